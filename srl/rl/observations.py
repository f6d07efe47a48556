"""What the policy sees: observation wrappers around a :class:`srl.rl.task.SceneTask`.

- :class:`GroundTruthObservation`: the scene's true state (``info["state"]``, e.g. hand xyz in metres);
- :class:`EncoderObservation`: a frozen encoder applied to the rendered frame (learned or random encoder);
- pixels: no wrapper, the uint8 ``(H, W, 3)`` frame itself (stable-baselines3's ``CnnPolicy`` transposes it).

Every obs type but the ground truth renders the frame: :class:`GroundTruthObservation` turns the scene's rendering
off (``render_frames``, :mod:`sim.scenes.contract`), since its policy reads only ``info["state"]``; states, rewards
and the scene's random streams are those of a rendering scene (tested).

:data:`OBSERVATIONS` registers each type (``obs=<name>``, ``conf/obs/<name>.yaml``) with what it wraps the task in,
its frozen encoder (``learned``: the run folder's, :func:`srl.rl.encoders.load_learned`; ``random``: a fresh one),
and what it reads of the config; the env builders (:mod:`srl.rl.envs`) and the RL job read it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import torch


class GroundTruthObservation(gym.ObservationWrapper):
    def __init__(self, env: gym.Env, state_dim: int):
        super().__init__(env)
        env.unwrapped.render_frames = False  # the frame is never read: no getCameraImage per step
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(int(state_dim),), dtype=np.float32)
        self._state = np.zeros(int(state_dim), np.float32)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._state = np.asarray(info["state"], np.float32)
        return self.observation(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._state = np.asarray(info["state"], np.float32)
        return self.observation(obs), reward, terminated, truncated, info

    def observation(self, observation):
        return self._state.copy()


class EncoderObservation(gym.ObservationWrapper):
    """``encoder.encode`` (uint8 frames -> states) on each frame, one frame at a time, without gradients."""

    def __init__(self, env: gym.Env, encoder):
        super().__init__(env)
        self.encoder = encoder
        size = env.observation_space.shape
        with torch.no_grad():
            dim = encoder.encode(torch.zeros((1, *size), dtype=torch.uint8)).shape[-1]
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(int(dim),), dtype=np.float32)

    def observation(self, observation):
        with torch.no_grad():
            s = self.encoder.encode(torch.from_numpy(np.ascontiguousarray(observation))[None])
        return s[0].numpy().astype(np.float32)


@dataclass(frozen=True)
class ObservationType:
    """An ``obs=<name>``: ``wrap(env, spec)`` the observation wrapper around the task env (given ``encoder`` when the
    type has one); ``encoder(spec)`` its frozen encoder, or None; ``from_config(cfg, spec)`` what it adds to the env
    spec from the config; ``reads_run``: it needs ``run=<srl-train run folder>``; ``vector``: the policy sees a
    vector (then ``normalize_obs`` applies)."""

    name: str
    wrap: Callable
    encoder: Callable[[dict], object] | None = None
    from_config: Callable | None = None
    reads_run: bool = False
    vector: bool = True


OBSERVATIONS: dict[str, ObservationType] = {}


def register_observation(kind: ObservationType) -> ObservationType:
    if kind.name in OBSERVATIONS and OBSERVATIONS[kind.name] != kind:
        raise ValueError(f"observation {kind.name!r} is already registered")
    OBSERVATIONS[kind.name] = kind
    return kind


def _learned(spec: dict):
    from srl.rl.encoders import load_learned  # lazy: Lightning and the run's method, only where one is loaded

    return load_learned(spec["run"])


def _random(spec: dict):
    from srl.rl.encoders import random_encoder  # lazy: Lightning, only where an encoder is built

    r = spec["random"]
    return random_encoder(r["backbone"], int(r["state_dim"]), int(spec["image_size"]), int(r["seed"]))


def _random_spec(cfg, spec: dict) -> dict:
    return {"random": {"backbone": str(cfg.obs.backbone), "state_dim": int(cfg.obs.state_dim or spec["state_dim"]),
                       "seed": int(cfg.obs.encoder_seed if cfg.obs.encoder_seed is not None else cfg.seed)}}


register_observation(ObservationType("ground_truth", wrap=lambda env, spec: GroundTruthObservation(
    env, int(spec["state_dim"]))))
register_observation(ObservationType("learned", wrap=EncoderObservation, encoder=_learned, reads_run=True))
register_observation(ObservationType("pixels", wrap=lambda env, spec: env, vector=False))
register_observation(ObservationType("random", wrap=EncoderObservation, encoder=_random, from_config=_random_spec))
