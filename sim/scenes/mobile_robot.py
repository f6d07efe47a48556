"""Dataset 1: a mobile robot in a square room with four coloured walls, seen from above.

Geometry (metres, z up; the image shows +x to the right and +y upwards):

- the floor inside the walls is the square ``[-1, 1] x [-1, 1]``; four walls 0.15 m thick and 0.15 m high
  surround it: **left** (x = -1) yellow, **top** (y = +1) red, **right** (x = +1) blue, **bottom**
  (y = -1) green.  The rewarded *top-left corner* is the one between the yellow and the red wall, as in
  the paper ("close to the yellow and red wall").
- the robot is a dark cylinder of radius 0.1 m moved kinematically in the plane (no dynamics): its centre
  stays in ``[-0.9, 0.9]^2``.  A move that would cross a wall stops the robot against it (per axis).
- ground truth state: the robot centre ``(x, y)``.

Actions: 16 discrete moves = 8 directions (0 deg = +x, counter-clockwise in 45 deg steps) x 2 step lengths
(0.1 m and 0.2 m, Euclidean length of the move).  Action ``k`` is direction ``k % 8`` with length
``STEP_LENGTHS[k // 8]``; see :data:`ACTIONS`.

Reward of a frame:

- ``+10`` when the robot centre is in the top-left corner region ``x <= -0.5 and y >= 0.5`` (this wins
  over the wall penalty; the region touches two walls);
- ``-1`` when the robot touches a wall (its centre is on the ``[-0.9, 0.9]`` bound of either axis);
- ``0`` otherwise.

Reference point ``"corner"``: point ``(-0.7, 0.7)`` with tolerance ``(0.2, 0.2)`` per axis, i.e. exactly
the rewarded region.

Extras: ``wall_contact`` uint8 (4,): contact flags for the (left, top, right, bottom) walls.

Exploration policy: uniformly random actions with persistence (the previous action is repeated with
probability 0.8); after a bump the action is redrawn with probability 0.5, so walls get touched without
the robot spending whole sequences pressed against one.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pybullet as p

from sim.scenes.contract import observed_frame

HALF = 1.0  # half side of the floor inside the walls
WALL_THICKNESS = 0.15
WALL_HEIGHT = 0.15
ROBOT_RADIUS = 0.1
ROBOT_HEIGHT = 0.08
LIMIT = HALF - ROBOT_RADIUS  # the robot centre stays in [-LIMIT, LIMIT]^2
CORNER_BOUND = 0.5  # rewarded region: x <= -CORNER_BOUND and y >= CORNER_BOUND
STEP_LENGTHS = (0.1, 0.2)

_ANGLES = [k * math.pi / 4 for k in range(8)]
ACTIONS = np.array(
    [[length * math.cos(a), length * math.sin(a)] for length in STEP_LENGTHS for a in _ANGLES],
    dtype=np.float32,
)
ACTIONS[np.abs(ACTIONS) < 1e-7] = 0.0

WALL_COLORS = {  # name -> (rgba, centre xy, half extents xy)
    "left": ((1.0, 0.85, 0.0, 1.0), (-HALF - WALL_THICKNESS / 2, 0.0), (WALL_THICKNESS / 2, HALF + WALL_THICKNESS)),
    "top": ((0.9, 0.1, 0.1, 1.0), (0.0, HALF + WALL_THICKNESS / 2), (HALF, WALL_THICKNESS / 2)),
    "right": ((0.1, 0.3, 0.95, 1.0), (HALF + WALL_THICKNESS / 2, 0.0), (WALL_THICKNESS / 2, HALF + WALL_THICKNESS)),
    "bottom": ((0.1, 0.7, 0.2, 1.0), (0.0, -HALF - WALL_THICKNESS / 2), (HALF, WALL_THICKNESS / 2)),
}
FLOOR_COLOR = (0.75, 0.75, 0.75, 1.0)
ROBOT_COLOR = (0.15, 0.15, 0.15, 1.0)
CAMERA_HEIGHT = 5.0


class MobileRobotEnv(gym.Env):
    """Top-down view of a kinematic robot in a four-coloured room (see the module docstring)."""

    render_frames = True  # False: reset/step return a black frame, nothing rendered (sim.scenes.contract)

    metadata = {"render_modes": ["rgb_array"]}

    state_dim = 2
    state_names = ["x", "y"]
    action_kind = "discrete"
    action_dim = 2
    action_table = ACTIONS
    reward_meaning = {
        "10.0": "robot in the top-left corner (between the yellow and the red wall)",
        "-1.0": "robot touches a wall",
        "0.0": "anything else",
    }
    reference_points = {
        "corner": {
            "point": [-(LIMIT + CORNER_BOUND) / 2, (LIMIT + CORNER_BOUND) / 2],
            "tolerance": [(LIMIT - CORNER_BOUND) / 2, (LIMIT - CORNER_BOUND) / 2],
        }
    }

    def __init__(self, image_size: int = 64, steps: int | None = None):
        if image_size < 16:
            raise ValueError(f"image_size must be >= 16, got {image_size}")
        self.image_size = int(image_size)
        self.observation_space = gym.spaces.Box(0, 255, (self.image_size, self.image_size, 3), np.uint8)
        self.action_space = gym.spaces.Discrete(len(ACTIONS))
        self.client = p.connect(p.DIRECT)
        self._build()
        extent = HALF + WALL_THICKNESS + 0.05
        fov = math.degrees(2 * math.atan(extent / (CAMERA_HEIGHT - WALL_HEIGHT)))
        self._view = p.computeViewMatrix([0, 0, CAMERA_HEIGHT], [0, 0, 0], [0, 1, 0], physicsClientId=self.client)
        self._proj = p.computeProjectionMatrixFOV(fov, 1.0, 0.1, 10.0, physicsClientId=self.client)
        self.camera = {
            "view_matrix": list(self._view),
            "projection_matrix": list(self._proj),
            "width": self.image_size,
            "height": self.image_size,
            "eye": [0.0, 0.0, CAMERA_HEIGHT],
            "target": [0.0, 0.0, 0.0],
            "up": [0.0, 1.0, 0.0],
            "fov_deg": fov,
        }
        self.pos = np.zeros(2, dtype=np.float64)
        self._contact = np.zeros(4, dtype=np.uint8)

    # --- scene -----------------------------------------------------------------------------------
    def _box(self, half_extents, rgba, position):
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half_extents, rgbaColor=rgba, physicsClientId=self.client)
        return p.createMultiBody(0, -1, vis, basePosition=position, physicsClientId=self.client)

    def _build(self):
        outer = HALF + WALL_THICKNESS
        self._box([outer + 0.3, outer + 0.3, 0.005], FLOOR_COLOR, [0, 0, -0.005])
        for rgba, (cx, cy), (hx, hy) in WALL_COLORS.values():
            self._box([hx, hy, WALL_HEIGHT / 2], rgba, [cx, cy, WALL_HEIGHT / 2])
        vis = p.createVisualShape(
            p.GEOM_CYLINDER, radius=ROBOT_RADIUS, length=ROBOT_HEIGHT, rgbaColor=ROBOT_COLOR,
            physicsClientId=self.client,
        )
        self.robot = p.createMultiBody(0, -1, vis, basePosition=[0, 0, ROBOT_HEIGHT / 2], physicsClientId=self.client)

    def _place(self):
        p.resetBasePositionAndOrientation(
            self.robot, [float(self.pos[0]), float(self.pos[1]), ROBOT_HEIGHT / 2], [0, 0, 0, 1],
            physicsClientId=self.client,
        )

    def render_frame(self) -> np.ndarray:
        _, _, rgba, _, _ = p.getCameraImage(
            self.image_size, self.image_size, self._view, self._proj,
            lightDirection=[0.3, 0.2, 1.0], shadow=0, lightAmbientCoeff=0.6, lightDiffuseCoeff=0.5,
            lightSpecularCoeff=0.0, renderer=p.ER_TINY_RENDERER, flags=p.ER_NO_SEGMENTATION_MASK,
            physicsClientId=self.client,
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(self.image_size, self.image_size, 4)[:, :, :3].copy()

    # --- reward / info ---------------------------------------------------------------------------
    def _update_contact(self):
        x, y = self.pos
        eps = 1e-6
        self._contact[:] = (x <= -LIMIT + eps, y >= LIMIT - eps, x >= LIMIT - eps, y <= -LIMIT + eps)

    def reward(self) -> float:
        x, y = self.pos
        if x <= -CORNER_BOUND and y >= CORNER_BOUND:
            return 10.0
        if self._contact.any():
            return -1.0
        return 0.0

    def _info(self, reward: float) -> dict[str, Any]:
        return {
            "state": self.pos.astype(np.float32),
            "reward": reward,
            "extras": {"wall_contact": self._contact.copy()},
        }

    # --- gymnasium API -------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        start = None if options is None else options.get("start")
        if start is None:
            start = self.np_random.uniform(-LIMIT + 0.1, LIMIT - 0.1, size=2)
        self.pos = np.clip(np.asarray(start, dtype=np.float64), -LIMIT, LIMIT)
        self._update_contact()
        self._place()
        r = self.reward()
        return observed_frame(self), self._info(r)

    def step(self, action):
        self.pos = np.clip(self.pos + self.action_vector(action).astype(np.float64), -LIMIT, LIMIT)
        self._update_contact()
        self._place()
        r = self.reward()
        return observed_frame(self), r, False, False, self._info(r)

    def action_vector(self, action) -> np.ndarray:
        return ACTIONS[self.action_index(action)]

    def action_index(self, action) -> int:
        k = int(action)
        if not 0 <= k < len(ACTIONS):
            raise ValueError(f"action must be in [0, {len(ACTIONS)}), got {action!r}")
        return k

    def close(self):
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None


class PersistentRandomPolicy:
    """Random discrete actions; repeats the previous one with probability ``persistence``."""

    def __init__(self, num_actions: int, rng: np.random.Generator, persistence: float = 0.8,
                 redraw_after_bump: float = 0.5):
        self.num_actions = num_actions
        self.rng = rng
        self.persistence = persistence
        self.redraw_after_bump = redraw_after_bump
        self.prev: int | None = None

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> int:
        bumped = bool(np.any(info["extras"]["wall_contact"]))
        keep = self.prev is not None and self.rng.random() < self.persistence
        if keep and bumped and self.rng.random() < self.redraw_after_bump:
            keep = False
        if not keep:
            self.prev = int(self.rng.integers(self.num_actions))
        return self.prev


def make_env(**kwargs) -> MobileRobotEnv:
    return MobileRobotEnv(**kwargs)


def make_policy(env: MobileRobotEnv, rng: np.random.Generator) -> PersistentRandomPolicy:
    return PersistentRandomPolicy(len(env.action_table), rng)
