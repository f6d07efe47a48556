"""The dataset writer: :class:`DatasetWriter` fills ``.<name>.tmp-*`` beside the dataset folder episode by episode,
hashing as it goes, and renames it into place when complete (:mod:`sim.leftovers` removes what an interrupted
writer left); :func:`write_dataset` writes a whole in-memory dataset. The schema is :mod:`sim.format`'s."""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from sim.format import (
    ARRAYS_FILE,
    CORE_ARRAYS,
    EXTRA_PREFIX,
    FRAMES_FILE,
    META_FILE,
    SCHEMA_VERSION,
    WRITER_META_KEYS,
    DatasetError,
    file_sha256,
    jsonable,
    package_version,
    update_with_array,
)
from sim.leftovers import scratch_path

__all__ = ["DatasetWriter", "write_dataset"]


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
        update_with_array(self._file_hash, frames)
        update_with_array(self._data_hash, frames)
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
            update_with_array(self._data_hash, arrays[key])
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
            json.dump(jsonable(full), f, indent=2)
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


