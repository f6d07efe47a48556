"""The method registry: name (``method.name``) -> what the method trains on, whether it trains, how its system
is built and loaded back. One entry per method file of :mod:`srl.methods`, added with :func:`register_method`;
the builders (:mod:`srl.run.build`), the training job, ``srl-evaluate`` and the config checks read it.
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
    - ``build(cfg, dm, encoder, settings)``: the system, from the composed config, the set-up DataModule, the
      encoder's keyword arguments (:func:`srl.run.build.encoder_kwargs`) and what ``check`` returned; None for a
      method with no model (the ground truth);
    - ``module``: the LightningModule class its checkpoints load into (``srl-evaluate``), or None when nothing is
      saved;
    - ``refit``: ``srl-evaluate`` rebuilds it from the training frames instead (deterministic: pixels, PCA);
    - ``priors``: it reads the ``priors.*`` config (weights, reference point: :class:`srl.priors.PriorSettings`);
    - ``check(cfg)``: its own config checks, run once before any work; raise ``ValueError("<key>: <message>")``;
      what it returns (the priors method: its :class:`srl.priors.PriorSettings`; None for most) is the method's
      settings, handed to the DataModule's builder, ``check_data`` and ``build``;
    - ``uses_labels``: it reads the ground-truth states (the supervised encoder, the ground truth itself): ranked
      apart from the unsupervised methods;
    - ``check_data(cfg, dm, settings)``: its checks against the set-up dataset (e.g. a loss that needs actions on a
      dataset without any), run by :func:`srl.run.build.build_module` before the build; the same kind of error.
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
    uses_labels: bool = False


METHODS: dict[str, Method] = {}


def register_method(method: Method) -> Method:
    if method.data not in ("transitions", "frames"):
        raise ValueError(f"method {method.name!r}: data must be 'transitions' or 'frames', got {method.data!r}")
    if method.name in METHODS and METHODS[method.name] != method:
        raise ValueError(f"method {method.name!r} is already registered")
    METHODS[method.name] = method
    return method
