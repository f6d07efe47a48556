"""The local dashboard: a TensorBoard logger that also records the run's config as hyper-parameters (with the
final metrics, for TensorBoard's HParams view), and one function that sends a drawn figure to every logger
that shows images (TensorBoard: ``add_image`` at a step; W&B: ``log_image``).

``logger=tensorboard`` (or ``logger=both``) writes ``<run_dir>/tensorboard/events.out.tfevents.*``;
``make dashboard`` serves ``outputs/`` and ``multirun/``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from lightning.pytorch.loggers import TensorBoardLogger
from lightning.pytorch.utilities import rank_zero_only

# final metrics (logged by srl.report.evaluation at the end of a run) declared as the HParams view's metric columns
HPARAM_METRICS = ("eval/val/knn_mse_ratio", "eval/val/knn_mse", "eval/all/knn_mse_ratio", "eval/val/nieqa_local",
                  "eval/val/nieqa_global", "eval/val/linear_probe_r2", "eval/val/seq_cluster_ratio")


class RunTensorBoardLogger(TensorBoardLogger):
    """TensorBoardLogger in ``<save_dir>/<version>`` that remembers the last step it logged at and writes the
    hyper-parameters once, at the end, with real metric values (:meth:`log_final`).

    ``params``: the run's (nested) config; flattened to ``group/key`` by Lightning.  ``log_images``: whether
    :func:`log_figure` sends images here.
    """

    def __init__(self, save_dir: str, version: str, params: dict | None = None, log_images: bool = True):
        super().__init__(save_dir=save_dir, name="", version=version, default_hp_metric=False)
        self.run_params = dict(params or {})
        self.log_images = log_images
        self.last_step = 0

    def log_metrics(self, metrics, step=None):
        if step is not None:
            self.last_step = max(self.last_step, int(step))
        super().log_metrics(metrics, self.last_step if step is None else step)

    @rank_zero_only
    def log_final(self, metrics: dict) -> None:
        """The end-of-run metrics as scalars at the last step, and the config as hyper-parameters with the
        :data:`HPARAM_METRICS` among ``metrics`` as the HParams view's metrics."""
        hp = {k: v for k, v in metrics.items() if k in HPARAM_METRICS}
        rest = {k: v for k, v in metrics.items() if k not in hp}
        if rest:
            self.log_metrics(rest)
        if hp:
            self.log_hyperparams(self.run_params, metrics=hp, step=self.last_step)
        self.experiment.flush()


def png_array(path: str | Path) -> np.ndarray:
    """A PNG file as an H x W x 3 uint8 array."""
    import matplotlib.image as mpimg  # lazy: matplotlib, only when a figure is logged

    img = mpimg.imread(str(path))
    if img.dtype != np.uint8:
        img = np.clip(np.round(img * 255), 0, 255).astype(np.uint8)
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, axis=2)
    return np.ascontiguousarray(img[..., :3])


def log_figure(loggers, key: str, path: str | Path, step: int | None = None, wandb: bool = True) -> None:
    """Send the figure saved at ``path`` to every logger that shows images, under ``key``.

    TensorBoard (:class:`RunTensorBoardLogger` with ``log_images``): ``add_image`` at ``step`` (default: the
    last step it logged); W&B (any logger with ``log_image``), when ``wandb``.  Rank 0 only (under DDP the
    other ranks neither draw nor log).
    """
    if rank_zero_only.rank != 0:
        return
    for logger in loggers:
        if isinstance(logger, RunTensorBoardLogger):
            if logger.log_images:
                logger.experiment.add_image(key, png_array(path), global_step=logger.last_step if step is None
                                            else step, dataformats="HWC")
        elif wandb and hasattr(logger, "log_image"):
            logger.log_image(key=key, images=[str(path)], **({} if step is None else {"step": step}))
