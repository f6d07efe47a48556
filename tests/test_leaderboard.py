"""sweeps.leaderboard and sweeps.claims: the committed pages are what the committed CSVs give (a hand edit does not
survive), every number on them moves with the CSVs, and the user's mistakes are one line."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import pytest

from sweeps import claims, leaderboard
from sweeps.committed import RESULTS
from sweeps.folders import CollectError


def _copy(tmp_path: Path) -> Path:
    """The committed CSVs and README.md in a folder of their own."""
    folder = tmp_path / "results"
    folder.mkdir()
    for p in [*RESULTS.glob("*.csv"), RESULTS / "README.md"]:
        shutil.copy(p, folder / p.name)
    return folder


def _edit(path: Path, change) -> None:
    """Rewrite a long CSV with ``change(row)`` applied to every row (a row returned as None is dropped)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    rows = [r for r in (change(dict(r)) for r in rows) if r is not None]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["column", "seed", "split", "metric", "value"])
        w.writeheader()
        w.writerows(rows)


def _row(md: str, label: str) -> list[str]:
    """The cells of the table line whose first or second cell is ``label`` (a leaderboard row, a wall-time row)."""
    rows = [[c.strip() for c in line.strip().strip("|").split("|")] for line in md.splitlines()
            if line.startswith("| ")]
    return next(r for r in rows if label in r[:2] and r[0] not in ("#", "table"))


def test_the_committed_pages_are_what_the_csvs_give():
    """leaderboard.md, claims.md and README.md's generated blocks, regenerated from the committed CSVs, are the
    committed files byte for byte (run `python -m sweeps.leaderboard` after a CSV changes)."""
    texts = leaderboard.outputs(RESULTS)
    assert set(texts) == {RESULTS / "leaderboard.md", RESULTS / "claims.md", RESULTS / "README.md",
                          RESULTS / "srlzoo-orderings.md"}
    for path, text in texts.items():
        assert path.read_text() == text, f"{path.name} differs from what python -m sweeps.leaderboard writes"
    assert leaderboard.main(["--check", str(RESULTS)]) == 0


def test_a_hand_edit_is_found(tmp_path, capsys):
    folder = _copy(tmp_path)
    assert leaderboard.main([str(folder), "--no-figure"]) == 0
    md = folder / "leaderboard.md"
    md.write_text(md.read_text().replace("| 1 | `ground_truth` |", "| 1 | `my_method` |"))
    assert leaderboard.main(["--check", str(folder)]) == 1
    assert "leaderboard.md differs" in capsys.readouterr().err


def test_every_number_moves_with_the_csvs(tmp_path):
    """Change table 2's five-prior values in a copy of the CSVs: its cell, its rank and the claims that read it change
    with them; the figure is drawn from the copy."""
    folder = _copy(tmp_path)
    before_md = leaderboard.leaderboard_md(leaderboard.gather(folder))
    before = {c.quote: v for c, v in claims.evaluate(folder)}
    claim = next(q for q in before if q.startswith("we proposed a new prior"))
    assert before[claim]["cpu"].status == claims.HOLDS

    def worse(r):
        if (r["column"], r["split"], r["metric"]) == ("priors5_freeze3", "val", "knn_mse_ratio"):
            r["value"] = str(float(r["value"]) + 10.0)
        return r

    _edit(folder / "table2-cpu.csv", worse)
    board = leaderboard.gather(folder)
    after_md = leaderboard.leaderboard_md(board)
    cells = _row(after_md, "`priors5_freeze3`")
    assert cells[4] == "12.5 ± 0.1 (5)" and cells != _row(before_md, "`priors5_freeze3`")
    after = {c.quote: v for c, v in claims.evaluate(folder)}
    assert after[claim]["cpu"].status == claims.NOT and "5p 12.5 ≮ 4p 2.80 (0/5 seeds)" in after[claim]["cpu"].numbers
    assert after[claim]["pretrained"] == before[claim]["pretrained"]  # the other profile's files are untouched
    # a table column dropped from a profile: its cells say "not run" and its claims cannot be checked there
    _edit(folder / "table2-pretrained.csv", lambda r: None if r["column"] == "priors4_freeze3" else r)
    after = {c.quote: v for c, v in claims.evaluate(folder)}
    assert after[claim]["pretrained"].status == claims.NOT_RUN
    assert after[claim]["pretrained"].numbers == "T2: no priors4_freeze3"
    assert _row(leaderboard.leaderboard_md(leaderboard.gather(folder)), "`priors4_freeze3`")[8] == "not run"
    out = leaderboard.figure(board, folder / "leaderboard.png")
    assert out.stat().st_size > 10_000


