"""Scene registry.

Every scene is a Gymnasium environment (see :mod:`sim.scenes.base` for the contract the recorder relies
on).  ``make_env(name, **kwargs)`` builds one; ``make_policy(name, env, rng)`` builds its exploration
policy.  Scene modules are imported lazily so that importing :mod:`sim` stays cheap.
"""

from __future__ import annotations

import importlib

# dataset/scene name -> (module, env factory kwargs)
SCENES: dict[str, tuple[str, dict]] = {
    "mobile_robot": ("sim.scenes.mobile_robot", {}),
    "static_button_distractors": ("sim.scenes.arm", {"variant": "static_button_distractors"}),
    "complex_3d": ("sim.scenes.arm", {"variant": "complex_3d"}),
    "colorful75": ("sim.scenes.arm", {"variant": "colorful75"}),
}


def _module(name: str):
    if name not in SCENES:
        raise KeyError(f"unknown scene {name!r}; known scenes: {', '.join(SCENES)}")
    return importlib.import_module(SCENES[name][0])


def make_env(name: str, **kwargs):
    """Build the Gymnasium environment of scene ``name`` (kwargs: image_size, steps, ...)."""
    mod = _module(name)
    return mod.make_env(**{**SCENES[name][1], **kwargs})


def scene_version(name: str) -> int:
    """The scene module's ``SCENE_VERSION``: bumped whenever a change alters what the scene records, so that
    datasets generated before the change are detected (``sim.generate`` and ``srl-train`` refuse them)."""
    return int(getattr(_module(name), "SCENE_VERSION", 1))


def make_policy(name: str, env, rng):
    """Build the exploration policy of scene ``name`` for ``env`` driven by ``numpy.random.Generator`` rng."""
    return _module(name).make_policy(env, rng)
