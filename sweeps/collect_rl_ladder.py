"""Collect RL under distraction (``sweeps.rl_ladder``) into one long CSV, its markdown and its figure.

    python -m sweeps.collect_rl_ladder multirun/rl_ladders-<time> [--out docs/results --stem rl-ladders]
    python -m sweeps.collect_rl_ladder --from-csv docs/results/rl-ladders.csv       redraw the .md and .png
    python -m sweeps.collect_rl_ladder multirun/rl_ladders-<time> --out docs/results --merge docs/results/rl-ladders.csv

``--merge FILE`` (an RL ladder finished in pieces, some on other machines, whose folders are gone): the rows of a
collected CSV for every (point, column, seed) cell the folder has no job of are kept beside the folder's; a cell the
folder has replaces the file's (all its rows: the RL outcome and its encoder's state metrics go together). The
markdown counts the cells each source gave.

The CSV (``<stem>.csv``; default ``<folder>/rl-ladders.csv``) has one row per point, column, seed, split and metric:
``point, ladder, level, column, seed, split, metric, value``. Split ``eval``: the RL job's fixed evaluation
(``success_rate``, ``mean_return``: ``sweeps.collect_rl``); split ``job``: its ``wall_time_s``; split ``val``: the
state the policy saw, measured on the point's dataset: ``knn_mse_ratio`` (validation KNN-MSE ÷ floor) and
``seq_cluster_ratio`` from the metrics.json of the srl-train run that was the job's encoder (the point sweep's
``sweep.json`` names it), and for the column the definition marks ``floor: true`` (the true state) KNN-MSE ÷ floor
= 1 by definition (the floor is its own KNN-MSE). The markdown gives mean ± std (n) per point and column and
Spearman's rank correlation between the mean KNN-MSE ratio and the mean success rate (then the mean return) over
every (column, point) cell that has both; the figure the success rate per point, one bar per column with its seeds
as dots. Everything is drawn from the CSV.
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import sys
from collections import defaultdict
from pathlib import Path

import yaml

from srl.files import atomic_target, write_text
from sweeps.collect_rl import collect as collect_rl
from sweeps.folders import CollectError
from sweeps.rl_correlation import spearman

FIELDS = ("point", "ladder", "level", "column", "seed", "split", "metric", "value")
MANIFEST = "rl_ladder.json"
STATE_METRICS = ("knn_mse_ratio", "seq_cluster_ratio")
OUTCOMES = ("success_rate", "mean_return")


def state_rows(point_dir: Path) -> list[dict]:
    """The val state metrics of each learned job's encoder, and ground truth's KNN-MSE ratio (1 by definition)."""
    sweep = json.loads((point_dir / "sweep.json").read_text())
    runs = (sweep.get("representations") or {}).get("runs") or {}
    definition = Path(sweep.get("definition") or "")
    columns = yaml.safe_load(definition.read_text())["columns"] if definition.is_file() else []
    floor = {c["column"] for c in columns if c.get("floor")}  # the true state: the definition marks it
    out = []
    for job in sweep.get("expected", []):
        if job["column"] in floor:
            out.append({"column": job["column"], "seed": job["seed"], "split": "val", "metric": "knn_mse_ratio",
                        "value": 1.0})
            continue
        run = runs.get(f"{job.get('train')}_s{job['seed']}")
        metrics = Path(run) / "metrics.json" if run else None
        if metrics is None or not metrics.is_file():
            if job.get("train") and (Path(job.get("dir", "")) / "rl.json").is_file():
                print(f"sweeps.collect_rl_ladder: warning: {point_dir.name} {job['column']} seed {job['seed']}: no "
                      f"encoder run recorded in sweep.json{'' if run else ' (its stage 1 still running?)'}: no state "
                      "metrics for it", file=sys.stderr)
            continue
        val = json.loads(metrics.read_text()).get("val", {})
        out += [{"column": job["column"], "seed": job["seed"], "split": "val", "metric": m, "value": float(val[m])}
                for m in STATE_METRICS if isinstance(val.get(m), (int, float))]
    return out


def rl_ladder_rows(folder: Path) -> tuple[dict, list[dict], list[str]]:
    """(manifest, long rows, failures) of an RL-ladder folder."""
    if not (folder / MANIFEST).is_file():
        raise CollectError(f"{folder}: not an RL-ladder folder (no {MANIFEST}, which sweeps.run writes for one)")
    manifest = json.loads((folder / MANIFEST).read_text())
    rows, failures = [], []
    for p in manifest.get("points", []):
        point_dir = folder / p["point"]
        if not (point_dir / "sweep.json").is_file():
            continue
        rl, failed = collect_rl(point_dir)
        failures += failed
        keep = {(r["column"], r["seed"]) for r in rl}  # the state of a job that ran
        for r in [*rl, *(s for s in state_rows(point_dir) if (s["column"], s["seed"]) in keep)]:
            rows.append({"point": p["point"], "ladder": p["ladder"], "level": int(p["level"]), **r})
    return manifest, rows, failures


def cell(r: dict) -> tuple[str, str, int]:
    return r["point"], r["column"], int(r["seed"])


def merged(rows: list[dict], kept: list[dict]) -> tuple[list[dict], int]:
    """``rows`` (a folder's) and the rows of ``kept`` (a collected CSV's) whose cell ``rows`` lacks; and how many
    cells came from ``kept``. Refuses (CollectError) a point whose ladder or level differ between the two."""
    where = {r["point"]: (r["ladder"], int(r["level"])) for r in rows}
    for r in kept:
        if where.get(r["point"], (r["ladder"], int(r["level"]))) != (r["ladder"], int(r["level"])):
            raise CollectError(f"point {r['point']!r} is {where[r['point']]} in the folder but "
                               f"{(r['ladder'], r['level'])} in the merged CSV")
    have = {cell(r) for r in rows}
    extra = [r for r in kept if cell(r) not in have]
    return [*rows, *extra], len({cell(r) for r in extra})


def write_csv(rows: list[dict], path: Path, order: list[str]) -> None:
    points = list(dict.fromkeys(r["point"] for r in rows))
    with atomic_target(path) as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS, lineterminator="\n")
        w.writeheader()
        for r in sorted(rows, key=lambda r: (points.index(r["point"]), order.index(r["column"])
                                             if r["column"] in order else len(order), r["column"], r["seed"],
                                             r["split"], r["metric"])):
            w.writerow({k: r[k] for k in FIELDS})


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames is None or tuple(reader.fieldnames) != FIELDS:
            raise CollectError(f"{path}: not an RL-ladder CSV (expected the header {','.join(FIELDS)})")
        return [{**r, "level": int(r["level"]), "seed": int(r["seed"]), "value": float(r["value"])} for r in reader]


def values(rows: list[dict], metric: str) -> dict[tuple[str, str], dict[int, float]]:
    """{(point, column): {seed: value}} of one metric."""
    out: dict = defaultdict(dict)
    for r in rows:
        if r["metric"] == metric:
            out[(r["point"], r["column"])][r["seed"]] = r["value"]
    return out


def correlation(rows: list[dict], outcome: str) -> tuple[float, list[tuple[str, str, float, float]]]:
    """Spearman's rho between the mean KNN-MSE ratio and the mean ``outcome`` over the (point, column) cells that
    have both (means over the seeds both have), and the cells."""
    knn, out = values(rows, "knn_mse_ratio"), values(rows, outcome)
    cells = []
    for key in sorted(set(knn) & set(out)):
        seeds = sorted(set(knn[key]) & set(out[key]))
        if seeds:
            cells.append((*key, statistics.fmean(knn[key][s] for s in seeds),
                          statistics.fmean(out[key][s] for s in seeds)))
    return spearman([c[2] for c in cells], [c[3] for c in cells]), cells


def _fmt(v: dict[int, float]) -> str:
    if not v:
        return "not run"
    xs = list(v.values())
    return f"{statistics.fmean(xs):.3g} ± {statistics.stdev(xs) if len(xs) > 1 else 0.0:.2g} ({len(xs)})"


def tables(rows: list[dict], order: list[str], manifest: dict | None = None, merged_from: tuple | None = None) -> str:
    points = list(dict.fromkeys(r["point"] for r in rows))
    where = {r["point"]: f"{r['ladder']} level {r['level']}" for r in rows}
    lines = [f"# RL under distraction: {(manifest or {}).get('name', 'rl-ladders')} (env "
             f"{(manifest or {}).get('env', 'complex_3d')})", "",
             "PPO on the point's scene; mean ± sample std (seeds). KNN-MSE ÷ floor and the sequence-clustering ratio "
             "are the policy's encoder's, on the point's dataset (validation split); ground truth's KNN-MSE ratio is "
             "1 by definition. Generated by `python -m sweeps.collect_rl_ladder` from the CSV alone.", ""]
    if merged_from and merged_from[1]:  # a merge that kept nothing says nothing
        name, n = merged_from
        lines += [f"Merged: {n} of the {len({cell(r) for r in rows})} (point, column, seed) cells are the rows of "
                  f"`{name}` (an earlier piece's collection), the rest the folder's jobs.", ""]
    metrics = [("success_rate", "success rate"), ("mean_return", "mean return"), ("knn_mse_ratio", "KNN-MSE ÷ floor"),
               ("seq_cluster_ratio", "clustering ratio"), ("wall_time_s", "wall per job (s)")]
    for metric, label in metrics:
        v = values(rows, metric)
        lines += [f"## {label}", "", "| column | " + " | ".join(f"{p} ({where[p]})" for p in points) + " |",
                  "|---|" + "---|" * len(points)]
        for col in order:
            if any((p, col) in v for p in points):
                lines.append(f"| {col} | " + " | ".join(_fmt(v.get((p, col), {})) for p in points) + " |")
        lines.append("")
    lines += ["## Does KNN-MSE predict RL success?", ""]
    for outcome in OUTCOMES:
        rho, cells = correlation(rows, outcome)
        lines.append(f"- Spearman's rho between the mean KNN-MSE ratio and the mean {outcome} over {len(cells)} "
                     f"(column, point) cells: **{rho:+.2f}** (a good predictor is negative): "
                     + ", ".join(f"{c} at {p} {k:.3g}/{o:.3g}" for p, c, k, o in cells))
    return "\n".join(lines) + "\n"


def figure(rows: list[dict], out: Path, order: list[str], title: str) -> Path:
    import matplotlib  # lazy: matplotlib only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # lazy: as above

    points = list(dict.fromkeys(r["point"] for r in rows))
    v = values(rows, "success_rate")
    cols = [c for c in order if any((p, c) in v for p in points)]
    width = 0.8 / max(1, len(cols))
    fig, ax = plt.subplots(figsize=(2.2 + 2.2 * len(points), 4))
    colors = plt.get_cmap("tab10")
    for j, col in enumerate(cols):
        for i, p in enumerate(points):
            seeds = list(v.get((p, col), {}).values())
            if not seeds:
                continue
            x = i + (j - (len(cols) - 1) / 2) * width
            ax.bar(x, statistics.fmean(seeds), width * 0.9, color=colors(j % 10), label=col if i == 0 else None)
            ax.plot([x] * len(seeds), seeds, "k.", ms=4)
    ax.set_xticks(range(len(points)), points)
    ax.set_ylabel("RL success rate (fixed evaluation)")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=7, ncol=3)
    ax.set_title(title)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    with atomic_target(out) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return out


def column_order(rows: list[dict], manifest: dict | None = None) -> list[str]:
    order = []
    if manifest and manifest.get("definition") and Path(manifest["definition"]).is_file():
        order = [c["column"] for c in yaml.safe_load(Path(manifest["definition"]).read_text())["columns"]]
    return order + sorted({r["column"] for r in rows} - set(order))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sweeps.collect_rl_ladder", description=__doc__.splitlines()[0])
    ap.add_argument("folder", nargs="?", type=Path)
    ap.add_argument("--out", type=Path, default=None, help="output folder (default: the RL-ladder folder)")
    ap.add_argument("--stem", default="rl-ladders", help="file names: <stem>.csv, .md, .png (default rl-ladders)")
    ap.add_argument("--from-csv", type=Path, default=None, help="redraw a collected CSV (.md and .png)")
    ap.add_argument("--merge", type=Path, default=None,
                    help="a collected CSV whose cells the folder lacks are kept (an RL ladder run in pieces)")
    ap.add_argument("--no-figure", action="store_true")
    a = ap.parse_args(argv)
    merged_from = None
    if a.merge and not a.folder:
        ap.error("--merge keeps a CSV's cells beside an RL-ladder folder's: give the folder")
    try:
        if a.from_csv:
            rows, manifest, failures = read_csv(a.from_csv), None, []
            out = a.out or a.from_csv.parent
        elif a.folder:
            manifest, rows, failures = rl_ladder_rows(a.folder)
            if a.merge:
                rows, n = merged(rows, read_csv(a.merge))
                merged_from = (a.merge.name, n)
            out = a.out or a.folder
            out.mkdir(parents=True, exist_ok=True)
            write_csv(rows, out / f"{a.stem}.csv", column_order(rows, manifest))
            rows = read_csv(out / f"{a.stem}.csv")
        else:
            ap.error("give an RL-ladder folder or --from-csv FILE")
    except (CollectError, OSError) as e:
        print(f"sweeps.collect_rl_ladder: error: {e}", file=sys.stderr)
        return 2
    order = column_order(rows, manifest)
    write_text(out / f"{a.stem}.md", tables(rows, order, manifest, merged_from))
    if rows and not a.no_figure:
        figure(rows, out / f"{a.stem}.png", order, f"RL under distraction ({(manifest or {}).get('env', '')})")
    for f in failures:
        print(f"sweeps.collect_rl_ladder: failed job: {f}", file=sys.stderr)
    print(f"[collect_rl_ladder] {len(rows)} rows -> {out / (a.stem + '.csv')}, .md, .png", flush=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
