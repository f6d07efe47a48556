"""The environments the RL job trains and evaluates on, built from a plain, picklable ``spec`` dict (so that
every ``SubprocVecEnv`` worker builds its own scene and, with ``encode=worker``, loads its own copy of the frozen
encoder).

``spec`` keys: ``scene``, ``image_size``, ``max_steps``, ``success``, ``obs`` (ground_truth | learned |
pixels | random), ``state_dim``, ``run`` (learned: the run folder), ``random`` (random: backbone, state_dim,
seed), ``threads`` (torch threads per worker).
"""

from __future__ import annotations

OBS_TYPES = ("ground_truth", "learned", "pixels", "random")
ENCODED = ("learned", "random")  # the obs types with a frozen encoder
ENCODE = ("worker", "main")      # where that encoder runs (make_vec_env)


def make_env(spec: dict):
    """One task env: the scene, :class:`~srl.rl.task.SceneTask`, then the observation wrapper of ``spec["obs"]``."""
    import torch

    from sim.scenes import make_env as make_scene
    from srl.rl.observations import EncoderObservation, GroundTruthObservation
    from srl.rl.task import SceneTask

    torch.set_num_threads(int(spec.get("threads") or 1))
    env = SceneTask(make_scene(spec["scene"], image_size=int(spec["image_size"])), spec["scene"],
                    int(spec["max_steps"]), spec.get("success", "end"))
    obs = spec["obs"]
    if obs == "ground_truth":
        return GroundTruthObservation(env, int(spec["state_dim"]))
    if obs == "pixels":
        return env
    return EncoderObservation(env, make_encoder(spec))


def make_encoder(spec: dict):
    """The frozen encoder of an ``obs=learned`` (the run folder's) or ``obs=random`` spec."""
    obs = spec["obs"]
    if obs == "learned":
        from srl.rl.encoders import load_learned

        return load_learned(spec["run"])
    if obs == "random":
        from srl.rl.encoders import random_encoder

        r = spec["random"]
        return random_encoder(r["backbone"], int(r["state_dim"]), int(spec["image_size"]), int(r["seed"]))
    raise ValueError(f"obs.name: unknown observation {obs!r}; expected one of {', '.join(OBS_TYPES)}")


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
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    if kind not in ("subproc", "dummy"):
        raise ValueError(f"vec_env: expected subproc or dummy, got {kind!r}")
    if encode not in ENCODE:
        raise ValueError(f"encode: expected {' or '.join(ENCODE)}, got {encode!r}")
    in_main = encode == "main" and spec["obs"] in ENCODED
    fns = [_EnvFn({**spec, "obs": "pixels"} if in_main else spec) for _ in range(int(n_envs))]
    venv = SubprocVecEnv(fns, start_method="forkserver") if kind == "subproc" else DummyVecEnv(fns)
    venv.seed(int(seed))
    venv = VecMonitor(venv, info_keywords=("is_success", "touched_any"))
    if in_main:
        from srl.rl.vec_encode import VecEncode

        venv = VecEncode(venv, make_encoder(spec))
    return venv
