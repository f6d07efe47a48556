"""The dataset reader: :func:`load_dataset` reads a dataset folder and validates it (keys of dataset.json, shapes
and dtypes of the arrays, checksums), :func:`read_meta` its ``dataset.json`` alone; :class:`Dataset` is what a
reader gets. Every problem is a :class:`sim.format.DatasetError` naming the file."""

from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sim.format import (
    ARRAYS_FILE,
    AUTO_VERIFY_MAX_BYTES,
    CORE_ARRAYS,
    EXTRA_PREFIX,
    FRAMES_FILE,
    META_FILE,
    META_KEYS,
    SCHEMA_VERSION,
    DatasetError,
    data_checksum,
    file_sha256,
)

__all__ = ["Dataset", "load_dataset", "read_meta"]


@dataclass
class Dataset:
    """A loaded dataset: ``meta`` (dataset.json), ``frames`` (N, H, W, 3) uint8 and ``arrays``."""

    path: Path
    meta: dict[str, Any]
    frames: np.ndarray
    arrays: dict[str, np.ndarray]

    @property
    def num_frames(self) -> int:
        return len(self.frames)

    @property
    def num_episodes(self) -> int:
        return int(self.meta["num_episodes"])

    @property
    def episode_starts(self) -> np.ndarray:
        """Index of the first frame of every episode, plus ``num_frames`` at the end (E + 1,)."""
        bounds = np.flatnonzero(np.diff(self.arrays["episode"])) + 1
        return np.concatenate([[0], bounds, [self.num_frames]]).astype(np.int64)

    def data_checksum(self) -> str:
        """Recompute the determinism checksum (compare with ``meta['checksums']['data']``)."""
        return data_checksum(self.frames, self.arrays)


def _npy_header(path: Path) -> tuple[tuple[int, ...], bool, np.dtype, int]:
    with open(path, "rb") as f:
        version = np.lib.format.read_magic(f)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
        else:
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(f)
        return shape, fortran, dtype, f.tell()


def read_meta(path: str | os.PathLike) -> dict:
    """The JSON object of ``<path>/dataset.json`` (not validated further); a :class:`DatasetError` naming the
    file when it is missing, unreadable or not a JSON object."""
    meta_path = Path(path) / META_FILE
    try:
        meta = json.loads(meta_path.read_text())
    except FileNotFoundError as e:
        raise DatasetError(f"{meta_path}: missing") from e
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise DatasetError(f"{meta_path}: not valid JSON ({e})") from e
    if not isinstance(meta, dict):
        raise DatasetError(f"{meta_path}: expected a JSON object, got {type(meta).__name__}")
    return meta


