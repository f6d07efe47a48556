"""The backbone registry: name -> encoder class, the number of children ``backbone.freeze`` counts, and what
they are (for messages). One entry per encoder file of :mod:`srl.backbones`, added with
:func:`register_backbone`; :func:`build_encoder` and the config checks (:mod:`srl.run.config`) read it.

No Lightning or Hydra here.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass

from torch import nn

from srl.backbones.base import check_state_dim, parse_pretrained

__all__ = ["BACKBONES", "Backbone", "build_encoder", "default_backbone", "register_backbone"]


@dataclass(frozen=True)
class Backbone:
    """One encoder family.

    ``depth``: how many leading children ``backbone.freeze`` can freeze (0..depth); ``children``: what they are,
    in words, for the error of an out-of-range freeze; ``pretrained``: whether the class takes a ``pretrained``
    argument (weights); ``input_norm``: whether it takes the input normalisation (``backbone.normalize``) as
    ``input_norm`` (weights trained on another normalisation convert it in their stem);
    ``auto_cache_min_freeze``: from which freeze depth ``backbone.frozen_cache=auto`` caches the frozen prefix
    (None: never automatically).
    """

    name: str
    cls: type[nn.Module]
    depth: int
    children: str
    pretrained: bool = False
    input_norm: bool = False
    auto_cache_min_freeze: int | None = None


BACKBONES: dict[str, Backbone] = {}


def register_backbone(name: str, *, depth: int, children: str, pretrained: bool = False, input_norm: bool = False,
                      auto_cache_min_freeze: int | None = None, default: bool = False) -> Callable[[type], type]:
    """Class decorator: register the encoder class under ``name`` (``backbone.name``); ``default``: it is the
    encoder a module built without naming one gets (one backbone says so: :func:`default_backbone`)."""

    def add(cls: type) -> type:
        if name in BACKBONES and BACKBONES[name].cls is not cls:
            raise ValueError(f"backbone {name!r} is already registered ({BACKBONES[name].cls.__name__})")
        cls.auto_cache_min_freeze = auto_cache_min_freeze
        BACKBONES[name] = Backbone(name, cls, int(depth), children, bool(pretrained), bool(input_norm),
                                   auto_cache_min_freeze)
        if default:
            _DEFAULT[:] = [name]
        return cls

    return add


_DEFAULT: list[str] = []


def default_backbone() -> str:
    """The name of the backbone registered with ``default=True`` (the project's default encoder, as
    ``conf/train.yaml``'s ``backbone`` default names it)."""
    if not _DEFAULT:
        raise RuntimeError("no backbone is registered with default=True")
    return _DEFAULT[0]


def build_encoder(name: str | None = None, state_dim: int = 3, freeze: int = 0,
                  pretrained: bool | str | os.PathLike = False, normalize: str | None = None, **kw) -> nn.Module:
    """The encoder registered as ``name``; extra keyword args go to its class (ResNet: ``hidden``; CNN:
    ``channels``, ``hidden``, ``strides``, ``pool_size``; EfficientNet-Lite0: ``hidden``, ``pool_size``).
    ``normalize``: the input normalisation (``preprocess``'s mode), given to the backbones that take it."""
    check_state_dim(state_dim)
    name = default_backbone() if name is None else name
    spec = BACKBONES.get(str(name))
    if spec is None:
        raise ValueError(f"unknown encoder backbone.name={name!r}; expected one of {', '.join(BACKBONES)}")
    if spec.input_norm and normalize is not None:
        kw["input_norm"] = normalize
    if spec.pretrained:
        kw["pretrained"] = pretrained
    elif parse_pretrained(pretrained) is not False:
        raise ValueError(f"backbone.pretrained={pretrained!r}: the {name!r} encoder has no pretrained weights")
    return spec.cls(state_dim=state_dim, freeze=freeze, **kw)
