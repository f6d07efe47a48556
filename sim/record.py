"""Record a dataset with a scene's exploration policy (the library under ``srl-generate``).

:func:`generate_dataset` (plain arguments) writes a dataset folder; :func:`generate_from_config` takes a config
with the keys of ``conf/generate.yaml``.

Episode ``i`` is recorded with an env seed and a policy generator derived from ``(seed, i)`` by
``numpy.random.SeedSequence``, so the output does not depend on the number of workers.  Each worker
process builds its scene once and records many episodes; ``workers=1`` records in this process.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
import time
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from sim import scenes
from sim.dataset_reader import load_dataset
from sim.dataset_writer import DatasetWriter
from sim.format import EXTRA_PREFIX, DatasetError, image_size_problem
from sim.leftovers import remove_stale

#: generator-config keys that define a dataset (compared when the target folder exists)
CONFIG_KEYS = ("name", "scene", "episodes", "steps", "image_size", "seed", "scene_kwargs", "scene_version")


# -------------------------------------------------------------------------------------------- seeding
def episode_seeds(seed: int, episode: int) -> tuple[int, np.random.Generator]:
    """(env reset seed, policy generator) of ``episode``; depends on ``(seed, episode)`` only."""
    env_seed = int(np.random.SeedSequence(seed, spawn_key=(episode, 0)).generate_state(1, np.uint32)[0])
    policy_rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(episode, 1)))
    return env_seed, policy_rng


# -------------------------------------------------------------------------------------------- recording
def record_episode(env, scene: str, episode: int, steps: int, seed: int, on_frame=None) -> dict[str, np.ndarray]:
    """Record one episode: frame 0 from ``reset``, then ``steps - 1`` policy actions.

    Returns ``{"frames": (T, H, W, 3) uint8, "episode", "step", "action", "action_id", "reward",
    "state", "extra_<name>"...}`` (``action[t]`` is the action between frame t and t + 1; the last
    frame has action 0 and action_id -1).
    """
    env_seed, rng = episode_seeds(seed, episode)
    obs, info = env.reset(seed=env_seed)
    policy = scenes.make_policy(scene, env, rng)
    obs = np.asarray(obs)
    frames = np.empty((steps, *obs.shape), dtype=np.uint8)
    action = np.zeros((steps, env.action_dim), dtype=np.float32)
    action_id = np.full(steps, -1, dtype=np.int64)
    reward = np.empty(steps, dtype=np.float32)
    state = np.empty((steps, env.state_dim), dtype=np.float32)
    extras = {k: np.empty((steps, *np.shape(v)), dtype=np.asarray(v).dtype) for k, v in info["extras"].items()}

    def put(t, obs, r, info):
        frames[t] = obs
        reward[t] = r
        state[t] = info["state"]
        for k, v in info["extras"].items():
            extras[k][t] = v
        if on_frame is not None:
            on_frame()

    put(0, obs, info["reward"], info)
    for t in range(steps - 1):
        a = policy.act(obs, info)
        action[t] = env.action_vector(a)
        action_id[t] = env.action_index(a)
        obs, r, _terminated, _truncated, info = env.step(a)
        put(t + 1, obs, r, info)
    out = {
        "frames": frames,
        "episode": np.full(steps, episode, dtype=np.int32),
        "step": np.arange(steps, dtype=np.int32),
        "action": action,
        "action_id": action_id,
        "reward": reward,
        "state": state,
    }
    out.update({EXTRA_PREFIX + k: v for k, v in extras.items()})
    return out


def scene_meta(env) -> dict[str, Any]:
    """The scene-describing part of ``dataset.json``."""
    table = getattr(env, "action_table", None)
    return {
        "state_dim": int(env.state_dim),
        "state_names": list(env.state_names),
        "action_kind": env.action_kind,
        "action_dim": int(env.action_dim),
        "action_table": None if table is None else np.asarray(table).tolist(),
        "reward_meaning": dict(env.reward_meaning),
        "reference_points": dict(env.reference_points),
        "camera": dict(env.camera),
    }


# worker-process state (one scene per process)
_WORKER: dict[str, Any] = {}


def _worker_init(scene: str, image_size: int, scene_kwargs: dict, steps: int, seed: int, ready) -> None:
    try:
        _WORKER.update(env=scenes.make_env(scene, image_size=image_size, **scene_kwargs), scene=scene,
                       steps=steps, seed=seed, error=None)
    except Exception as e:  # reported by the first task instead of killing the pool
        _WORKER.update(env=None, error=f"{type(e).__name__}: {e}")
    ready.put(os.getpid())


def _worker_episode(episode: int) -> dict[str, np.ndarray]:
    if _WORKER["error"] is not None:
        raise RuntimeError(f"scene {_WORKER.get('scene')!r} failed to build in a worker: {_WORKER['error']}")
    return record_episode(_WORKER["env"], _WORKER["scene"], episode, _WORKER["steps"], _WORKER["seed"])


def _mp_context():
    methods = mp.get_all_start_methods()
    return mp.get_context("forkserver" if "forkserver" in methods else "spawn")


class _Recorder:
    """Yields recorded episodes in order, from this process (workers=1) or a pool of workers."""

    def __init__(self, scene: str, episodes: int, steps: int, image_size: int, seed: int, workers: int,
                 scene_kwargs: dict, on_frame=None):
        self.args = (scene, episodes, steps, image_size, seed, workers, scene_kwargs)
        self.on_frame = on_frame
        self.env = None
        self.pool = None

    def start(self):
        """Build the scene (in every worker); returns an env of this process for the metadata."""
        scene, episodes, steps, image_size, seed, workers, scene_kwargs = self.args
        self.env = scenes.make_env(scene, image_size=image_size, **scene_kwargs)
        if workers > 1:
            ctx = _mp_context()
            ready = ctx.SimpleQueue()
            self.pool = ctx.Pool(workers, initializer=_worker_init,
                                 initargs=(scene, image_size, scene_kwargs, steps, seed, ready))
            for _ in range(workers):  # wait until every worker has built its scene
                ready.get()
        return self.env

    def __iter__(self) -> Iterator[dict[str, np.ndarray]]:
        scene, episodes, steps, image_size, seed, workers, scene_kwargs = self.args
        if self.pool is None:
            for i in range(episodes):
                yield record_episode(self.env, scene, i, steps, seed, on_frame=self.on_frame)
        else:
            yield from self.pool.imap(_worker_episode, range(episodes), chunksize=1)

    def close(self):
        if self.pool is not None:
            self.pool.terminate()
            self.pool.join()
            self.pool = None
        if self.env is not None:
            self.env.close()
            self.env = None


# -------------------------------------------------------------------------------------------- API
class GenerateError(ValueError):
    """A bad generation argument (the message starts with its name): the user's to fix."""


