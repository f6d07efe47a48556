"""Checkpoints written as the other result files are (:mod:`srl.files`): to a temporary name beside the file, then
renamed onto it, so that a job killed while Lightning saves ``last.ckpt`` leaves the previous ``last.ckpt`` (which a
resume reads), never a truncated one; a full disk is one line naming the checkpoint."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from lightning.pytorch.plugins.io import TorchCheckpointIO

from srl.files import atomic_target


class AtomicCheckpointIO(TorchCheckpointIO):
    """Lightning's torch checkpoint writer, written and renamed."""

    def save_checkpoint(self, checkpoint: dict[str, Any], path, storage_options: Any | None = None) -> None:
        path = Path(os.fspath(path))
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_target(path, "a checkpoint") as tmp:
            super().save_checkpoint(checkpoint, tmp, storage_options)
