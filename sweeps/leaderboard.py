"""The leaderboard of the committed results: one row per representation, one column per table and profile.

    python -m sweeps.leaderboard [docs/results]      # writes leaderboard.md, leaderboard.png, claims.md,
                                                     # srlzoo-orderings.md (sweeps.srlzoo_orderings) and the
                                                     # generated blocks of README.md in that folder
    python -m sweeps.leaderboard --check             # exit 1 when a written file differs from what it would write

Reads only the committed long CSVs (``tableN-<profile>.csv`` and their pieces ``tableN-<profile>-*.csv``, the RL table
``rl-table2.csv`` and its pieces: :mod:`sweeps.rows`) and the definitions that say what their columns are (the sweep
definitions, the method registry's ``uses_labels``: :mod:`sweeps.committed`). Every number it writes is computed from
the CSVs; ``tests/test_leaderboard.py`` regenerates the markdown and finds it identical to the committed files, so a
hand edit does not survive.

- A cell is the validation KNN-MSE ÷ ground-truth floor (metric ``knn_mse_ratio``, split ``val``) of one column of
  one table under one profile: mean ± sample std over its seeds (how many). "not run": the CSVs have no row for it.
- The rank of a row in a table-and-profile column is its mean's place among the rows that have that cell (ties share
  the average place); the mean rank is over the cells the row has, their number beside it.
- RL: the success rate of PPO on the RL table's task with the row's representation (mean ± std over seeds) under
  the profile its encoder was trained with; an RL observation with no table column (the frame end to end, a random
  encoder) is a row of its own.
- Job wall times: the ``wall_time_s`` rows (split ``job``) the collectors write since they exist; "unknown" where a
  file has none (every file collected before).
- New rows: a folder written by ``python -m sweeps.run benchmark`` (:mod:`sweeps.benchmark`) holds the committed CSVs
  with its own beside them and ``new-rows.json``, which marks the rows it ran (``new``; ``other data`` when they may
  not have run on the committed rows' data) and names the RL columns of those rows; ``python -m sweeps.leaderboard
  <that folder>`` regenerates its pages the same way.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import statistics
import sys
from dataclasses import dataclass, field
from pathlib import Path

from srl.files import atomic_target, write_text
from sweeps import claims, srlzoo_orderings
from sweeps.collect import fmt
from sweeps.committed import (
    RESULTS,
    TABLES,
    profiles,
    rl_definitions,
    rl_profile,
    rl_sources,
    table_definition,
    uses_labels,
)
from sweeps.folders import CollectError
from sweeps.rl_correlation import ranks
from sweeps.rows import JOB_SPLIT, WALL_TIME, load, read_rows, rl_files, table_files

METRIC = "knn_mse_ratio"
SPLIT = "val"
RL_METRIC = "success_rate"
RL_SPLIT = "eval"
NOT_RUN = "not run"
#: the generated files of the folder
MARKDOWN, FIGURE, CLAIMS, README = "leaderboard.md", "leaderboard.png", "claims.md", "README.md"
#: a benchmark folder's marks of its new rows: {"columns": {column: {"marks": [...]}}, "rl": {RL column: {"profile",
#: "train", "obs"}}, "notes": [lines]} (sweeps.benchmark writes it)
NEW_ROWS = "new-rows.json"


@dataclass
class Row:
    """One representation: a table column, or an RL column with no table column (``rl_only``: its observation)."""

    key: str
    label: str
    labels: bool = False
    paper: bool = False
    rl_only: str | None = None
    marks: list = field(default_factory=list)  # more marks: a benchmark's "new", "other data"
    cells: dict = field(default_factory=dict)  # (profile, table) -> {seed: value}
    rl: dict = field(default_factory=dict)  # profile -> {seed: success rate}
    ranks: dict = field(default_factory=dict)  # (profile, table) -> rank

    @property
    def mean_rank(self) -> float | None:
        return statistics.fmean(self.ranks.values()) if self.ranks else None


@dataclass
class Board:
    columns: list[tuple[str, int]]  # (profile, table) with a committed file
    rl_profiles: list[str]
    rows: list[Row]
    files: list[Path]
    wall: dict  # (profile, table) or ("rl", profile) -> {(column, seed): seconds or None}
    notes: list = field(default_factory=list)  # a benchmark's lines on its new rows


def _mean(values: dict) -> float:
    finite = [v for v in values.values() if math.isfinite(v)]
    return statistics.fmean(finite) if finite else math.nan


def cell_text(per_seed: dict) -> str:
    """mean ± sample std (seeds), the std to the mean's last decimal (3 significant digits); non-finite values left
    out and counted."""
    values = [v for v in per_seed.values() if math.isfinite(v)]
    bad = len(per_seed) - len(values)
    if not values:
        return f"– [{bad} non-finite]"
    mean = fmt(statistics.fmean(values))
    decimals = len(mean.split(".")[1]) if "." in mean and "e" not in mean else 0
    text = f"{mean} ± {statistics.stdev(values):.{decimals}f}" if len(values) > 1 else mean
    return f"{text} ({len(values)})" + (f" [{bad} non-finite]" if bad else "")


def seeds_text(seeds) -> str:
    """0, 1, 2, 3, 4 -> "0–4"; 0, 2 -> "0, 2"."""
    s = sorted(set(seeds))
    if not s:
        return "none"
    if len(s) > 2 and s == list(range(s[0], s[-1] + 1)):
        return f"{s[0]}–{s[-1]}"
    return ", ".join(map(str, s))


def paper_columns() -> set[str]:
    """The table columns the paper reports (``paper:`` named in a table definition)."""
    return {c["column"] for n in TABLES for c in table_definition(n)["columns"] if c.get("paper")}


def new_rows(folder: Path) -> dict:
    """The folder's ``new-rows.json`` (a benchmark's marks of its new rows), ``{}`` when it has none."""
    path = Path(folder) / NEW_ROWS
    if not path.is_file():
        return {}
    try:
        return json.loads(path.read_text())
    except ValueError as e:
        raise CollectError(f"{path}: not JSON ({e})") from None


def gather(folder: Path = RESULTS) -> Board:
    """The leaderboard's numbers from the folder's CSVs (and its ``new-rows.json``, when it has one)."""
    folder = Path(folder)
    new = new_rows(folder)
    columns, files, wall = [], [], {}
    rows: dict[str, Row] = {}
    in_paper = paper_columns()

    def row(key: str, label: str | None = None, rl_only: str | None = None) -> Row:
        if key not in rows:
            rows[key] = Row(key, label or f"`{key}`", labels=rl_only is None and uses_labels(key),
                            paper=key in in_paper, rl_only=rl_only)
        return rows[key]

    for profile in profiles(folder):
        for table in TABLES:
            paths = table_files(folder, table, profile)
            if not paths:
                continue
            columns.append((profile, table))
            files += paths
            values = load(paths, SPLIT)
            for (col, metric), per_seed in values.items():
                if metric == METRIC and per_seed:
                    row(col).cells[(profile, table)] = per_seed
            wall[(profile, table)] = _wall(paths, values)
    paths = rl_files(folder)
    files += paths
    rl_values = load(paths, RL_SPLIT)
    sources = rl_sources()
    obs = {c["column"]: c["obs"] for d in rl_definitions() for c in d["columns"]}
    col_profile = {c["column"]: rl_profile(d) for d in rl_definitions() for c in d["columns"]}
    for col, c in (new.get("rl") or {}).items():  # a benchmark's RL columns (in no committed RL definition)
        sources[col] = (c["profile"], c["train"]) if c.get("train") else None
        obs[col], col_profile[col] = c.get("obs", "learned"), c["profile"]
    rl_profiles = list(dict.fromkeys(col_profile.values()))
    for (col, metric), per_seed in rl_values.items():
        if metric != RL_METRIC or not per_seed:
            continue
        if col not in col_profile:
            owner = next(p for p in paths if any(r["column"] == col for r in read_rows(p, named="")))
            raise CollectError(f"{owner}: RL column {col} is in no RL definition (sweeps/rl_table2*.yaml)")
        source = sources[col]
        if source is None:  # no table column: a row of its own
            row(f"rl:{col}", f"`{col}` (RL only: obs={obs[col]})", rl_only=obs[col]).rl[col_profile[col]] = per_seed
        else:
            row(source[1]).rl[source[0]] = per_seed
    for p in rl_profiles:
        wall[("rl", p)] = _wall(paths, rl_values, {c for c, q in col_profile.items() if q == p})
    for col, c in (new.get("columns") or {}).items():
        if col in rows:
            rows[col].marks = list(c.get("marks", ["new"]))
    for key in columns:
        have = [r for r in rows.values() if key in r.cells]
        for r, rank in zip(have, ranks([_mean(r.cells[key]) for r in have]), strict=True):
            r.ranks[key] = rank
    ordered = sorted(rows.values(), key=lambda r: (r.mean_rank is None, r.mean_rank or 0.0, -len(r.ranks), r.key))
    return Board(columns, rl_profiles, ordered, files, wall, list(new.get("notes") or []))


def _wall(paths: list[Path], values: dict, only: set[str] | None = None) -> dict:
    """{(column, seed): wall time in seconds, or None where the file has no ``wall_time_s`` row} of every job."""
    times = load(paths, JOB_SPLIT)
    jobs = {(c, s) for (c, _m), per in values.items() for s in per if only is None or c in only}
    return {(c, s): times.get((c, WALL_TIME), {}).get(s) for c, s in sorted(jobs)}


def column_label(key: tuple[str, int]) -> str:
    profile, table = key
    return f"T{table} {profile}"


def best_without_labels(board: Board, key, rl: bool = False) -> str | None:
    """The row key with the lowest mean in a table column (the highest RL success), among rows without labels."""
    pick = [(r.key, _mean(r.rl[key] if rl else r.cells[key])) for r in board.rows
            if not r.labels and key in (r.rl if rl else r.cells)]
    pick = sorted(((-m if rl else m), k) for k, m in pick if math.isfinite(m))
    return pick[0][1] if pick else None


def table_lines(board: Board) -> list[str]:
    """The leaderboard as a markdown table."""
    best = {k: best_without_labels(board, k) for k in board.columns}
    best_rl = {p: best_without_labels(board, p, rl=True) for p in board.rl_profiles}
    header = ["#", "representation", "marks", *map(column_label, board.columns),
              *(f"RL {p}" for p in board.rl_profiles), "mean rank (cells)"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for i, r in enumerate(board.rows, 1):
        marks = ", ".join([*(m for m, on in (("labels", r.labels), ("paper", r.paper)) if on), *r.marks]) or ""
        cells = []
        for k in board.columns:
            text = cell_text(r.cells[k]) if k in r.cells else NOT_RUN
            cells.append(f"**{text}**" if best[k] == r.key else text)
        for p in board.rl_profiles:
            text = cell_text(r.rl[p]) if p in r.rl else NOT_RUN
            cells.append(f"**{text}**" if best_rl[p] == r.key else text)
        rank = f"{r.mean_rank:.1f} ({len(r.ranks)})" if r.ranks else "–"
        lines.append("| " + " | ".join([str(i), r.label, marks, *cells, rank]) + " |")
    return lines


def datasets_line(board: Board) -> str:
    tables = list(dict.fromkeys(t for _, t in board.columns))
    return "; ".join(f"T{t} `{table_definition(t)['dataset']}`" for t in tables)


def wall_lines(board: Board) -> list[str]:
    lines = ["| table | jobs | with a wall time | total | mean per job |", "|---|---|---|---|---|"]
    for key, jobs in board.wall.items():
        name = f"RL {key[1]}" if key[0] == "rl" else column_label(key)
        known = [v for v in jobs.values() if v is not None]
        total = f"{sum(known):.0f} s" if known else "unknown"
        mean = f"{statistics.fmean(known):.0f} s" if known else "unknown"
        if known and len(known) < len(jobs):
            total += f" (of {len(known)} jobs; the others unknown)"
        lines.append(f"| {name} | {len(jobs)} | {len(known)} | {total} | {mean} |")
    return lines


def runs_lines(board: Board) -> list[str]:
    """What was run: per table, the columns and seeds of each profile's files."""
    profiles_ = list(dict.fromkeys(p for p, _ in board.columns))
    lines = ["| table | dataset | " + " | ".join(profiles_) + " |", "|---|---|" + "---|" * len(profiles_)]
    for t in dict.fromkeys(t for _, t in board.columns):
        cells = []
        for p in profiles_:
            have = [r.cells[(p, t)] for r in board.rows if (p, t) in r.cells]
            cells.append(f"{len(have)} columns × seeds {seeds_text(s for d in have for s in d)}" if have else NOT_RUN)
        lines.append(f"| {t} | `{table_definition(t)['dataset']}` | " + " | ".join(cells) + " |")
    cells = []
    for p in profiles_:
        have = [r.rl[p] for r in board.rows if p in r.rl]
        cells.append(f"{len(have)} columns × seeds {seeds_text(s for d in have for s in d)}" if have else NOT_RUN)
    env = rl_definitions()[0].get("env", "?") if rl_definitions() else "?"
    lines.append(f"| RL | `{env}`'s task | " + " | ".join(cells) + " |")
    return lines


