"""One sweep job: srl-train's own config (``conf/train.yaml``) and ``srl.run.training.run``, with two additions.

1. A failure is *recorded*, not raised. Hydra 1.3's sweeper runs every job of a batch, then re-raises the
   first failed job's exception: the multirun exits 1, only that first error is printed, and a job that failed
   before srl-train's own ``try`` (config check, data loading) leaves no ``metrics.json`` at all. Here every
   failed job gets a ``metrics.json`` with ``"status": "failed"`` and ``"error"`` (srl-train's own record is
   kept when it wrote one) plus ``error.txt`` with the traceback, and the job returns NaN, so Hydra carries on
   (with any launcher and any ``max_batch_size``) and the collector reports every failure.
2. Progress lines ``[sweep] job i/N ...`` (N from ``SRL_SWEEP_TOTAL``, set by ``sweeps.run``) and, with
   ``SRL_SWEEP_GPUS=n`` (``sweeps.run gpus=n``), one GPU per concurrent job: the job holds an exclusive lock on
   ``<sweep dir>/.gpu<i>.lock`` and trains on ``trainer.devices=[i]``.
3. Resume and stop. While it runs, the job's folder holds ``job.pid`` (its process: ``sweeps.run status`` and
   ``sweeps.run``'s stop read it). SIGTERM or SIGINT ends the job at once: it records ``"status":
   "interrupted"`` in ``metrics.json`` (its ``checkpoints/last.ckpt``, saved by Lightning after each epoch
   through an fsspec transaction, is kept) and its process exits (a joblib worker must not go on to the next
   job). A rerun of the sweep
   (``SRL_SWEEP_PLAN``, written by ``sweeps.run``) tells each job to skip (done with the same config: returns
   at once), resume (``ckpt_path=<its last.ckpt>``: srl-train's resume) or start afresh. A resumed job's
   ``wall_time_s`` is the sum over its runs (``wall_time_segments_s``; the earlier ones from the plan's
   ``earlier_s``: ``sweeps.folders.earlier_runs``).

``python -m sweeps.job -m ...`` takes exactly the overrides of ``srl-train -m ...``.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import signal
import sys
import time
import traceback
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, open_dict

from sim.dataset_reader import read_meta
from sim.format import data_identity
from srl.errors import CheckpointError, check_checkpoint
from srl.files import write_json
from srl.run.build import CONF_DIR, dataset_dir
from srl.run.training import run
from sweeps.folders import LAST_CKPT, with_earlier_runs, write_pid_file


class JobInterrupted(BaseException):
    """SIGTERM or SIGINT reached the job (a BaseException, like KeyboardInterrupt, so that no ``except
    Exception`` swallows it; not a KeyboardInterrupt, which Lightning turns into ``sys.exit(1)``)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _interrupt(signum, _frame):
    # once: the signals that follow (the sweep signals a job by its process group, its job.pid, submitit's
    # controller) must not cut its interruption record short
    for s in (signal.SIGTERM, signal.SIGINT):
        signal.signal(s, signal.SIG_IGN)
    raise JobInterrupted(signum)


def _plan(cfg) -> dict:
    """This job's entry of the rerun plan (``SRL_SWEEP_PLAN``): {"action": skip|resume|fresh, "dir"}."""
    path = os.environ.get("SRL_SWEEP_PLAN")
    if not path:
        return {"action": "fresh", "dir": None}
    try:
        jobs = json.loads(Path(path).read_text())["jobs"]
    except (OSError, ValueError, KeyError):
        return {"action": "fresh", "dir": None}
    return jobs.get(f"{cfg.get('column')}|{cfg.seed}") or {"action": "fresh", "dir": None}


def _only_hydra(d: Path) -> bool:
    """A folder Hydra has just made for this launch (its ``.hydra`` and an empty log, nothing of a job's)."""
    return all(p.name == ".hydra" or (p.suffix == ".log" and p.stat().st_size == 0) for p in d.iterdir())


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


def _data(cfg) -> dict:
    """The data identity of the job's dataset (``dataset.json``'s checksum and scene version), for its records:
    a rerun tells from it that a resumed job would go on with other data. Empty when it cannot be read."""
    try:
        return data_identity(read_meta(dataset_dir(cfg)))
    except Exception:  # noqa: BLE001 (no dataset.json yet, or unreadable: the record says nothing of it)
        return {}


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
    write_json(path, record, "the failure record")
    return record["error"]


