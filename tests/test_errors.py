"""Errors that are the user's: every CLI prints one line ``<prog>: error: <message>`` on stderr and exits 2
(real subprocesses; pybullet's import banner aside); a bug keeps its traceback; srl-train still writes its failure
record. Plus: a metric that cannot be computed on a small run is recorded, not raised."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from srl.errors import CheckpointError, user_error_message

ROOT = Path(__file__).resolve().parent.parent


def _cli(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
           "WANDB_MODE": "offline"}
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def _one_line(res: subprocess.CompletedProcess, prog: str, *needles: str) -> str:
    """The run failed with exit status 2 and exactly one stderr line ``prog: error: ...`` holding ``needles``."""
    assert res.returncode == 2, (res.returncode, res.stderr[-3000:])
    assert "Traceback" not in res.stderr + res.stdout, res.stderr[-3000:]
    # pybullet's C module prints its build banner on import (not ours to silence): the only other line allowed
    lines = [ln for ln in res.stderr.splitlines() if ln.strip() and not ln.startswith("pybullet build time:")]
    assert len(lines) == 1, res.stderr[-3000:]
    assert lines[0].startswith(f"{prog}: error: "), lines[0]
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


def _failed_record(run_dir: Path, kind: str) -> dict:
    record = json.loads((run_dir / "metrics.json").read_text())
    assert record["status"] == "failed" and record["error"].startswith(kind), record
    return record


def test_user_error_classification():
    assert user_error_message(CheckpointError("a.ckpt: no such\ncheckpoint")) == "a.ckpt: no such checkpoint"
    assert user_error_message(RuntimeError("backbone.pretrained=true: could not download")) is not None
    assert user_error_message(ValueError("shapes do not match")) is None  # a bug: traceback
    assert user_error_message(KeyError("x")) is None


def test_srl_train_cli(tmp_path):
    res = _cli(tmp_path, "-m", "srl.run.cli", "state_dim=0", f"hydra.run.dir={tmp_path / 'run'}",
               f"data_root={tmp_path / 'data'}")
    _one_line(res, "srl-train", "state_dim: must be >= 1, got 0")
    _failed_record(tmp_path / "run", "ConfigError")


def _train_error(tmp_path, name, overrides) -> tuple[str, dict]:
    """srl-train's job in this process: the message srl-train would print and the failure record it wrote."""
    from hydra_utils import compose_train

    from srl.run.training import run

    run_dir = tmp_path / name
    with pytest.raises(Exception) as info:
        run(compose_train(overrides, run_dir))
    message = user_error_message(info.value)
    assert message is not None, f"not a user error: {info.value!r}"
    return message, json.loads((run_dir / "metrics.json").read_text())


def test_srl_train_user_errors(tmp_path, tiny_button_dir):
    folder = tmp_path / "data" / "tiny_button-64px"
    folder.mkdir(parents=True)
    (folder / "dataset.json").write_text('{"schema_version": 1, ')
    msg, rec = _train_error(tmp_path, "json", ["dataset=tiny_button", f"data_root={tmp_path / 'data'}"])
    assert msg.startswith(f"{folder / 'dataset.json'}: not valid JSON") and rec["error"].startswith("DatasetError")
    ok = [f"data_root={tiny_button_dir.parent}", "dataset=tiny_button"]
    msg, rec = _train_error(tmp_path, "ckpt1", [*ok, f"ckpt_path={tmp_path / 'nope.ckpt'}"])
    assert msg.startswith("ckpt_path: no checkpoint at") and rec["error"].startswith("CheckpointError")
    bad = tmp_path / "last.ckpt"
    bad.write_bytes(b"not a checkpoint")
    msg, rec = _train_error(tmp_path, "ckpt2", [*ok, f"ckpt_path={bad}"])
    assert msg.startswith(f"{bad}: not a readable checkpoint") and rec["status"] == "failed"
    msg, rec = _train_error(tmp_path, "weights", [*ok, "backbone=resnet18",
                                                  f"backbone.pretrained={tmp_path / 'missing.pth'}"])
    assert msg.startswith("backbone.pretrained: weights file") and "missing.pth" in msg
    assert rec["error"].startswith("FileNotFoundError")