def leaderboard_md(board: Board) -> str:
    files = ", ".join(f"[`{p.name}`]({p.name})" for p in board.files)
    n_jobs = sum(len(j) for j in board.wall.values())
    n_known = sum(v is not None for j in board.wall.values() for v in j.values())
    lines = [
        "# Leaderboard: every representation on every table",
        "",
        "Generated by `python -m sweeps.leaderboard` from the committed CSVs of this folder; do not edit (a test "
        "regenerates it and compares). Figure: [leaderboard.png](leaderboard.png); the paper's claims: "
        "[claims.md](claims.md); the front page: [README.md](README.md).",
        "",
        f"Cells: validation KNN-MSE ÷ ground-truth floor (`{METRIC}`, split `{SPLIT}`; 1 = as good as the true state, "
        "lower is better), mean ± sample std (number of seeds); **bold**: the best without labels in its column; "
        f"\"{NOT_RUN}\": no row in the CSVs. Tables: {datasets_line(board)}. RL: success rate of PPO on the RL "
        "table's task with the representation trained under that profile (mean ± std (seeds); **bold**: the "
        "highest without labels). Marks: *labels*, the method reads the true state (the method registry's "
        "`uses_labels`); *paper*, a column of the paper's tables. Rank: the row's place by mean in each column "
        "(ties share), averaged over the cells it has (how many in brackets); rows are in that order.",
        "",
        *table_lines(board),
        "",
        *(["## New rows", "", *board.notes, ""] if board.notes else []),
        "![leaderboard](leaderboard.png)",
        "",
        "## What was run",
        "",
        *runs_lines(board),
        "",
        "## Job wall times",
        "",
        f"From the CSVs' `{WALL_TIME}` rows (split `{JOB_SPLIT}`, written by `srl-collect` and `sweeps.collect_rl` "
        f"since they exist): {n_known} of {n_jobs} jobs have one; the others were collected before and their time is "
        "unknown here (the CPU tables' sweep totals, measured by hand at the time: "
        "[2026-12-14-cpu-tables-run.md](2026-12-14-cpu-tables-run.md)).",
        "",
        *wall_lines(board),
        "",
        f"Read: {files}.",
    ]
    return "\n".join(lines) + "\n"


