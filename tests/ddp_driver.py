"""Test helper (not a test): ``srl-train`` itself (its Hydra main, so Lightning's DDP launcher re-runs this
script for rank 1) with one extra callback that records every training batch each rank trained on."""

from __future__ import annotations

import hashlib
import json
import os
import sys
from pathlib import Path

import lightning as L

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import srl.run.training as training  # noqa: E402


def fingerprint(batch) -> str:
    """A transition batch by its content: the states and actions of its transitions, in order."""
    h = hashlib.sha1(batch["state"].cpu().numpy().tobytes())
    h.update(batch["action"].cpu().numpy().tobytes())
    return h.hexdigest()


class BatchRecorder(L.Callback):
    def __init__(self, out: Path):
        self.out, self.seen = out, []

    def on_train_batch_start(self, trainer, pl_module, batch, batch_idx):
        self.seen.append({"epoch": trainer.current_epoch, "step": batch_idx, "batch": fingerprint(batch)})

    def on_train_end(self, trainer, pl_module):
        self.out.mkdir(parents=True, exist_ok=True)
        (self.out / f"batches_rank{trainer.global_rank}.json").write_text(json.dumps(
            {"world_size": trainer.world_size, "pid": os.getpid(), "batches": self.seen}))


def _patch():
    """Extra callback + small validation batches, for this script's process only (rank 0 and rank 1)."""
    callbacks, datamodule = training.build_callbacks, training.build_datamodule

    def small_eval_batches(cfg, path, *settings):
        dm = datamodule(cfg, path, *settings)
        dm.eval_batch_size = int(os.environ.get("SRL_EVAL_BATCH", dm.eval_batch_size))  # several val batches
        return dm

    training.build_datamodule = small_eval_batches
    training.build_callbacks = lambda cfg, run_dir: [*callbacks(cfg, run_dir),
                                                     BatchRecorder(Path(os.environ["SRL_BATCHES"]))]


if __name__ == "__main__":
    from srl.run.cli import train_main as main

    _patch()
    main()
