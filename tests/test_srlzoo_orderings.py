"""sweeps.srlzoo_orderings: ranks, flipped pairs, Δ and its SE worked out by hand on tiny tables."""

from __future__ import annotations

import csv
import math

from sweeps import srlzoo_orderings as O


def test_flipped_pairs_by_hand():
    ours = {"a": 1.0, "b": 2.0, "c": 3.0, "d": 4.0}
    zoo = {"a": 1.0, "b": 3.5, "c": 3.0, "d": 0.5}  # b passes c; d passes everyone
    assert O.flipped(ours, zoo) == [("a", "d"), ("b", "c"), ("b", "d"), ("c", "d")]
    assert O.flipped(ours, dict(ours)) == []
    assert O.flipped({"a": 1.0, "b": 2.0}, {"a": 2.0, "b": 2.0}) == []  # a tie is not an order
    assert O.order({"a": 2.0, "b": 1.0, "c": 2.0}) == {"a": 2.5, "b": 1.0, "c": 2.5}


def test_compare_by_hand():
    values = {"ground_truth": {0: 1.0, 1: 1.0}, "pixels": {0: 9.0, 1: 11.0},
              "inverse": {0: 10.0, 1: 12.0}, "inverse_srlzoo": {0: 7.0, 1: 9.0},
              "vae": {0: 20.0, 1: 22.0}}  # vae has no rerun: it keeps its value under srl-zoo's
    r = O.compare(values)
    assert r["rerun"] == ["inverse"]
    assert r["rank_ours"] == {"ground_truth": 1.0, "pixels": 2.0, "inverse": 3.0, "vae": 4.0}
    assert r["rank_zoo"]["inverse"] == 2.0 and r["rank_zoo"]["pixels"] == 3.0
    assert r["flipped"] == [("pixels", "inverse")]
    row = r["rows"][0]
    # means 11 and 8; each std sqrt(2); SE = sqrt(2/2 + 2/2) = sqrt(2); |Δ| = 3 > 2 sqrt(2) = 2.83
    assert row["delta"] == -3.0 and math.isclose(row["se"], math.sqrt(2)) and row["beyond"]
    assert math.isclose(row["ratio"], 8 / 11)
    assert O.compare({"inverse": {0: 1.0}}) is None


def _write(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["column", "seed", "split", "metric", "value"])
        w.writerows(rows)


def test_page_from_csvs(tmp_path):
    _write(tmp_path / "table2-cpu.csv", [["ground_truth", s, "val", "knn_mse_ratio", 1.0] for s in (0, 1)]
           + [["pixels", s, "val", "knn_mse_ratio", v] for s, v in ((0, 9.0), (1, 11.0))])
    _write(tmp_path / "table2-cpu-anchors.csv", [["inverse", s, "val", "knn_mse_ratio", v]
                                                 for s, v in ((0, 10.0), (1, 12.0))])
    _write(tmp_path / "table2-cpu-srlzoo.csv", [["inverse_srlzoo", s, "val", m, v] for s, v in ((0, 7.0), (1, 9.0))
                                                for m in ("knn_mse_ratio", "knn_mse_srlzoo_ratio")]
           + [["inverse_srlzoo", 0, "train", "knn_mse_ratio", 99.0]])  # another split: not read
    text = O.page(tmp_path)
    assert "| `inverse` | 11.0 ± 1.41 (2) | 8.00 ± 1.41 (2) | -3.00 (± 1.41) **beyond the seeds' spread** |" in text
    assert "3 → 2" in text and "**1 of the table's pairs change order** (0 between two anchors, 1 between" in text
    assert "`pixels` < `inverse` under ours (10.0 < 11.0), `inverse` < `pixels` under srl-zoo's (8.00 < 10.0)" in text
    assert "No committed CSV of table 3" in text
    assert "srl-zoo's KNN-MSE equals ours on every rerun and seed" in text  # 7, 9 both ways
    assert O._same_knn({0: 1.0}, {0: 1.0 + 1e-6}) is False and O._same_knn({0: 1.0}, None) is False
    assert O.main([str(tmp_path)]) == 0