@hydra.main(config_path=CONF_DIR, config_name="train", version_base="1.3")
def main(cfg: DictConfig) -> float:
    t0 = time.time()
    hc = HydraConfig.get()
    num = int(hc.job.num) if hc.job.get("num") is not None else 0
    total = os.environ.get("SRL_SWEEP_TOTAL", "?")
    label = f"{cfg.get('column') or cfg.method.name} seed {cfg.seed}"
    run_dir = Path(cfg.run_dir)
    plan = _plan(cfg)
    home = Path(plan["dir"]) if plan.get("dir") else run_dir  # a rerun keeps a (column, seed) in its first folder
    if plan["action"] == "skip":
        metrics = json.loads((home / "metrics.json").read_text())
        print(f"[sweep] job {num + 1}/{total} already done: {label} ({home}, kept)", flush=True)
        if home != run_dir and _only_hydra(run_dir):
            shutil.rmtree(run_dir, ignore_errors=True)
        return float(metrics["val"]["knn_mse"])
    if home != run_dir:  # another folder of this (column, seed), from a run with other columns or seeds
        shutil.copytree(run_dir / ".hydra", home / ".hydra", dirs_exist_ok=True)
        with open_dict(cfg):
            cfg.run_dir = str(home)
    earlier: list[float] = []  # the seconds of this job's earlier runs, when it resumes from their checkpoint
    if plan["action"] == "resume":
        ckpt = home / LAST_CKPT
        try:
            check_checkpoint(ckpt)
            with open_dict(cfg):
                cfg.ckpt_path = str(ckpt)
            earlier = [float(x) for x in plan.get("earlier_s", [])]  # read by sweeps.run before it dropped the record
            print(f"[sweep] job {num + 1}/{total} resuming: {label} from {ckpt}", flush=True)
        except CheckpointError as e:
            print(f"[sweep] job {num + 1}/{total}: {e}; starting afresh", flush=True)
    lock = pid_file = None
    previous = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        for s in previous:
            signal.signal(s, _interrupt)
    except ValueError:  # not the main thread: the launcher's own handling applies
        previous = {}
    try:
        home.mkdir(parents=True, exist_ok=True)
        pid_file = write_pid_file(home)
        print(f"[sweep] job {num + 1}/{total} started: {label} -> {home}", flush=True)
        gpus = int(os.environ.get("SRL_SWEEP_GPUS") or 0)
        if gpus > 0:
            gpu, lock = _claim_gpu(Path(hc.sweep.dir), gpus)
            with open_dict(cfg):
                cfg.trainer.devices = [gpu]
            print(f"[sweep] job {num + 1}/{total} on GPU {gpu}", flush=True)
        metrics = run(cfg)
        took = f"{time.time() - t0:.0f} s"
        if earlier:  # its record says what the job cost, its earlier runs included
            record = with_earlier_runs(json.loads((home / "metrics.json").read_text()), earlier)
            write_json(home / "metrics.json", record, "the run's metrics")
            took += f"; {record['wall_time_s']:.0f} s over its {len(earlier) + 1} runs"
        print(f"[sweep] job {num + 1}/{total} ok: {label} (val KNN-MSE ratio "
              f"{metrics['val']['knn_mse_ratio']:.3g}, {took})", flush=True)
        return float(metrics["val"]["knn_mse"])
    except JobInterrupted as exc:
        write_json(home / "metrics.json", with_earlier_runs({
            "status": "interrupted", "signal": str(exc), "wall_time_s": round(time.time() - t0, 2), **_data(cfg),
            "error": f"interrupted by {exc} (run the sweep's command again to resume it)"}, earlier),
            "the interruption record")
        print(f"[sweep] job {num + 1}/{total} interrupted by {exc}: {label}", flush=True)
        if pid_file is not None:
            pid_file.unlink(missing_ok=True)
        sys.stdout.flush()
        os._exit(128 + exc.signum)  # the process ends: a joblib worker must not start the next job
    except Exception as exc:  # noqa: BLE001 (recorded for the collector; KeyboardInterrupt still stops the sweep)
        error = _record_failure(home, exc, t0)
        print(f"[sweep] job {num + 1}/{total} FAILED: {label}: {error} (traceback in {home / 'error.txt'})",
              flush=True)
        return float("nan")
    finally:
        if lock is not None:
            lock.close()
        if pid_file is not None:
            pid_file.unlink(missing_ok=True)
        for s, h in previous.items():
            signal.signal(s, h)
        if home != run_dir and _only_hydra(run_dir):
            shutil.rmtree(run_dir, ignore_errors=True)


if __name__ == "__main__":
    main()
