"""A small synthetic dataset in the real on-disk format (``sim.format``), for unit tests of the data and
training code that need no PyBullet: a square blob moving in the image plane with 8 discrete actions,
reward 1 near a "button" point, -1 near the border, 0 elsewhere. ``actions="continuous"``: a random displacement
per step (multiples of 0.04, ids −1, as datasets 3–4); ``actions="none"``: the blob jumps at random and every action
is zero (a dataset without actions)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.dataset_writer import write_dataset

ACTIONS = np.array([[1, 0], [-1, 0], [0, 1], [0, -1], [1, 1], [1, -1], [-1, 1], [-1, -1]], np.float32) * 0.08
BUTTON = np.array([0.3, 0.3], np.float32)


def _render(pos: np.ndarray, size: int, bg: np.ndarray) -> np.ndarray:
    img = np.empty((size, size, 3), np.uint8)
    img[:] = bg
    c = ((pos + 1) / 2 * (size - 1)).astype(int)
    r = max(2, size // 16)
    y0, y1 = max(0, c[1] - r), min(size, c[1] + r + 1)
    x0, x1 = max(0, c[0] - r), min(size, c[0] + r + 1)
    img[y0:y1, x0:x1] = (255, 60, 40)
    b = ((BUTTON + 1) / 2 * (size - 1)).astype(int)
    img[b[1] - 1:b[1] + 2, b[0] - 1:b[0] + 2] = (40, 220, 60)
    return img


def make_synthetic(path: str | Path, episodes: int = 6, steps: int = 30, size: int = 64, seed: int = 0,
                   actions: str = "discrete") -> Path:
    rng = np.random.default_rng(seed)
    frames, cols = [], {k: [] for k in ("episode", "step", "action", "action_id", "reward", "state")}
    for e in range(episodes):
        pos = rng.uniform(-0.6, 0.6, 2).astype(np.float32)
        bg = rng.integers(0, 80, 3)
        for t in range(steps):
            frames.append(_render(pos, size, bg))
            near_button = np.abs(pos - BUTTON).max() < 0.12
            border = np.abs(pos).max() > 0.85
            reward = 1.0 if near_button else (-1.0 if border else 0.0)
            a = int(rng.integers(len(ACTIONS))) if t < steps - 1 else -1
            move = ACTIONS[a] if a >= 0 else np.zeros(2, np.float32)
            if actions == "continuous" and a >= 0:
                move, a = (rng.integers(-2, 3, 2) * 0.04).astype(np.float32), -1
            elif actions == "none" and a >= 0:
                move, a = rng.uniform(-0.1, 0.1, 2).astype(np.float32), -1
            for k, v in (("episode", e), ("step", t), ("action_id", a), ("reward", reward), ("state", pos.copy()),
                         ("action", np.zeros(2, np.float32) if actions == "none" else move)):
                cols[k].append(v)
            if t < steps - 1:
                pos = np.clip(pos + move, -0.95, 0.95).astype(np.float32)
    dtypes = {"episode": np.int32, "step": np.int32, "action": np.float32, "action_id": np.int64,
              "reward": np.float32, "state": np.float32}
    arrays = {k: np.asarray(v, dtype=dtypes[k]) for k, v in cols.items()}
    meta = {"name": "synthetic", "scene": "synthetic", "generator": {"seed": seed, "episodes": episodes,
            "steps": steps}, "image_size": size, "state_dim": 2, "state_names": ["x", "y"],
            "action_kind": "discrete" if actions == "discrete" else "continuous", "action_dim": 2,
            "action_table": ACTIONS.tolist() if actions == "discrete" else None,
            "reward_meaning": {"1": "near the button", "-1": "near the border", "0": "elsewhere"},
            "reference_points": {"button": {"point": BUTTON.tolist(), "tolerance": [0.12, 0.12]}},
            "camera": {}}
    return write_dataset(path, np.stack(frames), arrays, meta)
