"""Sweeps: the column recipes compose, the smoke sweep runs as a real Hydra multirun (joblib, 2 jobs) and is
collected, a failing job is reported, and the collector's statistics on a hand-made sweep folder."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hydra_utils import compose_train

from sweeps.collect import collect

ROOT = Path(__file__).resolve().parent.parent
COLS = sorted(p.stem for p in (ROOT / "conf" / "experiment" / "cols").glob("*.yaml"))
TABLES = ["table1", "table2", "table3", "table4", "smoke"]


def _sweep(args: list[str], timeout: int = 600) -> subprocess.CompletedProcess:
    env = dict(os.environ, OMP_NUM_THREADS="1", WANDB_MODE="offline")
    return subprocess.run([sys.executable, "-m", "sweeps.run", *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=timeout)


def _section(md: str, split: str) -> str:
    """The part of results.md under the ``split`` table's heading (up to the next heading)."""
    title = {"val": "## Validation split", "train": "## Training split", "all": "## All frames"}[split]
    return md.split(title, 1)[1].split("\n## ", 1)[0]


def _csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("profile,partial", [("cpu", 1), ("paper", 3)])
def test_every_column_composes(profile, partial, tmp_path):
    for col in COLS:
        cfg = compose_train([f"experiment=cols/{col}", f"profile={profile}", "dataset=colorful75"], tmp_path)
        assert cfg.column == col
        freeze = {"ground_truth": cfg.backbone.freeze, "priors5_freeze0": 0, "pixels": cfg.backbone.freeze,
                  "pca": cfg.backbone.freeze}.get(col, partial)
        assert cfg.backbone.freeze == freeze, col
        assert cfg.method.name == ("priors" if col.startswith("priors") else col)
        if col.startswith("priors"):
            assert cfg.priors.name == ("four" if col.startswith("priors4") else
                                       "five_random" if "random" in col else "five")
            assert cfg.priors.reference.mode == ("random" if "random" in col else "adhoc")
        assert cfg.dataset.reference == {"priors5_ref_begin": "start"}.get(col, "button")


def test_definitions_name_paper_methods_and_columns():
    paper = {(int(r["table"]), r["method"]) for r in _csv(ROOT / "sweeps" / "paper_tables.csv")}
    for name in TABLES:
        d = yaml.safe_load((ROOT / "sweeps" / f"{name}.yaml").read_text())
        assert d["seeds"] == {"smoke": [0]}.get(name, [0, 1, 2, 3, 4])  # the reported seeds
        assert set(d["profiles"]) == {"cpu", "paper"} and "trainer=gpu" in d["profiles"]["paper"]
        for c in d["columns"]:
            assert c["column"] in COLS
            assert c["paper"] is None or (d["table"], c["paper"]) in paper, (name, c)  # None: not in the paper
        if name != "smoke":  # every paper method of the table is a column; the new baselines on every table
            assert {m for t, m in paper if t == d["table"]} == {c["paper"] for c in d["columns"]} - {None}
            assert {"pixels", "pca"} <= {c["column"] for c in d["columns"]}
        if name == "table1":  # the paper's random reference location
            assert any("random" in c["column"] for c in d["columns"])


def test_slurm_launcher_composes(tmp_path):
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("train", overrides=["hydra/launcher=slurm", "hydra.launcher.partition=gpu"],
                      return_hydra_config=True)
    assert cfg.hydra.launcher._target_.startswith("hydra_plugins.hydra_submitit_launcher.")
    assert cfg.hydra.launcher.partition == "gpu" and cfg.hydra.launcher.gpus_per_node == 1


def test_dry_run_writes_the_manifest(tmp_path):
    from sweeps.run import main

    assert main(["table3", "profile=paper", "seeds=4,5", "columns=ground_truth,priors5_freeze3",
                 f"sweep_dir={tmp_path}", "dry_run=true"]) == 0
    m = json.loads((tmp_path / "sweep.json").read_text())
    assert m["table"] == 3 and m["dataset"] == "complex_3d" and m["seeds"] == [4, 5]
    assert [c["column"] for c in m["columns"]] == ["ground_truth", "priors5_freeze3"]
    assert len(m["expected"]) == 4
    for part in ("experiment=cols/ground_truth,cols/priors5_freeze3", "seed=4,5", "profile=paper", "trainer=gpu",
                 "hydra/launcher=joblib", "hydra.launcher.n_jobs=1", "sweep_name=table3-paper"):
        assert part in m["command"], part


