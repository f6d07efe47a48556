"""The frozen encoder applied in the main process to the frames of the whole vector at once (``encode=main``):
the env workers only render (obs=pixels), and :class:`VecEncode` encodes the ``n_envs`` frames of a step (and
the terminal frames of the episodes that ended, which PPO bootstraps from) as one batch. The same encoder on
the same frames as :class:`srl.rl.observations.EncoderObservation` in each worker (``encode=worker``): the
observations are equal up to float rounding of a batch of several frames against one at a time.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.vec_env import VecEnvWrapper


class VecEncode(VecEnvWrapper):
    def __init__(self, venv, encoder):
        self.encoder = encoder
        shape = venv.observation_space.shape
        with torch.no_grad():
            dim = encoder.encode(torch.zeros((1, *shape), dtype=torch.uint8)).shape[-1]
        super().__init__(venv, observation_space=gym.spaces.Box(-np.inf, np.inf, shape=(int(dim),),
                                                                dtype=np.float32))

    def _encode(self, frames: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            s = self.encoder.encode(torch.from_numpy(np.ascontiguousarray(frames)))
        return s.numpy().astype(np.float32)

    def reset(self):
        return self._encode(self.venv.reset())

    def step_wait(self):
        frames, rewards, dones, infos = self.venv.step_wait()
        ended = [i for i, info in enumerate(infos) if "terminal_observation" in info]
        batch = np.concatenate([frames, np.stack([infos[i]["terminal_observation"] for i in ended])]) \
            if ended else frames
        states = self._encode(batch)
        for k, i in enumerate(ended):
            infos[i]["terminal_observation"] = states[len(frames) + k]
        return states[:len(frames)], rewards, dones, infos
