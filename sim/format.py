"""Dataset format v1: a folder with ``dataset.json``, ``frames.npy`` and ``arrays.npz``: the schema (file names,
core arrays and their dtypes, the keys of dataset.json), the error type and the checksums.

See ``docs/dataset_format.md`` for the specification.  :class:`sim.dataset_writer.DatasetWriter` (or
:func:`sim.dataset_writer.write_dataset`) writes a dataset into a temporary sibling folder and renames it into
place only when complete; :func:`sim.dataset_reader.load_dataset` reads and validates one.  Every problem is
reported as a :class:`DatasetError` whose message starts with the offending file.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

SCHEMA_VERSION = 1
FRAMES_FILE = "frames.npy"
ARRAYS_FILE = "arrays.npz"
META_FILE = "dataset.json"

#: arrays every dataset has, with their dtypes (first axis: frames)
CORE_ARRAYS: dict[str, np.dtype] = {
    "episode": np.dtype(np.int32),
    "step": np.dtype(np.int32),
    "action": np.dtype(np.float32),
    "action_id": np.dtype(np.int64),
    "reward": np.dtype(np.float32),
    "state": np.dtype(np.float32),
}
EXTRA_PREFIX = "extra_"

#: keys of dataset.json (all required)
META_KEYS = (
    "schema_version", "name", "scene", "generator", "num_frames", "num_episodes", "steps_per_episode",
    "image_size", "state_dim", "state_names", "action_kind", "action_dim", "action_table", "reward_meaning",
    "reference_points", "camera", "arrays", "checksums", "created", "package_version",
)
#: keys the caller of the writer provides (the rest is computed by the writer)
WRITER_META_KEYS = (
    "name", "scene", "generator", "state_dim", "state_names", "action_kind", "action_dim",
    "action_table", "reward_meaning", "reference_points", "camera",
)

#: with ``verify_checksums=None`` frames.npy is hashed only when it is at most this big
AUTO_VERIFY_MAX_BYTES = 256 * 2**20
# Images that srl-train can learn from: its encoders and decoder halve the image five times. srl-generate
# refuses other sizes (sim.record.generate_from_config) and srl.run.config.check_config applies the same rule.
IMAGE_SIZE_MULTIPLE = 32


def jsonable(x):
    """``x`` with numpy values and paths made plain JSON values (recursively); what ``dataset.json`` and a run's
    ``metrics.json`` are written from."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, Path):
        return str(x)
    return x


def data_identity(meta: dict) -> dict:
    """What a result records of the data it was made on, read from ``dataset.json`` (never re-hashed): the data
    checksum (frames + arrays) and the scene version; None where the file has none."""
    return {"data_checksum": (meta.get("checksums") or {}).get("data"),
            "scene_version": (meta.get("generator") or {}).get("scene_version")}


def image_size_problem(size: int) -> str | None:
    """Why ``size`` is not a trainable image size (``must be a multiple of 32 ...``), or None."""
    if size < IMAGE_SIZE_MULTIPLE or size % IMAGE_SIZE_MULTIPLE:
        return (f"must be a multiple of {IMAGE_SIZE_MULTIPLE} (>= {IMAGE_SIZE_MULTIPLE}) for the encoders/decoder, "
                f"got {size}")
    return None

_CHUNK = 8 * 2**20


class DatasetError(Exception):
    """A dataset folder is missing, incomplete or inconsistent."""


def package_version() -> str:
    try:
        from importlib.metadata import version

        return version("srl-priors")
    except Exception:  # not installed (e.g. run from a checkout with PYTHONPATH)
        return "unknown"


def file_sha256(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while chunk := f.read(_CHUNK):
            h.update(chunk)
    return h.hexdigest()


def update_with_array(h, a: np.ndarray) -> None:
    a = np.ascontiguousarray(a)
    if a.size:
        h.update(memoryview(a).cast("B"))


def data_checksum(frames: np.ndarray, arrays: dict[str, np.ndarray]) -> str:
    """sha256 over the raw bytes of ``frames`` then of every array in sorted key order."""
    h = hashlib.sha256()
    for start in range(0, len(frames), 256):
        update_with_array(h, frames[start:start + 256])
    for key in sorted(arrays):
        update_with_array(h, arrays[key])
    return h.hexdigest()
