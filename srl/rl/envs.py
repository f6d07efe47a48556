"""The environments the RL job trains and evaluates on, built from a plain, picklable ``spec`` dict (so that
every ``SubprocVecEnv`` worker builds its own scene and, with ``encode=worker``, loads its own copy of the frozen
encoder).

``spec`` keys: ``scene``, ``scene_kwargs`` (the scene's options, e.g. a severity knob), ``image_size``,
``max_steps``, ``success``, ``actions`` (:mod:`srl.rl.actions`; absent: the scene's own), ``obs`` (a name of
:data:`srl.rl.observations.OBSERVATIONS`), ``state_dim``, ``run`` (learned: the run folder), ``random`` (random:
backbone, state_dim, seed), ``threads`` (torch threads per worker).
"""

from __future__ import annotations

import torch
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

from sim.scenes import make_env as make_scene
from srl.rl.actions import with_action_set
from srl.rl.observations import OBSERVATIONS
from srl.rl.task import SceneTask
from srl.rl.vec_encode import VecEncode

ENCODE = ("worker", "main")      # where a frozen encoder runs (make_vec_env)
#: the raw frame, what the envs return when the encoder runs in the main process (the type with no wrapper)
FRAME_OBS = next(name for name, kind in OBSERVATIONS.items() if not kind.vector)


def make_env(spec: dict):
    """One task env: the scene, :class:`~srl.rl.task.SceneTask`, then the observation wrapper of ``spec["obs"]``."""
    torch.set_num_threads(int(spec.get("threads") or 1))
    scene = make_scene(spec["scene"], image_size=int(spec["image_size"]), **(spec.get("scene_kwargs") or {}))
    scene = with_action_set(scene, spec.get("actions", "native"))
    env = SceneTask(scene, spec["scene"],
                    int(spec["max_steps"]), spec.get("success", "end"))
    kind = OBSERVATIONS[spec["obs"]]
    return kind.wrap(env, make_encoder(spec)) if kind.encoder is not None else kind.wrap(env, spec)


def make_encoder(spec: dict):
    """The frozen encoder of an obs type that has one (``obs=learned``: the run folder's; ``obs=random``)."""
    obs = spec["obs"]
    if obs not in OBSERVATIONS or OBSERVATIONS[obs].encoder is None:
        known = ", ".join(n for n, k in OBSERVATIONS.items() if k.encoder is not None)
        raise ValueError(f"obs.name: {obs!r} has no encoder; expected one of {known}")
    return OBSERVATIONS[obs].encoder(spec)


class _EnvFn:
    """Picklable env factory (a closure would not survive every start method)."""

    def __init__(self, spec: dict):
        self.spec = dict(spec)

    def __call__(self):
        return make_env(self.spec)


def make_vec_env(spec: dict, n_envs: int, seed: int, kind: str = "subproc", encode: str = "main"):
    """``n_envs`` task envs in a ``SubprocVecEnv`` (``kind="subproc"``) or ``DummyVecEnv`` (``"dummy"``), with
    ``VecMonitor`` (episode returns for the logged return curve). Env ``i`` is seeded ``seed + i``.
    ``encode`` (obs learned/random only): ``worker`` — each env applies the frozen encoder to its own frame;
    ``main`` — the envs return frames and :class:`srl.rl.vec_encode.VecEncode` encodes them in this process as
    one batch per step."""

    if kind not in ("subproc", "dummy"):
        raise ValueError(f"vec_env: expected subproc or dummy, got {kind!r}")
    if encode not in ENCODE:
        raise ValueError(f"encode: expected {' or '.join(ENCODE)}, got {encode!r}")
    in_main = encode == "main" and OBSERVATIONS[spec["obs"]].encoder is not None
    fns = [_EnvFn({**spec, "obs": FRAME_OBS} if in_main else spec) for _ in range(int(n_envs))]
    venv = SubprocVecEnv(fns, start_method="forkserver") if kind == "subproc" else DummyVecEnv(fns)
    venv.seed(int(seed))
    venv = VecMonitor(venv, info_keywords=("is_success", "touched_any"))
    if in_main:
        venv = VecEncode(venv, make_encoder(spec))
    return venv
