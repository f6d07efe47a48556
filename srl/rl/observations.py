"""What the policy sees: observation wrappers around a :class:`srl.rl.task.SceneTask`.

- :class:`GroundTruthObservation`: the scene's true state (``info["state"]``, e.g. hand xyz in metres);
- :class:`EncoderObservation`: a frozen encoder applied to the rendered frame (learned or random encoder);
- pixels: no wrapper, the uint8 ``(H, W, 3)`` frame itself (stable-baselines3's ``CnnPolicy`` transposes it).

Every obs type renders the frame (the scene always does): only what the policy is given differs.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch


class GroundTruthObservation(gym.ObservationWrapper):
    def __init__(self, env: gym.Env, state_dim: int):
        super().__init__(env)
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