def _check_args(scene, episodes, steps, image_size, workers):
    if scene not in scenes.SCENES:
        raise GenerateError(f"unknown scene {scene!r}; known scenes: {', '.join(scenes.SCENES)}")
    for name, value, low in (("episodes", episodes, 1), ("steps", steps, 2), ("image_size", image_size, 16),
                             ("workers", workers, 1)):
        if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < low:
            raise GenerateError(f"{name} must be an integer >= {low}, got {value!r}")


def generate_dataset(
    scene: str,
    out_dir: str | os.PathLike,
    episodes: int,
    steps: int,
    image_size: int = 64,
    seed: int = 0,
    workers: int = 1,
    name: str | None = None,
    progress: bool = False,
    overwrite: bool = False,
    preview: bool = False,
    scene_kwargs: dict | None = None,
    quiet: bool = False,
) -> Path:
    """Record ``episodes`` x ``steps`` frames of ``scene`` into the dataset folder ``out_dir``.

    If ``out_dir`` already holds a valid dataset with the same generator config it is returned as it is
    ("exists, skipping"); if its config differs (or it is not a valid dataset) a :class:`DatasetError`
    asks for ``overwrite=True``, which regenerates it.  Returns the dataset folder.
    """
    _check_args(scene, episodes, steps, image_size, workers)
    out_dir = Path(out_dir).resolve()
    name = name or out_dir.name
    scene_kwargs = dict(scene_kwargs or {})
    config = {"name": name, "scene": scene, "episodes": int(episodes), "steps": int(steps),
              "image_size": int(image_size), "seed": int(seed), "scene_kwargs": scene_kwargs,
              "scene_version": scenes.scene_version(scene)}
    say = (lambda *a: None) if quiet else print
    remove_stale(out_dir, say=say)  # scratch folders of a killed earlier run (sim/leftovers.py)

    if out_dir.exists():
        try:
            existing = load_dataset(out_dir, verify_checksums=False)
            old = {k: existing.meta["generator"].get(k) for k in CONFIG_KEYS}
            old["scene_version"] = scenes.recorded_scene_version(existing.meta)
            problem = None if old == config else f"it was generated with {_diff(old, config)}"
        except DatasetError as e:
            problem = f"it is not a valid dataset ({e})"
        if problem is None and not overwrite:
            say(f"{out_dir}: exists, skipping (same generator config; overwrite=true regenerates it)")
            return out_dir
        problem = problem or "overwrite=true was given"

        if not overwrite:
            raise DatasetError(f"{out_dir}: already exists and {problem}; pass overwrite=true to replace it")
        say(f"{out_dir}: exists and {problem}; overwriting")

    num_frames = episodes * steps
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=num_frames, unit="frame", desc=name, dynamic_ncols=True, file=sys.stderr)
    on_frame = bar.update if (bar is not None and workers == 1) else None
    rec = _Recorder(scene, episodes, steps, image_size, seed, workers, scene_kwargs, on_frame=on_frame)
    t_start = time.perf_counter()
    rewards: Counter = Counter()
    try:
        env = rec.start()
        meta = {"name": name, "scene": scene, "generator": {**config, "workers": int(workers)}, **scene_meta(env)}
        t_ready = time.perf_counter()
        with DatasetWriter(out_dir, num_frames=num_frames, image_size=image_size, overwrite=True) as writer:
            for ep in rec:
                frames = ep.pop("frames")
                writer.add_episode(frames, ep)
                rewards.update(ep["reward"].tolist())
                if bar is not None and on_frame is None:
                    bar.update(len(frames))
            t_recorded = time.perf_counter()
            rec.close()
            # not part of any checksum: how fast the frames were recorded (after the scene(s) were built,
            # including streaming them into frames.npy, excluding arrays.npz/dataset.json/preview)
            meta["timing"] = {
                "startup_s": round(t_ready - t_start, 4),
                "record_s": round(t_recorded - t_ready, 4),
                "frames_per_s": round(num_frames / max(t_recorded - t_ready, 1e-9), 2),
            }

            def finish(tmp: Path) -> None:
                if preview:
                    from sim.preview import make_preview

                    make_preview(tmp, tmp / "preview.png")

            writer.commit(meta, before_commit=finish)
    finally:
        rec.close()
        if bar is not None:
            bar.close()
    t_end = time.perf_counter()
    counts = ", ".join(f"{v:g}: {c}" for v, c in sorted(rewards.items()))
    say(f"{out_dir}: {num_frames} frames ({episodes} episodes x {steps} steps, {image_size}px), "
        f"rewards {{{counts}}}, {t_end - t_start:.1f} s (start-up {t_ready - t_start:.1f} s), "
        f"{num_frames / (t_end - t_start):.0f} frames/s overall with {workers} worker(s)")
    return out_dir