def figure(board: Board, out: Path) -> Path:
    """leaderboard.png: the table columns as a heatmap of log10(mean ratio), the RL success beside them."""
    import matplotlib  # lazy: matplotlib, for the figure only

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # lazy: the same
    import numpy as np  # lazy: the same

    rows = board.rows
    knn = np.array([[_mean(r.cells[k]) if k in r.cells else np.nan for k in board.columns] for r in rows])
    rl = np.array([[_mean(r.rl[p]) if p in r.rl else np.nan for p in board.rl_profiles] for r in rows])
    fig, (a, b) = plt.subplots(1, 2, figsize=(2.2 + 0.95 * (len(board.columns) + len(board.rl_profiles)) + 3,
                                              1.6 + 0.32 * len(rows)),
                               gridspec_kw={"width_ratios": [len(board.columns), max(1, len(board.rl_profiles))]})
    names = [re.sub(r"`", "", r.label) + (" *" if r.labels else "") for r in rows]
    im = a.imshow(np.log10(knn), aspect="auto", cmap="viridis_r")
    for (i, j), v in np.ndenumerate(knn):
        a.text(j, i, fmt(float(v)) if np.isfinite(v) else "–", ha="center", va="center", fontsize=7,
               color="white" if np.isfinite(v) and np.log10(v) > np.nanmean(np.log10(knn)) else "black")
    a.set_xticks(range(len(board.columns)), [column_label(k) for k in board.columns], fontsize=8, rotation=30)
    a.set_yticks(range(len(rows)), names, fontsize=8)
    a.set_title("validation KNN-MSE ÷ floor (mean over seeds; colour: log10; –: not run)", fontsize=9)
    fig.colorbar(im, ax=a, fraction=0.03, pad=0.01, label="log10 ratio")
    im2 = b.imshow(rl, aspect="auto", cmap="RdYlGn", vmin=0, vmax=1)
    for (i, j), v in np.ndenumerate(rl):
        b.text(j, i, f"{v:.2f}" if np.isfinite(v) else "–", ha="center", va="center", fontsize=7)
    b.set_xticks(range(len(board.rl_profiles)), [f"RL {p}" for p in board.rl_profiles], fontsize=8, rotation=30)
    b.set_yticks([])
    b.set_title("RL success rate", fontsize=9)
    fig.colorbar(im2, ax=b, fraction=0.1, pad=0.02)
    fig.suptitle("Leaderboard (rows by mean rank; * uses labels)", fontsize=10)
    fig.tight_layout()
    out = Path(out)
    with atomic_target(out, "the leaderboard figure") as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)
    return out


