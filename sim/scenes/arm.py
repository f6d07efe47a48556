"""Button-reaching arm scenes: the paper's datasets 2-4 rebuilt in PyBullet.

A KUKA iiwa (the operative, "left" arm) stands on a pedestal in front of a table with a red button, two
coloured cubes and a lever on it.  A fixed camera (:data:`CAM_EYE`, :data:`CAM_TARGET`, :data:`CAM_FOV`)
stands across the table, above it, facing the robot: the paper's head camera looked from behind the
arms, but an iiwa seen from behind hides its own hand, so ours looks from the front.  The hand moves
kinematically in Cartesian space (inverse kinematics + ``resetJointState``; no physics stepping), so
rendering dominates the cost of a step.

Variants (``make_env(variant=...)``):

- ``static_button_distractors`` (dataset 2): 26 discrete actions, every non-zero vector of
  {-0.05, 0, 0.05}^3 m (:data:`ACTIONS`); the cubes random-walk on the table and the lever angle
  random-walks during each sequence, as does the lever base (no distractor is static within a sequence:
  a static-per-sequence distractor is dataset 3's difficulty, the second arm).

  The paper's distractors "move randomly", which is what lets the priors ignore them.  We make that
  precise: the frame-to-frame motion of every distractor, relative to its spread, is larger than the
  hand's, i.e. E‖Δx‖² / (2 Var x) is 0.08-0.13 for the cubes, lever base and lever angle against 0.053
  for the hand (:data:`CUBE_STEP`, :data:`LEVER_STEP`; ``tests/test_arm_scenes.py`` checks it).  With
  slower distractors a distractor is a *cheaper* feature than the hand for the temporal-coherence prior
  (at 0.03 m per frame the ratio was 0.008, six times smoother than the hand), and the four priors
  encoded a cube or the lever instead of the hand's depth (see ``docs/results/2026-12-13-dataset2-v1-failure.md``).
- ``complex_3d`` (dataset 3): as 2 plus a second KUKA (the "right", non-operative arm) beside the first,
  static within a sequence and posed anew each sequence; continuous actions uniform in
  [-0.068, 0.068]^3 m.
- ``colorful75`` (dataset 4): as 3 plus domain randomisation per sequence (colours of table, floor,
  button, cubes, lever and both arms, and the light direction); every sequence starts at :data:`START`.

Severity knobs (``make_env`` keywords, ``scene_kwargs`` of a dataset; ``None`` = the variant's own scene, so every
preset records exactly the data it recorded before the knobs existed; ``tests/test_severity_knobs.py``):

- ``distractor_step`` (m), ``lever_step`` (rad): the distractors' per-frame random-walk std (0 allowed: placed anew
  each sequence, then still).  The walk draws its numbers at every step, so every step size shares them.
- ``second_arm`` (complex_3d, colorful75): ``false`` hides the second arm and its pedestal (the camera, actions and
  draws stay the variant's).  ``second_arm_spread`` s in [0, 1]: the second arm's pose is ``s * drawn + (1 - s) *
  centre`` (hand target and Euler angles; centre = :data:`SECOND_TARGET_CENTRE`, :data:`SECOND_EULER_CENTRE`): 0
  is one pose shared by every sequence, 1 is the variant's own per-sequence pose (the same draw at every s).
- ``randomization`` a in [0, 1] (static_button_distractors, complex_3d): colours and light direction are ``default
  + a * (random - default)`` with dataset 4's random colours and light, drawn at every a (0 = the variant's look).
  These draws come from a stream of their own (spawned from the reset seed, :data:`AUX_STREAM`), so that the
  variant's own draws (start pose, distractors, second arm) are those of the scene without the knob.

So the levels of a ladder (docs/dataset_format.md, ``sweeps/ladder_*.yaml``) share their common random numbers:
start pose, actions, hand path and rewards are equal at every level, and only the knob's quantity changes.

Geometry (world frame, metres; z up, the arm looks along +x):

- the action amplitudes are the paper's (0.05 m steps; 0.068 m continuous bound), not rescaled;
- camera: :data:`CAM_EYE`, :data:`CAM_TARGET`, :data:`CAM_FOV` (dataset 2); datasets 3-4 use the slightly
  wider :data:`CAM2_EYE`, :data:`CAM2_TARGET`, :data:`CAM2_FOV` so that the second arm stays in view;
- table top at z = :data:`TABLE_TOP`; operative arm base at :data:`ARM_BASE`, second arm at
  :data:`SECOND_ARM_BASE`;
- hand = the world position of the last link's frame (link 6 of the iiwa, the flange; the tool tip is
  ~0.048 m below it when pointing down).  The hand always points down.
- the hand target is clipped to the hard box :data:`HARD_LO`/:data:`HARD_HI` (keeps IK sane); the
  workspace box :data:`WORK_LO`/:data:`WORK_HI` lies inside it.  The lowest hand height
  :data:`Z_PRESS` puts the tool tip just above the button top, so "press" = hand at the floor of the box.

Rewards of a frame: ``-1`` when the hand is out of the workspace box or out of the camera's field of view
(:meth:`ArmButtonEnv.in_view`: the hand point, multiplied by the projection x view matrices, lies in
front of the camera with normalised device coordinates inside [-1, 1]^2), else ``1`` when the hand
touches the button (:meth:`ArmButtonEnv.touching`: |dx|, |dy| <= :data:`TOUCH_XY` from the button centre
and z <= :data:`Z_PRESS` + :data:`TOUCH_Z`), else ``0``.

Colours (``extras["colors"]``, rows in :data:`COLOR_NAMES` order) are RGB in [0, 1]; the hand link is
drawn at half the arm colour so it stands out.  They are constant outside ``colorful75``.
"""

