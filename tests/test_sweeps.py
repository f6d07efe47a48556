"""Sweeps: the column recipes compose, the smoke sweep runs as a real Hydra multirun (joblib, 2 jobs) and is
collected, a failing job is reported, and the collector's statistics on a hand-made sweep folder. Resume and
stop: a sweep killed with kill -9 resumes (done jobs kept, the interrupted one from its last.ckpt) to the
results of an uninterrupted one; SIGTERM ends every job process; a changed config is refused; ``status``."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from hydra_utils import compose_train

from sweeps.collect import collect

ROOT = Path(__file__).resolve().parent.parent
COLS = sorted(p.stem for p in (ROOT / "conf" / "experiment" / "cols").glob("*.yaml"))
TABLES = ["table1", "table2", "table3", "table4", "smoke"]
LONGER = ["epochs=5"]  # the smoke sweep with a few more epochs (debug=fast: 2): time to stop a job half-way


def _env() -> dict:
    return dict(os.environ, OMP_NUM_THREADS="1", WANDB_MODE="offline")


def _sweep(args: list[str], timeout: int = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sweeps.run", *args], cwd=ROOT, env=_env(), capture_output=True,
                          text=True, timeout=timeout)


@pytest.fixture(scope="module")
def smoke_sweep(data_root, tiny_button_dir, tmp_path_factory):
    """The smoke sweep, uninterrupted (joblib, 2 jobs, ``LONGER``): (its folder, its CompletedProcess)."""
    sweep = tmp_path_factory.mktemp("smoke") / "sweep"
    p = _sweep(["smoke", "jobs=2", f"data_root={data_root}", f"sweep_dir={sweep}", *LONGER])
    return sweep, p


def _section(md: str, split: str) -> str:
    """The part of results.md under the ``split`` table's heading (up to the next heading)."""
    title = {"val": "## Validation split", "train": "## Training split", "all": "## All frames"}[split]
    return md.split(title, 1)[1].split("\n## ", 1)[0]


def _csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("profile,partial,finetune", [("cpu", 1, 0), ("paper", 3, 0), ("pretrained", 18, 17)])
def test_every_column_composes(profile, partial, finetune, tmp_path):
    for column in COLS:
        cfg = compose_train([f"experiment=cols/{column}", f"profile={profile}", "dataset=colorful75"], tmp_path)
        assert cfg.column == column
        col = column.removesuffix("_srlzoo")  # an anchor column with srl-zoo's definitions composes as the column
        freeze = {"ground_truth": cfg.backbone.freeze, "priors5_freeze0": finetune, "pixels": cfg.backbone.freeze,
                  "pca": cfg.backbone.freeze, "pretrained_pca": cfg.backbone.freeze,
                  "untrained": cfg.backbone.freeze}.get(col, partial)  # no training: freezing means nothing
        assert cfg.backbone.freeze == freeze, col
        # srl-zoo's model losses are entries of the priors' registry (priors.weights.*); the VAE is its own method
        model_losses = {"inverse", "forward_inverse", "reward_inverse", "split_ae_inverse_reward"}
        assert cfg.method.name == ("priors" if col.startswith("priors") or col in model_losses else col)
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
        assert set(d["profiles"]) == ({"cpu", "paper"} if name == "smoke" else {"cpu", "paper", "pretrained"})
        assert "trainer=gpu" in d["profiles"]["paper"]
        for c in d["columns"]:
            assert c["column"] in COLS
            assert c["paper"] is None or (d["table"], c["paper"]) in paper, (name, c)  # None: not in the paper
        if name != "smoke":  # every paper method of the table is a column; the new baselines on every table
            assert {m for t, m in paper if t == d["table"]} == {c["paper"] for c in d["columns"]} - {None}
            assert {"pixels", "pca", "pretrained_pca"} <= {c["column"] for c in d["columns"]}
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


def test_threads_on_the_command_line_win_over_cores_per_job(tmp_path, capsys):
    from sweeps.run import main

    assert main(["table3", "seeds=4", "columns=ground_truth", "jobs=1", "threads=3",
                 f"sweep_dir={tmp_path}", "dry_run=true"]) == 0
    m = json.loads((tmp_path / "sweep.json").read_text())
    assert m["threads"] == 3
    assert [a for a in m["argv"] if a.startswith("threads=")] == ["threads=3"]
    assert main(["table3", "seeds=4", "columns=ground_truth", "threads=0",
                 f"sweep_dir={tmp_path / 'bad'}", "dry_run=true"]) == 2
    assert "threads=0: must be an integer >= 1" in capsys.readouterr().err