def test_srl_evaluate_errors(tmp_path, synthetic_dir, capsys, monkeypatch):
    from hydra_utils import compose_train
    from omegaconf import OmegaConf

    import srl.run.cli as evaluate

    run_dir = tmp_path / "run"
    (run_dir / ".hydra").mkdir(parents=True)
    OmegaConf.save(compose_train([f"dataset.dir={synthetic_dir}", "state_dim=2"], run_dir),
                   run_dir / ".hydra" / "config.yaml")
    (run_dir / "checkpoints").mkdir()
    for target, needle in ((tmp_path / "nope", "no such run folder or checkpoint"),
                           (tmp_path, ".hydra/config.yaml: missing"), (run_dir, "no checkpoint to evaluate")):
        with pytest.raises(SystemExit) as info:
            evaluate.evaluate_main([str(target)])
        err = capsys.readouterr().err
        assert info.value.code == 2 and err.startswith("srl-evaluate: error: ") and needle in err
        assert err.count("\n") == 1
    ckpt = run_dir / "checkpoints" / "last.ckpt"
    ckpt.write_bytes(b"\x80\x04truncated")
    res = _cli(tmp_path, "-m", "srl.run.cli", "evaluate", str(run_dir))  # the real CLI
    _one_line(res, "srl-evaluate", str(ckpt), "not a readable checkpoint")

    def bug(target):
        raise ZeroDivisionError("our bug")

    monkeypatch.setattr(evaluate, "load_run", bug)  # a bug is not a user error: it propagates (traceback)
    with pytest.raises(ZeroDivisionError):
        evaluate.evaluate_main([str(run_dir)])


def test_srl_generate_cli(tmp_path):
    folder = tmp_path / "data" / "tiny_button-64px"
    folder.mkdir(parents=True)
    for f in ("frames.npy", "arrays.npz"):
        (folder / f).write_bytes(b"")
    (folder / "dataset.json").write_text("not json")
    res = _cli(tmp_path, "-m", "sim.generate", "dataset=tiny_button", f"data_root={tmp_path / 'data'}",
               f"hydra.run.dir={tmp_path / 'hydra'}", "workers=1", "progress=false")
    _one_line(res, "srl-generate", str(folder / "dataset.json"), "not valid JSON", "overwrite=true")


def test_srl_collect_and_sweeps_run_errors(tmp_path):
    res = _cli(tmp_path, "-m", "sweeps.collect", str(tmp_path / "nope"))
    _one_line(res, "srl-collect", "nope: no such folder")
    res = _cli(tmp_path, "-m", "sweeps.run", "no_such_table")
    _one_line(res, "sweeps.run", "no sweep definition 'no_such_table'")
    res = _cli(tmp_path, "-m", "sweeps.run", "smoke", "launcher=nope")
    _one_line(res, "sweeps.run", "launcher must be")
    res = _cli(tmp_path, "-m", "sweeps.run", "smoke", "dry_run=true", "dataset=no_such_dataset",
               f"sweep_dir={tmp_path / 'sweep'}")
    _one_line(res, "sweeps.run", "no_such_dataset")


@pytest.fixture(scope="module")
def small_run(tiny_button_dir, tmp_path_factory):
    """A finished srl-train run on tiny_button (16 validation frames): too few for global NIEQA."""
    from hydra_utils import compose_train
    from omegaconf import OmegaConf

    from srl.run.training import run

    run_dir = tmp_path_factory.mktemp("small") / "run"
    overrides = [f"data_root={tiny_button_dir.parent}", "dataset=tiny_button", "debug=fast", "nieqa=true"]
    metrics = run(compose_train(overrides, run_dir))
    (run_dir / ".hydra").mkdir()
    OmegaConf.save(compose_train(overrides, run_dir), run_dir / ".hydra" / "config.yaml")
    return run_dir, metrics


