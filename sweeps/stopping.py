"""How a sweep stops: the signals that stop it and the output that must not. Standard library only.

A sweep (``sweeps.run``, ``sweeps.rl_run``, and the parents of parts: a benchmark, a ladder) runs its jobs in
sessions of their own, so that a signal meant for the sweep does not reach them half-way; the sweep then ends them
and records them. Three ways that stop was cut short, leaving jobs running with no sweep (found by running the
benchmark, 2026-12-24):

- a **second signal** while the sweep stops (a second Ctrl-C, a supervisor's repeated SIGTERM, a parent forwarding
  each one it gets): the handler raised again inside the stopping code. Now the first stop signal is the only one
  raised; those that follow do nothing (``raise_stopped``).
- **the reader of its output gone** (``... | head``, ``| tee`` killed, a closed terminal): the next line printed
  raised ``BrokenPipeError``, the stopping code's first line among them. Now such a write is dropped and the rest of
  the output goes to ``/dev/null`` (``lossy_output``); ``sweep.log`` and the records on disk are the sweep's own.
- **SIGHUP** (the terminal closed): Python's default ends the sweep at once and its jobs, in their own sessions,
  never hear of it. Now SIGHUP stops a sweep as SIGTERM does, unless it is ignored (``nohup``), which stays so.
"""

from __future__ import annotations

import os
import signal
import sys

STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)
AGAIN = "a second signal is ignored while they stop; kill -9 forces"


class Stopped(Exception):
    """A stop signal (SIGTERM, SIGINT, SIGHUP) reached a sweep (``sweeps.run``, ``sweeps.rl_run``)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def raise_stopped(signum, _frame):
    """Signal handler: turn a stop signal into :class:`Stopped`, once: the stop signals that follow do nothing, so
    the sweep's stopping code (end the jobs, record them) is not itself cut short. The sweep restores its handlers
    (``restore``) when it returns."""
    for s in STOP_SIGNALS:  # a no-op handler, not SIG_IGN: a child started meanwhile must not inherit "ignored"
        if signal.getsignal(s) is raise_stopped:
            signal.signal(s, _ignore)
    raise Stopped(signum)


def _ignore(_signum, _frame) -> None:
    """The handler after the first stop signal: nothing (the stop under way goes on)."""


def catch_stops(handler=raise_stopped) -> dict:
    """``handler`` for every stop signal but an ignored SIGHUP (``nohup``: it stays ignored); returns the handlers
    it replaced, for ``restore``."""
    return {s: signal.signal(s, handler) for s in STOP_SIGNALS
            if s != signal.SIGHUP or signal.getsignal(s) is not signal.SIG_IGN}


def restore(handlers: dict) -> None:
    for s, h in handlers.items():
        signal.signal(s, h)


class LossyStream:
    """A text stream whose failed write or flush (the reader gone: EPIPE, a hung-up terminal: EIO) is dropped, not
    raised; the stream's file descriptor then points at ``/dev/null``, so that later writes (and the interpreter's
    own flush at exit) go nowhere quietly."""

    def __init__(self, stream):
        self._stream = stream
        self.lost = False

    def _lose(self) -> None:
        self.lost = True
        try:
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, self._stream.fileno())
            os.close(null)
        except (OSError, ValueError, AttributeError):
            pass

    def write(self, text: str) -> int:
        if not self.lost:
            try:
                return self._stream.write(text)
            except OSError:
                self._lose()
        return len(text)

    def flush(self) -> None:
        if not self.lost:
            try:
                self._stream.flush()
            except OSError:
                self._lose()

    def __getattr__(self, name):
        return getattr(self._stream, name)


def lossy_output() -> None:
    """``sys.stdout`` and ``sys.stderr`` as :class:`LossyStream`: for a sweep's process (``python -m sweeps.run``),
    whose output is a courtesy and whose jobs must be stopped whatever happened to its reader."""
    if sys.stdout is not None:  # None: started with the descriptor closed (print then writes nothing anyway)
        sys.stdout = LossyStream(sys.stdout)
    if sys.stderr is not None:
        sys.stderr = LossyStream(sys.stderr)
