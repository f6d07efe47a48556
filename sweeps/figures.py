"""Figures of a sweep from its files alone (matplotlib, Agg; no torch, lightning or wandb), written by
``srl-collect`` beside ``results.md``:

- ``learning_curves.png``: validation KNN-MSE ÷ ground-truth floor after each epoch (from every job folder's
  ``csv/metrics.csv``: ``val/knn_mse_ratio``, else ``val/knn_mse`` / ``val/knn_mse_floor``), one line per
  column: the mean over seeds, the band from the lowest to the highest seed, the paper's final ratio as a
  diamond at the right edge;
- ``results.png``: per column, our final KNN-MSE ÷ floor (mean ± std over seeds, each seed a dot) on the
  validation split (and on the training split when ``results.csv`` has one) beside the paper's ratio (its
  method's KNN-MSE divided by its ground-truth row).

The results figure of a committed table, from its results.csv and the sweep definition of its table::

    python -m sweeps.figures docs/results/table2-cpu.csv        # -> docs/results/table2-cpu.png

Profiles side by side (``compare_figure``: validation KNN-MSE ÷ floor of each profile's table and the paper's, one
group of bars per column)::

    python -m sweeps.figures --compare docs/results/table3-cpu.csv docs/results/table3-pretrained.csv \
        --out docs/results/table3-compare.png
"""

from __future__ import annotations

import argparse
import csv
import math
import re
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

from sweeps.common import floor_column  # noqa: E402
from sweeps.paper import load_paper, paper_floor  # noqa: E402

SWEEPS = Path(__file__).resolve().parent
SPLITS = (("val", "ours, validation"), ("train", "ours, training"))


def _float(x) -> float | None:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def log_files(job_dir: str | Path) -> list[Path]:
    """A job folder's CSV logs in the order they were written: ``csv/metrics.csv``, then one per resume
    (``csv_resumed``, ``csv_resumed2``, ...: ``srl.run.build.resumed_suffix``)."""
    found = {}
    for d in Path(job_dir).glob("csv*"):
        m = re.fullmatch(r"csv(_resumed(\d*))?", d.name)
        if m and (d / "metrics.csv").is_file():
            found[0 if m.group(1) is None else int(m.group(2) or 1)] = d / "metrics.csv"
    return [found[k] for k in sorted(found)]


def read_curve(job_dir: str | Path) -> dict[int, float]:
    """{epoch (1 = after the first epoch): validation KNN-MSE ÷ floor} of one job folder ({} without a CSV).
    A resumed run's ``csv_resumed/metrics.csv`` continues (and overrides) ``csv/metrics.csv``, and each later
    resume's (``csv_resumed2/``, ``csv_resumed3/``, ...) the ones before it."""
    out: dict[int, float] = {}
    for path in log_files(job_dir):
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                epoch = _float(row.get("epoch"))
                ratio = _float(row.get("val/knn_mse_ratio"))
                if ratio is None:
                    value, floor = _float(row.get("val/knn_mse")), _float(row.get("val/knn_mse_floor"))
                    ratio = value / floor if value is not None and floor else None
                if epoch is not None and ratio is not None:
                    out[int(epoch) + 1] = ratio
    return dict(sorted(out.items()))


def learning_curves(jobs: list[dict]) -> dict[str, dict[int, dict[int, float]]]:
    """{column: {seed: {epoch: ratio}}} of the ok jobs (dicts with column, seed, dir, status) that have one."""
    out: dict = {}
    for j in jobs:
        if j.get("status", "ok") != "ok":  # (a column with no training has no per-epoch rows: no curve)
            continue
        curve = read_curve(j["dir"])
        if curve:
            out.setdefault(j["column"], {})[j["seed"]] = curve
    return out


def ratios(rows: list[dict]) -> dict[tuple[str, str], list[float]]:
    """{(column, split): [KNN-MSE ÷ floor of each seed]} from results.csv rows (long format); the ratio row
    when there is one, else knn_mse / knn_mse_floor."""
    by: dict = {}
    for r in rows:
        by.setdefault((r["column"], r["split"], r["seed"]), {})[r["metric"]] = _float(r["value"])
    out: dict = {}
    for (col, split, _seed), m in sorted(by.items(), key=lambda kv: str(kv[0][2])):
        v = m.get("knn_mse_ratio")
        if v is None and m.get("knn_mse") is not None and m.get("knn_mse_floor"):
            v = m["knn_mse"] / m["knn_mse_floor"]
        if v is not None:
            out.setdefault((col, split), []).append(v)
    return out


