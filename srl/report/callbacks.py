"""Callbacks: validation KNN-MSE every epoch (``val/knn_mse``, the ground-truth floor once) and the
state-space plot; both skipped during Lightning's sanity check."""

from __future__ import annotations

from pathlib import Path

import lightning as L
import numpy as np
import torch
import torch.distributed as dist
from lightning.pytorch.utilities import rank_zero_info

from srl.metrics.scores import knn_mse
from srl.report.loggers import log_figure
from srl.report.plots import state_space_figure


class KNNMSEMonitor(L.Callback):
    """Collects the validation states and logs ``val/knn_mse``, ``val/knn_mse_floor`` and their ratio.

    ``plot``: "epoch" writes ``plots/state_space_epoch<E>.png`` each epoch, "end" only after the last
    validation, "none" never.  Each drawn figure goes to TensorBoard (``val/state_space`` at
    the global step) and, when ``log_images``, to W&B.
    """

    def __init__(self, k: int = 5, every_n_epochs: int = 1, plot: str = "end", out_dir: str | None = None,
                 log_images: bool = True):
        if plot not in ("epoch", "end", "none"):
            raise ValueError(f"callbacks.plot: expected epoch, end or none, got {plot!r}")
        self.k, self.every, self.plot, self.out_dir, self.log_images = k, max(1, every_n_epochs), plot, out_dir, \
            log_images
        self.floor = None
        self.history: list[float] = []
        self._reset()

    def _reset(self):
        self._states, self._gt, self._reward, self._episode, self._index = [], [], [], [], []

    def _active(self, trainer) -> bool:
        return not trainer.sanity_checking and (trainer.current_epoch + 1) % self.every == 0

    def on_validation_epoch_start(self, trainer, pl_module):
        self._reset()

    def on_validation_batch_end(self, trainer, pl_module, outputs, batch, batch_idx, dataloader_idx=0):
        if not self._active(trainer) or outputs is None:
            return
        self._states.append(outputs["states"].float().cpu())
        self._gt.append(batch["state"].cpu())
        self._reward.append(batch["reward"].cpu())
        self._episode.append(batch["episode"].cpu())
        self._index.append(batch["index"].cpu())

    def on_validation_epoch_end(self, trainer, pl_module):
        if not self._active(trainer) or not self._states:
            return
        val = _gather_frames(trainer, {"states": self._states, "gt": self._gt, "reward": self._reward,
                                       "episode": self._episode, "index": self._index})
        states, gt = val["states"], val["gt"]
        if not np.isfinite(states).all():
            pl_module.log("val/knn_mse", float("inf"))
            return
        value = knn_mse(states, gt, k=self.k)
        if self.floor is None:
            self.floor = knn_mse(gt, gt, k=self.k)
        self.history.append(value)
        sync = trainer.world_size > 1  # the same value on every rank (gathered frames): keeps Lightning quiet
        pl_module.log("val/knn_mse", value, prog_bar=True, sync_dist=sync)
        pl_module.log("val/knn_mse_floor", self.floor, sync_dist=sync)
        pl_module.log("val/knn_mse_ratio", value / max(self.floor, 1e-12), sync_dist=sync)
        rank_zero_info(f"epoch {trainer.current_epoch + 1}/{trainer.max_epochs}: val/knn_mse {value:.4g} "
                       f"(ground-truth floor {self.floor:.4g}, ratio {value / max(self.floor, 1e-12):.2f})")
        last = trainer.current_epoch + 1 >= (trainer.max_epochs or 0)
        if trainer.is_global_zero and (self.plot == "epoch" or (self.plot == "end" and last)):
            self._plot(trainer, states, val["reward"], val["episode"], trainer.current_epoch)

    def _plot(self, trainer, states, reward, episode, epoch):
        out = Path(self.out_dir or trainer.default_root_dir) / "plots" / f"state_space_epoch{epoch:03d}.png"
        state_space_figure(states, reward, episode, out, title=f"validation states, epoch {epoch}")
        log_figure(trainer.loggers, "val/state_space", out, step=trainer.global_step, wandb=self.log_images)


def _gather_frames(trainer, parts: dict) -> dict:
    """This rank's validation arrays, or under DDP every rank's: each rank saw its share of the validation
    batches (Lightning's distributed sampler, which pads the ranks to equal length by repeating batches);
    the frames are put together by frame ``index``, each once, in frame order: the whole validation set."""
    local = {k: torch.cat(v).numpy() for k, v in parts.items()}
    if trainer.world_size <= 1:
        return local

    every = [None] * trainer.world_size
    dist.all_gather_object(every, local)
    index = np.concatenate([p["index"] for p in every])
    _, first = np.unique(index, return_index=True)  # padding duplicates dropped
    return {k: np.concatenate([p[k] for p in every])[first] for k in local}