from __future__ import annotations

import itertools
from typing import Any

import gymnasium as gym
import numpy as np
import pybullet as p
import pybullet_data

from sim.scenes.contract import observed_frame

VARIANTS = ("static_button_distractors", "complex_3d", "colorful75")
# 2: distractors move faster (CUBE_STEP 0.03 -> 0.12 m, LEVER_STEP 0.12 -> 0.4 rad); see the docstring
SCENE_VERSION = 2

STEP = 0.05  # discrete action amplitude per axis (m), the paper's
CONT_MAX = 0.068  # continuous action bound per axis (m), the paper's
ACTIONS = np.array(
    [v for v in itertools.product((-STEP, 0.0, STEP), repeat=3) if any(v)], dtype=np.float32
)  # (26, 3)

TABLE_TOP = 0.625
TABLE_POS = (0.75, 0.0, 0.0)  # table.urdf, turned 90 deg: x in [0.25, 1.25], y in [-0.75, 0.75]
ARM_BASE = (0.1, 0.2, 0.6)  # on a pedestal; shoulder (joint 2) at z = 0.96
SECOND_ARM_BASE = (0.1, -0.35, 0.6)
HAND_LINK = 6
HAND_DOWN = p.getQuaternionFromEuler((0.0, np.pi, 0.0))

BUTTON_RADIUS = 0.05
BUTTON_HEIGHT = 0.02
BUTTON_XY = (0.55, 0.25)
Z_PRESS = 0.70  # lowest hand height: tool tip ~7 mm above the button top
TOUCH_XY = 0.04
TOUCH_Z = 0.03

WORK_LO = np.array([0.38, -0.07, Z_PRESS], dtype=np.float64)
WORK_HI = np.array([0.74, 0.47, 0.97], dtype=np.float64)
HARD_LO = np.array([0.32, -0.15, Z_PRESS], dtype=np.float64)
HARD_HI = np.array([0.80, 0.55, 1.05], dtype=np.float64)
START_LO = np.array([0.42, 0.00, 0.76], dtype=np.float64)  # random start box (datasets 2, 3)
START_HI = np.array([0.70, 0.42, 0.95], dtype=np.float64)
START = np.array([BUTTON_XY[0], BUTTON_XY[1], Z_PRESS + 0.25], dtype=np.float64)  # colorful75 start

CUBE_SIZE = 0.06
CUBE_LO = np.array([0.33, -0.25])  # region the cubes wander in (xy)
CUBE_HI = np.array([0.80, 0.62])
CUBE_STEP = 0.12  # std (m, per axis) of the per-frame random walk of the cubes and the lever base (clipped)
KEEP_OFF_BUTTON = 0.10  # distractors stay this far (xy) from the button centre
LEVER_STEP = 0.4  # std of the per-frame lever angle random walk (rad, clipped to +-LEVER_MAX)
LEVER_MAX = 1.0

CAM_EYE = (1.60, 0.08, 1.80)
CAM_TARGET = (0.50, 0.15, 0.80)
CAM_FOV = 28.0  # narrow enough that the workspace fills the 64 px image (40 deg left the hand ~3 px wide)
# scenes with the second arm (datasets 3-4) look a little more to its side, a little wider, to keep it in view
CAM2_EYE = (1.60, -0.05, 1.80)
CAM2_TARGET = (0.50, 0.02, 0.80)
CAM2_FOV = 32.0
CAM_NEAR, CAM_FAR = 0.05, 4.0
LIGHT_DIR = (0.4, 0.3, 1.0)