def test_small_run_records_nieqa_global_as_not_computable(small_run, capsys):
    from srl.run.cli import evaluate_main

    run_dir, trained = small_run
    assert trained["status"] == "ok"
    assert trained["val"]["nieqa_global"] is None
    assert "representative points" in trained["val"]["not_computable"]["nieqa_global"]
    for fig in ("state_space_val.png", "state_space_all.png", "neighbours.png"):
        (run_dir / "plots" / fig).unlink()
    assert evaluate_main([str(run_dir)]) == 0
    out = capsys.readouterr().out
    assert "NIEQA global not computable (only" in out
    m = json.loads((run_dir / "metrics.json").read_text())
    assert m["val"]["nieqa_global"] is None and "nieqa_global" in m["val"]["not_computable"]
    for key in ("knn_mse", "knn_mse_floor", "knn_mse_ratio", "nieqa_local", "gt_corr_mean", "seq_cluster_ratio",
                "linear_probe_r2"):
        assert isinstance(m["val"][key], float), key
    assert isinstance(m["all"]["nieqa_global"], float)  # all 64 frames are enough
    for fig in ("state_space_val.png", "state_space_all.png", "neighbours.png"):
        assert (run_dir / "plots" / fig).stat().st_size > 1000
    assert (run_dir / "states.npz").exists()


def test_killed_generator_leaves_scratch_that_the_next_run_removes(tmp_path):
    """``kill -9`` of a real srl-generate mid-recording leaves ``.<name>.tmp-<pid>-*``; the next run deletes it
    (its process is gone) and writes the dataset."""
    import signal
    import time

    from sim.dataset_reader import load_dataset

    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    args = [sys.executable, "-m", "sim.generate", "dataset=tiny_button", f"data_root={tmp_path}",
            f"hydra.run.dir={tmp_path / 'hydra'}", "workers=1", "progress=false", "preview=false"]
    proc = subprocess.Popen([*args, "steps=400"], cwd=tmp_path, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while not list(tmp_path.glob(".tiny_button-64px.tmp-*/frames.npy")) and time.time() < deadline:
        assert proc.poll() is None, "srl-generate ended before it was killed"
        time.sleep(0.05)
    time.sleep(0.5)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    left = list(tmp_path.glob(".tiny_button-64px.tmp-*"))
    assert len(left) == 1 and left[0].name.startswith(f".tiny_button-64px.tmp-{proc.pid}-")
    res = subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    assert f"{left[0]}: removed, left by an interrupted writer (process {proc.pid} is gone" in res.stdout
    assert not left[0].exists() and not list(tmp_path.glob(".tiny_button-64px.*"))
    assert load_dataset(tmp_path / "tiny_button-64px").num_frames == 64


def test_scratch_of_a_live_writer_is_kept(tmp_path):
    from sim.leftovers import remove_stale, scratch_path, stale

    target = tmp_path / "ds"
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        mine = scratch_path(target)  # this process's own scratch folder
        theirs = tmp_path / scratch_path(target).name.replace(f"-{os.getpid()}-", f"-{live.pid}-")
        other_host = tmp_path / f".ds.tmp-{live.pid + 1}-otherhost-abcd1234"
        for p in (mine, theirs, other_host):
            p.mkdir()
        assert stale(target) == []
    finally:
        live.kill()
        live.wait()
    assert stale(target) == [theirs]
    assert remove_stale(target, say=lambda *a: None) == [theirs] and not theirs.exists()
    assert mine.exists() and other_host.exists()


@pytest.mark.parametrize("module, prog, override, needle", [
    ("srl.run.cli", "srl-train", "dataset=nope", "Could not find 'dataset/nope'"),
    ("sim.generate", "srl-generate", "dataset=nope", "Could not find 'dataset/nope'"),
    ("srl.rl.cli", "srl-rl", "env=nope", "Could not find 'env/nope'"),
    ("srl.run.cli", "srl-train", "no_such_key=1", "Could not override 'no_such_key'"),
])
def test_config_hydra_cannot_compose_is_one_line(tmp_path, module, prog, override, needle):
    # Hydra's own report is several lines and exit 1; sim.hydra_cli composes first and reports it in one
    line = _one_line(_cli(tmp_path, "-m", module, override), prog, needle)
    assert "Config search path" not in line


@pytest.mark.parametrize("override, key", [("epochs=", "epochs"), ("lr=abc", "lr"),
                                           ("priors.weights.temporal=x", "priors.weights.temporal")])
def test_config_value_that_is_not_a_number_names_its_key(tmp_path, override, key):
    res = _cli(tmp_path, "-m", "srl.run.cli", override, f"hydra.run.dir={tmp_path / 'run'}",
               f"data_root={tmp_path / 'data'}")
    _one_line(res, "srl-train", f"{key}: expected")
    _failed_record(tmp_path / "run", "ConfigError")
