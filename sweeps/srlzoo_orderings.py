"""Our definitions or srl-zoo's (issue 38): the six anchor columns beside their ``<column>_srlzoo`` reruns
(``compat=srlzoo``, docs/methods.md), and whether any ordering of the table changes.

    python -m sweeps.srlzoo_orderings [docs/results]    # prints the page; `python -m sweeps.leaderboard` writes it
                                                        # to docs/results/srlzoo-orderings.md

Reads the validation rows of ``tableN-cpu.csv`` and its pieces (:mod:`sweeps.rows`; the anchors' columns in
``tableN-cpu-anchors.csv``, their reruns in ``tableN-cpu-srlzoo.csv``); every number shown is computed from them.

- A column's value is its validation KNN-MSE ÷ ground-truth floor (``knn_mse_ratio``), mean ± sample std over seeds.
- "Ours" ranks every column of the table except the ``_srlzoo`` ones; "srl-zoo's" ranks the same columns with each
  anchor column replaced by its ``_srlzoo`` rerun (1 = lowest mean; ties share the average place).
- A pair's ordering changes when the two columns' means are in one order under ours and in the other under srl-zoo's.
- Δ = srl-zoo's mean − ours, with its standard error sqrt(s²/n + s'²/n'); "beyond the seeds' spread" when |Δ| > 2 SE.
- srl-zoo's KNN-MSE (``knn_mse_srlzoo_ratio``: 2000 sampled queries, its neighbour handling) where the rerun has it.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
from pathlib import Path

from sweeps.collect import fmt
from sweeps.committed import RESULTS
from sweeps.folders import CollectError
from sweeps.rl_correlation import ranks
from sweeps.rows import load, table_files

#: a rerun's column name: the column's with this suffix (conf/experiment/cols/<column>_srlzoo.yaml); the columns
#: compared are those the CSVs have with and without it, in the CSVs' order (the anchors of issue 19)
SUFFIX = "_srlzoo"
TABLES = (2, 3)
PROFILE = "cpu"
RATIO, ZOO_RATIO, SPLIT = "knn_mse_ratio", "knn_mse_srlzoo_ratio", "val"
#: the generated page in docs/results
PAGE = "srlzoo-orderings.md"


def _stats(per_seed: dict) -> tuple[float, float, int]:
    values = [v for v in per_seed.values() if math.isfinite(v)]
    if not values:
        return math.nan, math.nan, 0
    std = statistics.stdev(values) if len(values) > 1 else math.nan
    return statistics.fmean(values), std, len(values)


def _cell(per_seed: dict | None) -> str:
    if not per_seed:
        return "not run"
    mean, std, n = _stats(per_seed)
    return f"{fmt(mean)} ± {fmt(std)} ({n})" if math.isfinite(std) else f"{fmt(mean)} ({n})"


def _rank(r: float) -> str:
    return f"{r:.0f}" if float(r).is_integer() else f"{r:.1f}"


def order(means: dict[str, float]) -> dict[str, float]:
    """{column: rank} of the columns' means (1 = lowest; ties share the average place)."""
    names = list(means)
    return dict(zip(names, ranks([means[c] for c in names]), strict=True))


def flipped(ours: dict[str, float], zoo: dict[str, float]) -> list[tuple[str, str]]:
    """The pairs (a, b) of columns with a's mean below b's under ``ours`` and above it under ``zoo`` (or the
    reverse), a before b in ``ours``'s order; ties are not an order."""
    names = sorted(ours, key=lambda c: (ours[c], c))
    out = []
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            if (ours[a] - ours[b]) * (zoo[a] - zoo[b]) < 0:
                out.append((a, b))
    return out


def compare(values: dict) -> dict | None:
    """``values``: {column: {seed: ratio}} of one table. None when no column has its rerun; else the rows and
    orderings of the page (every other column keeps its own value under srl-zoo's)."""
    base = {c: v for c, v in values.items() if not c.endswith(SUFFIX) and v}
    rerun = [c for c in base if values.get(c + SUFFIX)]
    if not rerun:
        return None
    ours = {c: _stats(v)[0] for c, v in base.items()}
    zoo = dict(ours, **{c: _stats(values[c + SUFFIX])[0] for c in rerun})
    rows = []
    for c in rerun:
        m1, s1, n1 = _stats(base[c])
        m2, s2, n2 = _stats(values[c + SUFFIX])
        se = math.sqrt(s1 ** 2 / n1 + s2 ** 2 / n2) if n1 > 1 and n2 > 1 else math.nan
        rows.append({"column": c, "delta": m2 - m1, "se": se, "ratio": m2 / m1 if m1 else math.nan,
                     "beyond": bool(math.isfinite(se) and abs(m2 - m1) > 2 * se)})
    return {"rerun": rerun, "ours": ours, "zoo": zoo, "rank_ours": order(ours), "rank_zoo": order(zoo),
            "anchors_ours": order({c: ours[c] for c in rerun}), "anchors_zoo": order({c: zoo[c] for c in rerun}),
            "flipped": flipped(ours, zoo), "rows": rows}