# ---------------------------------------------------------------- the README's generated blocks


def begin(name: str) -> str:
    return f"<!-- generated: {name} (python -m sweeps.leaderboard; do not edit by hand) -->"


def end(name: str) -> str:
    return f"<!-- end of generated: {name} -->"


def blocks(board: Board, folder: Path) -> dict[str, str]:
    """The generated parts of README.md: what was run, the leaderboard, the claims table."""
    return {"runs": "\n".join(runs_lines(board)), "leaderboard": "\n".join(table_lines(board)),
            "claims": "\n".join(claims.table_lines(claims.evaluate(folder)))}


def fill(text: str, parts: dict[str, str], path: Path) -> str:
    """``text`` with each generated block replaced by its part; a block missing from it is a CollectError."""
    for name, body in parts.items():
        pattern = re.compile(re.escape(begin(name)) + r"\n.*?" + re.escape(end(name)), re.S)
        if not pattern.search(text):
            raise CollectError(f"{path}: no generated block {name!r} (a line {begin(name)!r}, then {end(name)!r})")
        text = pattern.sub(lambda _m, n=name, b=body: f"{begin(n)}\n{b}\n{end(n)}", text)
    return text


def outputs(folder: Path = RESULTS) -> dict[Path, str]:
    """{path: its text} of every generated markdown file of ``folder`` (README.md only when it has the blocks)."""
    folder = Path(folder)
    board = gather(folder)
    out = {folder / MARKDOWN: leaderboard_md(board), folder / CLAIMS: claims.claims_md(folder),
           folder / srlzoo_orderings.PAGE: srlzoo_orderings.page(folder)}
    readme = folder / README
    if readme.exists() and begin("leaderboard") in readme.read_text():
        out[readme] = fill(readme.read_text(), blocks(board, folder), readme)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m sweeps.leaderboard", description=__doc__.split("\n")[0])
    p.add_argument("folder", nargs="?", default=str(RESULTS), help="the committed tables (default: docs/results)")
    p.add_argument("--check", action="store_true", help="write nothing; exit 1 when a generated file differs")
    p.add_argument("--no-figure", action="store_true", help="do not draw leaderboard.png")
    args = p.parse_args(argv)
    folder = Path(args.folder)
    if not folder.is_dir():
        print(f"{p.prog}: error: {folder}: no such folder", file=sys.stderr)
        return 2
    try:
        texts = outputs(folder)
    except CollectError as e:
        print(f"{p.prog}: error: {e}", file=sys.stderr)
        return 2
    if args.check:
        stale = [str(path) for path, text in texts.items() if not path.exists() or path.read_text() != text]
        for s in stale:
            print(f"{p.prog}: {s} differs from what the CSVs give (run python -m sweeps.leaderboard)", file=sys.stderr)
        return 1 if stale else 0
    for path, text in texts.items():
        write_text(path, text, "the leaderboard's pages")
        print(f"wrote {path}")
    if not args.no_figure:
        print(f"wrote {figure(gather(folder), folder / FIGURE)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
