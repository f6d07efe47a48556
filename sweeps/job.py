"""One sweep job: srl-train's own config (``conf/train.yaml``) and ``srl.training.run``, with two additions.

1. A failure is *recorded*, not raised. Hydra 1.3's sweeper runs every job of a batch, then re-raises the
   first failed job's exception: the multirun exits 1, only that first error is printed, and a job that failed
   before srl-train's own ``try`` (config check, data loading) leaves no ``metrics.json`` at all. Here every
   failed job gets a ``metrics.json`` with ``"status": "failed"`` and ``"error"`` (srl-train's own record is
   kept when it wrote one) plus ``error.txt`` with the traceback, and the job returns NaN, so Hydra carries on
   (with any launcher and any ``max_batch_size``) and the collector reports every failure.
2. Progress lines ``[sweep] job i/N ...`` (N from ``SRL_SWEEP_TOTAL``, set by ``sweeps.run``) and, with
   ``SRL_SWEEP_GPUS=n`` (``sweeps.run gpus=n``), one GPU per concurrent job: the job holds an exclusive lock on
   ``<sweep dir>/.gpu<i>.lock`` and trains on ``trainer.devices=[i]``.

``python -m sweeps.job -m ...`` takes exactly the overrides of ``srl-train -m ...``.
"""

from __future__ import annotations

import fcntl
import json
import os
import time
import traceback
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, open_dict

from srl.build import CONF_DIR
from srl.training import run


def _claim_gpu(lock_dir: Path, n: int):
    """Block until one of ``n`` GPU slots is free; returns (index, open lock file)."""
    while True:
        for i in range(n):
            f = open(lock_dir / f".gpu{i}.lock", "w")  # noqa: SIM115 (held for the job's lifetime)
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
                return i, f
            except OSError:
                f.close()
        time.sleep(1.0)


def _record_failure(run_dir: Path, exc: BaseException, t0: float) -> str:
    run_dir.mkdir(parents=True, exist_ok=True)
    tb = traceback.format_exc()
    (run_dir / "error.txt").write_text(tb)
    path = run_dir / "metrics.json"
    record = {}
    if path.exists():
        try:
            record = json.loads(path.read_text())
        except ValueError:
            record = {}
    if record.get("status") != "failed":  # srl-train failed before writing its own record
        record = {"status": "failed", "error": f"{type(exc).__name__}: {exc}",
                  "wall_time_s": round(time.time() - t0, 2)}
    record["traceback_file"] = "error.txt"
    path.write_text(json.dumps(record, indent=2))
    return record["error"]


@hydra.main(config_path=CONF_DIR, config_name="train", version_base="1.3")
def main(cfg: DictConfig) -> float:
    t0 = time.time()
    hc = HydraConfig.get()
    num = int(hc.job.num) if hc.job.get("num") is not None else 0
    total = os.environ.get("SRL_SWEEP_TOTAL", "?")
    label = f"{cfg.get('column') or cfg.method.name} seed {cfg.seed}"
    run_dir = Path(cfg.run_dir)
    lock = None
    print(f"[sweep] job {num + 1}/{total} started: {label} -> {run_dir}", flush=True)
    try:
        gpus = int(os.environ.get("SRL_SWEEP_GPUS") or 0)
        if gpus > 0:
            gpu, lock = _claim_gpu(Path(hc.sweep.dir), gpus)
            with open_dict(cfg):
                cfg.trainer.devices = [gpu]
            print(f"[sweep] job {num + 1}/{total} on GPU {gpu}", flush=True)
        metrics = run(cfg)
        print(f"[sweep] job {num + 1}/{total} ok: {label} (val KNN-MSE ratio "
              f"{metrics['val']['knn_mse_ratio']:.3g}, {time.time() - t0:.0f} s)", flush=True)
        return float(metrics["val"]["knn_mse"])
    except Exception as exc:  # noqa: BLE001 (recorded for the collector; KeyboardInterrupt still stops the sweep)
        error = _record_failure(run_dir, exc, t0)
        print(f"[sweep] job {num + 1}/{total} FAILED: {label}: {error} (traceback in {run_dir / 'error.txt'})",
              flush=True)
        return float("nan")
    finally:
        if lock is not None:
            lock.close()


if __name__ == "__main__":
    main()