def _diff(old: dict, new: dict) -> str:
    parts = [f"{k}={old.get(k)!r} (now {new.get(k)!r})" for k in new if old.get(k) != new.get(k)]
    return ", ".join(parts)


def generate_from_config(cfg) -> Path:
    """Generate from a config with the keys of ``conf/generate.yaml`` (a DictConfig or a plain dict).

    ``dataset.dir`` (already interpolated) is the output folder; a relative one is taken relative to the
    launch directory (Hydra's original working directory when run under Hydra).
    """
    ds = cfg["dataset"]
    size = cfg["image_size"]
    problem = image_size_problem(size) if isinstance(size, int) and size >= 16 else None  # < 16: _check_args
    if problem:  # a dataset srl-train would refuse: not written at all
        raise GenerateError(f"image_size {problem} (srl-train's rule)")
    out_dir = _absolute(str(ds["dir"]))
    return generate_dataset(
        scene=ds["scene"], out_dir=out_dir, episodes=int(cfg["episodes"]), steps=int(cfg["steps"]),
        image_size=int(cfg["image_size"]), seed=int(cfg["seed"]), workers=int(cfg.get("workers", 1)),
        name=ds["name"], progress=bool(cfg.get("progress", False)), overwrite=bool(cfg.get("overwrite", False)),
        preview=bool(cfg.get("preview", False)), scene_kwargs=dict(ds.get("scene_kwargs", None) or {}),
    )


def _absolute(path: str) -> str:
    from hydra.core.hydra_config import HydraConfig
    from hydra.utils import to_absolute_path

    return to_absolute_path(path) if HydraConfig.initialized() else os.path.abspath(path)


