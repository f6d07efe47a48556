"""Severity ladders (issue 37): a real ladder on the tiny preset (two levels, one run as a committed table's reuse),
its status, resume and collection; the findings page's verdicts on hand-made CSVs."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from sim.scenes import make_env
from sweeps.collect_ladder import FIELDS, cells, read_csv
from sweeps.ladder import load_ladder, reuse_check, scene_overrides
from sweeps.ladder_findings import falls_behind, findings_page, first_clustered, motion_verdict
from sweeps.rows import read_rows
from sweeps.run import compose_job_config

ROOT = Path(__file__).resolve().parent.parent


def _sweep(args, timeout=300):
    env = dict(os.environ, OMP_NUM_THREADS="1", WANDB_MODE="offline")
    return subprocess.run([sys.executable, "-m", "sweeps.run", *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=timeout)


def _tiny_ladder(tmp_path: Path) -> Path:
    path = tmp_path / "ladder_tiny.yaml"
    path.write_text(yaml.safe_dump({
        "kind": "ladder", "name": "ladder_tiny", "dataset": "tiny_complex", "knob": "second-arm pose spread",
        "levels": [{"level": 0, "value": None, "scene_kwargs": {"second_arm": False}},
                   {"level": 1, "value": 1.0, "scene_kwargs": {"second_arm_spread": 1.0}, "reuse": 9}],
        "columns": [{"column": "ground_truth", "paper": "ground_truth", "floor": True},
                    {"column": "pixels", "paper": None}],
        "seeds": [0], "profiles": {"cpu": ["profile=cpu"]}, "overrides": ["debug=fast"]}))
    return path


@pytest.mark.slow  # ~1-2 min on 2 cores (three sweeps of two levels, real Hydra multiruns)
def test_a_tiny_ladder_runs_reuses_a_committed_level_resumes_and_collects(tmp_path):
    ladder, data, root = _tiny_ladder(tmp_path), tmp_path / "data", tmp_path / "ladder"
    # the committed table the reuse level stands for: tiny_complex itself, run as a plain sweep first
    table = tmp_path / "table.yaml"
    table.write_text(yaml.safe_dump({"name": "table9", "table": 9, "dataset": "tiny_complex",
                                     "columns": [{"column": "ground_truth", "paper": "ground_truth", "floor": True},
                                                 {"column": "pixels", "paper": None}],
                                     "seeds": [0], "profiles": {"cpu": ["profile=cpu"]}, "overrides": ["debug=fast"]}))
    p = _sweep([str(table), f"sweep_dir={tmp_path / 't9'}", f"data_root={data}"])
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    tables = tmp_path / "results"
    tables.mkdir()
    committed = read_rows(tmp_path / "t9" / "results.csv")
    with open(tables / "table9-cpu.csv", "w", newline="") as f:  # the committed file: the pixels column only, so
        w = csv.DictWriter(f, fieldnames=["column", "seed", "split", "metric", "value"])  # the floor runs again
        w.writeheader()
        w.writerows(r for r in committed if r["column"] == "pixels")

    args = [str(ladder), f"sweep_dir={root}", f"data_root={data}", f"tables={tables}"]
    p = _sweep(args)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    assert "reuse check: pixels seed 0 val" in p.stdout and "DIFFERENT" not in p.stdout
    manifest = json.loads((root / "ladder.json").read_text())
    assert manifest["levels"]["L0"]["reused"] is None
    assert manifest["levels"]["L1"]["reused"]["columns"] == []  # pixels was the check; ground_truth was not committed
    # level 1 = tiny_complex, byte for byte: its own dataset folder holds the same data
    sums = [json.loads((data / d / "dataset.json").read_text())["checksums"]["data"]
            for d in ("tiny_complex-64px", "ladder_tiny-L1-64px", "ladder_tiny-L0-64px")]
    assert sums[0] == sums[1] != sums[2]

    rows = read_csv(root / "ladder.csv")
    assert {(r["level"], r["column"]) for r in rows if r["metric"] == "knn_mse_ratio"} == {
        (0, "ground_truth"), (0, "pixels"), (1, "ground_truth"), (1, "pixels")}
    assert {r["source"] for r in rows} == {"run"}
    assert (root / "ladder.png").stat().st_size > 0 and "L1 (1.0)" in (root / "ladder.md").read_text()

    st = _sweep(["status", f"sweep_dir={root}"])
    assert st.returncode == 0 and "level folder L0" in st.stdout and "level folder L1" in st.stdout, st.stdout
    again = _sweep(args)  # the same command: every job is done, nothing runs again
    assert again.returncode == 0 and again.stdout.count("every job is done already") == 2, again.stdout[-2000:]


def test_a_failed_reuse_check_says_so():
    rows = [{"column": "pixels", "seed": 0, "split": "val", "metric": "knn_mse", "value": 1.0}]
    ok, lines = reuse_check(rows, [dict(rows[0], value=1.0 + 1e-9)], [0], ["pixels"])
    assert ok and "same" in lines[0]
    ok, lines = reuse_check(rows, [dict(rows[0], value=1.01)], [0], ["pixels"])
    assert not ok and "DIFFERENT" in lines[0]
    ok, _ = reuse_check(rows, rows, [0, 1], ["pixels"])  # seed 1 not checked: no reuse
    assert not ok


def _write(path: Path, table: dict) -> Path:
    """A ladder CSV from {(column, level): {seed: (ratio, clustering)}}."""
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        for (col, lv), seeds in table.items():
            for s, (ratio, clus) in seeds.items():
                for metric, v in (("knn_mse_ratio", ratio), ("seq_cluster_ratio", clus)):
                    w.writerow({"level": lv, "knob_value": lv / 4, "column": col, "seed": s, "split": "val",
                                "metric": metric, "value": v, "source": "run"})
    return path


def test_findings_verdicts_on_a_hand_made_ladder(tmp_path):
    four = {0: (2.0, 1.0), 1: (3.0, 1.5), 2: (9.0, 2.5), 3: (12.0, 3.0)}  # clusters from L2 (2.5 > 2)
    five = {0: (1.5, 1.0), 1: (2.0, 1.1), 2: (2.5, 1.2), 3: (5.0, 1.4)}  # 1.2 <= 1.3 at L2
    ae = {0: (4.0, 1.0), 1: (4.0, 1.0), 2: (4.0, 1.0), 3: (4.0, 1.0)}
    table = {}
    for col, vals in (("priors4_freeze3", four), ("priors5_freeze3", five), ("autoencoder", ae)):
        for lv, (r, c) in vals.items():
            table[(col, lv)] = {0: (r - 0.1, c - 0.05), 1: (r + 0.1, c + 0.05)}  # the means are the values above
    path = _write(tmp_path / "ladder-static-cpu.csv", table)
    rows = read_csv(path)

    clus, ratio = cells(rows, "seq_cluster_ratio"), cells(rows, "knn_mse_ratio")
    assert first_clustered(clus, "priors4_freeze3") == 2
    assert falls_behind(ratio, "priors4_freeze3", "autoencoder") == 2  # 9 > 4 and 12 > 4; at L1 3 < 4
    assert falls_behind(ratio, "priors5_freeze3", "autoencoder") == 3
    assert falls_behind(ratio, "autoencoder", "priors4_freeze3") is None  # ahead at L2, L3: never from a level on
    page = findings_page(tmp_path)
    assert "static distractors break the four priors" in page and "**holds from L2**" in page  # ladder_static's
    assert "data sequence' problem\"): **holds up to L2**" in page  # 1.4 > 1.3 at L3
    assert "Four priors cluster by sequence from L2" in page and "Five priors stay ≤ 1.3 there" in page
    assert "priors4_freeze3 falls behind autoencoder (val KNN-MSE ÷ floor) from L2 on" in page
    assert page.index("| priors4_freeze3 |") < page.index("| autoencoder |")  # the definition's column order
    # a number changed in the CSV changes the page: nothing is typed
    table[("priors5_freeze3", 2)] = {0: (2.4, 1.5), 1: (2.6, 1.6)}
    _write(path, table)
    assert "Five priors do not stay ≤ 1.3 there" in findings_page(tmp_path)


def test_motion_verdicts_on_hand_made_levels():
    def cl(values):  # {level: mean clustering ratio} as cells() gives them (two seeds around each mean)
        return {"p4": {lv: {0: v - 0.05, 1: v + 0.05} for lv, v in values.items()}}

    assert "**holds**" in motion_verdict(cl({0: 2.5, 1: 1.5, 2: 1.2}), "p4", [0, 1, 2])
    assert "from L1 on" in motion_verdict(cl({0: 2.5, 1: 1.5, 2: 1.2}), "p4", [0, 1, 2])
    assert "from L2 on" in motion_verdict(cl({0: 2.5, 1: 2.1, 2: 1.2}), "p4", [0, 1, 2])
    assert "with still distractors (L0) the four priors do not cluster" in motion_verdict(cl({0: 1.9, 1: 1.5}), "p4",
                                                                                          [0, 1])
    assert "cluster with moving distractors too" in motion_verdict(cl({0: 2.5, 1: 1.5, 2: 2.2}), "p4", [0, 1, 2])
    assert motion_verdict(cl({0: 2.5}), "p4", [0]).startswith("not tested")


def test_committed_ladders_page_is_generated(tmp_path):
    page = ROOT / "docs" / "results" / "ladders.md"
    if not list(page.parent.glob("ladder-*.csv")):
        pytest.skip("no ladder committed yet")
    assert page.read_text() == findings_page(page.parent), "regenerate: python -m sweeps.ladder_findings docs/results"


def test_a_ladder_dry_run_lists_every_level(tmp_path):
    p = _sweep(["ladder_motion", "dry_run=true", f"sweep_dir={tmp_path / 'm'}", f"data_root={tmp_path / 'data'}"])
    assert p.returncode == 0, p.stderr[-2000:]
    levels = yaml.safe_load((ROOT / "sweeps" / "ladder_motion.yaml").read_text())["levels"]
    assert p.stdout.count("[ladder] level ") == len(levels)
    assert (tmp_path / "m" / "ladder.json").is_file() and (tmp_path / "m" / "L0" / "sweep.json").is_file()


@pytest.mark.parametrize("name", ["ladder_static", "ladder_randomization", "ladder_motion"])
def test_every_level_of_the_committed_ladders_composes_with_its_scene_options(name):
    d = load_ladder(ROOT / "sweeps" / f"{name}.yaml")
    for lv in d["levels"]:
        cfg = compose_job_config([f"dataset={d['dataset']}", "profile=cpu", *scene_overrides(d, lv),
                                  f"experiment=cols/{d['columns'][1]['column']}", "seed=0", "data_root=data"])
        assert dict(cfg.dataset.scene_kwargs) == lv["scene_kwargs"]
        assert str(cfg.dataset.dir) == f"data/{name}-L{lv['level']}-64px"
        make_env(d["dataset"], image_size=16, **lv["scene_kwargs"]).close()  # the scene accepts the options


def test_the_recipes_ladder_composes(tmp_path):
    """docs/extending.md's ladder recipe: its yaml block loads as a ladder, and every level composes and builds."""
    text = (ROOT / "docs" / "extending.md").read_text()
    block = text.split("<!-- ladder-recipe -->", 1)[1].split("```yaml", 1)[1].split("```", 1)[0]
    path = tmp_path / "ladder_look2.yaml"
    path.write_text(block)
    d = load_ladder(path)
    assert [lv["level"] for lv in d["levels"]] == [0, 1, 2]
    for lv in d["levels"]:
        cfg = compose_job_config([f"dataset={d['dataset']}", "profile=cpu", *scene_overrides(d, lv),
                                  f"experiment=cols/{d['columns'][1]['column']}", "seed=0"])
        assert dict(cfg.dataset.scene_kwargs) == lv["scene_kwargs"]
        make_env(d["dataset"], image_size=16, **lv["scene_kwargs"]).close()