def test_smoke_sweep_is_a_real_multirun(data_root, tiny_button_dir, tmp_path):
    sweep = tmp_path / "sweep"
    p = _sweep(["smoke", "jobs=2", f"data_root={data_root}", f"sweep_dir={sweep}"])
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-4000:]
    assert "Joblib.Parallel(n_jobs=2" in p.stdout and "[sweep] 3/3 finished" in p.stdout
    manifest = json.loads((sweep / "sweep.json").read_text())
    assert manifest["returncode"] == 0 and len(manifest["expected"]) == 3
    assert (sweep / "multirun.yaml").exists()  # written by Hydra's sweeper
    md = (sweep / "results.md").read_text()
    header = next(line for line in md.splitlines() if line.startswith("| Criterion"))
    for col in ("ground_truth", "priors5_freeze3 (paper: priors5)", "supervised"):
        assert col in header
    train = _section(md, "train")  # the paper's values sit beside the training split only
    knn = next(line for line in train.splitlines() if line.startswith("| KNN-MSE |"))
    assert knn.count("(1) · paper") == 3
    ratio = next(line for line in train.splitlines() if line.startswith("| KNN-MSE ÷ GT floor |"))
    assert ratio.split("|")[2].strip().startswith("1.00 (1) · paper 1.00")
    val_knn = next(line for line in _section(md, "val").splitlines() if line.startswith("| KNN-MSE |"))
    assert val_knn.count("(1)") == 3 and "paper" not in val_knn
    rows = _csv(sweep / "results.csv")
    gt = [r for r in rows if r["column"] == "ground_truth" and r["metric"] == "knn_mse_ratio"]
    assert {r["split"] for r in gt} == {"val", "train", "all"}
    assert all(float(r["value"]) == pytest.approx(1) for r in gt)
    assert {r["column"] for r in rows} == {"ground_truth", "priors5_freeze3", "supervised"}
    assert "None: every expected job" in md


def test_a_failing_job_is_reported_and_the_others_run(data_root, tiny_button_dir, tmp_path):
    definition = tmp_path / "broken.yaml"
    definition.write_text(yaml.safe_dump({
        "name": "broken", "table": 2, "dataset": "tiny_button", "seeds": [0],
        "columns": [{"column": "ground_truth", "paper": "ground_truth"}, {"column": "priors5_freeze3",
                                                                          "paper": "priors5"}],
        "profiles": {"cpu": ["profile=cpu"]}, "overrides": ["debug=fast"]}))
    sweep = tmp_path / "sweep"
    # a negative prior weight fails srl-train's config check in the priors job only
    p = _sweep([str(definition), "jobs=2", f"data_root={data_root}", f"sweep_dir={sweep}",
                "priors.weights.temporal=-1"])
    assert p.returncode == 1, p.stdout[-4000:] + p.stderr[-4000:]
    assert "[sweep] 2/2 finished" in p.stdout
    failed = json.loads(next(sweep.glob("*_priors5_freeze3_s0/metrics.json")).read_text())
    assert failed["status"] == "failed" and "priors.weights.temporal" in failed["error"]
    assert json.loads(next(sweep.glob("*_ground_truth_s0/metrics.json")).read_text())["status"] == "ok"
    md = (sweep / "results.md").read_text()
    section = md.split("## Missing or failed jobs")[1]
    assert "priors5_freeze3, seed 0: failed: ConfigError: priors.weights.temporal" in section
    assert "ground_truth" not in section


def _job(sweep: Path, name: str, column: str, seed: int, metrics: dict | None) -> None:
    d = sweep / name
    (d / ".hydra").mkdir(parents=True)
    (d / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump([f"experiment=cols/{column}", f"seed={seed}"]))
    if metrics is not None:
        (d / "metrics.json").write_text(json.dumps(metrics))


