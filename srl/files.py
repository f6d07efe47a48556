"""Result files that a reader never sees half-written, and a failed write in one line.

Every file that resume, ``status`` and the collector read (a run's ``metrics.json``, ``states.npz`` and checkpoints,
an RL job's ``rl.json``, a sweep's ``sweep.json``, ``results.csv`` and ``results.md``) is written to a temporary name
beside it, flushed to disk, then renamed onto its name (``os.replace``, atomic on one filesystem): a job killed at any
instant leaves the old file or the new one. A write that fails (no space left, permission denied, a read-only
folder, a file-size limit) leaves no partial file and raises :class:`WriteError`, one line naming the file and what
was being written. Standard library only: the sweeps' ``status`` imports it.
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterator
from pathlib import Path

from srl.errors import UserError

__all__ = ["WriteError", "atomic_target", "write_failure", "write_json", "write_text"]


class WriteError(UserError, OSError):
    """A result file that could not be written; the message names the file and what it holds."""


def _message(path: Path, what: str, exc: OSError) -> str:
    reason = exc.strerror or type(exc).__name__
    return f"{path}: {reason} (writing {what}); nothing partial was left (free space or fix the folder, then rerun)"


@contextlib.contextmanager
def atomic_target(path: str | os.PathLike, what: str | None = None) -> Iterator[Path]:
    """A temporary path beside ``path`` to write the file to; renamed onto ``path`` when the block ends, removed when
    it raises. An OSError while writing or renaming is a :class:`WriteError` naming ``path`` and ``what``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    what = what or path.name
    try:
        yield tmp
        with open(tmp, "rb+") as f:  # on disk before it takes the name (a crash of the machine, not only ours)
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(e, WriteError):
            raise
        raise WriteError(e.errno, _message(path, what, e)) from e
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_text(path: str | os.PathLike, text: str, what: str | None = None) -> Path:
    """``path`` holding ``text`` (UTF-8), written atomically."""
    with atomic_target(path, what) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_json(path: str | os.PathLike, obj, what: str | None = None, **dumps) -> Path:
    """``path`` holding ``obj`` as JSON (``indent=2`` unless given), written atomically."""
    return write_text(path, json.dumps(obj, **{"indent": 2, **dumps}), what)


def write_failure(path: str | os.PathLike, exc: BaseException, wall_time_s: float) -> None:
    """A job's failure record at ``path`` (``{"status": "failed", "error", "wall_time_s"}``); on a disk that refuses
    it (full, read-only) nothing is written: the error that stopped the job is the one to report, not this one."""
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        write_json(path, {"status": "failed", "error": f"{type(exc).__name__}: {exc}",
                          "wall_time_s": round(wall_time_s, 2)}, "the failure record")
    except OSError:
        pass
