"""sweeps.figures: the learning-curve reader on hand-written Lightning CSVs, the paper ratios, and the two
figures srl-collect writes for a hand-made sweep folder (real PNGs), plus the CLI on a committed-style CSV."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import matplotlib.image as mpimg
import pytest
import yaml

from sweeps import figures
from sweeps.collect import collect, load_paper

ROOT = Path(__file__).resolve().parent.parent
HEADER = ["epoch", "step", "train/loss", "val/knn_mse", "val/knn_mse_floor", "val/knn_mse_ratio"]


def _metrics_csv(path: Path, epochs: list[tuple[float, float]], ratio_column: bool = True, start: int = 0):
    """A CSVLogger-shaped file: per epoch a training row (no val) and a validation row (knn_mse, floor)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    header = HEADER if ratio_column else HEADER[:-1]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for i, (value, floor) in enumerate(epochs):
            e = start + i
            w.writerow([e, 10 * e + 9, 0.5, "", "", ""][:len(header)])
            w.writerow([e, 10 * e + 9, "", value, floor, value / floor][:len(header)])


def _job(sweep: Path, name: str, column: str, seed: int, ratio: float | None, curve=None, ratio_column=True):
    d = sweep / name
    (d / ".hydra").mkdir(parents=True)
    (d / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump([f"experiment=cols/{column}", f"seed={seed}"]))
    if ratio is not None:
        (d / "metrics.json").write_text(json.dumps({"status": "ok", "val": {"knn_mse": ratio * 0.01,
                                                                            "knn_mse_floor": 0.01,
                                                                            "knn_mse_ratio": ratio},
                                                    "all": {"knn_mse_ratio": ratio * 0.9}}))
    if curve is not None:
        _metrics_csv(d / "csv" / "metrics.csv", curve, ratio_column=ratio_column)
    return d


def _is_png(path: Path, min_px: int = 300) -> None:
    assert path.exists() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = mpimg.imread(path)
    assert img.shape[0] >= min_px and img.shape[1] >= min_px
    assert img[..., :3].std() > 0.05  # not a blank canvas


def test_read_curve_per_epoch(tmp_path):
    d = tmp_path / "job"
    _metrics_csv(d / "csv" / "metrics.csv", [(0.04, 0.01), (0.03, 0.01), (0.02, 0.01)])
    assert figures.read_curve(d) == pytest.approx({1: 4.0, 2: 3.0, 3: 2.0})
    # no ratio column: knn_mse / floor; a resumed run continues (and overrides) the first CSV
    _metrics_csv(d / "csv" / "metrics.csv", [(0.05, 0.02), (0.04, 0.02)], ratio_column=False)
    _metrics_csv(d / "csv_resumed" / "metrics.csv", [(0.03, 0.02), (0.01, 0.02)], start=1)
    assert figures.read_curve(d) == pytest.approx({1: 2.5, 2: 1.5, 3: 0.5})
    assert figures.read_curve(tmp_path / "nothing") == {}


def test_read_curve_reads_every_resume_in_order(tmp_path):
    """A job interrupted three times: csv, csv_resumed, csv_resumed2, ..., csv_resumed10 (numeric order, not the
    names' order), each later one overriding the epochs it repeats; other csv* folders are not logs."""
    d = tmp_path / "job"
    _metrics_csv(d / "csv" / "metrics.csv", [(0.09, 0.01), (0.08, 0.01)])  # epochs 1, 2
    _metrics_csv(d / "csv_resumed" / "metrics.csv", [(0.07, 0.01), (0.06, 0.01)], start=1)  # 2 again, 3
    _metrics_csv(d / "csv_resumed2" / "metrics.csv", [(0.05, 0.01)], start=3)  # 4
    _metrics_csv(d / "csv_resumed10" / "metrics.csv", [(0.02, 0.01)], start=3)  # 4 again, last written
    _metrics_csv(d / "csv_old" / "metrics.csv", [(1.0, 0.01)] * 9)
    assert [p.parent.name for p in figures.log_files(d)] == ["csv", "csv_resumed", "csv_resumed2", "csv_resumed10"]
    assert figures.read_curve(d) == pytest.approx({1: 9.0, 2: 7.0, 3: 6.0, 4: 2.0})


def test_learning_curves_of_ok_trained_jobs(tmp_path):
    jobs = [{"column": "a", "seed": 0, "status": "ok", "dir": _job(tmp_path, "a0", "a", 0, 2.0, [(0.3, 0.1)])},
            {"column": "a", "seed": 1, "status": "ok", "dir": _job(tmp_path, "a1", "a", 1, 2.0, [(0.5, 0.1)])},
            {"column": "b", "seed": 0, "status": "failed", "dir": _job(tmp_path, "b0", "b", 0, None, [(0.2, 0.1)])},
            {"column": "ground_truth", "seed": 0, "status": "ok", "dir": _job(tmp_path, "g", "ground_truth", 0, 1.0)}]
    curves = figures.learning_curves(jobs)
    assert curves == {"a": {0: pytest.approx({1: 3.0}), 1: pytest.approx({1: 5.0})}}


