"""End-to-end fast runs with the real Lightning Trainer on CPU: one per method on a tiny real PyBullet
dataset, W&B offline run files, resume from ``last``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from hydra_utils import compose_train

from srl.run.training import run

FAST = ["debug=fast", "callbacks.plot=end"]


def _check_run_folder(run_dir: Path, trained: bool = True) -> dict:
    metrics = json.loads((run_dir / "metrics.json").read_text())
    assert metrics["status"] == "ok"
    for split in ("val", "all"):
        m = metrics[split]
        assert m["knn_mse"] >= 0 and m["knn_mse_floor"] > 0 and m["knn_mse_ratio"] > 0
    assert (run_dir / "states.npz").exists()
    assert (run_dir / "plots" / "state_space_val.png").exists() and (run_dir / "plots" / "neighbours.png").exists()
    assert (run_dir / "viewer.html").exists()  # callbacks.viewer: true by default
    if trained:
        assert (run_dir / "checkpoints" / "last.ckpt").exists()
        assert list((run_dir / "checkpoints").glob("best-*.ckpt"))
        csv = (run_dir / "csv" / "metrics.csv").read_text()
        assert "val/knn_mse" in csv.splitlines()[0]
    return metrics


@pytest.mark.parametrize("method", ["priors", "supervised", "autoencoder"])
def test_fast_run_per_method(method, tiny_button_dir, tmp_path):
    cfg = compose_train([f"method={method}", "dataset=tiny_button", f"dataset.dir={tiny_button_dir}", *FAST],
                        tmp_path / method)
    metrics = run(cfg)
    on_disk = _check_run_folder(tmp_path / method)
    assert on_disk["val"]["knn_mse"] == pytest.approx(metrics["val"]["knn_mse"])
    assert on_disk["config"]["method"] == method


def test_ground_truth_is_the_floor(tiny_button_dir, tmp_path):
    cfg = compose_train(["method=ground_truth", "dataset=tiny_button", f"dataset.dir={tiny_button_dir}", *FAST],
                        tmp_path)
    m = run(cfg)
    _check_run_folder(tmp_path, trained=False)
    assert m["val"]["knn_mse"] == pytest.approx(m["val"]["knn_mse_floor"])
    assert m["val"]["knn_mse_ratio"] == pytest.approx(1.0)


def test_four_priors_log_pair_counts(synthetic_dir, tmp_path):
    cfg = compose_train(["priors=four", f"dataset.dir={synthetic_dir}", "state_dim=2", "callbacks.viewer=false", *FAST],
                        tmp_path)
    run(cfg)
    assert (tmp_path / "plots" / "neighbours.png").exists() and not (tmp_path / "viewer.html").exists()
    header = (tmp_path / "csv" / "metrics.csv").read_text().splitlines()[0]
    assert "pairs/same_action" in header and "pairs/causality" in header and "train/reference_point" not in header


def test_wandb_offline_writes_a_real_run(tiny_button_dir, tmp_path, monkeypatch):
    wandb_dir = tmp_path / "wandb_root"
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_DIR", str(wandb_dir))
    cfg = compose_train(["logger=wandb", "dataset=tiny_button", f"dataset.dir={tiny_button_dir}", *FAST,
                         "sweep_name=pytest"], tmp_path / "run")
    run(cfg)
    runs = list(wandb_dir.glob("wandb/offline-run-*"))
    assert len(runs) == 1, list(wandb_dir.rglob("*"))[:20]
    assert list(runs[0].glob("*.wandb")), "no .wandb run file"
    import wandb

    assert wandb.run is None  # finished


def test_resume_from_last_continues_the_epoch_count(synthetic_dir, tmp_path):
    base = [f"dataset.dir={synthetic_dir}", "state_dim=2", "debug=fast", "nieqa=false"]
    first = tmp_path / "2026-01-01_00-00-00"
    run(compose_train([*base, "epochs=1"], first))
    ck = torch.load(first / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=False)
    assert ck["epoch"] == 0
    # a new invocation (new Hydra folder beside it) with ckpt_path=last picks the newest run of this dataset/method
    run(compose_train([*base, "epochs=3", "ckpt_path=last"], tmp_path / "2026-01-01_00-10-00"))
    ck = torch.load(first / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=False)
    assert ck["epoch"] == 2
    rows = (first / "csv_resumed" / "metrics.csv").read_text().splitlines()
    epochs = {r.split(",")[0] for r in rows[1:]}
    assert epochs == {"1", "2"}  # the resumed run trained epochs 1 and 2 only


def test_a_run_resumed_twice_keeps_both_partial_logs(synthetic_dir, tmp_path):
    """Each resume logs to a folder of its own (csv_resumed, then csv_resumed2): the first resume's log is kept,
    and the learning curve reads them all in order."""
    from sweeps.figures import read_curve

    base = [f"dataset.dir={synthetic_dir}", "state_dim=2", "debug=fast", "nieqa=false", "logger=tensorboard",
            "evaluate_at_end=false"]
    out = tmp_path / "run"
    run(compose_train([*base, "epochs=1"], out))
    ckpt = f"ckpt_path={out / 'checkpoints' / 'last.ckpt'}"
    run(compose_train([*base, "epochs=2", ckpt], out))
    first = (out / "csv_resumed" / "metrics.csv").read_bytes()
    run(compose_train([*base, "epochs=3", ckpt], out))
    assert (out / "csv_resumed" / "metrics.csv").read_bytes() == first  # untouched by the second resume

    def epochs(sub: str) -> set[str]:
        return {r.split(",")[0] for r in (out / sub / "metrics.csv").read_text().splitlines()[1:]}

    assert (epochs("csv"), epochs("csv_resumed"), epochs("csv_resumed2")) == ({"0"}, {"1"}, {"2"})
    assert sorted(p.name for p in out.glob("tensorboard*")) == ["tensorboard", "tensorboard_resumed",
                                                                "tensorboard_resumed2"]
    assert sorted(read_curve(out)) == [1, 2, 3]


def test_last_checkpoint_is_the_last_epoch_even_when_the_best_is_earlier(synthetic_dir, tmp_path):
    """last.ckpt must follow the final epoch, not the best one (ckpt_path=last resumes from it).

    The monitored value here is the ground-truth floor, constant over epochs, so the best checkpoint stays at
    epoch 0 while training goes on to epoch 2."""
    base = [f"dataset.dir={synthetic_dir}", "state_dim=2", "debug=fast", "nieqa=false", "epochs=3",
            "callbacks.checkpoint_monitor=val/knn_mse_floor"]
    out = tmp_path / "run"
    run(compose_train(base, out))
    best = sorted((out / "checkpoints").glob("best-*.ckpt"))
    assert [p.name for p in best] == ["best-00.ckpt"]
    ck = torch.load(out / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=False)
    assert ck["epoch"] == 2
    # the end-of-run metrics use the final weights by default (no ground truth in the choice) ...
    m = json.loads((out / "metrics.json").read_text())
    assert m["config"]["evaluated"] == "last"
    # ... and say where they came from: the precision Lightning trained in (auto resolved) and the machine
    from srl.machine import machine
    from srl.run.build import resolve_precision

    assert m["config"]["precision"] == str(resolve_precision("auto", "cpu")) and m["config"]["machine"] == machine()
    # ... and callbacks.evaluate=best evaluates the monitored best instead: here a different model (epoch 0)
    out_best = tmp_path / "run_best"
    run(compose_train([*base, "callbacks.evaluate=best"], out_best))
    mb = json.loads((out_best / "metrics.json").read_text())
    assert mb["config"]["evaluated"] == "best"
    assert mb["val"]["knn_mse"] != m["val"]["knn_mse"]


def test_cli_main_job_writes_run_folder(synthetic_dir, tmp_path):
    """The real console script, from another working directory."""
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    out = tmp_path / "cli"
    cmd = [sys.executable, "-m", "srl.run.cli", f"dataset.dir={synthetic_dir}", "state_dim=2", "debug=fast",
           f"hydra.run.dir={out}"]
    res = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "val KNN-MSE" in res.stdout
    _check_run_folder(out)


def test_cli_missing_dataset_message(tmp_path):
    res = subprocess.run([sys.executable, "-m", "srl.run.cli", "dataset=complex_3d", f"data_root={tmp_path}",
                          f"hydra.run.dir={tmp_path / 'x'}"], cwd=tmp_path, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode != 0
    assert "srl-generate dataset=complex_3d image_size=64" in res.stderr + res.stdout


def test_a_dataset_from_an_older_scene_version_is_refused(tiny_button_dir, tmp_path):
    """A scene change bumps SCENE_VERSION; data generated before it must not be trained on silently."""
    import shutil

    from srl.run.config import ConfigError

    old = tmp_path / "tiny_button-64px"
    shutil.copytree(tiny_button_dir, old)
    meta = json.loads((old / "dataset.json").read_text())
    meta["generator"].pop("scene_version", None)  # as written before scene versions existed (= version 1)
    (old / "dataset.json").write_text(json.dumps(meta))
    base = ["dataset=tiny_button", f"data_root={tmp_path}", "debug=fast", "nieqa=false"]
    cfg = compose_train([*base, "dataset.auto_generate=false"], tmp_path / "run")
    with pytest.raises(ConfigError, match=r"^dataset\.dir: .*version 1 .*current one is version 2.*overwrite=true"):
        run(cfg)
    # a preset that srl-train generates itself (the main job's) is regenerated instead, then trained on
    run(compose_train(base, tmp_path / "run2"))
    assert json.loads((old / "dataset.json").read_text())["generator"]["scene_version"] == 2
    assert json.loads((tmp_path / "run2" / "metrics.json").read_text())["status"] == "ok"


def test_step_values_logged_only_on_logging_steps_are_the_same(synthetic_dir, tmp_path):
    """The per-prior losses and pair counts are logged on the loggers' steps only (trainer.log_every_n_steps):
    the CSV rows of a run that writes every 2nd step hold the values the every-step run writes at those steps."""
    import csv

    rows = {}
    for every in (1, 2):
        out = tmp_path / f"every{every}"
        run(compose_train(["priors=five", f"dataset.dir={synthetic_dir}", "state_dim=2", "callbacks.viewer=false",
                           "epochs=6", f"trainer.log_every_n_steps={every}",
                           "priors.reference.tolerance=[0.5,0.5]"], out))
        with open(out / "csv" / "metrics.csv") as f:
            rows[every] = {int(r["step"]): r for r in csv.DictReader(f) if r.get("train/temporal")}
    assert len(rows[1]) >= 4 and set(rows[2]) < set(rows[1]) and len(rows[2]) >= 2
    for step, r in rows[2].items():
        for k in ("train/loss", "train/temporal", "train/reference_point", "pairs/same_action", "pairs/reference"):
            assert r[k] and float(r[k]) == pytest.approx(float(rows[1][step][k]), rel=1e-6), (step, k)
