"""Dataset format v1: a folder with ``dataset.json``, ``frames.npy`` and ``arrays.npz``.

See ``docs/dataset_format.md`` for the specification.  :class:`DatasetWriter` (or :func:`write_dataset`)
writes a dataset into a temporary sibling folder and renames it into place only when complete;
:func:`load_dataset` reads and validates one.  Every problem is reported as a :class:`DatasetError`
whose message starts with the offending file.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import shutil
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sim.leftovers import scratch_path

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
# refuses other sizes (sim.record.generate_from_config) and srl.config.check_config applies the same rule.
IMAGE_SIZE_MULTIPLE = 32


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


def _update_with_array(h, a: np.ndarray) -> None:
    a = np.ascontiguousarray(a)
    if a.size:
        h.update(memoryview(a).cast("B"))


def data_checksum(frames: np.ndarray, arrays: dict[str, np.ndarray]) -> str:
    """sha256 over the raw bytes of ``frames`` then of every array in sorted key order."""
    h = hashlib.sha256()
    for start in range(0, len(frames), 256):
        _update_with_array(h, frames[start:start + 256])
    for key in sorted(arrays):
        _update_with_array(h, arrays[key])
    return h.hexdigest()


# ------------------------------------------------------------------------------------------------ writer
class DatasetWriter:
    """Writes one dataset folder, episode by episode, into ``.<name>.tmp-*`` next to ``path``.

    ``add_episode`` streams the frames into a memory-mapped ``frames.npy`` (so datasets larger than
    memory are fine); ``commit`` writes ``arrays.npz`` and ``dataset.json`` and renames the folder into
    place.  Until then ``path`` is untouched; on an exception inside a ``with`` block the temporary folder
    is removed.
    """

    def __init__(self, path: str | os.PathLike, *, num_frames: int, image_size: int, overwrite: bool = False):
        self.path = Path(path)
        if num_frames < 1:
            raise DatasetError(f"{self.path}: a dataset needs at least one frame, got num_frames={num_frames}")
        if self.path.exists() and not overwrite:
            raise DatasetError(f"{self.path}: already exists (pass overwrite=True to replace it)")
        self.num_frames = int(num_frames)
        self.image_size = int(image_size)
        self.overwrite = overwrite
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = scratch_path(self.path, "tmp")  # .<name>.tmp-<pid>-<host>-<random>: sim/leftovers.py
        self.tmp.mkdir()
        shape = (self.num_frames, self.image_size, self.image_size, 3)
        self._frames = np.lib.format.open_memmap(self.tmp / FRAMES_FILE, mode="w+", dtype=np.uint8, shape=shape)
        self._frames.flush()
        with open(self.tmp / FRAMES_FILE, "rb") as f:
            header = f.read(self._frames.offset)
        self._file_hash = hashlib.sha256(header)  # frames.npy = header + raw C-order bytes
        self._data_hash = hashlib.sha256()
        self._chunks: list[dict[str, np.ndarray]] = []
        self._lengths: list[int] = []
        self.filled = 0
        self.committed = False

    def __enter__(self) -> DatasetWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None or not self.committed:
            self.abort()

    def add_episode(self, frames: np.ndarray, arrays: dict[str, np.ndarray]) -> None:
        """Append one episode: ``frames`` uint8 (T, H, W, 3) and ``arrays`` name -> (T, ...)."""
        frames = np.asarray(frames)
        t = len(frames)
        if frames.dtype != np.uint8 or frames.shape[1:] != (self.image_size, self.image_size, 3):
            raise DatasetError(
                f"{self.path}: episode frames must be uint8 (T, {self.image_size}, {self.image_size}, 3), "
                f"got {frames.dtype} {frames.shape}"
            )
        if self.filled + t > self.num_frames:
            raise DatasetError(f"{self.path}: more frames than the announced {self.num_frames}")
        for key, a in arrays.items():
            if len(a) != t:
                raise DatasetError(f"{self.path}: array {key!r} has {len(a)} rows for an episode of {t} frames")
        self._frames[self.filled:self.filled + t] = frames
        _update_with_array(self._file_hash, frames)
        _update_with_array(self._data_hash, frames)
        self.filled += t
        self._chunks.append({k: np.asarray(v) for k, v in arrays.items()})
        self._lengths.append(t)

    def commit(self, meta: dict[str, Any], before_commit: Callable[[Path], None] | None = None) -> Path:
        """Finish the files, write ``dataset.json`` and rename the folder to ``path``.

        ``meta`` holds :data:`WRITER_META_KEYS` (more keys are kept as they are).  ``before_commit(tmp)``
        runs when the temporary folder is complete and loadable (e.g. to add a preview image).
        """
        if self.filled != self.num_frames:
            raise DatasetError(f"{self.path}: got {self.filled} frames, announced {self.num_frames}")
        missing = [k for k in WRITER_META_KEYS if k not in meta]
        if missing:
            raise DatasetError(f"{self.path}: metadata lacks {', '.join(missing)}")
        self._frames.flush()
        del self._frames
        keys = set(self._chunks[0])
        for chunk in self._chunks:
            if set(chunk) != keys:
                raise DatasetError(f"{self.path}: episodes record different arrays: {sorted(keys ^ set(chunk))}")
        arrays = {k: np.concatenate([c[k] for c in self._chunks]) for k in sorted(keys)}
        self._chunks = []
        for key, dtype in CORE_ARRAYS.items():
            if key not in arrays:
                raise DatasetError(f"{self.path}: array {key!r} missing")
            a = arrays[key]
            if not np.can_cast(a.dtype, dtype, casting="same_kind"):
                raise DatasetError(f"{self.path}: array {key!r} has dtype {a.dtype}, expected {dtype}")
            arrays[key] = a.astype(dtype, copy=False)
        for key in arrays:
            if key not in CORE_ARRAYS and not key.startswith(EXTRA_PREFIX):
                raise DatasetError(f"{self.path}: array {key!r} is neither a core array nor '{EXTRA_PREFIX}*'")
        for key in sorted(arrays):
            _update_with_array(self._data_hash, arrays[key])
        np.savez(self.tmp / ARRAYS_FILE, **arrays)

        lengths = sorted(set(self._lengths))
        full = dict(meta)
        full.update(
            schema_version=SCHEMA_VERSION,
            num_frames=self.num_frames,
            num_episodes=len(self._lengths),
            steps_per_episode=lengths[0] if len(lengths) == 1 else list(self._lengths),
            image_size=self.image_size,
            arrays={
                "frames": {"shape": [self.num_frames, self.image_size, self.image_size, 3], "dtype": "uint8"},
                **{k: {"shape": list(a.shape), "dtype": str(a.dtype)} for k, a in arrays.items()},
            },
            checksums={
                FRAMES_FILE: self._file_hash.hexdigest(),
                ARRAYS_FILE: file_sha256(self.tmp / ARRAYS_FILE),
                "data": self._data_hash.hexdigest(),
            },
            file_sizes={
                FRAMES_FILE: os.path.getsize(self.tmp / FRAMES_FILE),
                ARRAYS_FILE: os.path.getsize(self.tmp / ARRAYS_FILE),
            },
            created=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            package_version=package_version(),
        )
        if full.get("action_table") is not None:
            full["action_table"] = np.asarray(full["action_table"], dtype=np.float64).tolist()
        with open(self.tmp / META_FILE, "w") as f:
            json.dump(_jsonable(full), f, indent=2)
            f.write("\n")
        if before_commit is not None:
            before_commit(self.tmp)
        self._rename_into_place()
        self.committed = True
        return self.path

    def _rename_into_place(self) -> None:
        old = None
        if self.path.exists():
            if not self.overwrite:
                raise DatasetError(f"{self.path}: already exists (pass overwrite=True to replace it)")
            old = scratch_path(self.path, "old")
            os.replace(self.path, old)
        os.replace(self.tmp, self.path)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)

    def abort(self) -> None:
        """Drop the temporary folder (``path`` is left as it was)."""
        if hasattr(self, "_frames"):
            del self._frames
        if not self.committed:
            shutil.rmtree(self.tmp, ignore_errors=True)


def write_dataset(path: str | os.PathLike, frames: np.ndarray, arrays: dict[str, np.ndarray],
                  meta: dict[str, Any], overwrite: bool = False) -> Path:
    """Write a whole in-memory dataset (episodes are split by ``arrays['episode']``)."""
    frames = np.asarray(frames)
    episode = np.asarray(arrays["episode"])
    bounds = np.flatnonzero(np.diff(episode)) + 1
    starts = [0, *bounds.tolist()]
    ends = [*bounds.tolist(), len(episode)]
    with DatasetWriter(path, num_frames=len(frames), image_size=frames.shape[1], overwrite=overwrite) as w:
        for s, e in zip(starts, ends, strict=True):
            w.add_episode(frames[s:e], {k: np.asarray(v)[s:e] for k, v in arrays.items()})
        return w.commit(meta)


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, Path):
        return str(x)
    return x


# ------------------------------------------------------------------------------------------------ reader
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
    def image_size(self) -> int:
        return int(self.meta["image_size"])

    @property
    def episode(self) -> np.ndarray:
        return self.arrays["episode"]

    @property
    def step(self) -> np.ndarray:
        return self.arrays["step"]

    @property
    def action(self) -> np.ndarray:
        return self.arrays["action"]

    @property
    def action_id(self) -> np.ndarray:
        return self.arrays["action_id"]

    @property
    def reward(self) -> np.ndarray:
        return self.arrays["reward"]

    @property
    def state(self) -> np.ndarray:
        return self.arrays["state"]

    @property
    def extras(self) -> dict[str, np.ndarray]:
        """Scene extras without their ``extra_`` prefix."""
        n = len(EXTRA_PREFIX)
        return {k[n:]: v for k, v in self.arrays.items() if k.startswith(EXTRA_PREFIX)}

    @property
    def episode_starts(self) -> np.ndarray:
        """Index of the first frame of every episode, plus ``num_frames`` at the end (E + 1,)."""
        bounds = np.flatnonzero(np.diff(self.episode)) + 1
        return np.concatenate([[0], bounds, [self.num_frames]]).astype(np.int64)

    def episode_slice(self, i: int) -> slice:
        starts = self.episode_starts
        if not 0 <= i < len(starts) - 1:
            raise IndexError(f"episode {i} out of range [0, {len(starts) - 1})")
        return slice(int(starts[i]), int(starts[i + 1]))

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