def test_paper_ratio_and_ratios():
    cols = [{"column": "ground_truth", "paper": "ground_truth", "floor": True},
            {"column": "priors5_freeze3", "paper": "priors5"}, {"column": "mine", "paper": None}]
    assert figures.paper_ratios(load_paper(), 2, cols) == {"ground_truth": 1.0,
                                                           "priors5_freeze3": pytest.approx(0.053 / 0.024)}
    assert figures.paper_ratios(load_paper(), None, cols) == {}
    rows = [{"column": "x", "seed": "0", "split": "val", "metric": "knn_mse", "value": "0.3"},
            {"column": "x", "seed": "0", "split": "val", "metric": "knn_mse_floor", "value": "0.1"},
            {"column": "x", "seed": "1", "split": "val", "metric": "knn_mse_ratio", "value": "5"},
            {"column": "x", "seed": "1", "split": "train", "metric": "knn_mse_ratio", "value": "nan"}]
    assert figures.ratios(rows) == {("x", "val"): pytest.approx([3.0, 5.0])}


def test_collect_writes_both_figures(tmp_path):
    cols = [{"column": "ground_truth", "paper": "ground_truth", "floor": True},
            {"column": "supervised", "paper": "supervised"},
            {"column": "priors5_freeze3", "paper": "priors5"}, {"column": "autoencoder", "paper": "autoencoder"}]
    (tmp_path / "sweep.json").write_text(json.dumps({"name": "t", "table": 2, "dataset": "d", "profile": "cpu",
                                                     "columns": cols, "seeds": [0, 1, 2]}))
    for s in range(3):
        _job(tmp_path, f"{s}_gt", "ground_truth", s, 1.0)
        for col, base in (("supervised", 1.5), ("priors5_freeze3", 2.5), ("autoencoder", 8.0)):
            curve = [((base + 6 / (e + 1) + 0.1 * s) * 0.01, 0.01) for e in range(15)]
            _job(tmp_path, f"{s}_{col}", col, s, curve[-1][0] / 0.01, curve, ratio_column=s != 2)
    summary = collect(tmp_path)
    assert summary["figures"] == [str(tmp_path / "learning_curves.png"), str(tmp_path / "results.png")]
    _is_png(tmp_path / "learning_curves.png")
    _is_png(tmp_path / "results.png")

    # a train split in results.csv is drawn beside validation (a different figure); draw=False draws none
    val_only = (tmp_path / "results.png").read_bytes()
    rows = list(csv.DictReader(open(tmp_path / "results.csv", newline="")))
    rows += [dict(r, split="train", value=str(float(r["value"]) * 0.8)) for r in rows
             if r["split"] == "val" and r["metric"] == "knn_mse_ratio"]
    out = figures.results_figure(rows, tmp_path / "with_train.png", [c["column"] for c in cols])
    _is_png(out)
    assert out.read_bytes() != val_only
    (tmp_path / "results.png").unlink()
    assert collect(tmp_path, draw=False)["figures"] == [] and not (tmp_path / "results.png").exists()


def test_cli_draws_a_committed_table_without_heavy_imports(tmp_path, capsys):
    src = ROOT / "docs" / "results" / "table2-cpu.csv"
    dst = tmp_path / "table2-cpu.csv"
    dst.write_bytes(src.read_bytes())
    code = ("import sys, sweeps.figures as f; r = f.main([sys.argv[1]]); "
            "assert not {'torch', 'lightning', 'wandb'} & set(sys.modules), 'heavy import'; sys.exit(r)")
    p = subprocess.run([sys.executable, "-c", code, str(dst)], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    _is_png(tmp_path / "table2-cpu.png")
    with pytest.raises(SystemExit) as e:
        figures.main([str(tmp_path / "missing.csv")])
    assert e.value.code == 2 and "missing.csv: no such file" in capsys.readouterr().err


def test_compare_draws_profiles_side_by_side(tmp_path, capsys):
    """Two profiles of one table: a bar per profile and column; a column only one profile has still appears."""
    src = (ROOT / "docs" / "results" / "table2-cpu.csv").read_text().splitlines()
    header, body = src[0], src[1:]
    (tmp_path / "table2-cpu.csv").write_text("\n".join([header, *body]) + "\n")
    col = header.split(",").index("column")
    other = [line for line in body if line.split(",")[col] in ("priors5_freeze3", "supervised")]
    (tmp_path / "table2-pretrained.csv").write_text("\n".join([header, *other]) + "\n")
    out = tmp_path / "table2-compare.png"
    assert figures.main(["--compare", str(tmp_path / "table2-cpu.csv"), str(tmp_path / "table2-pretrained.csv"),
                         "--out", str(out)]) == 0
    _is_png(out)
    rows = {name: figures._read_rows(tmp_path / f"table2-{name}.csv") for name in ("cpu", "pretrained")}
    fig_path = figures.compare_figure(list(rows.items()), tmp_path / "direct.png", ["supervised", "priors5_freeze3"])
    _is_png(fig_path)
    # without --compare, several CSVs and --out are the pieces of one table: one figure of all their columns
    merged = tmp_path / "table2-merged.png"
    assert figures.main([str(tmp_path / "table2-cpu.csv"), str(tmp_path / "table2-pretrained.csv"),
                         "--out", str(merged)]) == 0
    _is_png(merged)
    assert merged.read_bytes() != out.read_bytes()
    with pytest.raises(SystemExit) as e:
        figures.main(["--compare", str(tmp_path / "table2-cpu.csv")])
    assert e.value.code == 2 and "--compare needs --out" in capsys.readouterr().err
