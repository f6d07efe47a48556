"""The contract between a scene and the recorder (``sim.generate``).

A scene module exposes ``make_env(**kwargs) -> SceneEnv`` and ``make_policy(env, rng) -> Policy``.

``SceneEnv`` is a ``gymnasium.Env`` rendering RGB observations with PyBullet's TinyRenderer in DIRECT
mode (one private physics client per env, so several envs live in one process and one env per worker
process is safe):

- ``reset(seed=..., options=None) -> (obs, info)``: starts a new sequence.  Sequence-level randomness
  (distractor arm pose, domain-randomised colours, start pose) is drawn from ``seed`` only.
- ``step(action) -> (obs, reward, terminated, truncated, info)``: ``reward`` is the reward of the *new*
  frame (r_{t+1}).  Scenes never terminate on their own; the recorder decides the sequence length.
- ``obs``: ``uint8`` array ``(image_size, image_size, 3)``.
- ``info`` (after reset and after every step) carries:
    ``"state"``: float32 ground-truth state (``state_dim``,), e.g. hand xyz in metres;
    ``"reward"``: float reward of this frame (so the first frame of a sequence has one too);
    ``"extras"``: dict name -> np.ndarray of scene extras for this frame (fixed shapes per scene),
    e.g. ``button_pos`` (3,), ``distractor_pos`` (K, 3), ``colors`` (C, 3).
- ``action_vector(action) -> np.ndarray`` float32 (``action_dim``,): the Cartesian displacement command
  an action stands for (for discrete scenes, the row of ``ACTIONS``; for continuous ones the action).
- ``action_index(action) -> int``: index in the discrete action set, ``-1`` for continuous actions.
- attributes: ``state_dim``, ``state_names``, ``action_kind`` ("discrete" | "continuous"),
  ``action_dim``, ``action_table`` (np.ndarray (num_actions, action_dim) for discrete scenes, else None),
  ``reward_meaning`` (dict str(value) -> text), ``reference_points`` (dict name ->
  {"point": [...], "tolerance": [...]}, in the ground-truth frame), ``camera`` (dict with the view and
  projection matrices used: ``{"view_matrix", "projection_matrix", "width", "height"}``),
  ``client`` (the PyBullet physics client id).
- ``render_frame() -> np.ndarray``: one ``getCameraImage`` call with the scene camera, nothing else (used by
  the benchmark as the bare-rendering baseline, and by ``reset``/``step`` to make ``obs``).
- ``render_frames`` (bool attribute, default True): False makes ``reset``/``step`` return a black frame of the same
  shape without rendering (:func:`observed_frame`); everything else (state, reward, extras, the random streams) is
  unchanged. For a consumer that reads only ``info`` (RL on the ground-truth state); the recorder always renders.

The policy has one method, ``act(obs, info) -> action`` (an int for discrete scenes, a float32 array for
continuous ones).
"""

from __future__ import annotations

import numpy as np


def observed_frame(env) -> np.ndarray:
    """The ``obs`` of ``reset``/``step``: ``env.render_frame()``, or, with ``env.render_frames`` False, a black uint8
    frame of the scene's shape (one array per env, reused: a consumer that reads only ``info`` never looks at it)."""
    if getattr(env, "render_frames", True):
        return env.render_frame()
    blank = getattr(env, "_blank_frame", None)
    if blank is None:
        blank = env._blank_frame = np.zeros((env.image_size, env.image_size, 3), np.uint8)
    return blank
