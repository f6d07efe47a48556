"""Scale-out exercised on this machine: a sweep submitted through submitit (its local executor, the Slurm
path's submission code), stopped by SIGTERM, its Slurm jobs' cancellation, and one srl-train job on 2 CPU processes
with DDP (gloo)."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
TESTS = Path(__file__).resolve().parent


def _env(**extra) -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
            "OMP_NUM_THREADS": "1", "WANDB_MODE": "offline", **extra}


# ------------------------------------------------------------------------------------------ submitit
def test_local_launcher_composes_and_sweeps_run_uses_it(tmp_path):
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from sweeps.run import main

    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("train", overrides=["hydra/launcher=local"], return_hydra_config=True)
    assert cfg.hydra.launcher._target_ == "hydra_plugins.hydra_submitit_launcher.submitit_launcher.LocalLauncher"
    assert main(["smoke", "launcher=local", f"sweep_dir={tmp_path}", "dry_run=true"]) == 0
    m = json.loads((tmp_path / "sweep.json").read_text())
    assert m["launcher"] == "local" and "hydra/launcher=local" in m["command"] and "threads=1" in m["command"]
    assert m["jobs"] == 3  # all at once: what status divides the time left by


@pytest.mark.slow
def test_sweep_through_submitit_local_executor(data_root, tiny_button_dir, tmp_path):
    """Two jobs of the same job code (sweeps.job), submitted and waited for by submitit, then collected."""
    definition = tmp_path / "two.yaml"
    definition.write_text(yaml.safe_dump({
        "name": "two", "table": 2, "dataset": "tiny_button", "seeds": [100],
        "columns": [{"column": "ground_truth", "paper": "ground_truth", "floor": True},
                    {"column": "priors5_freeze3", "paper": "priors5"}],
        "profiles": {"cpu": ["profile=cpu"]}, "overrides": ["debug=fast"]}))
    sweep = tmp_path / "sweep"
    p = subprocess.run([sys.executable, "-m", "sweeps.run", str(definition), "launcher=local",
                        f"data_root={data_root}", f"sweep_dir={sweep}"], cwd=ROOT, env=_env(), capture_output=True,
                       text=True, timeout=900)
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-4000:]
    assert "Submitit 'local' sweep output dir" in p.stdout
    submitted = sorted((sweep / ".submitit").glob("*/*_submitted.pkl"))
    results = sorted((sweep / ".submitit").glob("*/*_result.pkl"))
    assert len(submitted) == 2 and len(results) == 2  # two submitit jobs, each with its pickled result
    for log in (sweep / ".submitit").glob("*/*_log.out"):
        text = log.read_text()
        assert "[sweep] job" in text and "Job completed successfully" in text
    for job in ("0_ground_truth_s100", "1_priors5_freeze3_s100"):
        assert json.loads((sweep / job / "metrics.json").read_text())["status"] == "ok"
    md = (sweep / "results.md").read_text()
    assert "2/2 jobs ok" in md and "None: every expected job wrote an ok metrics.json." in md
    # the paper's values sit beside the training split's cells (the validation table comes first, without them)
    train = md.split("## Training split", 1)[1]
    knn = next(line for line in train.splitlines() if line.startswith("| KNN-MSE |"))
    assert knn.count("(1) · paper") == 2


def _procs() -> dict[int, tuple[int, int]]:
    """{pid: (ppid, session)} of every live process (from /proc; zombies left out)."""
    out = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] not in ("Z", "X"):
            out[int(stat.parent.name)] = (int(fields[1]), int(fields[3]))
    return out


def _tree(root: int) -> set[int]:
    procs, out, todo = _procs(), set(), [root]
    while todo:
        parent = todo.pop()
        new = {p for p, (ppid, _) in procs.items() if ppid == parent} - out
        out |= new
        todo += new
    return out


@pytest.mark.slow
def test_sigterm_cancels_the_jobs_of_a_submitit_local_sweep(data_root, tiny_button_dir, tmp_path):
    """SIGTERM to ``sweeps.run ... launcher=local`` while its submitit jobs run: exit 128 + 15; 3 s later nothing is
    left of the sweep (its tree and sessions, submitit's controllers named by ``.submitit/<pid>``, every job.pid);
    every job folder records ``"status": "interrupted"`` (a job still starting, which submitit's own SIGTERM handler
    lets through, is signalled again once it writes its job.pid) and ``status`` says so. (About 40 s on 2 cores.)"""
    from sweeps.folders import job_state

    sweep = tmp_path / "sweep"
    log = tmp_path / "sweep.log"
    proc = subprocess.Popen([sys.executable, "-m", "sweeps.run", "smoke", "columns=priors5_freeze3,supervised",
                             "launcher=local", f"data_root={data_root}", f"sweep_dir={sweep}", "epochs=500"], cwd=ROOT,
                            env=_env(), stdout=open(log, "w"), stderr=subprocess.STDOUT,  # noqa: SIM115
                            start_new_session=True)
    t0 = time.time()
    while not any((d / "job.pid").is_file() and (d / "checkpoints" / "last.ckpt").is_file()
                  for d in sweep.glob("*_s0")):  # a job trains
        assert proc.poll() is None and time.time() - t0 < 300, log.read_text()[-3000:]
        time.sleep(0.1)
    controllers = [int(d.name) for d in (sweep / ".submitit").iterdir() if d.name.isdigit()]
    assert len(controllers) == 2  # the local executor's job ids: its controllers' pids
    tree = _tree(proc.pid)
    assert set(controllers) <= tree
    procs = _procs()
    sessions = {procs[p][1] for p in tree if p in procs} | {proc.pid}
    os.kill(proc.pid, signal.SIGTERM)
    assert proc.wait(timeout=60) == 128 + signal.SIGTERM, log.read_text()[-3000:]
    pids = {json.loads(f.read_text())["pid"] for f in sweep.glob("*/job.pid")}
    time.sleep(3)
    left = {p: v for p, v in _procs().items() if p in tree or p in pids or v[1] in sessions}
    assert not left, f"processes of the sweep alive 3 s after it exited: {left}"
    out = log.read_text()
    assert "[sweep] SIGTERM: stopping every job" in out and "[sweep] stopped by SIGTERM" in out, out[-3000:]
    jobs = sorted(sweep.glob("*_s0"))
    assert jobs, out[-3000:]
    for d in jobs:
        record = json.loads((d / "metrics.json").read_text())
        assert record["status"] == "interrupted" and record["signal"] == "SIGTERM", (d.name, record)
        assert job_state(d)["state"] == "interrupted" and not (d / "job.pid").exists()
    status = subprocess.run([sys.executable, "-m", "sweeps.run", "status", f"sweep_dir={sweep}"], cwd=ROOT,
                            env=_env(), capture_output=True, text=True, timeout=60)
    assert status.stdout.count("interrupted by SIGTERM") == len(jobs), status.stdout


def test_a_stopped_slurm_sweep_scancels_its_unfinished_jobs(tmp_path, monkeypatch):
    """``cancel_submitted`` on a submitit folder as a Slurm array leaves it (``.submitit/<array>_<i>/``): submitit's
    ``SlurmJob.cancel`` runs ``scancel <id>`` for each job of this launch that has no result pickle (queued or
    running), not for a finished one nor for an earlier launch's. No Slurm here: ``scancel`` is a stand-in script
    on PATH that records its arguments."""
    from sweeps.run import cancel_submitted, submitted_jobs

    sub = tmp_path / ".submitit"
    for job_id, done in (("4242_0", False), ("4242_1", True), ("4242_2", False), ("17_0", False)):
        (sub / job_id).mkdir(parents=True)
        (sub / job_id / f"{job_id}_submitted.pkl").write_bytes(b"x")
        if done:
            (sub / job_id / f"{job_id}_0_result.pkl").write_bytes(b"x")
    since = time.time()
    os.utime(sub / "17_0" / "17_0_submitted.pkl", (since - 3600, since - 3600))  # an earlier launch's
    assert submitted_jobs(tmp_path, since) == ["4242_0", "4242_2"]
    assert submitted_jobs(tmp_path) == ["17_0", "4242_0", "4242_2"]
    bin_dir, calls = tmp_path / "bin", tmp_path / "scancel.calls"
    bin_dir.mkdir()
    (bin_dir / "scancel").write_text(f'#!/bin/sh\necho "$@" >> {calls}\n')
    (bin_dir / "scancel").chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    assert cancel_submitted(tmp_path, "slurm", since) == []
    assert calls.read_text().splitlines() == ["4242_0", "4242_2"]
    assert cancel_submitted(tmp_path, "joblib", since) == [] and len(calls.read_text().splitlines()) == 2


# ------------------------------------------------------------------------------------------ DDP
def _gather_worker(rank: int, world: int, port: int, out: str):
    import torch
    import torch.distributed as dist

    from srl.report.callbacks import _gather_frames

    os.environ.update(MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port))
    dist.init_process_group("gloo", rank=rank, world_size=world)
    # 7 frames in batches of 2 (0-1, 2-3, 4-5, 6): rank 0 gets batches 0 and 2, rank 1 gets 1, 3 and the
    # distributed sampler pads nothing here; a second call adds a padding duplicate (batch 0 again on rank 1)
    mine = {0: [[0, 1], [4, 5]], 1: [[2, 3], [6]]}[rank]
    padded = {0: [[0, 1], [4, 5]], 1: [[2, 3], [0, 1]]}[rank]
    got = []
    for batches in (mine, padded):
        idx = [torch.tensor(b) for b in batches]
        parts = {"index": idx, "states": [10.0 * i[:, None].float() for i in idx]}
        got.append(_gather_frames(SimpleNamespace(world_size=world), parts))
    if rank == 0:
        np.savez(out, **{f"{n}_{k}": v for n, g in enumerate(got) for k, v in g.items()})
    dist.destroy_process_group()


def test_gather_frames_two_processes(tmp_path):
    """Two real gloo processes: every rank's frames come back once each, in frame order."""
    import socket

    import torch.multiprocessing as mp

    import srl.report.callbacks  # noqa: F401 (imported once here: the forked workers inherit it)

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "gathered.npz"
    mp.start_processes(_gather_worker, args=(2, port, str(out)), nprocs=2, join=True, start_method="fork")
    g = np.load(out)
    assert g["0_index"].tolist() == list(range(7))
    assert g["0_states"][:, 0].tolist() == [10.0 * i for i in range(7)]
    assert g["1_index"].tolist() == [0, 1, 2, 3, 4, 5]  # the padding duplicates of 0 and 1 dropped


@pytest.mark.slow
def test_ddp_two_cpu_processes(tiny_button_dir, tmp_path):
    """``srl-train trainer=ddp trainer.accelerator=cpu trainer.devices=2`` (through tests/ddp_driver.py, which
    only adds a callback recording each rank's training batches): the ranks train on disjoint batches that
    together are the single-process epoch, rank 0 alone writes, and the logged val KNN-MSE is the whole
    validation set's."""
    from ddp_driver import fingerprint
    from hydra_utils import compose_train

    from srl.metrics.scores import knn_mse
    from srl.run.build import build_datamodule

    run_dir, rec = tmp_path / "run", tmp_path / "batches"
    overrides = ["dataset=tiny_button", f"data_root={tiny_button_dir.parent}", "epochs=2", "batch_size=10"]
    p = subprocess.run([sys.executable, str(TESTS / "ddp_driver.py"), *overrides, "trainer=ddp",
                        "trainer.accelerator=cpu", "trainer.devices=2", "trainer.enable_progress_bar=false",
                        f"hydra.run.dir={run_dir}"], cwd=tmp_path, env=_env(SRL_BATCHES=str(rec), SRL_EVAL_BATCH="6"),
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-4000:]
    # both ranks trained, one final line, one metrics.json
    ranks = [json.loads((rec / f"batches_rank{r}.json").read_text()) for r in (0, 1)]
    assert [r["world_size"] for r in ranks] == [2, 2] and ranks[0]["pid"] != ranks[1]["pid"]
    assert p.stdout.count("[srl-train] priors: val KNN-MSE") == 1
    assert sorted(x.name for x in run_dir.rglob("metrics.json")) == ["metrics.json"]
    m = json.loads((run_dir / "metrics.json").read_text())
    assert m["status"] == "ok" and m["num_frames"]["val"] == 16

    # disjoint batches: per epoch, rank 0's and rank 1's batches are disjoint halves of the single-process epoch
    dm = build_datamodule(compose_train(overrides, tmp_path / "x"), tiny_button_dir)
    dm.setup("fit")
    sampler, dataset = dm.train_sampler(), dm.train_dataloader().dataset
    assert len(sampler) == 4  # 45 training transitions // 10: two steps per rank
    for epoch in (0, 1):
        sampler.set_epoch(epoch)
        expected = [fingerprint(dataset[b]) for b in sampler]
        got = [[b["batch"] for b in r["batches"] if b["epoch"] == epoch] for r in ranks]
        assert len(got[0]) == len(got[1]) == 2 and not set(got[0]) & set(got[1])
        assert sorted(got[0] + got[1]) == sorted(expected)

    # the callback's val KNN-MSE (last epoch, csv) = the 16 validation frames scored whole by rank 0 afterwards
    with open(run_dir / "csv" / "metrics.csv", newline="") as f:
        logged = [float(r["val/knn_mse"]) for r in csv.DictReader(f) if r.get("val/knn_mse")]
    assert len(logged) == 2
    assert logged[-1] == pytest.approx(m["val"]["knn_mse"], rel=1e-5)
    # ... which rank 0's own share (val batches 0 and 2 of 6, 6, 4 frames) alone would not give
    st = np.load(run_dir / "states.npz")
    val = st["val_mask"]
    states, gt = st["states"][val], st["state"][val]
    share = np.r_[0:6, 12:16]
    assert knn_mse(states, gt, k=5) == pytest.approx(m["val"]["knn_mse"], rel=1e-5)
    assert abs(knn_mse(states[share], gt[share], k=5) - logged[-1]) > 1e-3 * logged[-1]
    assert sorted(x.name for x in (run_dir / "plots").iterdir()) == ["neighbours.png", "state_space_all.png",
                                                                     "state_space_epoch001.png",
                                                                     "state_space_val.png"]
