"""Does a benchmark's rerun give the committed numbers? ``python -m sweeps.reproduce <benchmark folder> [--out F]``.

For each part of a ``sweeps.run benchmark`` folder that has results (its ``results.csv`` / ``rl-results.csv``) and
each column the part ran: the rerun's and the committed mean ± sample std over seeds of the part's headline metric
(:data:`METRICS`: a table's validation KNN-MSE ÷ floor, the RL table's success rate), and a verdict
(:func:`verdict`): *identical* (every seed both have within :data:`SAME_TOL`, relative), *within the committed
spread* (the means differ by at most one committed std), *outside the committed spread* (by how many stds), or
*not committed* / *no committed spread* (fewer than two committed seeds); with each part's job time (its jobs'
``wall_time_s`` rows) and the costliest columns. Written to ``<folder>/reproduce.md``
(by the benchmark's merge after every piece, and by this command) and printed. Reads CSVs only; nothing is
selected on these numbers: they say whether a rerun (another machine, another day) lands where the committed
rows did."""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from pathlib import Path

from srl.files import write_text
from sweeps.folders import CollectError
from sweeps.leaderboard import cell_text
from sweeps.rows import JOB_SPLIT, WALL_TIME, load, pieces, rl_files
from sweeps.status import costs_text
from sweeps.wallclock import machines as piece_machines

METRICS = {"table": ("val", "knn_mse_ratio", "val KNN-MSE ÷ floor"), "rl": ("eval", "success_rate", "success rate")}
SAME_TOL = 1e-6
OUT = "reproduce.md"


def _finite(values: dict) -> dict:
    return {s: v for s, v in values.items() if math.isfinite(v)}


def verdict(new: dict[int, float], committed: dict[int, float]) -> tuple[str, bool | None]:
    """(the verdict's text, whether the rerun reproduces: True, False, or None when it cannot say) for one column's
    per-seed values, rerun and committed (non-finite values left out)."""
    new, committed = _finite(new), _finite(committed)
    if not new:
        return "not run here", None
    if not committed:
        return "not committed", None
    common = sorted(set(new) & set(committed))
    if common and len(common) == len(new) == len(committed) and all(
            abs(new[s] - committed[s]) <= SAME_TOL * max(abs(committed[s]), 1e-12) for s in common):
        return "identical", True
    if len(committed) < 2:
        return "no committed spread (one seed)", None
    gap = abs(statistics.fmean(new.values()) - statistics.fmean(committed.values()))
    spread = statistics.stdev(committed.values())
    if gap <= spread:
        return "within the committed spread", True
    if spread == 0:  # every committed seed gave the same value: say the gap, not "inf committed std"
        return f"**outside** the committed spread (every committed seed {statistics.fmean(committed.values()):.3g}; " \
               f"the means {gap:.3g} apart)", False
    return f"**outside** the committed spread ({gap / spread:.1f} committed std)", False


def _committed_files(part: dict, results: Path, profile: str) -> list[Path]:
    return rl_files(results) if part["kind"] == "rl" else pieces(results, f"table{part['table']}-{profile}")


def part_rows(part: dict, results: Path, profile: str) -> list[dict] | None:
    """One dict per column the part ran (column, rerun, committed: {seed: value}; text, ok), or None when the part
    has no results yet."""
    folder = Path(part["dir"])
    own = folder / ("rl-results.csv" if part["kind"] == "rl" else "results.csv")
    if not own.is_file():
        return None
    split, metric, _label = METRICS[part["kind"]]
    new = load([own], split)
    walls = load([own], JOB_SPLIT)
    committed = load(_committed_files(part, results, profile), split)
    out = []
    for col in dict.fromkeys([*part["new"], *([part["floor"]] if part.get("floor") else [])]):
        a, b = new.get((col, metric), {}), committed.get((col, metric), {})
        if not a and not b:
            continue
        text, ok = verdict(a, b)
        wall = _finite(walls.get((col, WALL_TIME), {}))
        out.append({"column": col, "rerun": a, "committed": b, "text": text, "ok": ok,
                    "wall": sorted(wall.values())})
    return out


def precisions(folder: Path) -> str | None:
    """What the part's trained jobs trained in (``config.precision`` of their ``metrics.json``), counted: "32-true
    (40 jobs), not recorded (12)"; None where no job folder says."""
    seen: dict[str, int] = {}
    for path in sorted(Path(folder).glob("*/metrics.json")):
        try:
            config = json.loads(path.read_text()).get("config") or {}
        except (OSError, ValueError):
            continue
        if config.get("evaluated") == "none":  # nothing trained: the floor, pixels, PCA
            continue
        key = config.get("precision") or "not recorded"
        seen[key] = seen.get(key, 0) + 1
    return ", ".join(f"`{k}` ({n} job{'s' if n != 1 else ''})" if k != "not recorded" else
                     f"not recorded ({n}: run before jobs wrote it)" for k, n in sorted(seen.items())) or None


