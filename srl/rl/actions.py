"""The RL task's action set (``env.actions``): the scene's own (``native``), or dataset 2's 26 discrete moves on a
continuous arm scene (``discrete``: every non-zero vector of {-0.05, 0, 0.05}^3 m, the table the scene itself
records for dataset 2, inside the continuous scenes' bound of 0.068 m per axis).

The scenes stay as they are (their datasets are versioned); this only changes what the policy chooses from. Issue 37:
the fallback for the RL ladders when PPO with continuous actions does not reach its budget's bar.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

ACTION_SETS = ("native", "discrete")


class DiscreteMoves(gym.ActionWrapper):
    """A continuous scene driven by a table of moves: action ``i`` is the row ``table[i]``."""

    def __init__(self, env: gym.Env, table: np.ndarray):
        super().__init__(env)
        self.table = np.asarray(table, dtype=np.float32)
        low, high = env.action_space.low, env.action_space.high
        if self.table.ndim != 2 or self.table.shape[1] != low.shape[0] or (self.table < low).any() or \
                (self.table > high).any():
            raise ValueError(f"env.actions: the move table {self.table.shape} does not fit the scene's action space "
                             f"{env.action_space}")
        self.action_space = gym.spaces.Discrete(len(self.table))

    def action(self, action) -> np.ndarray:
        return self.table[int(action)].copy()


def with_action_set(env: gym.Env, name: str) -> gym.Env:
    """``env`` with the action set ``name`` (:data:`ACTION_SETS`); a bad name or scene is a one-line ValueError."""
    if name == "native":
        return env
    if name != "discrete":
        raise ValueError(f"env.actions: expected one of {', '.join(ACTION_SETS)}, got {name!r}")
    scene = env.unwrapped
    if getattr(scene, "action_kind", None) != "continuous" or getattr(scene, "ACTIONS", None) is None:
        raise ValueError("env.actions: discrete is for a continuous arm scene (complex_3d, colorful75); this scene's "
                         f"actions are {getattr(scene, 'action_kind', 'unknown')!r} already")
    return DiscreteMoves(env, scene.ACTIONS)
