"""``srl-train``: compose the config (Hydra), build data + system, train with Lightning, evaluate.

Run folder (``run_dir``, Hydra's output dir): ``checkpoints/{best-*,last}.ckpt``, ``csv/metrics.csv``,
``plots/*.png``, ``metrics.json``, ``wandb/`` (with ``logger=wandb``) and Hydra's ``.hydra/`` config.
"""

from __future__ import annotations

import json
import os
import sys
import time
import warnings
from pathlib import Path

import hydra
import lightning as L
import numpy as np
import torch
from hydra.utils import to_absolute_path
from omegaconf import DictConfig, OmegaConf

from srl.config import check_config
from srl.data import SRLDataModule
from srl.module import MODULES

NO_TRAINING = ("ground_truth", "untrained")
# absolute, so that the console script finds the configs from any working directory
CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")


def dataset_dir(cfg) -> Path:
    return Path(to_absolute_path(str(cfg.dataset.dir)))


def ensure_dataset(cfg) -> Path:
    path = dataset_dir(cfg)
    if (path / "dataset.json").exists():
        return path
    import fcntl
    import multiprocessing

    from sim.generate import generate_dataset  # only when needed: keeps srl independent of the sim code

    path.parent.mkdir(parents=True, exist_ok=True)
    # parallel jobs of a sweep may all miss the folder: one generates it, the others wait for the lock
    with open(path.parent / f".{path.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not (path / "dataset.json").exists():
            print(f"[srl-train] generating the missing dataset {path} (dataset.auto_generate=true)")
            in_worker = multiprocessing.current_process().name != "MainProcess"  # e.g. a joblib/loky worker
            generate_dataset(scene=cfg.dataset.scene, out_dir=path, episodes=int(cfg.dataset.episodes),
                             steps=int(cfg.dataset.steps), image_size=int(cfg.image_size),
                             seed=int(cfg.dataset.seed), workers=1 if in_worker else 2, name=cfg.dataset.name,
                             progress=not in_worker, overwrite=False, preview=True)
    return path


def build_datamodule(cfg, path: Path) -> SRLDataModule:
    method = cfg.method.name
    frames = method in ("supervised", "autoencoder")
    batch = int(cfg.method.get("batch_size") or cfg.batch_size)
    uses_ref = method == "priors" and float(cfg.priors.weights.get("reference_point", 0)) > 0
    return SRLDataModule(
        path=str(path), mode="frames" if frames else "transitions", batch_size=batch,
        groups_per_batch=max(1, batch // 8), val_fraction=float(cfg.dataset.val_fraction),
        action_match=cfg.dataset.action_match, action_precision=float(cfg.dataset.action_precision),
        reference=cfg.dataset.reference if uses_ref else None,
        reference_mode=cfg.priors.reference.mode if method == "priors" else "adhoc",
        reference_tolerance=(None if method != "priors" or cfg.priors.reference.tolerance is None
                             else list(cfg.priors.reference.tolerance)),
        seed=int(cfg.seed), num_workers=int(cfg.num_workers))


def build_module(cfg, dm: SRLDataModule) -> L.LightningModule:
    method = cfg.method.name
    pretrained = cfg.backbone.pretrained
    if isinstance(pretrained, str):
        pretrained = to_absolute_path(pretrained)
    common = dict(backbone=cfg.backbone.name, state_dim=int(cfg.state_dim), freeze=int(cfg.backbone.freeze),
                  pretrained=pretrained, hidden=int(cfg.backbone.hidden), normalize=cfg.backbone.normalize,
                  image_size=int(cfg.image_size), lr=float(cfg.lr), lr_decay=float(cfg.lr_decay),
                  weight_decay=float(cfg.weight_decay), channels_last=bool(cfg.channels_last),
                  encoder_kwargs={"pool_size": int(cfg.backbone.pool_size)} if cfg.backbone.get("pool_size") else None)
    if method == "priors":
        ref = dm.reference
        return MODULES[method](
            weights=OmegaConf.to_container(cfg.priors.weights), action_match=cfg.dataset.action_match,
            action_precision=float(cfg.dataset.action_precision),
            action_tolerance=float(cfg.dataset.action_tolerance),
            cross_episode_only=bool(cfg.priors.cross_episode_only),
            reference_point=None if ref is None else ref.point.tolist(),
            reference_tolerance=None if ref is None else ref.tolerance.tolist(), **common)
    if method == "supervised":
        return MODULES[method](gt_mean=dm.gt_mean.tolist(), gt_std=dm.gt_std.tolist(), **common)
    if method == "autoencoder":
        return MODULES[method](noise_std=float(cfg.method.noise_std), **common)
    return MODULES[method](**common)


def build_loggers(cfg, run_dir: Path, resumed: bool):
    from lightning.pytorch.loggers import CSVLogger

    loggers = [CSVLogger(save_dir=str(run_dir), name="", version="csv_resumed" if resumed else "csv")]
    wcfg = cfg.logger.get("wandb")
    if wcfg:
        from lightning.pytorch.loggers import WandbLogger

        online = os.environ.get("WANDB_MODE", "offline") == "online"
        save_dir = os.environ.get("WANDB_DIR") or str(run_dir)
        Path(save_dir).mkdir(parents=True, exist_ok=True)
        loggers.append(WandbLogger(
            project=wcfg.project, entity=wcfg.entity, save_dir=save_dir, offline=not online,
            group=cfg.sweep_name or None, tags=list(wcfg.tags or []), job_type=cfg.method.name,
            name=f"{cfg.dataset.name}-{cfg.method.name}-{cfg.priors.name}-s{cfg.seed}",
            config=OmegaConf.to_container(cfg, resolve=True)))
    return loggers


def find_last_checkpoint(cfg, run_dir: Path) -> tuple[Path, Path]:
    """``ckpt_path=last``: the newest ``checkpoints/last.ckpt`` of a run of this dataset and method."""
    if cfg.ckpt_path not in (None, "last"):
        ckpt = Path(to_absolute_path(str(cfg.ckpt_path)))
        if not ckpt.exists():
            raise FileNotFoundError(f"ckpt_path: no checkpoint at {ckpt}")
        return ckpt.parent.parent, ckpt
    own = run_dir / "checkpoints" / "last.ckpt"
    if own.exists():
        return run_dir, own
    root = run_dir.parent
    found = sorted(root.glob("*/checkpoints/last.ckpt"), key=lambda p: p.stat().st_mtime)
    if not found:
        raise FileNotFoundError(f"ckpt_path=last: no run with checkpoints/last.ckpt under {root}")
    return found[-1].parent.parent, found[-1]


def _callbacks(cfg, run_dir: Path):
    from lightning.pytorch.callbacks import EarlyStopping, ModelCheckpoint

    from srl.callbacks import KNNMSEMonitor

    wandb_images = bool(cfg.logger.get("wandb") and cfg.logger.wandb.get("log_images", True))
    cbs = [KNNMSEMonitor(k=int(cfg.knn_k), every_n_epochs=int(cfg.callbacks.knn_every_n_epochs),
                         plot=cfg.callbacks.plot, out_dir=str(run_dir), log_images=wandb_images),
           ModelCheckpoint(dirpath=str(run_dir / "checkpoints"), filename="best-{epoch:02d}",
                           monitor=cfg.callbacks.checkpoint_monitor, mode="min", save_top_k=1,
                           auto_insert_metric_name=False),
           # last.ckpt after every epoch (what ckpt_path=last resumes).  A separate callback: save_last=True on
           # the monitored one only refreshes last.ckpt when the best improves.
           ModelCheckpoint(dirpath=str(run_dir / "checkpoints"), filename="last", monitor=None, save_top_k=1,
                           enable_version_counter=False)]
    if cfg.callbacks.early_stopping_patience:
        cbs.append(EarlyStopping(monitor=cfg.callbacks.checkpoint_monitor, mode="min",
                                 patience=int(cfg.callbacks.early_stopping_patience)))
    return cbs


def run(cfg: DictConfig) -> dict:
    """One training job; returns the metrics written to ``metrics.json``."""
    t0 = time.time()
    run_dir = Path(cfg.run_dir)
    loggers = []
    try:
        check_config(cfg, dataset_dir(cfg))
        if cfg.threads:
            torch.set_num_threads(int(cfg.threads))
        L.seed_everything(int(cfg.seed), workers=True, verbose=False)
        path = ensure_dataset(cfg)
        resumed = cfg.ckpt_path is not None
        ckpt = None
        if resumed:
            run_dir, ckpt = find_last_checkpoint(cfg, run_dir)
            print(f"[srl-train] resuming {ckpt}")
        run_dir.mkdir(parents=True, exist_ok=True)

        dm = build_datamodule(cfg, path)
        dm.setup("fit")
        method = cfg.method.name
        loggers = build_loggers(cfg, run_dir, resumed)
        best = None
        module = build_module(cfg, dm) if method != "ground_truth" else None
        if method not in NO_TRAINING:
            tcfg = OmegaConf.to_container(cfg.trainer, resolve=True)
            tcfg = {k: v for k, v in tcfg.items() if v is not None}
            trainer = L.Trainer(default_root_dir=str(run_dir), logger=loggers, callbacks=_callbacks(cfg, run_dir),
                                precision=cfg.precision, **tcfg)
            trainer.fit(module, datamodule=dm, ckpt_path=str(ckpt) if ckpt else None)
            best = trainer.checkpoint_callback.best_model_path or None
            if cfg.callbacks.evaluate == "best" and best:
                module = type(module).load_from_checkpoint(best, map_location="cpu")
        from srl.evaluate import evaluate_module

        summary = {"dataset": cfg.dataset.name, "dataset_dir": str(path), "method": method,
                   "priors": cfg.priors.name if method == "priors" else None,
                   "priors_weights": OmegaConf.to_container(cfg.priors.weights) if method == "priors" else None,
                   "backbone": cfg.backbone.name, "freeze": int(cfg.backbone.freeze),
                   "pretrained": cfg.backbone.pretrained, "image_size": int(cfg.image_size),
                   "state_dim": int(cfg.state_dim), "seed": int(cfg.seed), "epochs": int(cfg.epochs),
                   "batch_size": int(cfg.batch_size), "lr": float(cfg.lr), "best_checkpoint": best,
                   "evaluated": "none" if method in NO_TRAINING else cfg.callbacks.evaluate,
                   "sweep_name": cfg.sweep_name, "reference": None if dm.reference is None else
                   {"name": dm.reference.name, "point": dm.reference.point.tolist(),
                    "tolerance": dm.reference.tolerance.tolist()}}
        metrics = evaluate_module(module, dm, run_dir, k=int(cfg.knn_k), nieqa=bool(cfg.nieqa),
                                  figures=bool(cfg.evaluate_at_end), loggers=loggers)
        metrics.update({"config": summary, "wall_time_s": round(time.time() - t0, 2), "status": "ok"})
        (run_dir / "metrics.json").write_text(json.dumps(_jsonable(metrics), indent=2))
        print(f"[srl-train] {method}: val KNN-MSE {metrics['val']['knn_mse']:.4g} "
              f"(ground-truth floor {metrics['val']['knn_mse_floor']:.4g}, "
              f"ratio {metrics['val']['knn_mse_ratio']:.2f}); run folder {run_dir}")
        return metrics
    except BaseException as exc:
        run_dir.mkdir(parents=True, exist_ok=True)
        (run_dir / "metrics.json").write_text(json.dumps(
            {"status": "failed", "error": f"{type(exc).__name__}: {exc}", "wall_time_s": round(time.time() - t0, 2)},
            indent=2))
        raise
    finally:
        if any(type(lg).__name__ == "WandbLogger" for lg in loggers):
            import wandb

            wandb.finish()


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return x


@hydra.main(config_path=CONF_DIR, config_name="train", version_base="1.3")
def main(cfg: DictConfig) -> float:
    warnings.filterwarnings("ignore", message=".*LeafSpec.*")
    warnings.filterwarnings("ignore", message=".*log_every_n_steps.*")
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    from srl.config import ConfigError

    try:
        metrics = run(cfg)
    except ConfigError as exc:
        if HydraConfig.get().mode == RunMode.MULTIRUN:
            raise
        print(f"srl-train: error: {exc}", file=sys.stderr)
        sys.exit(2)
    return float(metrics["val"]["knn_mse"])


if __name__ == "__main__":
    main()