def test_collector_on_a_hand_made_sweep(tmp_path):
    cols = [{"column": "ground_truth", "paper": "ground_truth"}, {"column": "priors5_freeze3", "paper": "priors5"},
            {"column": "autoencoder", "paper": "autoencoder"}]
    (tmp_path / "sweep.json").write_text(json.dumps({"name": "t", "table": 2, "dataset": "d", "profile": "cpu",
                                                     "columns": cols, "seeds": [0, 1, 2]}))
    for s in range(3):
        _job(tmp_path, f"{s}_gt", "ground_truth", s, {"status": "ok", "val": {"knn_mse": 0.5, "knn_mse_ratio": 1.0},
                                                       "train": {"knn_mse": 0.3, "knn_mse_ratio": 1.0},
                                                       "all": {"knn_mse": 0.4}})
        _job(tmp_path, f"{s}_p5", "priors5_freeze3", s,
             {"status": "ok", "val": {"knn_mse": [0.1, 0.2, 0.3][s], "knn_mse_ratio": [2.0, 4.0, 6.0][s],
                                      "nieqa_local": 0.5},
              "train": {"knn_mse": [0.05, 0.1, 0.15][s], "knn_mse_ratio": [1.0, 2.0, 3.0][s]}, "all": {}})
    _job(tmp_path, "0_ae", "autoencoder", 0, {"status": "ok", "val": {"knn_mse": 0.9}, "all": {}})  # no train split
    _job(tmp_path, "1_ae", "autoencoder", 1, {"status": "failed", "error": "RuntimeError: boom"})
    _job(tmp_path, "2_ae", "autoencoder", 2, None)  # started, never finished
    summary = collect(tmp_path)
    assert summary["expected"] == 9 and summary["ok"] == 7
    md = (tmp_path / "results.md").read_text()
    assert md.index("## Validation split") < md.index("## Training split")
    assert "## Training split (the sequences the representation was trained on) — the paper's values are " \
           "compared with this split" in md
    val, train = _section(md, "val"), _section(md, "train")
    line = next(x for x in val.splitlines() if x.startswith("| KNN-MSE |")).split("|")
    assert [c.strip() for c in line[2:5]] == ["0.500 ± 0.00 (3)", "0.200 ± 0.100 (3)", "0.900 (1)"]
    ratio = next(x for x in val.splitlines() if x.startswith("| KNN-MSE ÷ GT floor |")).split("|")
    assert ratio[3].strip() == "4.00 ± 2.00 (3)"
    line = next(x for x in train.splitlines() if x.startswith("| KNN-MSE |")).split("|")
    assert line[2].strip() == "0.300 ± 0.00 (3) · paper 0.0240"
    assert line[3].strip() == "0.100 ± 0.0500 (3) · paper 0.0530"
    assert line[4].strip() == "– · paper 0.0990"  # the autoencoder job has no train split
    ratio = next(x for x in train.splitlines() if x.startswith("| KNN-MSE ÷ GT floor |")).split("|")
    assert ratio[3].strip() == f"2.00 ± 1.00 (3) · paper {0.053 / 0.024:#.3g}"
    assert summary["cells"][("train", "KNN-MSE ÷ GT floor", "priors5_freeze3")] == [1.0, 2.0, 3.0]
    assert summary["cells"][("val", "KNN-MSE ÷ GT floor", "priors5_freeze3")] == [2.0, 4.0, 6.0]
    assert "priors5_freeze3 (paper: priors5)" in md
    section = md.split("## Missing or failed jobs")[1]
    assert "autoencoder, seed 1: failed: RuntimeError: boom" in section
    assert "autoencoder, seed 2: missing: no metrics.json" in section
    rows = _csv(tmp_path / "results.csv")
    p5 = [r for r in rows if r["column"] == "priors5_freeze3" and r["metric"] == "knn_mse"]
    assert sorted((r["split"], r["seed"]) for r in p5) == [(sp, str(s)) for sp in ("train", "val") for s in range(3)]
    assert {"column", "seed", "split", "metric", "value"} == set(rows[0])
    # the CLI, and no heavy imports
    code = ("import sys, sweeps.collect as c; r = c.main([sys.argv[1], '--quiet']); "
            "assert not {'torch', 'lightning', 'wandb'} & set(sys.modules), sorted(sys.modules); sys.exit(r)")
    p = subprocess.run([sys.executable, "-c", code, str(tmp_path)], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "7/9 jobs ok" in p.stderr


def test_gpu_slots_are_exclusive(tmp_path):
    from sweeps.job import _claim_gpu

    first, f1 = _claim_gpu(tmp_path, 2)
    second, f2 = _claim_gpu(tmp_path, 2)
    assert {first, second} == {0, 1}
    f1.close()
    third, f3 = _claim_gpu(tmp_path, 2)
    assert third == first
    f2.close()
    f3.close()


def test_results_md_shows_the_sweep_folder_relative(tmp_path, monkeypatch):
    """results.md names the sweep folder relative to the project root, else to the working directory."""
    from sweeps.collect import shown_path

    sweep = tmp_path / "multirun" / "t-cpu"
    sweep.mkdir(parents=True)
    (sweep / "sweep.json").write_text(json.dumps({"name": "t", "table": None, "columns": [], "seeds": [0]}))
    monkeypatch.chdir(tmp_path)
    collect(sweep)
    assert "Sweep folder `multirun/t-cpu`;" in (sweep / "results.md").read_text()
    assert shown_path(ROOT / "multirun" / "x") == "multirun/x"
    assert shown_path(Path("/")) == "/"


def test_collector_merges_the_pieces_of_one_table(tmp_path):
    """Seeds 0-1 and seed 2 of a table, run as two sweeps, collect into one table; other tables are refused."""
    cols = [{"column": "ground_truth", "paper": "ground_truth"}, {"column": "priors5_freeze3", "paper": "priors5"}]
    first, second, out = tmp_path / "s01", tmp_path / "s2", tmp_path / "merged"
    for folder, seeds in ((first, [0, 1]), (second, [2])):
        folder.mkdir()
        (folder / "sweep.json").write_text(json.dumps({  # as sweeps.run writes it: the expected (column, seed)s
            "name": "t", "table": 2, "dataset": "d", "profile": "cpu", "columns": cols, "seeds": seeds,
            "started": str(seeds), "expected": [{"column": c["column"], "seed": s} for c in cols for s in seeds]}))
        for s in seeds:
            _job(folder, f"{s}_gt", "ground_truth", s, {"status": "ok", "val": {"knn_mse_ratio": 1.0}})
            _job(folder, f"{s}_p5", "priors5_freeze3", s, {"status": "ok", "val": {"knn_mse_ratio": 2.0 * (s + 1)}})
    (second / "2_p5" / "metrics.json").unlink()  # the second piece lost one job
    summary = collect([first, second], out_dir=out, draw=False)
    assert summary["expected"] == 6 and summary["ok"] == 5
    md = (out / "results.md").read_text()
    assert "Sweep folders `" in md and "s01`" in md and "s2`" in md and "started [0, 1], [2]" in md
    ratio = next(x for x in _section(md, "val").splitlines() if x.startswith("| KNN-MSE ÷ GT floor |")).split("|")
    assert ratio[2].strip() == "1.00 ± 0.00 (3)" and ratio[3].strip() == "3.00 ± 1.41 (2)"
    assert "priors5_freeze3, seed 2: missing: no metrics.json" in md.split("## Missing or failed jobs")[1]
    assert sorted({r["seed"] for r in _csv(out / "results.csv")}) == ["0", "1", "2"]
    assert not (first / "results.md").exists()  # --out: the pieces stay as they were
    # a folder of another table is the user's error: one line, exit 2
    other = tmp_path / "other"
    other.mkdir()
    (other / "sweep.json").write_text(json.dumps({"name": "u", "table": 3, "dataset": "e", "profile": "cpu",
                                                  "columns": cols, "seeds": [0]}))
    p = subprocess.run([sys.executable, "-m", "sweeps.collect", str(first), str(other), "--quiet"], cwd=ROOT,
                       capture_output=True, text=True)
    assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
    assert "srl-collect: error: the sweep folders disagree on 'name'" in p.stderr
