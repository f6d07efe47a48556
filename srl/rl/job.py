"""One RL job (``run(cfg)``): PPO (stable-baselines3) on a scene task with one observation type, then the
fixed evaluation; writes into the run folder (``cfg.run_dir``):

- ``rl.json``: ``status``, ``column`` (its table column, :func:`column_name`), the evaluation
  (``success_rate``, ``mean_return``, ``std_return``, ``touched_any_rate``, per-episode values),
  ``curve`` (the same evaluation every ``eval.every_steps`` steps during training, when set; PPO's
  learning rate is constant, so a point at ``n`` steps, taken after the update on those steps, is what a
  run with ``total_steps=n`` reports), the budget (``total_steps`` asked, ``steps_done``), the env, obs and PPO
  settings (``encode``: where the frozen encoder ran), ``train_wall_s``, ``wall_time_s`` and ``steps_per_s``;
  on failure ``status: failed`` and ``error``;
- ``logs/progress.csv`` and ``logs/events.out.tfevents.*``: the return curve (``rollout/ep_rew_mean``,
  ``rollout/success_rate``) and PPO's losses, per update;
- ``model.zip`` (the policy) and ``vecnormalize.pkl`` (observation statistics, when normalised).
"""

from __future__ import annotations

import time
from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf
from stable_baselines3 import PPO
from stable_baselines3.common.logger import configure
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecNormalize

from sim.scenes import make_env as make_scene
from srl.errors import CheckpointError
from srl.files import write_failure, write_json
from srl.rl.actions import ACTION_SETS, with_action_set
from srl.rl.encoders import run_info
from srl.rl.envs import ENCODE, make_vec_env
from srl.rl.observations import OBSERVATIONS
from srl.rl.rollouts import evaluate_policy
from srl.rl.sb3_callbacks import EvalCurve, ProgressBar


class RLConfigError(ValueError):
    """A bad value in the RL config; the message starts with the key."""


def build_spec(cfg: DictConfig) -> tuple[dict, dict | None]:
    """The env spec of :mod:`srl.rl.envs` from the config, and the run folder's info (obs=learned)."""
    obs = str(cfg.obs.name)
    if obs not in OBSERVATIONS:
        raise RLConfigError(f"obs: unknown observation {obs!r}; expected one of {', '.join(OBSERVATIONS)}")
    kind = OBSERVATIONS[obs]
    if int(cfg.total_steps) < 1:
        raise RLConfigError(f"total_steps: must be >= 1, got {cfg.total_steps}")
    if int(cfg.n_envs) < 1:
        raise RLConfigError(f"n_envs: must be >= 1, got {cfg.n_envs}")
    if str(cfg.encode) not in ENCODE:
        raise RLConfigError(f"encode: expected {' or '.join(ENCODE)}, got {cfg.encode!r}")
    scene_kwargs = cfg.env.get("scene_kwargs")
    scene_kwargs = {} if scene_kwargs is None else dict(OmegaConf.to_container(scene_kwargs, resolve=True))
    spec = {"scene": str(cfg.env.scene), "image_size": int(cfg.env.image_size), "max_steps": int(cfg.env.max_steps),
            "success": str(cfg.env.success), "obs": obs, "state_dim": int(cfg.env.state_dim),
            "threads": int(cfg.env_threads), "scene_kwargs": scene_kwargs,
            "actions": str(cfg.env.get("actions") or "native")}
    if spec["actions"] not in ACTION_SETS:
        raise RLConfigError(f"env.actions: expected one of {', '.join(ACTION_SETS)}, got {spec['actions']!r}")
    if scene_kwargs:  # the scene's own check of its options (e.g. a severity knob out of range): one line, now
        try:
            make_scene(spec["scene"], image_size=spec["image_size"], **scene_kwargs).close()
        except (TypeError, ValueError) as e:
            raise RLConfigError(f"env.scene_kwargs: {e}") from None
    if spec["actions"] != "native":  # an action set the scene cannot take: one line, now (not in a worker)
        scene = make_scene(spec["scene"], image_size=spec["image_size"], **scene_kwargs)
        try:
            with_action_set(scene, spec["actions"])
        except ValueError as e:
            raise RLConfigError(str(e)) from None
        finally:
            scene.close()
    info = None
    if kind.reads_run:
        if not cfg.run:
            raise RLConfigError("run: obs=learned needs run=<srl-train run folder>")
        path = Path(str(cfg.run)).expanduser().resolve()
        try:
            info = run_info(path)
        except CheckpointError as exc:  # the run folder's one-line error, under the key that named it
            raise RLConfigError(f"run={exc}") from None
        if info["scene"] != spec["scene"]:
            raise RLConfigError(f"run={path}: its encoder was trained on scene {info['scene']!r}, "
                                f"env={cfg.env.name} is scene {spec['scene']!r}")
        if info["scene_kwargs"] != scene_kwargs:  # e.g. a ladder level's encoder in another level's scene
            raise RLConfigError(f"env.scene_kwargs: {scene_kwargs} is not the scene options its encoder's data was "
                                f"made with ({info['scene_kwargs']}; run={path}): pass the same "
                                "+env.scene_kwargs.<key>=<value>")
        spec.update(run=str(path), image_size=info["image_size"])  # the encoder's input size
    elif cfg.run:
        readers = ", ".join(f"obs={n}" for n, k in OBSERVATIONS.items() if k.reads_run)
        raise RLConfigError(f"run: only {readers} reads a run folder (obs={obs})")
    if kind.from_config is not None:
        spec.update(kind.from_config(cfg, spec))
    return spec, info


