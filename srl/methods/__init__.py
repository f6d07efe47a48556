"""Methods, one file each, registered by name in :data:`METHODS` (:mod:`srl.methods.registry`): the robotic
priors, the supervised and autoencoder baselines, and the representations with no training.

Every module of this package is imported here, so a new method file registers itself
(``register_method(Method(...))``) without being named anywhere else (docs/extending.md).
"""

from __future__ import annotations

import importlib
import pkgutil

from srl.methods.registry import METHODS, Method, register_method

for _info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
    importlib.import_module(f"{__name__}.{_info.name}")

__all__ = ["METHODS", "Method", "register_method"]