def _same_knn(ours: dict | None, zoo: dict | None, rel: float = 1e-9) -> bool:
    """Whether srl-zoo's KNN-MSE ratio equals ours on every seed of a column (both present)."""
    if not ours or not zoo or set(ours) != set(zoo):
        return False
    return all(math.isclose(ours[s], zoo[s], rel_tol=rel) for s in ours)


def table_lines(table: int, values: dict, zoo_metric: dict, result: dict | None) -> list[str]:
    lines = [f"## Table {table}", ""]
    if result is None:
        return lines + [f"No `{SUFFIX}` column in the committed CSVs of table {table} ({PROFILE} profile): "
                        "not run.", ""]
    lines += ["| column | ours | srl-zoo's definitions | Δ (± SE) | srl-zoo's ÷ ours | rank ours → srl-zoo's "
              f"(of {len(result['ours'])}) | srl-zoo's KNN-MSE ÷ floor (rerun) |", "|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        c = r["column"]
        mark = " **beyond the seeds' spread**" if r["beyond"] else ""
        lines.append(f"| `{c}` | {_cell(values[c])} | {_cell(values[c + SUFFIX])} | {fmt(r['delta'])} "
                     f"(± {fmt(r['se'])}){mark} | {fmt(r['ratio'])} | {_rank(result['rank_ours'][c])} → "
                     f"{_rank(result['rank_zoo'][c])} | {_cell(zoo_metric.get(c + SUFFIX))} |")
    same = [c for c in result["rerun"] if _same_knn(values.get(c + SUFFIX), zoo_metric.get(c + SUFFIX))]
    if same and len(same) == len(result["rerun"]):
        lines += ["", "srl-zoo's KNN-MSE equals ours on every rerun and seed here: with fewer validation frames "
                  "than its 2 000 queries, it queries every frame, and no state is duplicated."]
    six = result["rerun"]
    by = lambda d: " < ".join(f"`{c}`" for c in sorted(six, key=lambda c: (d[c], c)))  # noqa: E731
    lines += ["", f"- The anchors among themselves, ours: {by(result['ours'])}.",
              f"- srl-zoo's: {by(result['zoo'])}."]
    pairs = result["flipped"]
    within = [p for p in pairs if p[0] in six and p[1] in six]
    other = [p for p in pairs if p not in within]
    if not pairs:
        lines.append(f"- **No ordering changes**: every pair of the table's {len(result['ours'])} columns keeps its "
                     "order.")
    else:
        lines.append(f"- **{len(pairs)} of the table's pairs change order** "
                     f"({len(within)} between two anchors, {len(other)} between an anchor and another column):")
        for a, b in pairs:
            lines.append(f"  - `{a}` < `{b}` under ours ({fmt(result['ours'][a])} < {fmt(result['ours'][b])}), "
                         f"`{b}` < `{a}` under srl-zoo's ({fmt(result['zoo'][b])} < {fmt(result['zoo'][a])})")
    return lines + [""]


def page(folder: Path = RESULTS) -> str:
    """The generated markdown page (docs/results/srlzoo-orderings.md)."""
    folder = Path(folder)
    lines = ["# Our definitions or srl-zoo's: does an ordering change? (issue 38)", "",
             "<!-- generated by python -m sweeps.leaderboard (sweeps/srlzoo_orderings.py); do not edit by hand -->", "",
             "The six anchor columns (ours: [anchors.md](anchors.md)) rerun with srl-zoo's definitions "
             "(`compat=srlzoo`, the columns `<column>_srlzoo`; what each switch changes: "
             "[../methods.md](../methods.md)), on the "
             f"{PROFILE} profile's tables {' and '.join(map(str, TABLES))}. Validation KNN-MSE ÷ ground-truth floor, "
             "mean ± std (seeds). How each number is computed: `sweeps/srlzoo_orderings.py`.", ""]
    for table in TABLES:
        files = table_files(folder, table, PROFILE)
        if not files:
            lines += [f"## Table {table}", "", f"No committed CSV of table {table} ({PROFILE} profile).", ""]
            continue
        values = {c: v for (c, m), v in load(files, split=SPLIT).items() if m == RATIO}
        zoo_metric = {c: v for (c, m), v in load(files, split=SPLIT).items() if m == ZOO_RATIO}
        lines += table_lines(table, values, zoo_metric, compare(values))
    return "\n".join(lines).rstrip() + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m sweeps.srlzoo_orderings", description=__doc__.split("\n")[0])
    p.add_argument("folder", nargs="?", default=str(RESULTS), help="the committed tables (default: docs/results)")
    args = p.parse_args(argv)
    try:
        print(page(Path(args.folder)), end="")
    except CollectError as e:
        print(f"{p.prog}: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