def test_at_a_glance_counts_cells_and_shortens_verdicts(tmp_path):
    from sweeps.ladder_findings import anchor, coverage, rl_glance, short

    d = {"columns": [{"column": "a"}, {"column": "b"}], "levels": [{"level": 0}, {"level": 1}], "seeds": [0, 1],
         "report_columns": {"pretrained": ["a"]}}
    rows = [{"column": "a", "level": lv, "seed": s, "split": "val", "metric": "knn_mse_ratio", "value": 1.0}
            for lv in (0, 1) for s in (0, 1)] + [
           {"column": "b", "level": 0, "seed": 0, "split": "val", "metric": "knn_mse_ratio", "value": 2.0}]
    assert coverage(rows, d, "cpu") == (8, [("b", 0, 1), ("b", 1, 0), ("b", 1, 1)])
    assert coverage(rows, d, "pretrained") == (4, [])  # the profile's reported columns only
    assert short("**holds from L2** (the four priors ...)") == "holds from L2"
    assert short("not tested: the four priors cluster at no level") == "not tested"
    assert anchor("ladder_static, profile cpu: second-arm pose spread") == \
        "ladder_static-profile-cpu-second-arm-pose-spread"
    assert rl_glance(tmp_path) == ["- RL under distraction (rl_ladders.yaml): not run yet, 0 of 45 (point, column, "
                                   "seed) cells."]
    with open(tmp_path / "rl-ladders.csv", "w", newline="") as f:  # two cells of one point, a learned one worse
        w = csv.writer(f)
        w.writerow(["point", "ladder", "level", "column", "seed", "split", "metric", "value"])
        for col, knn, success in (("ground_truth", 1.0, 0.8), ("priors5", 4.0, 0.3), ("random", 9.0, 0.4)):
            w.writerow(["static-L0", "ladder_static", 0, col, 0, "eval", "success_rate", success])
            w.writerow(["static-L0", "ladder_static", 0, col, 0, "val", "knn_mse_ratio", knn])
    line = rl_glance(tmp_path)[0]
    assert "3 of 45 (point, column, seed) cells (missing: static-L0 12 of 15, static-L4 15 of 15, randomization-L4 " \
        "15 of 15)" in line
    # ranks: KNN (1, 2, 3), success (3, 1, 2): centred (-1, 0, 1) . (1, -1, 0) = -1 over norms² 2 and 2
    assert "over 3 (column, point) cells -0.50" in line
    (tmp_path / "rl-ladders.csv").write_text("\n".join((tmp_path / "rl-ladders.csv").read_text().splitlines()[:3]))
    assert "over 1 (column, point) cells undefined (fewer than three cells" in rl_glance(tmp_path)[0]
