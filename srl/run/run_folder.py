"""The one reader of an ``srl-train`` run folder: its config (``.hydra/config.yaml``), ``metrics.json``, the dataset
it was trained on and the checkpoint it reported on; ``srl-evaluate``, the RL observations (``obs=learned``), the RL
table's reuse of representations and the viewer read runs through it. A folder that cannot be read is a
:class:`srl.errors.CheckpointError` naming the file (one line)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from srl.errors import CheckpointError, check_checkpoint
from srl.methods import METHODS, Method

__all__ = ["RunFolder", "load_run", "read_run"]


@dataclass(frozen=True)
class RunFolder:
    """A run folder: ``path``, its composed ``cfg`` and its ``metrics`` (``metrics.json``; empty when missing)."""

    path: Path
    cfg: DictConfig
    metrics: dict = field(default_factory=dict)

    @property
    def method(self) -> Method:
        return METHODS[self.cfg.method.name]

    @property
    def dataset_dir(self) -> Path:
        """The dataset folder the run read: the one ``metrics.json`` records, else the config's ``dataset.dir``."""
        return Path((self.metrics.get("config") or {}).get("dataset_dir") or str(self.cfg.dataset.dir))

    def checkpoint(self) -> Path | None:
        """The checkpoint ``srl-train`` reported on: the final epoch's unless the run used ``callbacks.evaluate=best``;
        None when the folder keeps none."""
        ckdir = self.path / "checkpoints"
        first = "best-*.ckpt" if self.cfg.callbacks.get("evaluate", "last") == "best" else "last.ckpt"
        cands = sorted(ckdir.glob(first)) or sorted(ckdir.glob("*.ckpt"))
        return cands[-1] if cands else None

    def load_module(self, ckpt: Path | None = None):
        """The trained system loaded from ``ckpt`` (default :meth:`checkpoint`) on the CPU; None for a method that
        keeps no checkpoint (no model, no training, or refitted from the frames: pixels, PCA)."""
        spec = self.method
        if spec.module is None or spec.refit:
            return None
        ckpt = ckpt or self.checkpoint()
        if ckpt is None:
            if spec.trains:  # a method with no training (untrained) keeps no checkpoint
                raise CheckpointError(f"{self.path}/checkpoints: no checkpoint to evaluate")
            return None
        check_checkpoint(ckpt)
        return spec.module.load_from_checkpoint(ckpt, map_location="cpu")


def read_run(target: str | Path) -> RunFolder:
    """The run folder ``target`` (or the folder of the checkpoint ``target``)."""
    target = Path(target)
    if not target.exists():
        raise CheckpointError(f"{target}: no such run folder or checkpoint")
    run_dir = target.parent.parent if target.is_file() else target
    cfg_file = run_dir / ".hydra" / "config.yaml"
    if not cfg_file.exists():
        raise CheckpointError(f"{cfg_file}: missing; not a run folder written by srl-train")
    cfg = OmegaConf.load(cfg_file)
    if cfg.method.name not in METHODS:
        raise CheckpointError(f"{cfg_file}: unknown method.name {cfg.method.name!r}; known: {', '.join(METHODS)}")
    metrics_file = run_dir / "metrics.json"
    try:
        metrics = json.loads(metrics_file.read_text()) if metrics_file.exists() else {}
    except ValueError as e:
        raise CheckpointError(f"{metrics_file}: not valid JSON ({e}); move it away to evaluate the run afresh") from e
    return RunFolder(run_dir, cfg, metrics if isinstance(metrics, dict) else {})


def load_run(target: str | Path):
    """``(cfg, run_dir, module)`` of a run folder or checkpoint: the module as :meth:`RunFolder.load_module` (from the
    checkpoint ``target`` itself when it is one)."""
    target = Path(target)
    folder = read_run(target)
    return folder.cfg, folder.path, folder.load_module(target if target.is_file() else None)
