"""What the committed ladders say: ``docs/results/ladders.md``, computed from the ladder CSVs alone.

    python -m sweeps.ladder_findings [docs/results]      # rewrites <folder>/ladders.md from <folder>/ladder-*.csv

Each ``ladder-<name>-<profile>.csv`` (``sweeps.collect_ladder``'s long format) is read with its definition
``sweeps/ladder_<name>.yaml``, whose ``roles`` name the columns the questions are about (``four``, ``five``,
``episode``: the prior columns; ``baselines``: the columns a prior column is compared with). Per ladder:

- the lowest level at which the four priors cluster by sequence (mean validation sequence-clustering ratio >
  :data:`CLUSTERED`), and whether the five priors stay ≤ :data:`REPAIRED` there;
- the verdict on each of the paper's claims the definition's ``claims`` names (:data:`CLAIMS`);
- for each prior column and each baseline, the level from which the prior column's mean validation KNN-MSE ÷ floor
  is above the baseline's at that level and every level after it ("falls behind");
- the clustering ratio's ceiling on each level, 1 / the ground truth's same-sequence fraction (``seq_cluster_gt``): a
  ratio there means every neighbour of every frame is from the frame's own sequence;
- every cell's mean and seed range, so each verdict's numbers are on the page.

No number is typed: the page is regenerated from the CSVs (a test compares the committed page with a fresh one).
"""

from __future__ import annotations

import re
import statistics
import sys
from pathlib import Path

import yaml

from srl.files import write_text
from sweeps.collect_ladder import cells, read_csv
from sweeps.common import SWEEPS

CLUSTERED = 2.0  # sequence-clustering ratio above which a representation clusters by sequence (issue 37)
REPAIRED = 1.3  # ... and at or below which the five priors count as repaired there
RL_DEFINITION = SWEEPS / "rl_ladders.yaml"  # RL under distraction: its points, columns and seeds
RL_CSV = "rl-ladders.csv"  # ... and its collected CSV (sweeps.collect_rl_ladder), beside the ladder CSVs


def definition(stem: str) -> tuple[dict, str]:
    """(ladder definition, profile) of a CSV stem ``ladder-<name>-<profile>``."""
    rest = stem.removeprefix("ladder-")
    name, _, profile = rest.rpartition("-")
    path = SWEEPS / f"ladder_{name}.yaml"
    if not path.is_file():
        raise ValueError(f"{stem}.csv: no ladder definition {path.name} (the file name is ladder-<name>-<profile>.csv)")
    d = yaml.safe_load(path.read_text())
    if "roles" not in d:
        raise ValueError(f"{path.name}: no `roles` (the columns the findings are about)")
    return d, profile


def _value(v) -> str:
    return "—" if v is None else f"{v:g}"


def means(c: dict, col: str) -> dict[int, float]:
    return {lv: statistics.fmean(v.values()) for lv, v in c.get(col, {}).items() if v}


def _cell(c: dict, col: str, lv: int) -> str:
    v = c.get(col, {}).get(lv)
    if not v:
        return "not run"
    vals = list(v.values())
    return f"{statistics.fmean(vals):.3g} [{min(vals):.3g}, {max(vals):.3g}] ({len(vals)} seeds)"


def first_clustered(cluster: dict, four: str) -> int | None:
    m = means(cluster, four)
    return next((lv for lv in sorted(m) if m[lv] > CLUSTERED), None)


def falls_behind(ratio: dict, col: str, baseline: str) -> int | None:
    """The lowest level from which ``col``'s mean ratio is above ``baseline``'s at every level both have."""
    a, b = means(ratio, col), means(ratio, baseline)
    levels = sorted(set(a) & set(b))
    for i, lv in enumerate(levels):
        if all(a[x] > b[x] for x in levels[i:]):
            return lv
    return None


CLAIMS = {  # the paper's robustness claims a ladder can test (its definition's `claims`), in the paper's words
    "break": "static distractors break the four priors (the paper: \"this does not equally generalize to the case "
             "where distractors are static but their position changes from one recorded sequence to another\")",
    "repair": "the reference point repairs it (the paper: the fifth prior helps \"avoiding the 'one cluster per "
              "data sequence' problem\")",
    "motion": "still distractors cause the per-sequence clustering and moving ones do not (the paper's explanation: "
              "\"the distractors are mostly static and are more difficult to filter out than the distractors of the "
              "previous dataset that were moving randomly and were therefore easier to identify as not related to "
              "the task\")",
}