PRIORS_COLUMN = {"five": "priors5", "four": "priors4"}


def column_name(cfg: DictConfig, info: dict | None) -> str:
    """The table column of a job: ``cfg.column`` if set, else the obs type, or for obs=learned the run's method
    (``priors5``/``priors4`` for the five/four priors, ``priors_<name>`` for other prior sets)."""
    if cfg.get("column"):
        return str(cfg.column)
    if info is None:
        return str(cfg.obs.name)
    if info["priors"] is not None:  # a method that reads priors.*: named by its prior set
        return PRIORS_COLUMN.get(info["priors"], f"priors_{info['priors']}")
    return info["method"]


def run(cfg: DictConfig) -> dict:
    """One RL job; returns what it wrote to ``rl.json``."""
    t0 = time.time()
    run_dir = Path(str(cfg.run_dir))
    venv = None
    try:
        spec, info = build_spec(cfg)


        run_dir.mkdir(parents=True, exist_ok=True)
        torch.set_num_threads(int(cfg.threads))
        set_random_seed(int(cfg.seed))
        venv = make_vec_env(spec, int(cfg.n_envs), seed=1000 * int(cfg.seed), kind=str(cfg.vec_env),
                            encode=str(cfg.encode))
        normalize = None
        if bool(cfg.normalize_obs) and OBSERVATIONS[spec["obs"]].vector:
            venv = normalize = VecNormalize(venv, norm_obs=True, norm_reward=False, clip_obs=10.0)
        ppo = OmegaConf.to_container(cfg.ppo, resolve=True)
        model = PPO(str(cfg.obs.policy), venv, seed=int(cfg.seed), verbose=0, device="cpu", **ppo)
        model.set_logger(configure(str(run_dir / "logs"), ["csv", "tensorboard"]))
        def evaluate(m):
            return evaluate_policy(m, spec, int(cfg.eval.episodes), int(cfg.eval.seed), normalize=normalize,
                                   deterministic=bool(cfg.eval.deterministic))

        curve = EvalCurve(evaluate, int(cfg.eval.every_steps or 0))
        callbacks = [curve] + ([ProgressBar()] if cfg.progress_bar else [])
        t1 = time.time()
        model.learn(total_timesteps=int(cfg.total_steps), callback=callbacks)
        train_wall = time.time() - t1 - curve.wall
        model.save(str(run_dir / "model.zip"))
        if normalize is not None:
            normalize.training = False
            normalize.save(str(run_dir / "vecnormalize.pkl"))
        venv.close()
        venv = None
        # the curve's evaluation at the end of training is the final one (same policy, statistics and seeds)
        ev = curve.last[1] if curve.last and curve.last[0] == model.num_timesteps else evaluate(model)
        out = {"status": "ok", "column": column_name(cfg, info), "success_rate": ev["success_rate"],
               "mean_return": ev["mean_return"],
               "std_return": ev["std_return"], "touched_any_rate": ev["touched_any_rate"], "eval": ev,
               "curve": curve.points,
               "budget": {"total_steps": int(cfg.total_steps), "steps_done": int(model.num_timesteps)},
               "env": {"name": str(cfg.env.name), **{k: v for k, v in spec.items() if k not in ("obs", "random")}},
               "obs": {"name": spec["obs"], "policy": str(cfg.obs.policy), "run": info, "random": spec.get("random")},
               "seed": int(cfg.seed), "n_envs": int(cfg.n_envs), "vec_env": str(cfg.vec_env),
               "encode": str(cfg.encode) if OBSERVATIONS[spec["obs"]].encoder is not None else None, "ppo": ppo,
               "normalize_obs": normalize is not None, "train_wall_s": round(train_wall, 2),
               "steps_per_s": round(model.num_timesteps / max(train_wall, 1e-9), 1),
               "wall_time_s": round(time.time() - t0, 2)}
        write_json(run_dir / "rl.json", out, "the RL job's results")
        print(f"[srl-rl] {spec['obs']} on {cfg.env.name}: success rate {out['success_rate']:.2f}, mean return "
              f"{out['mean_return']:.2f} over {ev['episodes']} evaluation episodes after {model.num_timesteps} "
              f"steps ({out['steps_per_s']:.0f} steps/s); run folder {run_dir}")
        return out
    except BaseException as exc:
        if not isinstance(exc, RLConfigError):
            write_failure(run_dir / "rl.json", exc, time.time() - t0)
        raise
    finally:
        if venv is not None:
            venv.close()
