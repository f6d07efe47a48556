"""The committed result CSVs of this folder, as the scripts beside it read them (best.py, goals.py,
rl_correlation.py, rl_goals.py).

Every file is the collectors' long format (``srl-collect``, ``sweeps.collect_rl``): one row per
column, seed, split, metric, value. A table is ``tableN-<profile>.csv`` plus its pieces ``tableN-<profile>-*.csv``
(other columns of the same table, e.g. ``table2-cpu-anchors.csv``); the RL table is ``rl-table2.csv`` and its pieces.
The pieces of one table have distinct columns.
"""

from __future__ import annotations

import csv
from collections import defaultdict
from pathlib import Path


def pieces(folder: Path, stem: str) -> list[Path]:
    """``<stem>.csv`` then its pieces ``<stem>-*.csv`` (sorted), those that exist."""
    main = folder / f"{stem}.csv"
    return ([main] if main.exists() else []) + sorted(folder.glob(f"{stem}-*.csv"))


def table_files(folder: Path, table: int, profile: str) -> list[Path]:
    """Table N under ``profile``: ``tableN-<profile>.csv`` and its pieces."""
    return pieces(folder, f"table{table}-{profile}")


def rl_files(folder: Path) -> list[Path]:
    """The RL table: ``rl-table2.csv`` and its pieces (e.g. ``rl-table2-anchors.csv``, the anchors' columns)."""
    return pieces(folder, "rl-table2")


def load(paths: list[Path], split: str | None = None) -> dict[tuple[str, str], dict[int, float]]:
    """{(column, metric): {seed: value}} of every file (rows of ``split`` only, when given), first file first.
    A column in two files is a ValueError naming both."""
    out: dict = defaultdict(dict)
    owner: dict[str, Path] = {}
    for path in paths:
        with open(path, newline="") as f:
            for r in csv.DictReader(f):
                if split is not None and r["split"] != split:
                    continue
                col = r["column"]
                if owner.setdefault(col, path) != path:
                    raise ValueError(f"{path}: column {col} is also in {owner[col]}")
                out[(col, r["metric"])][int(r["seed"])] = float(r["value"])
    return out