def motion_verdict(cluster: dict, four: str, shown: list[int]) -> str:
    """The ``motion`` claim on a ladder whose lowest level has still distractors and whose levels move them more and
    more: the four priors cluster at the lowest level, and do not from some level on (to the highest)."""
    m4 = means(cluster, four)
    have = [lv for lv in shown if lv in m4]
    if len(have) < 2:
        return "not tested: fewer than two levels"
    still, top = have[0], have[-1]
    if m4[still] <= CLUSTERED:
        return f"**does not hold**: with still distractors (L{still}) the four priors do not cluster: " \
               f"{_cell(cluster, four, still)}"
    calm = next((lv for i, lv in enumerate(have) if all(m4[x] <= CLUSTERED for x in have[i:])), None)
    if calm is None:
        return f"**does not hold**: the four priors cluster with moving distractors too (L{top}: " \
               f"{_cell(cluster, four, top)})"
    return (f"**holds**: with still distractors (L{still}) the four priors cluster by sequence "
            f"({_cell(cluster, four, still)}); from L{calm} on, moving ones, they do not (L{calm} "
            f"{_cell(cluster, four, calm)}" + (f"; L{top} {_cell(cluster, four, top)}" if top != calm else "") + ")")


def claim_lines(d: dict, cluster: dict, shown: list[int]) -> list[str]:
    """The verdict on each claim of the definition's ``claims``: holds / does not hold / holds up to level L."""
    return [f"- Claim: {CLAIMS[claim]}: {verdict}." for claim, verdict in claim_verdicts(d, cluster, shown)]


def short(verdict: str) -> str:
    """A verdict's deciding words: its bold part ("holds from L2", "does not hold"), else its first clause."""
    m = re.search(r"\*\*(.+?)\*\*", verdict)
    return m.group(1) if m else verdict.split(":")[0]


def claim_verdicts(d: dict, cluster: dict, shown: list[int]) -> list[tuple[str, str]]:
    """(claim, verdict) for each claim of the definition's ``claims``."""
    four, five = d["roles"].get("four"), d["roles"].get("five")
    m4, m5 = means(cluster, four), means(cluster, five)
    clustered = [lv for lv in shown if lv in m4 and m4[lv] > CLUSTERED]
    out = []
    for claim in d.get("claims", []):
        if claim == "break":
            if not clustered:
                verdict = "**does not hold** on these levels: the four priors never cluster by sequence"
            elif all(lv in clustered for lv in shown[shown.index(clustered[0]):]):
                verdict = (f"**holds from L{clustered[0]}** (the four priors cluster by sequence there and at every "
                           f"higher level: {_cell(cluster, four, clustered[0])}; below it "
                           + ("none" if shown.index(clustered[0]) == 0 else
                              _cell(cluster, four, shown[shown.index(clustered[0]) - 1])) + ")")
            else:
                verdict = f"**partly**: the four priors cluster at {', '.join(f'L{x}' for x in clustered)} only"
        elif claim == "repair":
            if not clustered:
                verdict = "not tested: the four priors cluster at no level"
            else:
                ok = [lv for lv in clustered if lv in m5 and m5[lv] <= REPAIRED]
                if ok == clustered:
                    verdict = "**holds** at every level where the four priors cluster"
                elif not ok:
                    verdict = ("**does not hold**: five priors " + "; ".join(
                        f"L{lv} {_cell(cluster, five, lv)}" for lv in clustered) + f" (> {REPAIRED})")
                else:
                    verdict = f"**holds up to L{max(ok)}** (" + "; ".join(
                        f"L{lv} {_cell(cluster, five, lv)}" for lv in clustered) + ")"
        elif claim == "motion":
            verdict = motion_verdict(cluster, four, shown)
        else:
            raise ValueError(f"{d['name']}: unknown claim {claim!r} (known: {', '.join(CLAIMS)})")
        out.append((claim, verdict))
    return out


def heading(d: dict, profile: str) -> str:
    return f"{d['name']}, profile {profile}: {d['knob']}"


def anchor(text: str) -> str:
    """The markdown anchor of a heading of plain text: lower case, letters, digits, ``_``, spaces and hyphens kept,
    spaces to hyphens (GitHub's rule for such text)."""
    return "".join(ch for ch in text.lower() if ch.isalnum() or ch in "_ -").replace(" ", "-")