COLOR_NAMES = ("table", "floor", "button", "cube1", "cube2", "lever", "arm", "second_arm")
DEFAULT_COLORS = np.array(
    [
        [1.00, 1.00, 1.00],  # table (a tint on table.png)
        [0.45, 0.47, 0.52],  # floor
        [0.90, 0.08, 0.08],  # button
        [0.10, 0.30, 0.95],  # cube1
        [0.10, 0.80, 0.20],  # cube2
        [0.98, 0.82, 0.05],  # lever
        [0.92, 0.92, 0.94],  # arm
        [0.92, 0.92, 0.94],  # second arm
    ],
    dtype=np.float32,
)
PEDESTAL_COLOR = (0.25, 0.25, 0.28, 1.0)

REST_POSE = (0.0, 0.6, 0.0, -1.5, 0.0, 1.0, 0.0)

# the second arm's per-sequence pose (datasets 3-4): its hand target (m) and orientation (Euler xyz, rad), uniform
SECOND_TARGET_LO = np.array([0.30, -0.55, 0.75])
SECOND_TARGET_HI = np.array([0.72, -0.12, 1.10])
SECOND_EULER_LO = np.array([-1.2, np.pi - 1.2, -np.pi])
SECOND_EULER_HI = np.array([1.2, np.pi + 1.2, np.pi])
# the one pose of ``second_arm_spread=0`` (the ranges' centres: the hand above the table's right half, pointing down)
SECOND_TARGET_CENTRE = (SECOND_TARGET_LO + SECOND_TARGET_HI) / 2
SECOND_EULER_CENTRE = (SECOND_EULER_LO + SECOND_EULER_HI) / 2
COLOR_LO, COLOR_HI = 0.05, 0.95  # domain randomisation (dataset 4): every colour uniform in this range
LIGHT_Z_LO, LIGHT_Z_HI = 0.4, 2.0  # ... and the light direction (cos az, sin az, z), az uniform in [-pi, pi]
AUX_STREAM = 1  # spawn key of the knobs' random stream (the variant's draws come from the env's own np_random)
# the severity knobs (module docstring): scene_kwargs of make_env, None = the variant's own scene
KNOBS = ("second_arm", "second_arm_spread", "randomization")


def _random_look(rng: np.random.Generator) -> tuple[np.ndarray, list[float]]:
    """Dataset 4's randomised colours (rows of :data:`COLOR_NAMES`) and light direction, in its order of draws."""
    colors = rng.uniform(COLOR_LO, COLOR_HI, size=DEFAULT_COLORS.shape).astype(np.float32)
    az = rng.uniform(-np.pi, np.pi)
    return colors, [float(np.cos(az)), float(np.sin(az)), float(rng.uniform(LIGHT_Z_LO, LIGHT_Z_HI))]


def _unit_interval(key: str, value) -> float | None:
    if value is None:
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{key}={value!r}: expected a number in [0, 1]") from None
    if not 0.0 <= x <= 1.0:
        raise ValueError(f"{key}={value!r}: expected a number in [0, 1]")
    return x


def _check_knobs(variant: str, variant_has_second_arm: bool, second_arm, spread, randomization):
    """(second arm shown, its pose spread, randomisation amplitude) of these knobs, or a one-line ValueError."""
    if second_arm is not None and not isinstance(second_arm, bool):
        raise ValueError(f"second_arm={second_arm!r}: expected true or false")
    if second_arm and not variant_has_second_arm:
        raise ValueError(f"second_arm=true: the {variant} scene has no second arm (complex_3d and colorful75 do)")
    shown = variant_has_second_arm if second_arm is None else second_arm
    spread = _unit_interval("second_arm_spread", spread)
    if spread is not None and not shown:
        raise ValueError(f"second_arm_spread={spread}: the {variant} scene shows no second arm here")
    randomization = _unit_interval("randomization", randomization)
    if randomization is not None and variant == "colorful75":
        raise ValueError("randomization: colorful75 is randomised already (amplitude 1); use it on complex_3d or "
                         "static_button_distractors")
    return shown, spread, randomization


