"""One training job (``run(cfg)``): build data + system, train with Lightning, evaluate, write ``metrics.json``.

Run folder (``run_dir``, Hydra's output dir): ``checkpoints/{best-*,last}.ckpt``, ``csv/metrics.csv``,
``plots/*.png``, ``metrics.json``, ``wandb/`` (with ``logger=wandb``) and Hydra's ``.hydra/`` config.
Used by ``srl-train`` (:mod:`srl.run.cli`) and the sweep job (``sweeps.job``).
"""

from __future__ import annotations

import time
from pathlib import Path

import lightning as L
import torch
from lightning.pytorch.utilities import rank_zero_only
from omegaconf import DictConfig, OmegaConf

from sim.format import data_identity, jsonable
from srl.errors import CheckpointError, check_checkpoint
from srl.files import write_failure, write_json
from srl.machine import machine
from srl.methods import METHODS
from srl.report.evaluation import evaluate_module
from srl.run.build import (
    build_callbacks,
    build_datamodule,
    build_loggers,
    build_module,
    dataset_dir,
    ensure_dataset,
    find_last_checkpoint,
    resolve_epochs,
    resolve_precision,
)
from srl.run.checkpoint_io import AtomicCheckpointIO
from srl.run.config import check_config


def run(cfg: DictConfig) -> dict:
    """One training job; returns the metrics written to ``metrics.json`` (under DDP: on rank 0; the other ranks
    return ``{"status": "ok", "rank": r}`` after training and write nothing)."""
    t0 = time.time()
    run_dir = Path(cfg.run_dir)
    loggers = []
    try:
        settings = check_config(cfg, dataset_dir(cfg))  # the method's checked settings, read once
        if cfg.threads:
            torch.set_num_threads(int(cfg.threads))
        L.seed_everything(int(cfg.seed), workers=True, verbose=False)
        path = ensure_dataset(cfg)
        resumed = cfg.ckpt_path is not None
        ckpt = None
        if resumed:
            try:
                found, ckpt = find_last_checkpoint(cfg, run_dir)
            except FileNotFoundError as e:
                raise CheckpointError(str(e)) from e
            check_checkpoint(ckpt)  # (a failure is recorded in this job's own folder)
            run_dir = found
            print(f"[srl-train] resuming {ckpt}")
        run_dir.mkdir(parents=True, exist_ok=True)

        dm = build_datamodule(cfg, path, settings)
        dm.setup("fit")
        method, spec = cfg.method.name, METHODS[cfg.method.name]
        loggers = build_loggers(cfg, run_dir, resumed)
        best = None
        module = build_module(cfg, dm, settings)
        epochs, precision = int(cfg.epochs), None
        if spec.trains:
            tcfg = OmegaConf.to_container(cfg.trainer, resolve=True)
            tcfg = {k: v for k, v in tcfg.items() if v is not None}
            min_steps = cfg.method.get("min_steps")
            if min_steps:
                steps = len(dm.train_dataloader())
                epochs = resolve_epochs(tcfg.get("max_epochs", epochs), min_steps, steps,
                                        limited=tcfg.get("limit_train_batches") is not None)
                if epochs != tcfg.get("max_epochs"):
                    print(f"[srl-train] {method}: {epochs} epochs instead of {tcfg.get('max_epochs')}, to train at "
                          f"least method.min_steps={min_steps} steps ({steps} steps an epoch)")
                tcfg["max_epochs"] = epochs
            precision = resolve_precision(cfg.precision, tcfg.get("accelerator", "auto"))
            trainer = L.Trainer(default_root_dir=str(run_dir), logger=loggers, callbacks=build_callbacks(cfg, run_dir),
                                precision=precision,
                                plugins=[AtomicCheckpointIO()], **tcfg)  # checkpoints written, then renamed
            trainer.fit(module, datamodule=dm, ckpt_path=str(ckpt) if ckpt else None)
            if trainer.global_rank != 0:  # DDP: rank 0 alone evaluates and writes metrics.json, states.npz, plots
                return {"status": "ok", "rank": int(trainer.global_rank)}
            best = trainer.checkpoint_callback.best_model_path or None
            if cfg.callbacks.evaluate == "best" and best:
                module = type(module).load_from_checkpoint(best, map_location="cpu")
        summary = {"dataset": cfg.dataset.name, "dataset_dir": str(path), **data_identity(dm.meta), "method": method,
                   "priors": cfg.priors.name if spec.priors else None,
                   "priors_weights": OmegaConf.to_container(cfg.priors.weights) if spec.priors else None,
                   "priors_split": {k: list(v) for k, v in getattr(module, "slices", {}).items()} or None,
                   "backbone": cfg.backbone.name, "freeze": int(cfg.backbone.freeze),
                   "pretrained": cfg.backbone.pretrained, "image_size": int(cfg.image_size),
                   "state_dim": int(cfg.state_dim), "seed": int(cfg.seed), "epochs": epochs,
                   "min_steps": cfg.method.get("min_steps"),
                   "batch_size": int(cfg.batch_size), "lr": float(cfg.lr), "best_checkpoint": best,
                   "evaluated": cfg.callbacks.evaluate if spec.trains else "none",
                   "sweep_name": cfg.sweep_name, "precision": None if precision is None else str(precision),
                   "machine": machine(),  # trained numbers and times differ between machines
                   "representation": module.describe() if hasattr(module, "describe") else None,  # pixels, pca
                   "reference": None if dm.reference is None else
                   {"name": dm.reference.name, "point": dm.reference.point.tolist(),
                    "tolerance": dm.reference.tolerance.tolist()}}
        metrics = evaluate_module(module, dm, run_dir, k=int(cfg.knn_k), nieqa=bool(cfg.nieqa),
                                  figures=bool(cfg.evaluate_at_end), loggers=loggers,
                                  viewer=bool(cfg.callbacks.get("viewer", True)), knn_srlzoo=cfg.get("knn_srlzoo"))
        metrics.update({"config": summary, "wall_time_s": round(time.time() - t0, 2), "status": "ok"})
        write_json(run_dir / "metrics.json", jsonable(metrics), "the run's metrics")
        print(f"[srl-train] {method}: val KNN-MSE {metrics['val']['knn_mse']:.4g} "
              f"(ground-truth floor {metrics['val']['knn_mse_floor']:.4g}, "
              f"ratio {metrics['val']['knn_mse_ratio']:.2f}); run folder {run_dir}")
        return metrics
    except BaseException as exc:
        if getattr(rank_zero_only, "rank", 0) != 0:  # DDP: rank 0 records the failure
            raise
        write_failure(run_dir / "metrics.json", exc, time.time() - t0)
        raise
    finally:
        if any(type(lg).__name__ == "WandbLogger" for lg in loggers):
            import wandb  # lazy: wandb (a slow import), only when a W&B logger ran

            wandb.finish()




