"""Collect ``srl-rl`` jobs (every ``rl.json`` under a folder) into the long format of the results tables.

    python -m sweeps.collect_rl <folder> [--out rl-table.csv] [--md rl-table.md]

``--out`` (default ``<folder>/rl-results.csv``): one row per (column, seed, split, metric) of every ok job,
``split`` = ``eval`` (the fixed evaluation episodes), ``metric`` in ``success_rate``, ``mean_return``.
``--md`` (default ``<folder>/rl-results.md``): mean ± sample std over seeds per column. Failed jobs are
listed, not counted. The column of a job is the ``column`` its ``rl.json`` records (``srl.rl.job.column_name``).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

METRICS = ("success_rate", "mean_return")


def collect(folder: str | Path) -> tuple[list[dict], list[str]]:
    """(rows, failures): rows of every ok job in (column, seed) order; failures as ``path: error``."""
    rows, failed = [], []
    for path in sorted(Path(folder).rglob("rl.json")):
        rl = json.loads(path.read_text())
        if rl.get("status") != "ok":
            failed.append(f"{path.parent}: {rl.get('error', 'no status')}")
            continue
        column = rl.get("column") or rl["obs"]["name"]
        rows += [{"column": column, "seed": int(rl["seed"]), "split": "eval", "metric": m, "value": float(rl[m])}
                 for m in METRICS]
    rows.sort(key=lambda r: (r["column"], r["seed"], METRICS.index(r["metric"])))
    return rows, failed


def table(rows: list[dict]) -> str:
    cols = list(dict.fromkeys(r["column"] for r in rows))
    out = ["| column | " + " | ".join(METRICS) + " | seeds |", "|---|" + "---|" * (len(METRICS) + 1)]
    for c in cols:
        cells = []
        for m in METRICS:
            v = np.array([r["value"] for r in rows if r["column"] == c and r["metric"] == m])
            cells.append(f"{v.mean():.3g} ± {v.std(ddof=1):.2g}" if len(v) > 1 else f"{v.mean():.3g}")
        n = len({r["seed"] for r in rows if r["column"] == c})
        out.append(f"| {c} | " + " | ".join(cells) + f" | {n} |")
    return "\n".join(out)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m sweeps.collect_rl", description=__doc__.split("\n\n")[0])
    p.add_argument("folder")
    p.add_argument("--out", default=None)
    p.add_argument("--md", default=None)
    args = p.parse_args(argv)
    folder = Path(args.folder)
    if not folder.is_dir():
        p.error(f"{folder}: no such folder")
    rows, failed = collect(folder)
    out = Path(args.out or folder / "rl-results.csv")
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["column", "seed", "split", "metric", "value"])
        w.writeheader()
        w.writerows(rows)
    md = table(rows) if rows else "(no ok jobs)"
    if failed:
        md += "\n\nFailed jobs:\n" + "\n".join(f"- {x}" for x in failed)
    Path(args.md or folder / "rl-results.md").write_text(md + "\n")
    print(md)
    print(f"written {out} ({len(rows)} rows)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