def ladder_section(path: Path) -> list[str]:
    rows = read_csv(path)
    d, profile = definition(path.stem)
    roles = d["roles"]
    ratio, cluster = cells(rows, "knn_mse_ratio"), cells(rows, "seq_cluster_ratio")
    levels = sorted({(r["level"], r["knob_value"]) for r in rows})
    seeds = sorted({r["seed"] for r in rows})
    shown = [lv for lv, _ in levels]
    lines = [f"## {heading(d, profile)}", "",
             f"Preset `{d['dataset']}`; levels {', '.join(f'L{lv} = {_value(v)}' for lv, v in levels)}; seeds "
             f"{', '.join(map(str, seeds))}; data: [{path.name}]({path.name}), figure "
             f"[{path.stem}.png]({path.stem}.png).", ""]
    reused = sorted({(r["level"], r["source"]) for r in rows if r["source"] != "run"})
    if reused:
        lines += ["Rows of the committed tables stand in for a level whose frames are that table's (checked): "
                  + "; ".join(f"L{lv} from {src}" for lv, src in reused) + ".", ""]
    gt_fraction = cells(rows, "seq_cluster_gt")
    ceilings = sorted({round(1 / v, 2) for per_level in gt_fraction.values() for per_seed in per_level.values()
                       for v in per_seed.values() if v > 0})
    if ceilings:
        lines += ["The clustering ratio cannot exceed 1 / the ground truth's same-sequence fraction of neighbours: "
                  f"{ceilings[0] if len(ceilings) == 1 else f'{ceilings[0]}–{ceilings[-1]}'} "
                  "on this ladder's validation frames; a value there means every neighbour of every frame is from its "
                  "own sequence.", ""]
    four, five = roles.get("four"), roles.get("five")
    if four in cluster:
        lv = first_clustered(cluster, four)
        if lv is None:
            lines.append(f"- **Four priors never cluster by sequence** on this ladder (mean clustering ratio ≤ "
                         f"{CLUSTERED} at every level: " + "; ".join(f"L{x} {_cell(cluster, four, x)}" for x in shown)
                         + ").")
        else:
            below = _cell(cluster, four, shown[shown.index(lv) - 1]) if shown.index(lv) else "none"
            lines.append(f"- **Four priors cluster by sequence from L{lv}** (clustering ratio "
                         f"{_cell(cluster, four, lv)} > {CLUSTERED}; the level below: {below}).")
            if five in cluster:
                m5 = means(cluster, five).get(lv)
                verdict = "stay" if m5 is not None and m5 <= REPAIRED else "do not stay"
                lines.append(f"  Five priors {verdict} ≤ {REPAIRED} there: {_cell(cluster, five, lv)}.")
    lines += claim_lines(d, cluster, shown)
    if four in cluster and len(shown) > 1:
        lo, hi = shown[0], shown[-1]
        lines.append(f"- Four priors' clustering at the lowest level L{lo}: {_cell(cluster, four, lo)}; at the highest "
                     f"L{hi}: {_cell(cluster, four, hi)}.")
    for col in [roles.get("four"), roles.get("five"), roles.get("episode")]:
        if col not in ratio:
            continue
        for base in roles.get("baselines", []):
            if base not in ratio:
                continue
            lv = falls_behind(ratio, col, base)
            if lv is None:
                lines.append(f"- {col} is not behind {base} (val KNN-MSE ÷ floor) from any level on.")
            else:
                lines.append(f"- {col} falls behind {base} (val KNN-MSE ÷ floor) from L{lv} on ({col} "
                             f"{_cell(ratio, col, lv)} against {base} {_cell(ratio, base, lv)}).")
    lines += ["", "| column | metric | " + " | ".join(f"L{lv}" for lv in shown) + " |",
              "|---|---|" + "---|" * len(shown)]
    order = [c["column"] if isinstance(c, dict) else c for c in d["columns"]]
    for col in sorted(set(ratio) | set(cluster), key=lambda c: order.index(c) if c in order else len(order)):
        lines.append(f"| {col} | KNN-MSE ÷ floor | " + " | ".join(_cell(ratio, col, x) for x in shown) + " |")
        lines.append(f"| {col} | clustering | " + " | ".join(_cell(cluster, col, x) for x in shown) + " |")
    return lines + [""]


def expected_columns(d: dict, profile: str) -> list[str]:
    """The columns reported under ``profile``: the definition's ``report_columns`` for it, else all its columns."""
    return list((d.get("report_columns") or {}).get(profile) or [c["column"] for c in d["columns"]])


def coverage(rows: list[dict], d: dict, profile: str) -> tuple[int, list[tuple[str, int, int]]]:
    """(cells expected, the (column, level, seed) cells without a validation KNN-MSE ratio) of a ladder CSV."""
    ratio = cells(rows, "knn_mse_ratio")
    want = [(c, lv["level"], int(s)) for c in expected_columns(d, profile) for lv in d["levels"] for s in d["seeds"]]
    return len(want), [w for w in want if w[2] not in ratio.get(w[0], {}).get(w[1], {})]


