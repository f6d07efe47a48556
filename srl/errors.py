"""Errors that are the user's to fix (a config value, a dataset file, a checkpoint, missing pretrained weights).

Every command-line tool reports them as one line, ``<prog>: error: <message>`` on stderr, exit status 2, and
keeps the traceback for everything else (our bugs). The kinds:

- :class:`srl.run.config.ConfigError`: a bad value in the training config (the message starts with the key);
- :class:`sim.format.DatasetError`: a dataset folder or file that is missing, stale or corrupt (names the file);
- :class:`CheckpointError`: a run folder or checkpoint that is missing or cannot be read (names the file);
- :class:`srl.files.WriteError`, or any OSError of a full disk, a missing permission or a read-only folder: a file
  that could not be written (names it);
- pretrained-weight errors of :mod:`srl.backbones` (a weights file that is missing or unreadable, or the ImageNet
  weights that cannot be downloaded offline): their messages start with ``backbone.pretrained``, the key to
  change.
"""

from __future__ import annotations

import errno
import sys
from pathlib import Path
from typing import NoReturn

from sim.format import DatasetError


class UserError(Exception):
    """A problem the user fixes; reported in one line without a traceback."""


class CheckpointError(UserError):
    """A run folder or checkpoint that is missing or cannot be read."""


#: the errors of a write that are the machine's, not the program's (no space, permission, read-only, size limit)
DISK_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EACCES, errno.EPERM, errno.EROFS, errno.EFBIG})


def user_error_message(exc: BaseException) -> str | None:
    """The one-line message of a user error, or ``None`` when ``exc`` is a bug (keep its traceback). A full disk, a
    folder without write permission or a read-only one is the user's too, wherever the write was (a log, Hydra's
    config copy): ``<file>: <reason>``."""
    if isinstance(exc, (UserError, DatasetError)):
        msg = str(exc)
    elif isinstance(exc, OSError) and exc.errno in DISK_ERRNOS:
        msg = f"{exc.filename}: {exc.strerror}" if exc.filename else f"{exc.strerror or exc}"
    elif isinstance(exc, (RuntimeError, OSError, ValueError)) and str(exc).startswith("backbone.pretrained"):
        msg = str(exc)
    else:
        return None
    return " ".join(line.strip() for line in msg.splitlines() if line.strip()) or type(exc).__name__


def exit_user_error(prog: str, message: str) -> NoReturn:
    print(f"{prog}: error: {message}", file=sys.stderr, flush=True)
    sys.exit(2)


def check_checkpoint(path: str | Path) -> None:
    """Raise :class:`CheckpointError` naming ``path`` when it is missing or not a readable Lightning checkpoint."""

    import torch  # lazy: the error classes stay light (the sweeps' status imports srl.files, which imports them)

    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as e:  # noqa: BLE001 (truncated, not a torch file, ...: all the file's fault)
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(e).__name__}: {e})") from e
    if not isinstance(ckpt, dict) or "state_dict" not in ckpt:
        raise CheckpointError(f"{path}: not a Lightning checkpoint (no state_dict)")
