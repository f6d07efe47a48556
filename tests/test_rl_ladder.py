"""RL under distraction (``python -m sweeps.run rl_ladders``, ``sweeps/rl_ladder.py``, ``sweeps/collect_rl_ladder.py``):
the dry run of each point (the env's scene options are the level's, the ladder's own runs are the encoders and stage
1 trains only the rest), one-line refusals, and the collector's rows and rank correlation on a folder with known
answers."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from sweeps.collect_rl_ladder import correlation, read_csv
from sweeps.collect_rl_ladder import main as collect_main

ROOT = Path(__file__).resolve().parent.parent


def _sweep(args: list[str]) -> subprocess.CompletedProcess:
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONWARNINGS="ignore")
    return subprocess.run([sys.executable, "-m", "sweeps.run", *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=300)


def _train_job(folder: Path, column: str, seed: int, val: dict | None = None) -> Path:
    """A finished srl-train job folder as a sweep leaves it (overrides + an ok metrics.json)."""
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump([f"experiment=cols/{column}", f"seed={seed}"]))
    (folder / "metrics.json").write_text(json.dumps({"status": "ok", "val": val or {"knn_mse": 0.1}}))
    return folder


def _fake_ladder(root: Path) -> Path:
    (root / "L0").mkdir(parents=True)
    (root / "ladder.json").write_text(json.dumps({"kind": "ladder", "name": "ladder_static", "profile": "cpu"}))
    return _train_job(root / "L0" / "9_priors5_freeze3_s0", "priors5_freeze3", 0)


def test_dry_run_builds_each_point_from_its_level(tmp_path):
    ladder = tmp_path / "ladder"
    p5 = _fake_ladder(ladder)
    out = tmp_path / "rl"
    p = _sweep(["rl_ladders", "seeds=0", "points=static-L0,randomization-L4", f"ladder_static={ladder}",
                f"sweep_dir={out}", "dry_run=true"])
    assert p.returncode == 0, p.stderr
    m = json.loads((out / "rl_ladder.json").read_text())
    assert [q["point"] for q in m["points"]] == ["static-L0", "randomization-L4"]
    s0 = json.loads((out / "static-L0" / "sweep.json").read_text())
    assert s0["representations"]["from"] == {"priors5_freeze3_s0": str(p5)}  # the ladder's own run
    # stage 1 trains only what the ladder lacks, on the level's own dataset
    assert "columns=autoencoder,priors5_inverse,untrained seeds=0" in s0["representations"]["command"]
    reps = yaml.safe_load((out / "static-L0-representations.yaml").read_text())
    assert "dataset.dir=${data_root}/ladder_static-L0-${image_size}px" in reps["overrides"]
    assert "+dataset.scene_kwargs.second_arm=false" in reps["overrides"]
    jobs = [x for x in p.stdout.splitlines() if x.startswith("[rl-sweep] job ")]
    assert len(jobs) == 10  # 5 columns x 1 seed x 2 points
    assert all("+env.scene_kwargs.second_arm=false" in x for x in jobs[:5])
    assert all("+env.scene_kwargs.randomization=1.0" in x for x in jobs[5:])
    assert f"run={p5}" in jobs[1] and "column=priors5" in jobs[1]
    assert "run=<untrained seed 0>" in jobs[4] and "obs=learned" in jobs[4]  # the random encoder, measured
    s4 = json.loads((out / "randomization-L4" / "sweep.json").read_text())
    assert s4["representations"]["from"] == {}  # no ladder folder given for it: stage 1 trains every encoder
    p = _sweep(["status", f"sweep_dir={out}"])
    assert p.returncode == 0 and "point static-L0 (ladder_static level 0)" in p.stdout, p.stdout + p.stderr


@pytest.mark.parametrize("args, says", [
    (["points=static-L9"], "points not in rl_ladders: static-L9"),
    (["ladder_static=nowhere"], "ladder_static=nowhere: not a ladder sweep folder"),
])
def test_bad_options_are_one_line_and_exit_2(args, says, tmp_path):
    p = _sweep(["rl_ladders", f"sweep_dir={tmp_path / 'rl'}", "dry_run=true", *args])
    assert p.returncode == 2 and says in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr


def _rl_job(folder: Path, column: str, seed: int, success: float) -> None:
    folder.mkdir(parents=True)
    (folder / "rl.json").write_text(json.dumps({"status": "ok", "column": column, "seed": seed,
                                                "success_rate": success, "mean_return": 100 * success - 50,
                                                "wall_time_s": 60.0}))


def test_collector_rows_and_rank_correlation(tmp_path):
    """Two points x (ground truth, one learned column) x 2 seeds, ground truth's ratio 1 by definition: Spearman's rho
    over the four cells, by hand from their ranks."""
    root = tmp_path / "rl"
    points = [("static-L0", 0, {"ground_truth": 0.9, "priors5": 0.6}, 2.0),
              ("static-L4", 4, {"ground_truth": 0.8, "priors5": 0.2}, 9.0)]
    (root).mkdir()
    (root / "rl_ladder.json").write_text(json.dumps({"kind": "rl_ladder", "name": "rl_ladders", "env": "complex_3d",
                                                     "points": [{"point": p, "ladder": "ladder_static", "level": lv}
                                                                for p, lv, _, _ in points]}))
    for point, _, success, ratio in points:
        d = root / point
        expected, runs = [], {}
        for i, (col, obs) in enumerate([("ground_truth", "ground_truth"), ("priors5", "learned")]):
            for seed in (0, 1):
                job = d / f"{i}_{col}_s{seed}"
                _rl_job(job, col, seed, success[col] + 0.01 * seed)
                expected.append({"column": col, "seed": seed, "obs": obs,
                                 "train": "priors5_freeze3" if obs == "learned" else None, "dir": str(job)})
                if obs == "learned":
                    runs[f"priors5_freeze3_s{seed}"] = str(_train_job(
                        d / "representations" / f"{seed}_p5_s{seed}", "priors5_freeze3", seed,
                        {"knn_mse_ratio": ratio + seed, "seq_cluster_ratio": 1.5}))
        (d / "definition.yaml").write_text(yaml.safe_dump({"columns": [
            {"column": "ground_truth", "obs": "ground_truth", "floor": True},
            {"column": "priors5", "obs": "learned", "train": "priors5_freeze3"}]}))
        (d / "sweep.json").write_text(json.dumps({"kind": "rl", "expected": expected, "definition": str(
            d / "definition.yaml"), "representations": {"runs": runs}}))
    assert collect_main([str(root), "--out", str(tmp_path / "out"), "--no-figure"]) == 0
    rows = read_csv(tmp_path / "out" / "rl-ladders.csv")
    with open(tmp_path / "out" / "rl-ladders.csv", newline="") as f:
        assert next(csv.reader(f)) == ["point", "ladder", "level", "column", "seed", "split", "metric", "value"]
    knn = {(r["point"], r["column"], r["seed"]): r["value"] for r in rows if r["metric"] == "knn_mse_ratio"}
    assert knn[("static-L0", "ground_truth", 1)] == 1.0 and knn[("static-L4", "priors5", 1)] == 10.0
    assert {r["level"] for r in rows if r["point"] == "static-L4"} == {4}
    rho, cells = correlation(rows, "success_rate")
    # cells (L0 gt, L0 p5, L4 gt, L4 p5): KNN ratio (1, 2.5, 1, 9.5) -> ranks (1.5, 3, 1.5, 4); success (.905, .605,
    # .805, .205) -> (4, 2, 3, 1); centred: (-1, .5, -1, 1.5) . (1.5, -.5, .5, -1.5) = -4.5; norms² 4.5 and 5
    assert len(cells) == 4 and rho == pytest.approx(-4.5 / (4.5 * 5) ** 0.5)
    md = (tmp_path / "out" / "rl-ladders.md").read_text()
    assert "| priors5 | 0.605 ± 0.0071 (2) | 0.205 ± 0.0071 (2) |" in md and "**-0.95**" in md


def test_merge_keeps_the_cells_a_folder_lacks(tmp_path):
    """An RL ladder run in pieces: the first piece's CSV, then a folder with one of its cells again (new values) and
    one cell more: the folder's cells win, the rest of the CSV is kept, and a point on another level is refused."""
    from sweeps.collect_rl_ladder import FIELDS

    def folder(root: Path, cells: dict) -> Path:
        (root / "static-L0").mkdir(parents=True)
        (root / "rl_ladder.json").write_text(json.dumps({"kind": "rl_ladder", "name": "rl_ladders", "points": [
            {"point": "static-L0", "ladder": "ladder_static", "level": 0}]}))
        expected = []
        for (col, seed), success in cells.items():
            job = root / "static-L0" / f"{len(expected)}_{col}_s{seed}"
            _rl_job(job, col, seed, success)
            expected.append({"column": col, "seed": seed, "obs": "ground_truth", "train": None, "dir": str(job)})
        (root / "static-L0" / "sweep.json").write_text(json.dumps({"kind": "rl", "expected": expected}))
        return root

    first = folder(tmp_path / "a", {("ground_truth", 0): 0.5, ("ground_truth", 1): 0.6})
    assert collect_main([str(first), "--out", str(tmp_path / "out"), "--no-figure"]) == 0
    second = folder(tmp_path / "b", {("ground_truth", 1): 0.9, ("ground_truth", 2): 0.7})
    csv_path = tmp_path / "out" / "rl-ladders.csv"
    assert collect_main([str(second), "--out", str(tmp_path / "out"), "--merge", str(csv_path), "--no-figure"]) == 0
    success = {r["seed"]: r["value"] for r in read_csv(csv_path) if r["metric"] == "success_rate"}
    assert success == {0: 0.5, 1: 0.9, 2: 0.7}
    assert sum(r["metric"] == "wall_time_s" for r in read_csv(csv_path)) == 3  # one job row per cell, none twice
    assert "Merged: 1 of the 3 (point, column, seed) cells are the rows of `rl-ladders.csv`" in \
        (tmp_path / "out" / "rl-ladders.md").read_text()
    # the folder has every cell of the CSV it merges: nothing was kept, and the page does not say "Merged: 0"
    assert collect_main([str(second), "--out", str(tmp_path / "o3"), "--no-figure"]) == 0
    assert collect_main([str(second), "--out", str(tmp_path / "o4"), "--merge", str(tmp_path / "o3" / "rl-ladders.csv"),
                         "--no-figure"]) == 0
    assert "Merged" not in (tmp_path / "o4" / "rl-ladders.md").read_text()
    other = tmp_path / "other.csv"
    with open(other, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(FIELDS)
        w.writerow(["static-L0", "ladder_static", 4, "ground_truth", 0, "eval", "success_rate", 0.1])
    assert collect_main([str(second), "--out", str(tmp_path / "o2"), "--merge", str(other), "--no-figure"]) == 2


@pytest.mark.slow  # ~3 min on 2 cores: a tiny ladder (one level of two), then PPO at both levels, a few steps each
def test_a_tiny_rl_ladder_end_to_end(tmp_path):
    """The real thing, small: a two-level ladder on the tiny arm preset run at level 0 only; the RL ladder at both
    levels reuses level 0's encoder, stage 1 trains level 1's on level 1's dataset, the envs get the level's scene
    options, and the collected CSV has each point's success and each encoder's KNN-MSE ratio."""
    ladder = tmp_path / "ladder_tiny.yaml"
    ladder.write_text(yaml.safe_dump({
        "kind": "ladder", "name": "ladder_tiny", "dataset": "tiny_complex", "knob": "second-arm pose spread",
        "levels": [{"level": 0, "value": None, "scene_kwargs": {"second_arm": False}},
                   {"level": 1, "value": 1.0, "scene_kwargs": {"second_arm_spread": 1.0}}],
        "columns": [{"column": "ground_truth", "paper": "ground_truth", "floor": True},
                    {"column": "untrained", "paper": None}],
        "seeds": [0], "profiles": {"cpu": ["profile=cpu"]}, "overrides": ["debug=fast"]}))
    data, lroot, root = tmp_path / "data", tmp_path / "ladder", tmp_path / "rl"
    p = _sweep([str(ladder), "levels=0", f"sweep_dir={lroot}", f"data_root={data}"])
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    rl = tmp_path / "rl_tiny.yaml"
    rl.write_text(yaml.safe_dump({
        "name": "rl_tiny", "kind": "rl_ladder", "env": "complex_3d", "total_steps": 64, "jobs": 2,
        "points": [{"point": "tiny-L0", "ladder": str(ladder), "level": 0},
                   {"point": "tiny-L1", "ladder": str(ladder), "level": 1}],
        "columns": [{"column": "ground_truth", "obs": "ground_truth", "floor": True},
                    {"column": "random", "obs": "learned", "train": "untrained"}],
        "seeds": [0], "overrides": ["env.max_steps=8", "ppo.n_steps=32", "ppo.batch_size=32", "ppo.n_epochs=1",
                                    "eval.episodes=2"]}))
    p = _sweep([str(rl), f"ladder_tiny={lroot}", f"sweep_dir={root}", f"data_root={data}"])
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-4000:]
    s0 = json.loads((root / "tiny-L0" / "sweep.json").read_text())
    s1 = json.loads((root / "tiny-L1" / "sweep.json").read_text())
    assert str(lroot / "L0") in s0["representations"]["runs"]["untrained_s0"]  # the ladder's own run
    assert str(root / "tiny-L1" / "representations") in s1["representations"]["runs"]["untrained_s0"]  # stage 1's
    trained = yaml.safe_load((Path(s1["representations"]["runs"]["untrained_s0"]) / ".hydra" / "config.yaml")
                             .read_text())
    assert trained["dataset"]["dir"] == "${data_root}/ladder_tiny-L1-${image_size}px"  # the level's own dataset,
    assert (data / "ladder_tiny-L1-64px" / "dataset.json").is_file()  # generated by stage 1 (the ladder ran L0 only)
    for point, kw in (("tiny-L0", {"second_arm": False}), ("tiny-L1", {"second_arm_spread": 1.0})):
        for job in (root / point).glob("*_s0"):
            if (job / "rl.json").is_file():
                got = json.loads((job / "rl.json").read_text())
                assert got["status"] == "ok", got
                assert got["env"]["scene_kwargs"] == kw, got["env"]
    rows = read_csv(root / "rl-ladders.csv")
    assert {(r["point"], r["column"]) for r in rows if r["metric"] == "success_rate"} == {
        (p_, c) for p_ in ("tiny-L0", "tiny-L1") for c in ("ground_truth", "random")}
    assert {(r["point"], r["column"]) for r in rows if r["metric"] == "knn_mse_ratio"} == {
        (p_, c) for p_ in ("tiny-L0", "tiny-L1") for c in ("ground_truth", "random")}
