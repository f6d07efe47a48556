"""A scene (``sim.scenes``) as an RL task: the dataset's own reward, episodes of the dataset's sequence length
from the scene's start distribution, the same action set, and a success flag.

The scenes themselves are untouched (their dataset behaviour is versioned by ``SCENE_VERSION``); this wrapper
only counts steps and reads the reward and ``info["state"]`` the scene already reports.

Success of an episode (``info["is_success"]`` on its last step, what stable-baselines3 averages into
``rollout/success_rate``):

- ``success: end`` (default): the last frame of the episode is a goal frame: the hand touches the button
  (arm scenes, reward 1) or the robot is in the top-left corner (mobile robot, reward 10), i.e. the policy
  reached the goal and stayed there;
- ``success: any``: at least one frame of the episode was a goal frame.

Both flags are reported in ``info`` at the end of every episode (``is_success``, ``touched_end``,
``touched_any``) and by the evaluation.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

# reward of a goal frame per scene module: arm scenes 1 (touching the button), mobile robot 10 (corner)
GOAL_REWARD = {"static_button_distractors": 1.0, "complex_3d": 1.0, "colorful75": 1.0, "mobile_robot": 10.0}
SUCCESS_MODES = ("end", "any")


class SceneTask(gym.Wrapper):
    """Time limit + success bookkeeping around a scene env. Observations stay the scene's (the frame);
    ``info["state"]`` (ground truth) is what :class:`srl.rl.observations.GroundTruthObservation` reads."""

    def __init__(self, env: gym.Env, scene: str, max_steps: int, success: str = "end"):
        super().__init__(env)
        if scene not in GOAL_REWARD:
            raise ValueError(f"env.scene: no RL task for scene {scene!r}; known: {', '.join(GOAL_REWARD)}")
        if int(max_steps) < 1:
            raise ValueError(f"env.max_steps: must be >= 1, got {max_steps}")
        if success not in SUCCESS_MODES:
            raise ValueError(f"env.success: expected one of {', '.join(SUCCESS_MODES)}, got {success!r}")
        self.scene = scene
        self.max_steps = int(max_steps)
        self.success = success
        self.goal_reward = GOAL_REWARD[scene]
        self._t = 0
        self._touched = False

    def _goal(self, reward: float) -> bool:
        return bool(np.isclose(reward, self.goal_reward))

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._t = 0
        self._touched = self._goal(info["reward"])
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(int(action) if np.ndim(action) == 0 else action)
        self._t += 1
        goal = self._goal(reward)
        self._touched |= goal
        if self._t >= self.max_steps:
            truncated = True
            info = dict(info, touched_end=goal, touched_any=self._touched,
                        is_success=goal if self.success == "end" else self._touched)
        return obs, float(reward), terminated, truncated, info