def test_smoke_sweep_is_a_real_multirun(smoke_sweep):
    sweep, p = smoke_sweep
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


@pytest.mark.slow  # tens of seconds on 2 cores: keeps the default suite under ~10 min (`make test-slow` runs it)
def test_a_failing_job_is_reported_and_the_others_run(data_root, tiny_button_dir, tmp_path):
    definition = tmp_path / "broken.yaml"
    definition.write_text(yaml.safe_dump({
        "name": "broken", "table": 2, "dataset": "tiny_button", "seeds": [0],
        "columns": [{"column": "ground_truth", "paper": "ground_truth", "floor": True}, {"column": "priors5_freeze3",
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
    cols = [{"column": "ground_truth", "paper": "ground_truth", "floor": True},
            {"column": "priors5_freeze3", "paper": "priors5"},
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
    """results.md names the sweep folder relative to the project root, else to the working directory, else by its
    name alone."""
    from sweeps.collect import shown_path

    sweep = tmp_path / "multirun" / "t-cpu"
    sweep.mkdir(parents=True)
    (sweep / "sweep.json").write_text(json.dumps({"name": "t", "table": None, "columns": [], "seeds": [0]}))
    monkeypatch.chdir(tmp_path)
    collect(sweep)
    assert "Sweep folder `multirun/t-cpu`;" in (sweep / "results.md").read_text()
    assert shown_path(ROOT / "multirun" / "x") == "multirun/x"
    assert shown_path(Path("/")) == "/"
    assert shown_path(Path("/elsewhere/t-cpu")) == "t-cpu"  # outside both: the name, not the machine's path


def test_collector_merges_the_pieces_of_one_table(tmp_path):
    """Seeds 0-1 and seed 2 of a table, run as two sweeps, collect into one table; other tables are refused."""
    cols = [{"column": "ground_truth", "paper": "ground_truth", "floor": True},
            {"column": "priors5_freeze3", "paper": "priors5"}]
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


def test_collector_restores_a_piece_from_its_committed_csv(tmp_path):
    """A piece whose folder is gone comes back from its results.csv (``--rows``): the table is the one the two
    folders give; a (column, seed) both in a folder and in the file, or a file that is not a results.csv, is the
    user's error, one line naming the file."""
    cols = [{"column": "ground_truth", "paper": "ground_truth", "floor": True},
            {"column": "priors5_freeze3", "paper": "priors5"}]
    first, second = tmp_path / "s01", tmp_path / "s2"
    for folder, seeds in ((first, [0, 1]), (second, [2])):
        folder.mkdir()
        (folder / "sweep.json").write_text(json.dumps({
            "name": "t", "table": 2, "dataset": "d", "profile": "cpu", "columns": cols, "seeds": seeds,
            "started": str(seeds), "expected": [{"column": c["column"], "seed": s} for c in cols for s in seeds]}))
        for s in seeds:
            _job(folder, f"{s}_gt", "ground_truth", s, {"status": "ok", "val": {"knn_mse_ratio": 1.0},
                                                        "train": {"knn_mse": 0.25 * s}})
            _job(folder, f"{s}_p5", "priors5_freeze3", s, {"status": "ok", "val": {"knn_mse_ratio": 2.0 * (s + 1)}})
    both = collect([first, second], out_dir=tmp_path / "both", draw=False)
    collect(first, out_dir=tmp_path / "committed", draw=False)  # seeds 0-1's results.csv; then the folder goes
    restored = collect(second, out_dir=tmp_path / "restored", draw=False,
                       rows_files=[tmp_path / "committed" / "results.csv"])
    assert restored["expected"] == both["expected"] == 6 and restored["ok"] == 6
    def rows(path):
        return sorted(tuple(r.values()) for r in _csv(path))

    assert rows(tmp_path / "restored" / "results.csv") == rows(tmp_path / "both" / "results.csv")
    md = (tmp_path / "restored" / "results.md").read_text()
    assert _section(md, "val") == _section((tmp_path / "both" / "results.md").read_text(), "val")
    ratio = next(x for x in _section(md, "val").splitlines() if x.startswith("| KNN-MSE ÷ GT floor |")).split("|")
    assert ratio[3].strip() == "4.00 ± 2.00 (3)"  # seeds 0, 1 from the file, seed 2 from the folder
    assert "and the rows of `" in md and "results.csv` (seeds 0, 1; no learning curves)" in md
    # the user's errors: one line, exit 2
    bad = tmp_path / "bad.csv"
    bad.write_text("column,seed,value\nx,0,1\n")
    for rows, expect in ((tmp_path / "both" / "results.csv", "ground_truth, seed 2 is also a job folder"),
                         (bad, "not a results.csv"), (tmp_path / "nope.csv", "no such file")):
        p = subprocess.run([sys.executable, "-m", "sweeps.collect", str(second), "--rows", str(rows), "--quiet",
                            "--out", str(tmp_path / "x")], cwd=ROOT, capture_output=True, text=True)
        assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
        assert p.stderr.startswith(f"srl-collect: error: --rows {rows}") and expect in p.stderr, p.stderr


def test_pieces_are_laid_out_in_the_definitions_column_order(tmp_path):
    """A late piece (table 4's autoencoder) collected with the committed rows of the others: the table's columns in
    sweeps/table4.yaml's order, not the folder's column first."""
    done, late = tmp_path / "done", tmp_path / "ae"
    for folder, cols in ((done, ["ground_truth", "priors5_ref_button"]), (late, ["autoencoder"])):
        folder.mkdir()
        (folder / "sweep.json").write_text(json.dumps({
            "name": "table4", "table": 4, "dataset": "colorful75", "profile": "pretrained",
            "columns": [{"column": c, "paper": c} for c in cols], "seeds": [0],
            "expected": [{"column": c, "seed": 0} for c in cols]}))
        for c in cols:
            _job(folder, f"0_{c}", c, 0, {"status": "ok", "val": {"knn_mse_ratio": 1.0}})
    collect(done, out_dir=tmp_path / "committed", draw=False)
    collect(late, out_dir=tmp_path / "all", draw=False, rows_files=[tmp_path / "committed" / "results.csv"])
    header = _section((tmp_path / "all" / "results.md").read_text(), "val").splitlines()
    header = next(x for x in header if x.startswith("| Criterion |"))
    assert [x.strip().split(" ")[0] for x in header.split("|")[2:-1]] == [
        "ground_truth", "autoencoder", "priors5_ref_button"]
    collect([late, done], out_dir=tmp_path / "both", draw=False)  # two folders, the late one first: the same
    assert next(x for x in _section((tmp_path / "both" / "results.md").read_text(), "val").splitlines()
                if x.startswith("| Criterion |")) == header
    order = ["ground_truth", "autoencoder", "priors5_ref_button"]  # results.csv's rows too, both ways of merging
    for out in ("all", "both"):
        with open(tmp_path / out / "results.csv") as f:
            assert list(dict.fromkeys(r["column"] for r in csv.DictReader(f))) == order, out


def test_pieces_of_a_definition_passed_by_path_follow_its_order(tmp_path):
    """``python -m sweeps.run path/to/mine.yaml``: its pieces are laid out in that file's order, which
    sweeps/<name>.yaml (absent here) cannot give."""
    mine = tmp_path / "mine.yaml"
    mine.write_text("name: mine\ntable: 9\ndataset: small_button\ncolumns:\n  - {column: supervised}\n"
                    "  - {column: ground_truth}\n  - {column: autoencoder}\nseeds: [0]\n")
    pieces = []
    for cols in (["autoencoder"], ["ground_truth", "supervised"]):
        folder = tmp_path / cols[0]
        folder.mkdir()
        (folder / "sweep.json").write_text(json.dumps({
            "name": "mine", "table": 9, "dataset": "small_button", "profile": "cpu", "definition": str(mine),
            "columns": [{"column": c, "paper": None} for c in cols], "seeds": [0],
            "expected": [{"column": c, "seed": 0} for c in cols]}))
        for c in cols:
            _job(folder, f"0_{c}", c, 0, {"status": "ok", "val": {"knn_mse_ratio": 1.0}})
        pieces.append(folder)
    collect(pieces, out_dir=tmp_path / "all", draw=False)
    with open(tmp_path / "all" / "results.csv") as f:
        assert list(dict.fromkeys(r["column"] for r in csv.DictReader(f))) == ["supervised", "ground_truth",
                                                                                "autoencoder"]



def test_each_jobs_wall_time_is_a_row_and_survives_rows(tmp_path):
    """results.csv holds each ok job's wall_time_s (split job); a job written without one has none; a committed
    results.csv read back with --rows keeps the rows, so the table collected from it is the same."""
    sweep = tmp_path / "sweep"
    (sweep).mkdir()
    (sweep / "sweep.json").write_text(json.dumps({"name": "t", "table": 2, "dataset": "d", "profile": "cpu",
                                                  "columns": [{"column": "pca", "paper": None}], "seeds": [0, 1]}))
    _job(sweep, "0_pca", "pca", 0, {"status": "ok", "val": {"knn_mse_ratio": 2.0}, "wall_time_s": 12.5})
    _job(sweep, "1_pca", "pca", 1, {"status": "ok", "val": {"knn_mse_ratio": 3.0}})  # an older record: no time
    collect(sweep, draw=False)
    rows = _csv(sweep / "results.csv")
    assert [(r["seed"], r["value"]) for r in rows if (r["split"], r["metric"]) == ("job", "wall_time_s")] == [
        ("0", "12.5")]
    md = (sweep / "results.md").read_text()
    assert "wall_time_s" not in md  # not a criterion of the paper's tables
    later = tmp_path / "later"
    later.mkdir()
    (later / "sweep.json").write_text((sweep / "sweep.json").read_text())
    collect(later, draw=False, rows_files=[sweep / "results.csv"])
    assert (later / "results.csv").read_text() == (sweep / "results.csv").read_text()


def test_a_resumed_jobs_wall_time_is_the_sum_over_its_runs(tmp_path):
    """A job resumed from its last.ckpt adds the seconds its interruption record holds (once, or the list of a job
    resumed before) to its own run; any other record (ok, failed, none: a kill -9) adds nothing."""
    from sweeps.folders import earlier_runs, with_earlier_runs

    job = tmp_path / "0_pca_s0"
    job.mkdir()
    assert earlier_runs(job) == []  # no record
    for record in ({"status": "ok", "wall_time_s": 9.0}, {"status": "failed", "wall_time_s": 9.0}):
        (job / "metrics.json").write_text(json.dumps(record))
        assert earlier_runs(job) == []
    (job / "metrics.json").write_text("{not json")
    assert earlier_runs(job) == []
    (job / "metrics.json").write_text(json.dumps({"status": "interrupted", "wall_time_s": 480.5}))
    assert earlier_runs(job) == [480.5]
    second = with_earlier_runs({"status": "interrupted", "wall_time_s": 100.25}, [480.5])
    assert second["wall_time_s"] == 580.75 and second["wall_time_segments_s"] == [480.5, 100.25]
    (job / "metrics.json").write_text(json.dumps(second))
    assert earlier_runs(job) == [480.5, 100.25]  # the list, not the sum counted once more
    done = with_earlier_runs({"status": "ok", "val": {}, "wall_time_s": 25.0}, earlier_runs(job))
    assert done["wall_time_s"] == 605.75 and done["wall_time_segments_s"] == [480.5, 100.25, 25.0]
    assert with_earlier_runs({"status": "ok", "wall_time_s": 25.0}, []) == {"status": "ok", "wall_time_s": 25.0}


# ------------------------------------------------------------------------------------ resume, stop, status
def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except OSError:
        return False


def _descendants(pid: int) -> set[int]:
    """Every process below ``pid`` (from /proc: ppid links)."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    out, todo = set(), [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            if c not in out:
                out.add(c)
                todo.append(c)
    return out


def _status(path: Path) -> str | None:
    try:
        return json.loads(path.read_text()).get("status")
    except (OSError, ValueError):
        return None


def _start_and_wait(args: list[str], log: Path, need_done: bool, timeout: float = 300):
    """Start a sweep in its own session; return (process, a job folder mid-training: last.ckpt, no metrics.json)
    once one is (and, with ``need_done``, once another job has finished ok)."""
    proc = subprocess.Popen([sys.executable, "-m", "sweeps.run", *args], cwd=ROOT, env=_env(),
                            stdout=open(log, "w"), stderr=subprocess.STDOUT, start_new_session=True)  # noqa: SIM115
    sweep = Path(next(a for a in args if a.startswith("sweep_dir=")).split("=", 1)[1])
    t0 = time.time()
    while time.time() - t0 < timeout:
        done = [m for m in sweep.glob("*/metrics.json") if _status(m) == "ok"]
        training = [d for d in sweep.glob("*_s0") if (d / "checkpoints" / "last.ckpt").is_file()
                    and not (d / "metrics.json").exists() and (d / "job.pid").is_file()]
        if training and (done or not need_done):
            return proc, training[0]
        assert proc.poll() is None, log.read_text()[-3000:]
        time.sleep(0.02)
    proc.kill()
    raise AssertionError(f"no job was caught training in {timeout} s: {log.read_text()[-3000:]}")


@pytest.mark.slow
def test_a_killed_sweep_resumes_to_the_uninterrupted_results(smoke_sweep, data_root, tmp_path):
    """kill -9 of the whole sweep (sweeps.run, the multirun, its workers) after one job finished and while another
    trains; the same command again keeps the finished job untouched, resumes the interrupted one from its
    last.ckpt, and collects the results.csv of the uninterrupted sweep. (About a minute on 2 cores: slow.)"""
    import torch

    reference, _ = smoke_sweep
    sweep = tmp_path / "sweep"
    args = ["smoke", "jobs=2", f"data_root={data_root}", f"sweep_dir={sweep}", *LONGER]
    proc, training = _start_and_wait(args, tmp_path / "first.log", need_done=True)
    pids = [json.loads(f.read_text())["pid"] for f in sweep.glob("*/job.pid")]
    os.killpg(proc.pid, signal.SIGKILL)  # a crash: nothing gets to record itself
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    proc.wait()
    time.sleep(0.5)
    done = {m.parent.name: (m.stat().st_mtime_ns, m.read_bytes()) for m in sweep.glob("*/metrics.json")
            if _status(m) == "ok"}
    assert done and training.name not in done
    interrupted = [d for d in sweep.glob("*_s0") if d.name not in done and (d / "checkpoints" / "last.ckpt").is_file()]
    assert training in interrupted
    epochs = [torch.load(d / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=False)["epoch"]
              for d in interrupted]

    status = subprocess.run([sys.executable, "-m", "sweeps.run", "status", f"sweep_dir={sweep}"], cwd=ROOT,
                            capture_output=True, text=True, timeout=60)
    assert status.returncode == 0, status.stderr
    line = next(x for x in status.stdout.splitlines() if x.endswith(training.name))
    assert "interrupted killed" in line and "resumes from checkpoints/last.ckpt" in line, status.stdout

    p = _sweep(args)
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-4000:]
    for name in done:  # not rerun: its files untouched
        assert "already done" in p.stdout and name in p.stdout
        m = sweep / name / "metrics.json"
        assert (m.stat().st_mtime_ns, m.read_bytes()) == done[name], name
    for d, epoch in zip(interrupted, epochs, strict=True):
        column = d.name.split("_", 1)[1].rsplit("_s", 1)[0]
        assert f"resuming: {column} seed 0 from {d / 'checkpoints' / 'last.ckpt'}" in p.stdout
        if epoch < 4:  # stopped before its last epoch (not in its final evaluation): the remaining epochs ran
            assert (d / "csv_resumed" / "metrics.csv").is_file()
    assert "[sweep] 3/3 finished" in p.stdout and "left" in p.stdout
    assert sorted(_csv(sweep / "results.csv"), key=str) == sorted(_csv(reference / "results.csv"), key=str)


@pytest.mark.slow  # tens of seconds on 2 cores: keeps the default suite under ~10 min (`make test-slow` runs it)
def test_sigterm_ends_every_job_and_leaves_them_resumable(data_root, tiny_button_dir, tmp_path):
    """SIGTERM to sweeps.run alone (its jobs run in another process group), and a second one while it stops them
    (ignored: it had cut the stop short): within seconds no process of the sweep is left (the joblib workers
    included), and the interrupted job says so and keeps its last.ckpt."""
    import torch

    sweep = tmp_path / "sweep"
    args = ["smoke", "jobs=2", f"data_root={data_root}", f"sweep_dir={sweep}", *LONGER]
    proc, training = _start_and_wait(args, tmp_path / "sweep.log", need_done=False)
    tree = _descendants(proc.pid)
    job_pid = json.loads((training / "job.pid").read_text())["pid"]
    assert job_pid in tree
    t0 = time.time()
    os.kill(proc.pid, signal.SIGTERM)
    while "stopping every job" not in (tmp_path / "sweep.log").read_text() and proc.poll() is None:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGTERM)  # the second, while the jobs stop
    assert proc.wait(timeout=30) == 128 + signal.SIGTERM
    took = time.time() - t0
    deadline = time.time() + 3
    while time.time() < deadline and any(_alive(p) for p in tree):
        time.sleep(0.1)
    assert not [p for p in tree if _alive(p)], f"processes of the sweep survived: {[p for p in tree if _alive(p)]}"
    assert took < 15, took
    log = (tmp_path / "sweep.log").read_text()
    assert "[sweep] SIGTERM: stopping every job" in log and "interrupted by SIGTERM" in log
    record = json.loads((training / "metrics.json").read_text())
    assert record["status"] == "interrupted" and record["signal"] == "SIGTERM"
    assert not (training / "job.pid").exists()
    ckpt = torch.load(training / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=False)
    assert "state_dict" in ckpt and ckpt["epoch"] >= 0
    status = subprocess.run([sys.executable, "-m", "sweeps.run", "status", f"sweep_dir={sweep}"], cwd=ROOT,
                            capture_output=True, text=True, timeout=60)
    assert "interrupted by SIGTERM; resumes from checkpoints/last.ckpt" in status.stdout, status.stdout
    assert json.loads((sweep / "sweep.json").read_text())["stopped"] == "SIGTERM"
    # the same command resumes it: its wall_time_s is what the job cost over both runs, not its last run's
    p = _sweep(args)
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-4000:]
    done = json.loads((training / "metrics.json").read_text())
    assert done["status"] == "ok", done
    assert "wall_time_segments_s" in done, "\n".join(x for x in p.stdout.splitlines() if "[sweep]" in x)
    first, last = done["wall_time_segments_s"]
    assert first == record["wall_time_s"] and done["wall_time_s"] == pytest.approx(first + last, abs=0.01)
    assert "over its 2 runs" in p.stdout


def test_a_rerun_keeps_done_jobs_and_refuses_a_changed_config(smoke_sweep, data_root):
    sweep, _ = smoke_sweep
    args = ["smoke", "jobs=2", f"data_root={data_root}", f"sweep_dir={sweep}", *LONGER]
    def files_now():  # every file of the sweep but its lock (taken by the refused rerun, then let go)
        return {p: (p.stat().st_mtime_ns, p.stat().st_size) for p in sweep.rglob("*")
                if p.is_file() and p.name != ".sweep.lock"}

    files = files_now()
    p = _sweep([*args, "lr=0.002"])
    assert p.returncode == 2, p.stdout[-3000:] + p.stderr[-3000:]
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sweeps.run: error: "), p.stderr
    assert "3 job(s) ran with another config" in lines[0] and "lr: 0.001 -> 0.002" in lines[0]
    assert "rerun=changed" in lines[0] and "1_priors5_freeze3_s0" in lines[0]
    assert files_now() == files
    # the same command again: every job is done, nothing is launched, the jobs' files stay as they were
    p = _sweep(args)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    assert "3 done (kept), 0 resumed" in p.stdout and "nothing to launch" in p.stdout
    for path, stamp in files.items():
        if path.parent != sweep:  # results.* and sweep.json are rewritten; the job folders are not
            assert (path.stat().st_mtime_ns, path.stat().st_size) == stamp, path


@pytest.mark.parametrize("args,message", [
    (["table2", "seeds=x"], "seeds=x: expected comma-separated integers"),
    (["table2", "jobs=two"], "jobs=two: expected an integer"),
    (["table2", "rerun=some"], "rerun=some: expected none, changed or all"),
    (["status", "sweep_dir=/nonexistent"], "sweep_dir=/nonexistent: no such folder"),
])
def test_bad_options_are_one_line(args, message, tmp_path):
    p = _sweep([*args, f"sweep_dir={tmp_path / 's'}"] if args[0] != "status" else args, timeout=120)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and lines[0].startswith("sweeps.run: error: "), p.stderr
    assert message in lines[0]


def test_collect_refuses_a_folder_that_is_not_a_sweep(tmp_path):
    run = tmp_path / "outputs" / "train" / "run1"  # a plain srl-train run: no sweep.json, no column
    (run / ".hydra").mkdir(parents=True)
    (run / ".hydra" / "overrides.yaml").write_text("[]\n")
    (run / ".hydra" / "config.yaml").write_text("seed: 0\n")
    for folder in (tmp_path / "outputs", tmp_path / "outputs" / "train"):
        p = subprocess.run([sys.executable, "-m", "sweeps.collect", str(folder), "--quiet"], cwd=ROOT,
                           capture_output=True, text=True)
        lines = p.stderr.strip().splitlines()
        assert p.returncode == 2 and len(lines) == 1, p.stderr
        assert lines[0].startswith(f"srl-collect: error: {folder}: not a sweep folder"), p.stderr
        assert not (folder / "results.md").exists()


def test_status_of_50_jobs_reads_files_only_and_is_fast(tmp_path):
    """A synthetic folder of 50 expected jobs in every state; ``status`` answers in well under 2 s and imports no
    torch, Lightning, Hydra or matplotlib."""
    cols = [f"c{i}" for i in range(10)]
    (tmp_path / "sweep.json").write_text(json.dumps({
        "name": "t", "table": 2, "dataset": "d", "profile": "cpu", "jobs": 2, "columns": [{"column": c} for c in cols],
        "seeds": list(range(5)), "expected": [{"column": c, "seed": s} for c in cols for s in range(5)]}))
    from sweeps.folders import write_pid_file

    states = {}
    for n, (c, s) in enumerate((c, s) for c in cols for s in range(5)):
        if n >= 40:
            continue  # 10 not started
        d = tmp_path / f"{n}_{c}_s{s}"
        (d / ".hydra").mkdir(parents=True)
        (d / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump([f"experiment=cols/{c}", f"seed={s}"]))
        kind = ["done", "done", "done", "running", "interrupted", "failed", "killed", "done"][n % 8]
        states[(c, s)] = kind
        if kind == "done":
            (d / "metrics.json").write_text(json.dumps({"status": "ok", "wall_time_s": 60.0}))
        elif kind == "running":
            write_pid_file(d)  # this test's own process: alive
        elif kind == "interrupted":
            (d / "checkpoints").mkdir()
            (d / "checkpoints" / "last.ckpt").write_bytes(b"x")
            (d / "metrics.json").write_text(json.dumps({"status": "interrupted", "signal": "SIGTERM"}))
        elif kind == "failed":
            (d / "metrics.json").write_text(json.dumps({"status": "failed", "error": "RuntimeError: boom\nmore"}))
        else:  # killed: a pid file of a process that is gone
            (d / "job.pid").write_text(json.dumps({"pid": 2**22 + 1, "start_ticks": 1, "host": None, "started": 0}))
    code = ("import sys, time; t = time.time(); import sweeps.run as r; rc = r.main(['status', sys.argv[1]]); "
            "heavy = {'torch', 'lightning', 'hydra', 'matplotlib', 'omegaconf'} & set(sys.modules); "
            "assert not heavy, heavy; print(f'took {time.time() - t:.3f}'); sys.exit(rc)")
    t0 = time.time()
    p = subprocess.run([sys.executable, "-c", code, f"sweep_dir={tmp_path}"], cwd=ROOT, capture_output=True,
                       text=True, timeout=60)
    wall = time.time() - t0
    assert p.returncode == 0, p.stderr
    assert wall < 2.0, wall  # the whole command, interpreter start included
    out = p.stdout.splitlines()
    assert out[0] == "[status] t (d, profile cpu): 50 jobs: 20 done, 5 running, 10 interrupted, 5 failed, " \
                     "10 not started", out[0]
    assert sum("failed      RuntimeError: boom" in x for x in out) == 5
    assert sum("interrupted by SIGTERM; resumes from checkpoints/last.ckpt" in x for x in out) == 5
    assert sum("restarts (no checkpoint)" in x for x in out) == 5
    # 30 jobs to go at 60 s each, 2 at a time (the running ones have run for a moment): about 15 min
    assert out[-2].startswith("[status] about 15 min left (30 jobs to go, 2 at a time; 60 s a job"), out[-2]


def _status_sweep(folder: Path, jobs: dict, parallel: int = 1) -> list[str]:
    """A hand-made sweep folder, ``jobs`` {(column, seed): ("done", wall s) | ("running", elapsed s) | ("not started",
    None)} (a running job's pid file names this test's own process, alive), and ``status``'s lines."""
    from sweeps.folders import write_pid_file
    from sweeps.status import status_lines

    folder.mkdir()
    cols = list(dict.fromkeys(c for c, _ in jobs))
    (folder / "sweep.json").write_text(json.dumps({
        "name": "t", "dataset": "d", "profile": "cpu", "jobs": parallel, "columns": [{"column": c} for c in cols],
        "expected": [{"column": c, "seed": s} for c, s in jobs]}))
    for n, ((c, s), (state, seconds)) in enumerate(jobs.items()):
        if state == "not started":
            continue
        d = folder / f"{n}_{c}_s{s}"
        (d / ".hydra").mkdir(parents=True)
        (d / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump([f"experiment=cols/{c}", f"seed={s}"]))
        if state == "done":
            (d / "metrics.json").write_text(json.dumps({"status": "ok", "wall_time_s": seconds}))
        else:
            info = json.loads(write_pid_file(d).read_text())
            (d / "job.pid").write_text(json.dumps({**info, "started": time.time() - seconds}))
    return status_lines(folder)


def test_status_of_a_job_running_past_its_expected_time_says_so(tmp_path):
    """A supervised job running for 100 s where its column's done job took 40 s: not "about 0 s left" (it has no
    end in sight then) but "past its column's mean (40 s)"; one at 30 s still has about 10 s left. The plan's time
    (a benchmark part's) when its column has no done job: "past the plan's 4 min"."""
    from sweeps.status import running_left

    out = _status_sweep(tmp_path / "a", {("supervised", 0): ("done", 40.0), ("supervised", 1): ("running", 100.0),
                                         ("supervised", 2): ("running", 30.0)}, parallel=2)
    assert "past its column's mean (40 s)" in next(x for x in out if x.lstrip().startswith("supervised seed 1"))
    assert "about 10 s left" in next(x for x in out if x.lstrip().startswith("supervised seed 2"))
    row = {"column": "ae", "state": "running", "elapsed_s": 300.0}
    assert running_left(row, {}, [40.0], {"ae": 240.0}) == "past the plan's 4 min"
    assert running_left(row, {}, [40.0], {"ae": 400.0}) == "about 2 min left"  # 100 s
    assert running_left(row, {}, [40.0]) == "time left unknown"


def test_status_time_left_of_a_running_job_of_a_column_with_no_done_job_is_unknown(tmp_path):
    """A 15-minute autoencoder running for 5 min beside 40-s supervised jobs: its time left is not the others' mean
    less what it has run (0 s), it is unknown, and the total says it is partial, leaving that job out."""
    out = _status_sweep(tmp_path / "a", {("supervised", 0): ("done", 40.0), ("supervised", 1): ("running", 20.0),
                                         ("autoencoder", 0): ("running", 300.0),
                                         ("autoencoder", 1): ("not started", None)})
    ae = next(x for x in out if x.lstrip().startswith("autoencoder seed 0"))
    assert "running     for 5 min (pid" in ae and "time left unknown" in ae, ae
    sup = next(x for x in out if x.lstrip().startswith("supervised seed 1"))
    assert "about 20 s left" in sup, sup
    # known: supervised seed 1 (40 - 20 s) + autoencoder seed 1, not started (the mean of the done jobs: 40 s)
    assert out[-1] == ("[status] about 60 s left, partial (3 jobs to go, 1 at a time; 40 s a job on average over 1 "
                       "done; not counting 1 running job of a column with no job done yet (autoencoder): time left "
                       "unknown)"), out[-1]
    # every job to go is such a running job: no number at all
    out = _status_sweep(tmp_path / "b", {("supervised", 0): ("done", 60.0), ("autoencoder", 0): ("running", 300.0),
                                         ("vae", 0): ("running", 10.0)}, parallel=2)
    assert out[-1].startswith("[status] time left unknown (2 jobs to go, 2 at a time; 60 s a job on average over 1 "
                              "done; not counting 2 running jobs of a column with no job done yet (autoencoder, "
                              "vae)"), out[-1]
    # once its column has a done job, the running one takes that column's mean (not the overall one)
    out = _status_sweep(tmp_path / "c", {("supervised", 0): ("done", 60.0), ("autoencoder", 0): ("done", 900.0),
                                         ("autoencoder", 1): ("running", 300.0)})
    assert "about 10 min left" in next(x for x in out if x.lstrip().startswith("autoencoder seed 1"))
    assert out[-1].startswith("[status] about 10 min left (1 job to go, 1 at a time; 480 s a job on average over "
                              "2 done)"), out[-1]


def test_config_diff_treats_an_added_null_key_as_no_change():
    from sweeps.run import config_diff
    old = {"lr": 0.001, "priors": {"weights": {"temporal": 1.0}}}
    assert config_diff(old, {**old, "priors": {"weights": {"temporal": 1.0}, "reconstruction_frames": None}}) == []
    assert config_diff(old, {**old, "priors": {"weights": {"temporal": 1.0}, "reconstruction_frames": 8}}) == [
        "priors.reconstruction_frames: <absent> -> 8"]
    assert config_diff({**old, "x": None}, old) == []
    assert config_diff(old, {**old, "lr": 0.002}) == ["lr: 0.001 -> 0.002"]


def test_config_diff_ignores_parallelism_and_memory_budgets():
    from sweeps.run import config_diff
    old = {"threads": 1, "lr": 0.001, "backbone": {"freeze": 18, "frozen_cache_mb": 1024}}
    assert config_diff(old, {**old, "threads": 2, "backbone": {"freeze": 18, "frozen_cache_mb": 4096}}) == []
    assert config_diff(old, {**old, "backbone": {"freeze": 17, "frozen_cache_mb": 4096}}) == [
        "backbone.freeze: 18 -> 17"]
    assert config_diff({"threadsx": 1}, {"threadsx": 2}) == ["threadsx: 1 -> 2"]  # a prefix is not the key
