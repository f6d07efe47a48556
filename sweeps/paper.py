"""The paper's values (``sweeps/paper_tables.csv``), read by the collector and the figures (csv only)."""

from __future__ import annotations

import csv
from pathlib import Path

PAPER_CSV = Path(__file__).resolve().parent / "paper_tables.csv"


def paper_floor(columns: list[dict]) -> str | None:
    """The paper's name of the definition's floor column (``floor: true``: the ground truth), the row every paper
    ratio divides by; None when the definition has none."""
    return next((c.get("paper") for c in columns if c.get("floor") and c.get("paper")), None)


def load_paper(path: Path = PAPER_CSV) -> dict:
    """{(table, method): {column: float}} from paper_tables.csv."""
    out = {}
    if not path.exists():
        return out
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            out[(int(row["table"]), row["method"])] = {k: float(row[k]) for k in ("knn_mse", "nieqa_local",
                                                                                  "nieqa_global")}
    return out
