"""One writer per sweep folder: ``<sweep_dir>/.sweep.lock``.

A sweep (``sweeps.run``, a table or an RL table, a rerun too) takes the folder's lock before it reads or writes
anything there, and keeps it until it exits. The lock is the kernel's (``flock`` on the file), so it goes with its
process however that ends (kill -9, a crash, a reboot); the file also says who holds it (pid, host, start, command),
which is what a refused sweep names. A lock left by a process that is gone is taken over, and the sweep says so; it
is refused while any job the folder's ``job.pid`` files name still runs (the jobs of a sweep killed alone). Reading a
folder needs no lock: ``python -m sweeps.run status`` and ``srl-collect`` work while a sweep runs."""

from __future__ import annotations

import fcntl
import json
import os
import socket
import time
from pathlib import Path

from sweeps.common import SweepError
from sweeps.folders import PID_FILE, _start_ticks, pid_alive, read_pid_file

LOCK_FILE = ".sweep.lock"


def _holder(path: Path) -> dict:
    try:
        info = json.loads(path.read_text() or "{}")
    except (OSError, ValueError):
        return {}
    return info if isinstance(info, dict) else {}


def _describe(info: dict) -> str:
    started = info.get("started")
    when = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(started)) if isinstance(started, (int, float)) else "?"
    return f"pid {info.get('pid', '?')} on {info.get('host', '?')} since {when}: {info.get('command', '?')}"


class SweepLock:
    """The lock of ``sweep_dir`` for the process that runs ``command``; ``acquire()`` or a SweepError (one line)."""

    def __init__(self, sweep_dir: str | os.PathLike, command: str):
        self.dir, self.command = Path(sweep_dir), command
        self.path = self.dir / LOCK_FILE
        self.fd: int | None = None

    def acquire(self) -> str | None:
        """Take the lock; returns a note when it took over a lock left by a process that is gone."""
        self.dir.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            info = _holder(self.path)
            raise SweepError(f"sweep_dir={self.dir}: in use by another sweep ({_describe(info)}); wait for it, stop "
                             f"it (kill {info.get('pid', '<pid>')}), or use another sweep_dir") from None
        previous = _holder(self.path)
        running = [f"{p.parent.name} (pid {read_pid_file(p.parent)['pid']})"
                   for p in sorted(self.dir.glob(f"*/{PID_FILE}")) if pid_alive(read_pid_file(p.parent))]
        if running:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)
            raise SweepError(f"sweep_dir={self.dir}: job(s) of an earlier sweep still running: {', '.join(running)}; "
                             "stop them first (or wait for them)")
        pid = os.getpid()
        mine = {"pid": pid, "start_ticks": _start_ticks(pid), "host": socket.gethostname(), "started": time.time(),
                "command": self.command}
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(mine).encode(), 0)
        self.fd = fd
        if previous.get("pid") not in (None, pid):
            return f"took over the lock of {_describe(previous)} (that process is gone)"
        return None

    def release(self) -> None:
        if self.fd is not None:
            try:
                os.ftruncate(self.fd, 0)
                fcntl.flock(self.fd, fcntl.LOCK_UN)
            finally:
                os.close(self.fd)
                self.fd = None

    def __enter__(self) -> SweepLock:
        return self

    def __exit__(self, *exc) -> None:
        self.release()
