"""A long command's wall time, kept on disk while it runs: ``<sweep dir>/piece.json``.

The benchmark's measured total is the sum of its pieces (each run of the command, ``benchmark.json``'s ``pieces``).
A piece that ends, or is stopped by SIGTERM / SIGINT, appends its record itself; one whose machine went away or that
was killed (kill -9, the end of a session) cannot. So the running piece's record is also a file of its own, rewritten
every ``every`` seconds (its wall time so far and the time of that beat); the next run of the command finds it
(:func:`adopt`) and counts the piece to its last beat, marked ``"rc": "killed"``, at most ``every`` seconds short.

``status`` reads the same file without a lock: beats younger than three periods say the piece runs
(:func:`live_line`); older ones, that it was killed and what it had run.
"""

from __future__ import annotations

import json
import os
import socket
import threading
import time
from datetime import datetime
from pathlib import Path

from srl.files import write_json
from srl.machine import describe, machine
from sweeps.status import fmt_duration

PIECE = "piece.json"
#: seconds between two beats of a running piece
EVERY_S = 60.0


def _now() -> str:
    return datetime.now().isoformat(timespec="seconds")


class PieceClock:
    """The wall time of this run of a command, written to ``path`` at :meth:`start` and every ``every`` seconds
    after, until :meth:`stop` returns the final record (``started``, ``ended``, ``wall_s``, ``parts``: the list
    passed in, as the run appends to it, ``rc``, ``host``, ``machine``); :meth:`remove` then deletes the file, once
    the caller has written the record where it belongs."""

    def __init__(self, path: str | os.PathLike, parts: list[str], every: float = EVERY_S):
        self.path, self.every = Path(path), float(every)
        self.t0 = time.time()
        self.record = {"id": f"{socket.gethostname()}-{os.getpid()}-{self.t0:.3f}", "started": _now(), "ended": None,
                       "wall_s": 0.0, "parts": parts, "rc": None, "host": socket.gethostname(),
                       "machine": machine(), "every_s": self.every}
        self._lock, self._halt, self._thread = threading.Lock(), threading.Event(), None

    def beat(self) -> None:
        """Write the wall time so far (``wall_s``) and the time of this beat (``beat``, epoch seconds)."""
        with self._lock:
            if self._halt.is_set():
                return
            now = time.time()
            self.record.update(wall_s=round(now - self.t0, 1), beat=round(now, 1))
            write_json(self.path, self.record, "the running piece's record")

    def start(self) -> PieceClock:
        self.beat()
        self._thread = threading.Thread(target=self._run, name="piece-clock", daemon=True)
        self._thread.start()
        return self

    def _run(self) -> None:
        while not self._halt.wait(self.every):
            try:
                self.beat()
            except OSError:  # a full disk must not stop the benchmark: the final record is written by stop()
                pass

    def stop(self, rc) -> dict:
        """The final record (``ended`` now, ``rc``); no beat after this one. The file stays until :meth:`remove`."""
        with self._lock:
            self._halt.set()
            self.record.update(ended=_now(), wall_s=round(time.time() - self.t0, 1), rc=rc)
            self.record.pop("beat", None)
        if self._thread is not None:
            self._thread.join(timeout=5)
        return {k: (list(v) if k == "parts" else v) for k, v in self.record.items()}

    def remove(self) -> None:
        self.path.unlink(missing_ok=True)


def read(path: str | os.PathLike) -> dict | None:
    """The piece record at ``path``, or None where there is none (or it cannot be read)."""
    try:
        record = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) and "wall_s" in record else None


def adopt(path: str | os.PathLike, known: list[dict]) -> dict | None:
    """The record of a piece that was killed (its file left at ``path``): ended at its last beat, ``"rc": "killed"``;
    None where there is no such file or ``known`` (the pieces recorded already) has its id; the next run's own
    record overwrites the file."""
    record = read(path)
    if record is None or record.get("id") in {p.get("id") for p in known}:
        return None
    beat = record.pop("beat", None)
    record.update(ended=_at(beat), rc="killed")
    return record


def machines(pieces: list[dict], unrecorded: str = "") -> list[str]:
    """The machines ``pieces`` ran on, in words, sorted; a piece recorded before machines were: its host name and
    ``unrecorded``."""
    return sorted({describe(x["machine"]) if x.get("machine") else f"host {x.get('host', '?')}{unrecorded}"
                   for x in pieces})


def live_line(path: str | os.PathLike, now: float | None = None) -> str | None:
    """``status``'s line on the piece file at ``path``: running (its wall time so far) or killed (what it ran, to
    its last beat, counted when the command runs again); None where there is no file."""
    record = read(path)
    if record is None:
        return None
    now = time.time() if now is None else now
    beat, every = record.get("beat"), float(record.get("every_s") or EVERY_S)
    parts = "+".join(record.get("parts") or []) or "no part yet"
    if isinstance(beat, (int, float)) and now - beat <= 3 * every:
        return (f"[status] this run of the command: {fmt_duration(record['wall_s'])} so far ({parts}; since "
                f"{record.get('started')})")
    return (f"[status] a run that was killed (no beat since {_at(beat)}): "
            f"{fmt_duration(record['wall_s'])} ({parts}); the next run of the command counts it as a piece")


def _at(beat) -> str:
    return datetime.fromtimestamp(beat).isoformat(timespec="seconds") if isinstance(beat, (int, float)) else "?"