def paper_ratios(paper: dict, table, columns: list[dict]) -> dict[str, float]:
    """{column: paper knn_mse / paper ground-truth knn_mse} (``paper`` as from ``sweeps.paper.load_paper``)."""
    floor = paper_floor(columns)
    if table is None or (int(table), floor) not in paper:
        return {}
    gt = paper[(int(table), floor)]["knn_mse"]
    return {c["column"]: paper[(int(table), c["paper"])]["knn_mse"] / gt for c in columns
            if c.get("paper") and (int(table), c["paper"]) in paper}


def label(column: str) -> str:
    """A short axis label: priors5_freeze3 -> "5 priors, 3 frozen"."""
    text = re.sub(r"priors(\d)", r"\1 priors", column)
    text = text.replace("_freeze3", "\n3 frozen").replace("_freeze0", "\nfine-tuned")
    text = text.replace("_ref_", "\nref. ").replace("autoencoder", "auto-\nencoder").replace("_", " ")
    return text


def _one_line(column: str) -> str:
    return label(column).replace("-\n", "").replace("\n", ", ")


def _colors(columns: list[str]) -> dict[str, tuple]:
    cmap = plt.get_cmap("tab10")
    return {c: cmap(i % 10) for i, c in enumerate(columns)}


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def learning_curves_figure(curves: dict, out: str | Path, order: list[str] | None = None, title: str = "",
                           paper: dict[str, float] | None = None) -> Path:
    """Mean over seeds of the validation KNN-MSE ÷ floor per epoch, band min-max over seeds, log scale."""
    columns = [c for c in (order or []) if c in curves] + [c for c in curves if c not in (order or [])]
    colors, paper = _colors(columns), paper or {}
    fig, ax = plt.subplots(figsize=(8, 4.4 + 0.22 * ((len(curves) + 1) // 2)))
    last = max(max(c) for seeds in curves.values() for c in seeds.values())
    for col in columns:
        epochs = sorted({e for c in curves[col].values() for e in c})
        vals = [[c[e] for c in curves[col].values() if e in c] for e in epochs]
        mean = np.array([np.mean(v) for v in vals])
        n = len(curves[col])
        ax.plot(epochs, mean, "-o", ms=3, color=colors[col],
                label=f"{_one_line(col)}: {mean[-1]:#.3g} at epoch {epochs[-1]} ({n} seed"
                      f"{'s' if n > 1 else ''})")
        if n > 1:
            ax.fill_between(epochs, [min(v) for v in vals], [max(v) for v in vals], color=colors[col], alpha=0.2,
                            lw=0)
        if col in paper:
            ax.plot([last + 0.6], [paper[col]], "D", color=colors[col], ms=6, mec="black", mew=0.6, clip_on=False)
    ax.axhline(1.0, color="black", lw=0.8, ls=":")
    ax.text(1, 1.0, " ground-truth floor", va="bottom", fontsize=8)
    ax.set_yscale("log")
    ax.set_xlim(0.5, last + 1)
    ax.set_xticks(range(1, last + 1, 1 if last <= 20 else max(1, last // 10)))
    ax.set_xlabel("epoch")
    ax.set_ylabel("validation KNN-MSE ÷ ground-truth floor (log)")
    several = any(len(seeds) > 1 for seeds in curves.values())
    note = ("lines: mean over seeds, band: lowest to highest seed" if several else "one seed per line") + \
        (", ◆: the paper's final value" if paper else "")
    ax.set_title((title + "\n" if title else "") + note, fontsize=9)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, frameon=False)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return _save(fig, out)


def results_figure(rows: list[dict], out: str | Path, order: list[str] | None = None,
                   paper: dict[str, float] | None = None, title: str = "", floor: str | None = None) -> Path:
    """Per column (the ``floor`` column left out: the ground truth, 1 by definition), grouped bars of KNN-MSE ÷
    floor: ours on the validation split (and the training split when present), mean ± std with each seed a dot, and
    the paper's."""
    r, paper = ratios(rows), paper or {}
    present = list(dict.fromkeys(row["column"] for row in rows))
    columns = [c for c in (order or []) if c in present] + [c for c in present if c not in (order or [])]
    columns = [c for c in columns if c != floor and ((c, "val") in r or c in paper)]
    splits = [(s, name) for s, name in SPLITS if any((c, s) in r for c in columns)]
    bars = [*splits, *([("paper", "paper")] if paper else [])]
    width = 0.8 / len(bars)
    fig, ax = plt.subplots(figsize=(max(6.0, 1.45 * len(columns) + 2), 4.8))
    styles = {"val": {"color": "#1f77b4"}, "train": {"color": "#9ecae1"},
              "paper": {"color": "#d9d9d9", "hatch": "//", "edgecolor": "#555555"}}
    best = min((np.mean(r[(c, "val")]), c) for c in columns if (c, "val") in r)[1] if columns else None
    for i, (split, name) in enumerate(bars):
        for x, col in enumerate(columns):
            pos = x - 0.4 + width * (i + 0.5)
            vals = [paper[col]] if split == "paper" and col in paper else r.get((col, split), [])
            if not vals:
                continue
            mean = float(np.mean(vals))
            std = float(np.std(vals, ddof=1)) if len(vals) > 1 else 0.0
            ax.bar(pos, mean, width * 0.92, label=name if x == min(j for j, c in enumerate(columns)
                   if (paper.get(c) if split == "paper" else r.get((c, split)))) else None, **styles[split],
                   yerr=std if std else None, capsize=3, error_kw={"lw": 1})
            if len(vals) > 1:
                ax.plot([pos] * len(vals), vals, "k.", ms=4)
            weight = "bold" if split == "val" and col == best else "normal"
            ax.text(pos, (mean + std) * 1.04, f"{mean:#.3g}".rstrip("."), ha="center", va="bottom", fontsize=8,
                    fontweight=weight)
    ax.axhline(1.0, color="black", lw=0.8, ls=":")
    ax.set_yscale("log")
    lo, hi = ax.get_ylim()
    ax.set_ylim(min(lo, 0.8), hi * 3)
    # the ordering at a glance: each column's rank among ours (validation) and among the paper's values
    ours = {c: i + 1 for i, c in enumerate(sorted((c for c in columns if (c, "val") in r),
                                                  key=lambda c: np.mean(r[(c, "val")])))}
    theirs = {c: i + 1 for i, c in enumerate(sorted((c for c in columns if c in paper), key=paper.get))}
    ticks = [label(c) + "\n" + " · ".join(t for t in (f"ours #{ours[c]}" if c in ours else "",
                                                      f"paper #{theirs[c]}" if c in theirs else "") if t)
             for c in columns]
    ax.set_xticks(range(len(columns)), ticks, fontsize=8.5)
    ax.set_ylabel("KNN-MSE ÷ ground-truth floor (log; 1 = floor, lower is better)")
    seeds = max((len(v) for v in r.values()), default=0)
    note = ((f"ours: final epoch, mean ± std over up to {seeds} seeds (dots: each seed)" if seeds > 1 else
             "ours: final epoch, one seed") + "; bold: our best; #: rank (1 = lowest)")
    ax.set_title((title + "\n" if title else "") + note, fontsize=9)
    ax.legend(fontsize=8, loc="upper left", framealpha=0.85)
    ax.grid(True, axis="y", which="both", alpha=0.3)
    fig.tight_layout()
    return _save(fig, out)


def compare_figure(tables: list[tuple[str, list[dict]]], out: str | Path, order: list[str] | None = None,
                   paper: dict[str, float] | None = None, title: str = "", floor: str | None = None) -> Path:
    """One group of bars per column: the validation KNN-MSE ÷ floor (mean ± std, each seed a dot) of every
    ``(name, results.csv rows)`` in ``tables`` (e.g. the CPU and the pretrained profile), then the paper's ratio.
    A column missing from a table has no bar there."""
    paper = paper or {}
    per = [(name, ratios(rows)) for name, rows in tables]
    present = list(dict.fromkeys(c for _, r in per for (c, split) in r if split == "val"))
    columns = [c for c in (order or []) if c in present] + [c for c in present if c not in (order or [])]
    columns = [c for c in columns if c != floor]
    bars = [*(name for name, _ in per), *(["paper"] if any(c in paper for c in columns) else [])]
    width = 0.8 / max(1, len(bars))
    fig, ax = plt.subplots(figsize=(max(7.0, 1.2 * len(columns) + 2), 4.8))
    cmap = plt.get_cmap("tab10")
    for i, name in enumerate(bars):
        style = ({"color": "#d9d9d9", "hatch": "//", "edgecolor": "#555555"} if name == "paper"
                 else {"color": cmap(i % 10)})
        labelled = False
        for x, col in enumerate(columns):
            vals = [paper[col]] if name == "paper" and col in paper else dict(per).get(name, {}).get((col, "val"), [])
            if not vals:
                continue
            pos = x - 0.4 + width * (i + 0.5)
            mean = float(np.mean(vals))
            std = float(np.std(vals, ddof=1)) if len(vals) > 1 else 0.0
            ax.bar(pos, mean, width * 0.92, label=None if labelled else name, yerr=std if std else None,
                   capsize=2, error_kw={"lw": 1}, **style)
            labelled = True
            if len(vals) > 1:
                ax.plot([pos] * len(vals), vals, "k.", ms=3)
            ax.text(pos, (mean + std) * 1.04, f"{mean:#.3g}".rstrip("."), ha="center", va="bottom", fontsize=6.5,
                    rotation=90)
    ax.axhline(1.0, color="black", lw=0.8, ls=":")
    ax.set_yscale("log")
    lo, hi = ax.get_ylim()
    ax.set_ylim(min(lo, 0.8), hi * 4)
    ax.set_xticks(range(len(columns)), [label(c) for c in columns], fontsize=7.5)
    ax.set_ylabel("KNN-MSE ÷ ground-truth floor (log; lower is better)")
    ax.set_title((title + "\n" if title else "") + "validation split, mean ± std over seeds (dots: each seed); "
                 "the paper: its training images", fontsize=9)
    ax.legend(fontsize=8, loc="upper left", framealpha=0.85)
    ax.grid(True, axis="y", which="both", alpha=0.3)
    fig.tight_layout()
    return _save(fig, out)


def sweep_figures(sweep_dir: str | Path, rows: list[dict], jobs: list[dict], order: list[str],
                  paper: dict[str, float], title: str = "", floor: str | None = None) -> list[str]:
    """Both figures of a collected sweep; returns the paths written (no learning curve without any CSV)."""
    sweep_dir, written = Path(sweep_dir), []
    curves = learning_curves(jobs)
    if curves:
        written.append(str(learning_curves_figure(curves, sweep_dir / "learning_curves.png", order, title, paper)))
    if rows:
        written.append(str(results_figure(rows, sweep_dir / "results.png", order, paper, title, floor)))
    return written


def _read_rows(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _definition(path: Path, table: str | None, parser) -> tuple[dict, list[dict]]:
    """The sweep definition of a results CSV (``table``, else tableN from a 'tableN' in its name; {} without one)
    and its columns as dicts."""
    m = re.search(r"table(\d+)", path.name)
    definition = table or (f"table{m.group(1)}" if m else None)
    d = {}
    if definition:
        dpath = Path(definition) if definition.endswith((".yaml", ".yml")) else SWEEPS / f"{definition}.yaml"
        if not dpath.exists():
            parser.error(f"{dpath}: no such sweep definition")
        d = yaml.safe_load(dpath.read_text())
    return d, [c if isinstance(c, dict) else {"column": c, "paper": c} for c in d.get("columns", [])]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m sweeps.figures", description="The results figure of a "
                                "results.csv (our KNN-MSE ÷ floor beside the paper's); reads files only.")
    p.add_argument("results_csv", nargs="+", help="results.csv files (e.g. docs/results/table2-cpu.csv)")
    p.add_argument("--compare", action="store_true", help="one figure of every results_csv side by side (the same "
                   "table under several profiles: names from the file names, tableN-<name>.csv); needs --out")
    p.add_argument("--table", default=None, help="sweep definition giving the columns' paper methods "
                   "(default: tableN from a 'tableN' in the file name)")
    p.add_argument("--out", default=None, help="output PNG (default: each CSV's path as .png); with several "
                   "results_csv and no --compare, they are the pieces of one table (e.g. tableN-cpu.csv and "
                   "tableN-cpu-anchors.csv), drawn as one figure")
    args = p.parse_args(argv)
    if args.compare and not args.out:
        p.error("--compare needs --out")
    missing = [n for n in args.results_csv if not Path(n).is_file()]
    if missing:
        p.error(f"{missing[0]}: no such file")
    if args.compare:
        d, columns = _definition(Path(args.results_csv[0]), args.table, p)
        tables = [(re.sub(r"^table\d+-", "", Path(n).stem), _read_rows(Path(n))) for n in args.results_csv]
        title = f"paper table {d['table']}, {d.get('dataset', '')}" if d.get("table") else ""
        out = compare_figure(tables, args.out, [c["column"] for c in columns],
                             paper_ratios(load_paper(), d.get("table"), columns), title, floor_column(columns))
        print(f"[sweeps.figures] wrote {out}", file=sys.stderr)
        return 0

    # several CSVs with --out are the pieces of one table (one figure of all their columns); else one figure each
    groups = [args.results_csv] if args.out and len(args.results_csv) > 1 else [[n] for n in args.results_csv]
    for group in groups:
        path = Path(group[0])
        d, columns = _definition(path, args.table, p)
        paper = paper_ratios(load_paper(), d.get("table"), columns)
        stem = path.stem if len(group) == 1 else Path(args.out).stem
        title = f"{stem}: paper table {d['table']}, {d.get('dataset', '')}" if d.get("table") else stem
        rows = [row for n in group for row in _read_rows(Path(n))]
        out = results_figure(rows, args.out or path.with_suffix(".png"), [c["column"] for c in columns], paper, title,
                             floor_column(columns))
        print(f"[sweeps.figures] wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