def load_dataset(path: str | os.PathLike, mmap: bool = True, verify_checksums: bool | None = None) -> Dataset:
    """Read and validate a dataset folder.

    ``mmap``: memory-map ``frames.npy`` (read-only) instead of reading it into memory.
    ``verify_checksums``: ``True`` hashes both files and compares with ``dataset.json``; ``False`` skips
    hashing (file sizes, shapes, dtypes and values are still checked); ``None`` (default) always hashes
    ``arrays.npz`` and hashes ``frames.npy`` only when it is at most 256 MiB (a 64 px dataset; a 224 px one
    takes seconds to hash, so it is only checked on request).
    """
    root = Path(path)
    if not root.is_dir():
        raise DatasetError(f"{root}: dataset folder not found" + (" (it is a file)" if root.exists() else ""))
    meta_path, frames_path, arrays_path = root / META_FILE, root / FRAMES_FILE, root / ARRAYS_FILE
    for f in (meta_path, frames_path, arrays_path):
        if not f.is_file():
            raise DatasetError(f"{f}: missing")

    # dataset.json
    meta = read_meta(root)
    version = meta.get("schema_version")
    if version != SCHEMA_VERSION:
        raise DatasetError(f"{meta_path}: schema_version is {version!r}, this reader understands {SCHEMA_VERSION}")
    missing = [k for k in META_KEYS if k not in meta]
    if missing:
        raise DatasetError(f"{meta_path}: missing keys {', '.join(missing)}")
    for key in ("num_frames", "num_episodes", "image_size", "state_dim", "action_dim"):
        if not isinstance(meta[key], int) or isinstance(meta[key], bool) or meta[key] < 1:
            raise DatasetError(f"{meta_path}: {key!r} must be a positive integer, got {meta[key]!r}")
    if meta["action_kind"] not in ("discrete", "continuous"):
        raise DatasetError(f"{meta_path}: action_kind must be 'discrete' or 'continuous', got {meta['action_kind']!r}")
    if not isinstance(meta["checksums"], dict) or not isinstance(meta["arrays"], dict):
        raise DatasetError(f"{meta_path}: 'checksums' and 'arrays' must be objects")
    n, size = meta["num_frames"], meta["image_size"]

    # frames.npy
    try:
        shape, fortran, dtype, offset = _npy_header(frames_path)
    except (OSError, ValueError, SyntaxError) as e:
        raise DatasetError(f"{frames_path}: not a readable .npy file ({e})") from e
    if dtype != np.uint8:
        raise DatasetError(f"{frames_path}: dtype {dtype}, expected uint8")
    if fortran:
        raise DatasetError(f"{frames_path}: Fortran order, expected C order")
    if tuple(shape) != (n, size, size, 3):
        raise DatasetError(f"{frames_path}: shape {tuple(shape)}, expected {(n, size, size, 3)} from {META_FILE}")
    expected_bytes = offset + int(np.prod(shape))
    actual_bytes = os.path.getsize(frames_path)
    if actual_bytes != expected_bytes:
        what = "truncated" if actual_bytes < expected_bytes else "too long"
        raise DatasetError(f"{frames_path}: {what}: {actual_bytes} bytes, header says {expected_bytes}")
    try:
        frames = np.load(frames_path, mmap_mode="r" if mmap else None, allow_pickle=False)
    except (OSError, ValueError) as e:
        raise DatasetError(f"{frames_path}: cannot be read ({e})") from e

    # arrays.npz
    try:
        with np.load(arrays_path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as e:
        raise DatasetError(f"{arrays_path}: cannot be read ({e})") from e
    _check_arrays(arrays_path, meta_path, meta, arrays)

    # checksums
    if verify_checksums is not False:
        files = [arrays_path]
        if verify_checksums or actual_bytes <= AUTO_VERIFY_MAX_BYTES:
            files.append(frames_path)
        for f in files:
            expected = meta["checksums"].get(f.name)
            if expected is None:
                raise DatasetError(f"{meta_path}: no checksum for {f.name}")
            if file_sha256(f) != expected:
                raise DatasetError(f"{f}: sha256 checksum mismatch (file changed or corrupt)")
    return Dataset(path=root, meta=meta, frames=frames, arrays=arrays)


def _check_arrays(arrays_path: Path, meta_path: Path, meta: dict, arrays: dict[str, np.ndarray]) -> None:
    n = meta["num_frames"]
    for key, dtype in CORE_ARRAYS.items():
        if key not in arrays:
            raise DatasetError(f"{arrays_path}: array {key!r} missing")
        if arrays[key].dtype != dtype:
            raise DatasetError(f"{arrays_path}: {key!r} has dtype {arrays[key].dtype}, expected {dtype}")
    for key, a in arrays.items():
        if key not in CORE_ARRAYS and not key.startswith(EXTRA_PREFIX):
            raise DatasetError(f"{arrays_path}: unexpected array {key!r} (extras are named '{EXTRA_PREFIX}*')")
        if a.ndim == 0 or len(a) != n:
            raise DatasetError(f"{arrays_path}: {key!r} has shape {a.shape}, expected {n} rows (num_frames)")
        declared = meta["arrays"].get(key)
        if declared is None:
            raise DatasetError(f"{meta_path}: 'arrays' does not describe {key!r}")
        if list(a.shape) != list(declared.get("shape", [])) or str(a.dtype) != declared.get("dtype"):
            raise DatasetError(
                f"{arrays_path}: {key!r} is {a.dtype} {list(a.shape)}, {META_FILE} says "
                f"{declared.get('dtype')} {declared.get('shape')}"
            )
    for key in meta["arrays"]:
        if key != "frames" and key not in arrays:
            raise DatasetError(f"{arrays_path}: array {key!r} (listed in {META_FILE}) missing")
    for key, dim in (("action", meta["action_dim"]), ("state", meta["state_dim"])):
        if arrays[key].shape != (n, dim):
            raise DatasetError(f"{arrays_path}: {key!r} has shape {arrays[key].shape}, expected {(n, dim)}")
    for key in ("episode", "step", "action_id", "reward"):
        if arrays[key].shape != (n,):
            raise DatasetError(f"{arrays_path}: {key!r} has shape {arrays[key].shape}, expected {(n,)}")
    for key in ("state", "action", "reward"):
        bad = ~np.isfinite(arrays[key])
        if bad.any():
            rows = np.unique(np.nonzero(bad)[0])
            raise DatasetError(f"{arrays_path}: {key!r} has NaN/inf values in {len(rows)} frames (first: {rows[0]})")

    # episodes and steps
    episode, step = arrays["episode"], arrays["step"]
    d = np.diff(episode)
    if episode[0] != 0 or ((d != 0) & (d != 1)).any():
        raise DatasetError(f"{arrays_path}: 'episode' must count 0, 1, 2, ... in contiguous blocks")
    num_episodes = int(episode[-1]) + 1
    if num_episodes != meta["num_episodes"]:
        raise DatasetError(f"{arrays_path}: {num_episodes} episodes, {META_FILE} says {meta['num_episodes']}")
    starts = np.concatenate([[0], np.flatnonzero(d) + 1])
    lengths = np.diff(np.concatenate([starts, [n]]))
    if not np.array_equal(step, np.arange(n) - np.repeat(starts, lengths)):
        raise DatasetError(f"{arrays_path}: 'step' must count 0, 1, ... within every episode")
    spe = meta["steps_per_episode"]
    expected_lengths = [spe] * num_episodes if isinstance(spe, int) else spe
    if list(lengths) != list(expected_lengths):
        raise DatasetError(f"{arrays_path}: episode lengths {sorted(set(lengths.tolist()))} do not match "
                           f"steps_per_episode={spe} in {META_FILE}")

    # actions
    last = starts + lengths - 1
    action_id, action = arrays["action_id"], arrays["action"]
    if (action_id[last] != -1).any() or (action[last] != 0).any():
        raise DatasetError(f"{arrays_path}: the last frame of every episode must have action_id -1 and action 0")
    if meta["action_kind"] == "continuous":
        if (action_id != -1).any():
            raise DatasetError(f"{arrays_path}: continuous actions must have action_id -1")
    else:
        table = meta["action_table"]
        if not isinstance(table, list) or not table:
            raise DatasetError(f"{meta_path}: discrete datasets need a non-empty 'action_table'")
        table = np.asarray(table, dtype=np.float64)
        if table.ndim != 2 or table.shape[1] != meta["action_dim"]:
            raise DatasetError(f"{meta_path}: 'action_table' shape {table.shape}, expected (K, {meta['action_dim']})")
        taken = np.ones(n, dtype=bool)
        taken[last] = False
        ids = action_id[taken]
        if ((ids < 0) | (ids >= len(table))).any():
            raise DatasetError(f"{arrays_path}: 'action_id' outside [0, {len(table)}) on non-final frames")
        if not np.allclose(action[taken], table[ids], atol=1e-6):
            raise DatasetError(f"{arrays_path}: 'action' rows differ from action_table[action_id]")