def _missing_cells(d: dict, missing: list[tuple[str, str, int]]) -> str:
    """The RL cells not run, per point: ``point k of n``."""
    n = len(d["columns"]) * len(d["seeds"])
    counts = {p["point"]: sum(q == p["point"] for q, _, _ in missing) for p in d["points"]}
    return ", ".join(f"{p} {k} of {n}" for p, k in counts.items() if k)


def rl_glance(folder: Path) -> list[str]:
    """The RL part's line: cells run of the RL ladder's definition, and KNN-MSE's rank correlation with success."""
    from sweeps.collect_rl_ladder import correlation  # lazy: the RL collector, only for this line
    from sweeps.collect_rl_ladder import read_csv as read_rl

    d = yaml.safe_load(RL_DEFINITION.read_text())
    want = [(p["point"], c["column"], int(s)) for p in d["points"] for c in d["columns"] for s in d["seeds"]]
    path = Path(folder) / RL_CSV
    if not path.is_file():
        return [f"- RL under distraction ({RL_DEFINITION.name}): not run yet, 0 of {len(want)} (point, column, seed) "
                "cells."]
    rows = read_rl(path)
    have = {(r["point"], r["column"], r["seed"]) for r in rows if r["metric"] == "success_rate"}
    rho, used = correlation(rows, "success_rate")
    missing = sorted(set(want) - have)
    return [f"- RL under distraction ({RL_DEFINITION.name}, [{RL_CSV}]({RL_CSV}), [{path.stem}.md]({path.stem}.md)): "
            f"{len(set(want) & have)} of {len(want)} (point, column, seed) cells"
            + (f" (missing: {_missing_cells(d, missing)})" if missing else "")
            + f"; Spearman's rho of mean KNN-MSE ÷ floor with mean success over {len(used)} (column, point) cells "
            + (f"{rho:+.2f} (a good predictor is negative)." if rho == rho else
               "undefined (fewer than three cells, or a side constant).")]


def glance(paths: list[Path], folder: Path) -> list[str]:
    """The issue's goals at a glance: each ladder's cells and claims' verdicts, and the RL part."""
    lines = ["## At a glance", "",
             "| ladder | profile | cells (column × level × seed) | four priors cluster from | five priors there | "
             "claims |", "|---|---|---|---|---|---|"]
    for path in paths:
        rows = read_csv(path)
        d, profile = definition(path.stem)
        cluster = cells(rows, "seq_cluster_ratio")
        shown = sorted({r["level"] for r in rows})
        n, missing = coverage(rows, d, profile)
        four, five = d["roles"].get("four"), d["roles"].get("five")
        lv = first_clustered(cluster, four) if four in cluster else None
        there = _cell(cluster, five, lv) if lv is not None and five in cluster else "—"
        claims = "; ".join(f"{claim}: {short(v)}" for claim, v in claim_verdicts(d, cluster, shown))
        cov = f"{n - len(missing)} of {n}" + (" (complete)" if not missing else
                                              f" (missing {', '.join(sorted({c for c, _, _ in missing}))})")
        lines.append(f"| [{d['name']}](#{anchor(heading(d, profile))}) | {profile} | {cov} | "
                     f"{'never' if lv is None else f'L{lv}'} | {there} | {claims or '—'} |")
    return lines + [""] + rl_glance(folder) + [""]


def findings_page(folder: Path) -> str:
    paths = sorted(Path(folder).glob("ladder-*.csv"))
    lines = ["# Robustness as curves: the severity ladders", "",
             "Generated by `python -m sweeps.ladder_findings docs/results` from the ladder CSVs beside this page "
             "(do not edit by hand). Validation split; cells are the mean over seeds [lowest, highest]. A "
             f"representation clusters by sequence when its clustering ratio is above {CLUSTERED}; the five priors "
             f"repair it when theirs is ≤ {REPAIRED} at that level. How the ladders are made and run: "
             "[the ladders' protocol](ladders-protocol.md).", ""]
    if not paths:
        lines.append("No ladder has been collected yet.")
    else:
        lines += glance(paths, Path(folder))
    for p in paths:
        lines += ladder_section(p)
    return "\n".join(lines).rstrip() + "\n"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    folder = Path(argv[0]) if argv else Path(__file__).resolve().parent.parent / "docs" / "results"
    try:
        text = findings_page(folder)
    except (ValueError, OSError) as e:
        print(f"sweeps.ladder_findings: error: {e}", file=sys.stderr)
        return 2
    write_text(folder / "ladders.md", text)
    print(folder / "ladders.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