def machines(manifest: dict) -> str:
    """The machines the benchmark's pieces ran on (``benchmark.json``'s ``pieces``), in words."""
    return "; ".join(piece_machines(manifest.get("pieces") or [], ", machine not recorded")) or "no piece recorded yet"


def report(root: Path, manifest: dict | None = None) -> tuple[str, str]:
    """(the page: a table per part with results; its one-line summary over all of them). ``manifest``: the folder's
    ``benchmark.json``, read when not given."""
    manifest = manifest or json.loads((Path(root) / "benchmark.json").read_text())
    profile, results = manifest["profile"], Path(manifest["results"])
    body, counts = [], {True: 0, False: 0, None: 0}
    for part in manifest["parts"]:
        rows = part_rows(part, results, profile)
        if rows is None:
            body += [f"## {part['name']}", "", "No results yet (the part's results file is written when it ends).", ""]
            continue
        body += [f"## {part['name']} ({METRICS[part['kind']][2]})", ""]
        trained = precisions(Path(part["dir"])) if part["kind"] == "table" else None
        if trained:
            body += [f"Trained in: {trained}.", ""]
        spent = sorted(((r["column"], len(r["wall"]), sum(r["wall"])) for r in rows if r["wall"]),
                       key=lambda x: (-x[2], x[0]))
        if spent:
            total = sum(x[2] for x in spent)
            body += [f"Job time {total:.0f} s over {sum(x[1] for x in spent)} jobs (each job's `wall_time_s`); "
                     f"costliest: {costs_text(spent, total)}.", ""]
        body += ["| column | rerun | committed | verdict | rerun's s a job |", "|---|---|---|---|---|"]
        for r in rows:
            counts[r["ok"]] += 1
            wall = f"{statistics.fmean(r['wall']):.0f}" if r["wall"] else "–"
            body.append(f"| `{r['column']}` | {cell_text(r['rerun']) if r['rerun'] else '–'} | "
                        f"{cell_text(r['committed']) if r['committed'] else '–'} | {r['text']} | {wall} |")
        body.append("")
    said = f"{counts[True]} of {counts[True] + counts[False]} compared columns reproduce (identical or within the " \
           f"committed spread); {counts[False]} do not; {counts[None]} cannot be compared"
    head = ["# The rerun: does it give the committed numbers, and what did each column cost?", "",
            f"Benchmark folder `{Path(root).name}` (profile {profile}) against the committed results "
            f"(`{results.parent.name}/{results.name}/`), generated by `python -m sweeps.reproduce`: per column, the "
            "mean ± sample std over seeds (their count in brackets) of the part's headline metric, rerun and "
            "committed; *identical*: every "
            f"seed equal (relative {SAME_TOL:g}); *within the committed spread*: the means differ by at most one "
            "committed std. The last column: the rerun's mean wall time of a job of the column (two at a time on "
            "the machine that ran it).", "",
            f"Rerun on: {machines(manifest)}. The committed rows do not record theirs "
            "(docs/results/benchmark-cpu.md, the machines).", "", f"**{said}.**", ""]
    return "\n".join(head + body).rstrip() + "\n", said


def write(root: Path, manifest: dict | None = None, out: Path | None = None) -> tuple[Path, str]:
    """Write ``<root>/reproduce.md`` (or ``out``); (its path, its summary line)."""
    page, said = report(root, manifest)
    out = Path(out) if out is not None else Path(root) / OUT
    write_text(out, page, "the reproduction page")
    return out, said


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sweeps.reproduce", description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path, help="a sweeps.run benchmark folder (it has benchmark.json)")
    ap.add_argument("--out", type=Path, help=f"write the page there (default: <folder>/{OUT}), e.g. a copy in "
                    "docs/results to commit")
    args = ap.parse_args(argv)
    if not (args.folder / "benchmark.json").is_file():
        print(f"sweeps.reproduce: error: {args.folder}: not a benchmark folder (no benchmark.json)", file=sys.stderr)
        return 2
    try:
        out, said = write(args.folder, out=args.out)
    except CollectError as e:
        print(f"sweeps.reproduce: error: {e}", file=sys.stderr)
        return 2
    print(out.read_text(), end="")
    print(f"[reproduce] {said}: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