def test_ranks_labels_and_rl_rows(tmp_path):
    """Ties share their rank; the mean rank counts the cells a row has; labels come from the method registry; an RL
    column is the row of the table column it trained (the RL definitions' train:), one without is a row of its own."""
    folder = tmp_path / "r"
    folder.mkdir()
    with open(folder / "table2-cpu.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["column", "seed", "split", "metric", "value"])
        for col, values in (("ground_truth", (1.0, 1.0)), ("supervised", (2.0, 2.0)), ("priors5_freeze3", (3.0, 3.0)),
                            ("autoencoder", (3.0, 3.0))):
            for seed, v in enumerate(values):
                w.writerow([col, seed, "val", "knn_mse_ratio", v])
                w.writerow([col, seed, "job", "wall_time_s", 10.0 * (seed + 1)])
    with open(folder / "table3-cpu.csv", "w", newline="") as f:  # no wall times here: unknown
        w = csv.writer(f)
        w.writerow(["column", "seed", "split", "metric", "value"])
        w.writerows([["autoencoder", 0, "val", "knn_mse_ratio", 5.0], ["pixels", 0, "val", "knn_mse_ratio", 6.0]])
    with open(folder / "rl-table2.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["column", "seed", "split", "metric", "value"])
        w.writerows([["priors5", 0, "eval", "success_rate", 0.5], ["random", 0, "eval", "success_rate", 0.1],
                     ["priors5_pretrained", 0, "eval", "success_rate", 0.4]])
    board = leaderboard.gather(folder)
    rows = {r.key: r for r in board.rows}
    assert rows["priors5_freeze3"].ranks == {("cpu", 2): 3.5} and rows["autoencoder"].ranks[("cpu", 2)] == 3.5
    assert rows["autoencoder"].mean_rank == 2.25 and len(rows["autoencoder"].ranks) == 2
    assert rows["supervised"].labels and rows["ground_truth"].labels and not rows["priors5_freeze3"].labels
    assert rows["priors5_freeze3"].rl == {"cpu": {0: 0.5}, "pretrained": {0: 0.4}}
    assert rows["rl:random"].rl == {"cpu": {0: 0.1}} and not rows["rl:random"].ranks
    md = leaderboard.leaderboard_md(board)
    assert [r.key for r in board.rows][-1] == "rl:random"  # no table cell: last
    assert _row(md, "`autoencoder`")[2:4] == ["paper", "**3.00 ± 0.00 (2)**"]  # tie for the best without labels
    assert _row(md, "T2 cpu") == ["T2 cpu", "8", "8", "120 s", "15 s"]
    assert _row(md, "T3 cpu") == ["T3 cpu", "2", "0", "unknown", "unknown"]


def test_the_users_mistakes_are_one_line(tmp_path, capsys):
    folder = _copy(tmp_path)
    readme = folder / "README.md"
    readme.write_text(readme.read_text().replace(leaderboard.end("claims"), ""))
    assert leaderboard.main([str(folder), "--no-figure"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("python -m sweeps.leaderboard: error: ") and "README.md: no generated block 'claims'" in err
    assert "\n" not in err
    with open(folder / "rl-table2.csv", "a", newline="") as f:
        csv.writer(f).writerow(["mystery", 0, "eval", "success_rate", 0.5])
    with pytest.raises(CollectError, match=r"rl-table2\.csv: RL column mystery is in no RL definition"):
        leaderboard.gather(folder)
    (folder / "table1-cpu-more.csv").write_text("column,seed,split,metric,value\nvae,0,val,knn_mse_ratio,1\n")
    assert leaderboard.main([str(folder), "--no-figure"]) == 2  # vae is in table1-cpu-anchors.csv too
    assert "column vae is also in" in capsys.readouterr().err
    assert leaderboard.main([str(tmp_path / "nowhere")]) == 2
    assert claims.main([str(tmp_path / "nowhere")]) == 2
