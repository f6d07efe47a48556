"""The method registry: name (``method.name``) -> what the method trains on, whether it trains, how its system
is built and loaded back. One entry per method file of :mod:`srl.methods`, added with :func:`register_method`;
the builders (:mod:`srl.build`), the training job, ``srl-evaluate`` and the config checks read it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["METHODS", "Method", "register_method"]


@dataclass(frozen=True)
class Method:
    """One representation-learning method (or a representation with no training).

    - ``data``: what the DataModule yields, ``"transitions"`` (frame t, frame t+1, action, reward, ...) or
      ``"frames"``;
    - ``trains``: whether ``srl-train`` runs ``Trainer.fit`` (False: evaluated as built);
    - ``build(cfg, dm, encoder)``: the system, from the composed config, the set-up DataModule and the encoder's
      keyword arguments (:func:`srl.build.encoder_kwargs`); None for a method with no model (the ground truth);
    - ``module``: the LightningModule class its checkpoints load into (``srl-evaluate``), or None when nothing is
      saved;
    - ``refit``: ``srl-evaluate`` rebuilds it from the training frames instead (deterministic: pixels, PCA);
    - ``priors``: it reads the ``priors.*`` config (weights, reference point);
    - ``check(cfg)``: its own config checks; raise ``ValueError("<key>: <message>")``;
    - ``check_data(cfg, dm)``: its checks of the config against the set-up dataset (e.g. a loss that needs actions
      on a dataset without any), run by :func:`srl.build.build_module` before the build; the same kind of error.
    """

    name: str
    data: str
    trains: bool
    build: Callable | None = None
    module: type | None = None
    refit: bool = False
    priors: bool = False
    check: Callable | None = None
    check_data: Callable | None = None


METHODS: dict[str, Method] = {}


def register_method(method: Method) -> Method:
    if method.data not in ("transitions", "frames"):
        raise ValueError(f"method {method.name!r}: data must be 'transitions' or 'frames', got {method.data!r}")
    if method.name in METHODS and METHODS[method.name] != method:
        raise ValueError(f"method {method.name!r} is already registered")
    METHODS[method.name] = method
    return method
