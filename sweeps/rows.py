"""Reading a committed results table: the long CSV (``column, seed, split, metric, value``) that ``srl-collect``
(results.csv) and ``sweeps.collect_rl`` (rl-results.csv) write. Both collectors' ``--rows`` read it back, so that
the committed file of an earlier piece stands in for its folder when that folder is gone."""

from __future__ import annotations

import csv
from pathlib import Path

from sweeps.folders import CollectError

#: the header of the long format, in its order
FIELDS = ("column", "seed", "split", "metric", "value")


def read_rows(path: str | Path) -> list[dict]:
    """The rows of a long-format CSV, seed an int, value a float. Raises :class:`CollectError` (one line naming the
    file) when it is missing or not in that format."""
    path = Path(path)
    if not path.is_file():
        raise CollectError(f"--rows {path}: no such file")
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames is None or set(reader.fieldnames) != set(FIELDS):
            raise CollectError(f"--rows {path}: not a results.csv (expected the header {','.join(FIELDS)}; got "
                               f"{','.join(reader.fieldnames or [])})")
        try:
            return [{"column": r["column"], "seed": int(r["seed"]), "split": r["split"], "metric": r["metric"],
                     "value": float(r["value"])} for r in reader]
        except (TypeError, ValueError) as e:
            raise CollectError(f"--rows {path}: line {reader.line_num}: {e}") from None
