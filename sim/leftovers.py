"""Temporary folders of dataset writers, and the removal of those an interrupted writer left behind.

:class:`sim.dataset_writer.DatasetWriter` fills ``.<name>.tmp-<pid>-<host>-<random>`` beside the dataset folder and
renames it into place at the end (an overwritten dataset is moved aside to ``.<name>.old-<pid>-<host>-...``
first). A writer killed with ``kill -9`` (or a crash of the machine) leaves that folder behind: 15 MB for
small_button, GBs at 224 px. :func:`remove_stale` deletes the ones whose writer process is gone; it is called
by every ``srl-generate`` run (and so by srl-train's auto-generation) before it writes. A folder made on
another host (a shared file system) is left alone: its process cannot be checked from here.
"""

from __future__ import annotations

import os
import re
import secrets
import shutil
import socket
from pathlib import Path

_NAME = re.compile(r"^\.(?P<name>.+)\.(?P<kind>tmp|old)-(?P<pid>\d+)-(?:(?P<host>[A-Za-z0-9_]+)-)?[0-9a-f]+$")


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9_]", "_", socket.gethostname())[:40] or "host"


def scratch_path(path: Path, kind: str = "tmp") -> Path:
    """``.<name>.<kind>-<pid>-<host>-<random>`` beside ``path`` (kind ``tmp`` or ``old``)."""
    return path.parent / f".{path.name}.{kind}-{os.getpid()}-{_host()}-{secrets.token_hex(4)}"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    return True


def stale(path: Path) -> list[Path]:
    """The leftover scratch folders of ``path`` whose writer (a process of this host) no longer runs."""
    path = Path(path)
    if not path.parent.is_dir():
        return []
    out = []
    for p in sorted(path.parent.glob(f".{path.name}.*-*")):
        m = _NAME.match(p.name)
        if not (m and m["name"] == path.name and p.is_dir()):
            continue
        if m["host"] not in (None, _host()) or int(m["pid"]) == os.getpid():
            continue
        if not _alive(int(m["pid"])):
            out.append(p)
    return out


def remove_stale(path: Path, say=print) -> list[Path]:
    """Delete :func:`stale` folders of ``path``; returns them."""
    removed = stale(path)
    for p in removed:
        size = sum(f.stat().st_size for f in p.rglob("*") if f.is_file())
        shutil.rmtree(p, ignore_errors=True)
        say(f"{p}: removed, left by an interrupted writer (process {_NAME.match(p.name)['pid']} is gone; "
            f"{size / 2**20:.1f} MB)")
    return removed