class ArmButtonEnv(gym.Env):
    """One of the three button-reaching scenes (see the module docstring)."""

    render_frames = True  # False: reset/step return a black frame, nothing rendered (sim.scenes.contract)

    metadata = {"render_modes": ["rgb_array"]}
    ACTIONS = ACTIONS

    def __init__(self, variant: str = "static_button_distractors", image_size: int = 64,
                 distractor_step: float | None = None, lever_step: float | None = None,
                 second_arm: bool | None = None, second_arm_spread: float | None = None,
                 randomization: float | None = None):
        if variant not in VARIANTS:
            raise ValueError(f"unknown arm variant {variant!r}; known: {', '.join(VARIANTS)}")
        self.distractor_step = float(CUBE_STEP if distractor_step is None else distractor_step)
        self.lever_step = float(LEVER_STEP if lever_step is None else lever_step)
        if self.distractor_step < 0 or self.lever_step < 0:
            raise ValueError(f"distractor_step and lever_step must be >= 0, got {self.distractor_step}, "
                             f"{self.lever_step}")
        self.variant = variant
        self.image_size = int(image_size)
        # the variant decides the camera, the action set and the order of the random draws; the knobs (module
        # docstring, "Severity knobs") change only what is shown
        self.variant_has_second_arm = variant != "static_button_distractors"
        self.has_second_arm, self.second_arm_spread, self.randomization = _check_knobs(
            variant, self.variant_has_second_arm, second_arm, second_arm_spread, randomization)
        self.randomize_colors = variant == "colorful75"
        self.fixed_start = variant == "colorful75"

        self.state_dim = 3
        self.state_names = ["hand_x", "hand_y", "hand_z"]
        self.action_dim = 3
        if variant == "static_button_distractors":
            self.action_kind = "discrete"
            self.action_table = ACTIONS.copy()
            self.action_space = gym.spaces.Discrete(len(ACTIONS))
        else:
            self.action_kind = "continuous"
            self.action_table = None
            self.action_space = gym.spaces.Box(-CONT_MAX, CONT_MAX, shape=(3,), dtype=np.float32)
        s = self.image_size
        self.observation_space = gym.spaces.Box(0, 255, shape=(s, s, 3), dtype=np.uint8)
        self.reward_meaning = {
            "-1": "hand out of the workspace box or out of the camera's field of view",
            "0": "otherwise",
            "1": "hand touching the button",
        }
        self.button_pos = np.array([BUTTON_XY[0], BUTTON_XY[1], TABLE_TOP + BUTTON_HEIGHT], np.float32)
        self.reference_points = {
            "button": {"point": [BUTTON_XY[0], BUTTON_XY[1], Z_PRESS], "tolerance": [0.04, 0.04, 0.04]},
            "start": {"point": START.tolist(), "tolerance": [0.04, 0.04, 0.04]},
        }
        self.workspace = {"low": WORK_LO.tolist(), "high": WORK_HI.tolist()}
        self.hard_limits = {"low": HARD_LO.tolist(), "high": HARD_HI.tolist()}

        eye, target, fov = ((CAM2_EYE, CAM2_TARGET, CAM2_FOV) if self.variant_has_second_arm
                            else (CAM_EYE, CAM_TARGET, CAM_FOV))
        self._view = p.computeViewMatrix(eye, target, (0.0, 0.0, 1.0))
        self._proj = p.computeProjectionMatrixFOV(fov, 1.0, CAM_NEAR, CAM_FAR)
        self._pv = (np.array(self._proj).reshape(4, 4).T @ np.array(self._view).reshape(4, 4).T)
        self.camera = {
            "view_matrix": list(self._view),
            "projection_matrix": list(self._proj),
            "width": s,
            "height": s,
            "eye": list(eye),
            "target": list(target),
            "fov_deg": fov,
        }
        self._light = list(LIGHT_DIR)

        self.client = p.connect(p.DIRECT)
        self._build()
        self._hand = np.zeros(3)
        self._cubes = np.zeros((2, 2))
        self._lever_xy = np.zeros(2)
        self._lever_angle = 0.0
        self._second_q = np.zeros(7, dtype=np.float32)
        self._colors = DEFAULT_COLORS.copy()
        self._apply_colors(self._colors)
        self._aux: np.random.Generator | None = None  # the knobs' own draws (randomization), see reset()

    # ------------------------------------------------------------------ scene construction
    def _build(self) -> None:
        c = self.client
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=c)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=(4.0, 4.0, 0.005), physicsClientId=c)
        self.floor = p.createMultiBody(0, -1, vis, (0.5, 0.0, -0.005), physicsClientId=c)
        self.table = p.loadURDF(
            "table/table.urdf", TABLE_POS, p.getQuaternionFromEuler((0, 0, np.pi / 2)),
            useFixedBase=True, physicsClientId=c,
        )
        ped_h = ARM_BASE[2]
        for base in [ARM_BASE] + ([SECOND_ARM_BASE] if self.has_second_arm else []):
            vis = p.createVisualShape(
                p.GEOM_BOX, halfExtents=(0.12, 0.12, ped_h / 2), rgbaColor=PEDESTAL_COLOR, physicsClientId=c
            )
            p.createMultiBody(0, -1, vis, (base[0], base[1], ped_h / 2), physicsClientId=c)
        self.arm = p.loadURDF("kuka_iiwa/model.urdf", ARM_BASE, useFixedBase=True, physicsClientId=c)
        self.second_arm = None
        if self.has_second_arm:
            self.second_arm = p.loadURDF(
                "kuka_iiwa/model.urdf", SECOND_ARM_BASE, useFixedBase=True, physicsClientId=c
            )
        vis = p.createVisualShape(
            p.GEOM_CYLINDER, radius=BUTTON_RADIUS, length=BUTTON_HEIGHT, physicsClientId=c
        )
        self.button = p.createMultiBody(
            0, -1, vis, (BUTTON_XY[0], BUTTON_XY[1], TABLE_TOP + BUTTON_HEIGHT / 2), physicsClientId=c
        )
        h = CUBE_SIZE / 2
        self.cubes = []
        for _ in range(2):
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=(h, h, h), physicsClientId=c)
            self.cubes.append(p.createMultiBody(0, -1, vis, (0.5, 0.0, TABLE_TOP + h), physicsClientId=c))
        base_vis = p.createVisualShape(p.GEOM_BOX, halfExtents=(0.035, 0.03, 0.015), physicsClientId=c)
        stick_vis = p.createVisualShape(
            p.GEOM_BOX, halfExtents=(0.008, 0.008, 0.06), visualFramePosition=(0, 0, 0.06), physicsClientId=c
        )
        self.lever = p.createMultiBody(
            baseMass=0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=base_vis,
            basePosition=(0.5, -0.2, TABLE_TOP + 0.015),
            linkMasses=[0], linkCollisionShapeIndices=[-1], linkVisualShapeIndices=[stick_vis],
            linkPositions=[(0, 0, 0.015)], linkOrientations=[(0, 0, 0, 1)],
            linkInertialFramePositions=[(0, 0, 0)], linkInertialFrameOrientations=[(0, 0, 0, 1)],
            linkParentIndices=[0], linkJointTypes=[p.JOINT_REVOLUTE], linkJointAxis=[(0, 1, 0)],
            physicsClientId=c,
        )

    def _apply_colors(self, colors: np.ndarray) -> None:
        c = self.client

        def paint(body, link, rgb):
            p.changeVisualShape(body, link, rgbaColor=(*map(float, rgb), 1.0), physicsClientId=c)

        paint(self.table, -1, colors[0])
        paint(self.floor, -1, colors[1])
        paint(self.button, -1, colors[2])
        paint(self.cubes[0], -1, colors[3])
        paint(self.cubes[1], -1, colors[4])
        paint(self.lever, -1, colors[5])
        paint(self.lever, 0, colors[5])
        arms = [(self.arm, colors[6])] + ([(self.second_arm, colors[7])] if self.has_second_arm else [])
        for body, rgb in arms:
            for link in range(-1, 7):
                paint(body, link, rgb * 0.5 if link == HAND_LINK else rgb)

    # ------------------------------------------------------------------ kinematics
    def _set_joints(self, body: int, q) -> None:
        for j in range(7):
            p.resetJointState(body, j, float(q[j]), physicsClientId=self.client)

    def _hand_position(self, body: int | None = None) -> np.ndarray:
        body = self.arm if body is None else body
        ls = p.getLinkState(body, HAND_LINK, computeForwardKinematics=True, physicsClientId=self.client)
        return np.array(ls[4], dtype=np.float64)

    def _solve(self, body: int, target, orn, iters: int) -> tuple[np.ndarray, float]:
        for _ in range(iters):
            q = p.calculateInverseKinematics(
                body, HAND_LINK, target, orn, maxNumIterations=40, residualThreshold=1e-5,
                physicsClientId=self.client,
            )
            self._set_joints(body, q)
            pos = self._hand_position(body)
            err = float(np.max(np.abs(pos - target)))
            if err < 5e-4:
                break
        return pos, err

    def _ik(self, body: int, target, orn=HAND_DOWN, iters: int = 3) -> np.ndarray:
        """Moves ``body``'s hand to ``target``; returns the hand position reached.

        Refines PyBullet's IK from the current pose; when that stalls (> 1 mm off, a local minimum), solves
        again from :data:`REST_POSE` and keeps the better of the two.  Joint limits are not enforced (the
        null-space solver that would enforce them misses the target in ~20 % of the hard box), so the elbow
        may fold past the real iiwa's 120 deg near the top of the box.  Deterministic given the pose.
        """
        target = np.asarray(target, dtype=np.float64)
        pos, err = self._solve(body, target, orn, iters)
        if err > 1e-3:
            q0 = [p.getJointState(body, j, physicsClientId=self.client)[0] for j in range(7)]
            self._set_joints(body, REST_POSE)
            pos2, err2 = self._solve(body, target, orn, 2 * iters)
            if err2 < err:
                return pos2
            self._set_joints(body, q0)
        return pos

    # ------------------------------------------------------------------ rewards
    def in_view(self, point) -> bool:
        """True when ``point`` projects inside the image (in front of the camera, NDC within [-1, 1]^2)."""
        clip = self._pv @ np.array([point[0], point[1], point[2], 1.0])
        if clip[3] <= CAM_NEAR:
            return False
        ndc = clip[:2] / clip[3]
        return bool(np.all(np.abs(ndc) <= 1.0))

    def project(self, point) -> np.ndarray:
        """Pixel (column, row) of a world point in the rendered image (row 0 at the top)."""
        clip = self._pv @ np.array([point[0], point[1], point[2], 1.0])
        ndc = clip[:2] / clip[3]
        s = self.image_size
        return np.array([(ndc[0] + 1) / 2 * s, (1 - ndc[1]) / 2 * s])

    def in_workspace(self, point) -> bool:
        eps = 1e-6
        return bool(np.all(point >= WORK_LO - eps) and np.all(point <= WORK_HI + eps))

    def touching(self, point) -> bool:
        return bool(
            abs(point[0] - BUTTON_XY[0]) <= TOUCH_XY
            and abs(point[1] - BUTTON_XY[1]) <= TOUCH_XY
            and point[2] <= Z_PRESS + TOUCH_Z
        )

    def reward_of(self, point) -> float:
        if not (self.in_workspace(point) and self.in_view(point)):
            return -1.0
        return 1.0 if self.touching(point) else 0.0

    # ------------------------------------------------------------------ distractors
    def _place_distractors(self) -> None:
        c = self.client
        h = CUBE_SIZE / 2
        for body, xy in zip(self.cubes, self._cubes, strict=True):
            p.resetBasePositionAndOrientation(body, (xy[0], xy[1], TABLE_TOP + h), (0, 0, 0, 1), physicsClientId=c)
        _, orn = p.getBasePositionAndOrientation(self.lever, physicsClientId=c)
        p.resetBasePositionAndOrientation(self.lever, (self._lever_xy[0], self._lever_xy[1], TABLE_TOP + 0.015), orn,
                                          physicsClientId=c)
        p.resetJointState(self.lever, 0, self._lever_angle, physicsClientId=c)

    def _random_xy_off_button(self, rng) -> np.ndarray:
        while True:
            xy = rng.uniform(CUBE_LO, CUBE_HI)
            if np.linalg.norm(xy - BUTTON_XY) >= KEEP_OFF_BUTTON + 0.03:
                return xy

    def _walk_distractors(self) -> None:
        rng = self.np_random
        for i in range(2):
            new = np.clip(self._cubes[i] + rng.normal(0.0, self.distractor_step, 2), CUBE_LO, CUBE_HI)
            if np.linalg.norm(new - BUTTON_XY) >= KEEP_OFF_BUTTON:
                self._cubes[i] = new
        self._lever_angle = float(np.clip(self._lever_angle + rng.normal(0.0, self.lever_step), -LEVER_MAX, LEVER_MAX))
        new = np.clip(self._lever_xy + rng.normal(0.0, self.distractor_step, 2), CUBE_LO, CUBE_HI)
        if np.linalg.norm(new - BUTTON_XY) >= KEEP_OFF_BUTTON:
            self._lever_xy = new
        self._place_distractors()

    # ------------------------------------------------------------------ gym API
    def render_frame(self) -> np.ndarray:
        s = self.image_size
        img = p.getCameraImage(
            s, s, self._view, self._proj, lightDirection=self._light, shadow=0,
            renderer=p.ER_TINY_RENDERER, flags=p.ER_NO_SEGMENTATION_MASK, physicsClientId=self.client,
        )
        return np.ascontiguousarray(np.reshape(img[2], (s, s, 4))[:, :, :3], dtype=np.uint8)

    def render(self) -> np.ndarray:
        return self.render_frame()

    def _info(self) -> dict[str, Any]:
        lever_base = p.getBasePositionAndOrientation(self.lever, physicsClientId=self.client)[0]
        dpos = np.array(
            [[*self._cubes[0], TABLE_TOP + CUBE_SIZE / 2], [*self._cubes[1], TABLE_TOP + CUBE_SIZE / 2], lever_base],
            dtype=np.float32,
        )
        return {
            "state": self._hand.astype(np.float32),
            "reward": float(self._reward),
            "extras": {
                "button_pos": self.button_pos.copy(),
                "distractor_pos": dpos,
                "lever_angle": np.array([self._lever_angle], dtype=np.float32),
                "colors": self._colors.copy(),
                "second_arm_joints": self._second_q.copy(),
            },
        }

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        rng = self.np_random
        c = self.client
        if seed is not None or self._aux is None:  # a stream of its own: the variant's draws stay as they were
            self._aux = np.random.default_rng(np.random.SeedSequence(self.np_random_seed, spawn_key=(AUX_STREAM,)))
        if self.randomization is not None:  # default + a * (random - default), drawn at every amplitude
            colors, light = _random_look(self._aux)
            a = self.randomization
            self._colors = (a * colors + (1.0 - a) * DEFAULT_COLORS).astype(np.float32)
            self._light = [float(a * x + (1.0 - a) * d) for x, d in zip(light, LIGHT_DIR, strict=True)]
            self._apply_colors(self._colors)
        # sequence-level draws, always in the same order so that a seed fixes all of them
        start = START.copy() if self.fixed_start else rng.uniform(START_LO, START_HI)
        self._cubes = np.stack([self._random_xy_off_button(rng) for _ in range(2)])
        self._lever_xy = self._random_xy_off_button(rng)
        self._lever_angle = float(rng.uniform(-LEVER_MAX, LEVER_MAX))
        if self.randomize_colors:
            self._colors, self._light = _random_look(rng)
            self._apply_colors(self._colors)
        if self.variant_has_second_arm:  # drawn whether or not the arm is shown (second_arm=false)
            target = rng.uniform(SECOND_TARGET_LO, SECOND_TARGET_HI)
            euler = rng.uniform(SECOND_EULER_LO, SECOND_EULER_HI)
        if self.has_second_arm:
            if self.second_arm_spread is not None:  # s * drawn + (1 - s) * centre: exact at s = 0 and s = 1
                s = self.second_arm_spread
                target = s * target + (1.0 - s) * SECOND_TARGET_CENTRE
                euler = s * euler + (1.0 - s) * SECOND_EULER_CENTRE
            orn = p.getQuaternionFromEuler(tuple(euler))
            self._set_joints(self.second_arm, REST_POSE)
            self._ik(self.second_arm, target, orn, iters=2)
            self._second_q = np.array(
                [p.getJointState(self.second_arm, j, physicsClientId=c)[0] for j in range(7)], dtype=np.float32
            )
        p.resetBasePositionAndOrientation(
            self.lever, (self._lever_xy[0], self._lever_xy[1], TABLE_TOP + 0.015),
            p.getQuaternionFromEuler((0, 0, float(rng.uniform(-np.pi, np.pi)))), physicsClientId=c,
        )
        self._place_distractors()
        self._set_joints(self.arm, REST_POSE)
        self._hand = self._ik(self.arm, start, iters=8)
        self._reward = self.reward_of(self._hand)
        return observed_frame(self), self._info()

    def action_vector(self, action) -> np.ndarray:
        if self.action_kind == "discrete":
            return ACTIONS[int(action)].copy()
        a = np.asarray(action, dtype=np.float32).reshape(3)
        return np.clip(a, -CONT_MAX, CONT_MAX)

    def action_index(self, action) -> int:
        return int(action) if self.action_kind == "discrete" else -1

    def step(self, action):
        target = np.clip(self._hand + self.action_vector(action), HARD_LO, HARD_HI)
        self._hand = self._ik(self.arm, target)
        self._walk_distractors()
        self._reward = self.reward_of(self._hand)
        return observed_frame(self), self._reward, False, False, self._info()

    def close(self) -> None:
        if getattr(self, "client", None) is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None


