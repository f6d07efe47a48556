"""Encoders, one file each, registered by name in :data:`BACKBONES` (:mod:`srl.backbones.registry`).

Every module of this package is imported here, so a new encoder file registers itself
(``@register_backbone(...)``) without being named anywhere else (docs/extending.md). Plain PyTorch.
"""

from __future__ import annotations

import importlib
import pkgutil

from srl.backbones.base import IMAGENET_MEAN, IMAGENET_STD, FreezableEncoder, parse_pretrained, preprocess
from srl.backbones.registry import BACKBONES, Backbone, build_encoder, default_backbone, register_backbone

for _info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
    importlib.import_module(f"{__name__}.{_info.name}")

from srl.backbones.cnn import CNNEncoder  # noqa: E402
from srl.backbones.resnet import RESNET_CHILDREN, ResNetEncoder  # noqa: E402

__all__ = ["BACKBONES", "IMAGENET_MEAN", "IMAGENET_STD", "RESNET_CHILDREN", "Backbone", "CNNEncoder",
           "FreezableEncoder", "ResNetEncoder", "build_encoder", "default_backbone", "parse_pretrained", "preprocess",
           "register_backbone"]