def make_env(variant: str = "static_button_distractors", image_size: int = 64, steps: int | None = None,
             distractor_step: float | None = None, lever_step: float | None = None, second_arm: bool | None = None,
             second_arm_spread: float | None = None, randomization: float | None = None,
             **kwargs) -> ArmButtonEnv:
    """Builds an arm scene. ``steps`` is accepted for the registry's sake and unused (the recorder decides
    the sequence length); any other keyword is an error."""
    if kwargs:
        raise TypeError(f"unexpected arm scene arguments: {', '.join(kwargs)}")
    return ArmButtonEnv(variant=variant, image_size=image_size, distractor_step=distractor_step,
                        lever_step=lever_step, second_arm=second_arm, second_arm_spread=second_arm_spread,
                        randomization=randomization)


class BabblingPolicy:
    """Random babbling in segments, so that all three rewards occur.

    Each segment picks a mode: ``reach`` (head for the button's press point, then keep pressing for a few
    frames), ``leave`` (head for a random point of the hard box outside the workspace, linger there) or
    ``random`` (random actions, each held for 1-4 frames).  Discrete scenes move with the table action
    closest to the wanted direction; continuous ones draw uniform actions in [-0.068, 0.068]^3 when random
    and clip the wanted displacement to that box when heading somewhere.
    """

    P_REACH, P_LEAVE, P_BACK = 0.35, 0.1, 0.85

    def __init__(self, env: ArmButtonEnv, rng: np.random.Generator):
        self.env = env
        self.rng = rng
        self.discrete = env.action_kind == "discrete"
        self.press_point = np.array(env.reference_points["button"]["point"])
        self.centre = (WORK_LO + WORK_HI) / 2
        self._mode = None
        self._left = 0

    def _new_segment(self) -> None:
        u = self.rng.random()
        if u < self.P_REACH:
            self._mode, self._goal, self._left = "reach", self.press_point, 30
            self._dwell = int(self.rng.integers(2, 9))  # frames spent at the goal before the segment ends
        elif u < self.P_REACH + self.P_LEAVE:
            goal = self.rng.uniform(HARD_LO, HARD_HI)
            axis = int(self.rng.integers(0, 3))
            side = int(self.rng.integers(0, 2)) if axis < 2 else 1  # z: only upwards (the floor is the table)
            goal[axis] = HARD_HI[axis] if side else HARD_LO[axis]
            self._mode, self._goal, self._left = "leave", goal, 30
            self._dwell = int(self.rng.integers(1, 6))
        else:
            self._mode, self._left, self._hold = "random", int(self.rng.integers(5, 20)), 0

    def _toward(self, delta: np.ndarray):
        if self.discrete:
            steps = np.clip(np.round(delta / STEP), -1, 1)
            if not steps.any():
                steps = np.array([0.0, 0.0, -1.0])  # at the goal: press down (the hand stays put)
            return int(np.argmin(np.abs(ACTIONS / STEP - steps).sum(axis=1)))
        if np.max(np.abs(delta)) < 1e-3:
            delta = np.array([0.0, 0.0, -CONT_MAX])
        return np.clip(delta, -CONT_MAX, CONT_MAX).astype(np.float32)

    def act(self, obs: np.ndarray, info: dict[str, Any]):
        if self._left <= 0:
            self._new_segment()
        self._left -= 1
        if self._mode in ("reach", "leave"):
            delta = self._goal - np.asarray(info["state"], dtype=np.float64)
            if np.all(np.abs(delta) <= 0.03):
                self._dwell -= 1
                if self._dwell <= 0:
                    self._left = 0
            return self._toward(delta)
        state = np.asarray(info["state"], dtype=np.float64)
        if not self.env.in_workspace(state) and self.rng.random() < self.P_BACK:
            self._hold = 0  # strayed out of the workspace: head back to its centre for a step
            return self._toward(self.centre - state)
        if self._hold <= 0:
            self._hold = int(self.rng.integers(1, 5))
            if self.discrete:
                self._action = int(self.rng.integers(0, len(ACTIONS)))
            else:
                self._action = self.rng.uniform(-CONT_MAX, CONT_MAX, 3).astype(np.float32)
        self._hold -= 1
        return self._action


def make_policy(env: ArmButtonEnv, rng: np.random.Generator) -> BabblingPolicy:
    return BabblingPolicy(env, rng)
