"""``python -m sweeps.run status sweep_dir=DIR``: each job's state and an estimate of the time left.

Reads files only (``sweep.json``, each job folder's ``.hydra/overrides.yaml``, ``metrics.json`` or ``rl.json``,
``job.pid``) and ``/proc`` (is a job's process alive): no torch, Hydra or matplotlib, so it answers at once on
a folder of any size. The same estimate follows each ``[sweep] k/N finished`` line of a running sweep."""

from __future__ import annotations

import json
import math
from pathlib import Path

from sweeps.folders import dataset_checksum, expected_jobs, job_key, job_state, record_checksum, rl_job_dirs

STATES = ("done", "running", "interrupted", "failed", "not started")


def _table_jobs(sweep_dir: Path, manifest: dict) -> list[dict]:
    """One row per expected (column, seed) of a table sweep, from its job folders (the best folder when a
    (column, seed) has several: done, then running, then the newest)."""
    folders: dict = {}
    for ov in sweep_dir.glob("*/.hydra/overrides.yaml"):
        d = ov.parent.parent
        folders.setdefault(job_key(d), []).append(d)
    rank = {"done": 4, "running": 3, "interrupted": 2, "failed": 1}
    rows = []
    keys = expected_jobs(manifest) if manifest else sorted(k for k in folders if None not in k)
    for k in [*keys, *sorted((k for k in folders if k not in keys and None not in k), key=str)]:
        best = None
        for d in folders.get(k, []):
            st = job_state(d)
            cand = (rank[st["state"]], d.stat().st_mtime)
            if best is None or cand > best[0]:
                best = (cand, d, st)
        row = {"column": k[0], "seed": k[1], "dir": None, "state": "not started", "reason": None,
               "wall_time_s": None, "elapsed_s": None, "checkpoint": False, "pid": None}
        if best:
            row.update(best[2], dir=str(best[1]))
        rows.append(row)
    return rows


def _rl_jobs(sweep_dir: Path, manifest: dict) -> list[dict]:
    """One row per expected job of an RL sweep, then one per job folder of other seeds or columns that earlier
    runs into the same folder left (as a table sweep's status lists them)."""
    there = rl_job_dirs(sweep_dir)
    entries = [(e["column"], e["seed"], Path(e["dir"])) for e in manifest.get("expected", [])]
    known = {(c, s) for c, s, _ in entries}
    entries += [(c, s, d) for (c, s), d in sorted(there.items(), key=lambda x: (x[0][1], int(x[1].name.split('_')[0])))
                if (c, s) not in known]
    rows = []
    for column, seed, d in entries:
        row = {"column": column, "seed": seed, "dir": str(d), "state": "not started", "reason": None,
               "wall_time_s": None, "elapsed_s": None, "checkpoint": False, "pid": None}
        if d.is_dir() and any(d.iterdir()):
            row.update(job_state(d, "rl.json"))
        rows.append(row)
    return rows


def sweep_jobs(sweep_dir: str | Path) -> tuple[dict, list[dict]]:
    """(manifest, one row per expected job: column, seed, dir, state, reason, wall_time_s, elapsed_s, ...)."""
    sweep_dir = Path(sweep_dir)
    try:
        manifest = json.loads((sweep_dir / "sweep.json").read_text())
    except OSError:
        manifest = {}
    rows = _rl_jobs(sweep_dir, manifest) if manifest.get("kind") == "rl" else _table_jobs(sweep_dir, manifest)
    return manifest, rows


def column_times(rows: list[dict]) -> tuple[dict, list[float]]:
    """({column: wall times of its done jobs}, every done job's wall time)."""
    by_col: dict = {}
    for r in rows:
        if r["state"] == "done" and isinstance(r["wall_time_s"], (int, float)):
            by_col.setdefault(r["column"], []).append(float(r["wall_time_s"]))
    return by_col, [t for times in by_col.values() for t in times]


def job_costs(rows: list[dict]) -> tuple[float, int, list[tuple[str, int, float]]]:
    """(job seconds of the done jobs, their number, [(column, done jobs, their seconds)] costliest first): where a
    sweep's time went. Job seconds add each job's own ``wall_time_s``: with 2 jobs at a time they are about twice
    the sweep's wall time."""
    by_col, overall = column_times(rows)
    items = sorted(((c, len(t), sum(t)) for c, t in by_col.items()), key=lambda x: (-x[2], x[0]))
    return sum(overall), len(overall), items


def costs_text(items: list[tuple[str, int, float]], total: float, top: int = 3) -> str:
    """``autoencoder 1800 s over 5 jobs (34 %), vae ...; the other 12 columns 1866 s (35 %)``: the ``top``
    costliest of ``items`` (labels, job counts, seconds; as :func:`job_costs` gives them) with their share of
    ``total``, then the rest together."""
    def share(s: float) -> str:
        return f"{100 * s / total:.0f} %" if total > 0 else "n/a"

    head = [f"{c} {s:.0f} s over {n} job{'s' if n != 1 else ''} ({share(s)})" for c, n, s in items[:top]]
    rest = items[top:]
    if rest:
        s = sum(x[2] for x in rest)
        head.append(f"the other {len(rest)} column{'s' if len(rest) != 1 else ''} {s:.0f} s ({share(s)})")
    return ", ".join(head)


def costs_line(rows: list[dict]) -> str | None:
    """``[status] job time: ...`` (see :func:`job_costs`, :func:`costs_text`); None when no job is done."""
    total, n, items = job_costs(rows)
    if not n:
        return None
    return (f"[status] job time: {total:.0f} s over {n} done job{'s' if n != 1 else ''}; "
            f"costliest: {costs_text(items, total)}")


def job_left(row: dict, by_col: dict, overall: list[float]) -> float | None:
    """Seconds one job has left: the mean wall time of the done jobs of its column (a job not started yet, of a
    column with none done: the mean of all done jobs), less what a running job has run (at least 0). None for a
    running job of a column with no done job (its elapsed time says nothing of its cost: a 15-minute autoencoder
    would show 0 s left) and when no job is done at all."""
    if row["state"] == "done":
        return 0.0
    times = by_col.get(row["column"])
    if row["state"] == "running":
        return max(0.0, sum(times) / len(times) - (row["elapsed_s"] or 0.0)) if times else None
    times = times or overall
    return sum(times) / len(times) if times else None


def running_left(row: dict, by_col: dict, overall: list[float], planned: dict | None = None) -> str:
    """A running job's time left in words: ``about 3 min left`` (its column's done jobs' mean, else ``planned``'s
    seconds for its column, less what it has run), ``past its column's mean (6 min)`` / ``past the plan's 4 min``
    once it has run longer than that (not "0 s left": how long it still runs is then unknown), or ``time left
    unknown``."""
    left = job_left(row, by_col, overall)
    times = by_col.get(row["column"])
    expected, whose = (sum(times) / len(times), "its column's mean") if times else (
        (planned or {}).get(row["column"]), "the plan's")
    if left is None and expected is not None:
        left = max(0.0, expected - (row["elapsed_s"] or 0.0))
    if left is None:
        return "time left unknown"
    if expected is not None and (row["elapsed_s"] or 0.0) > expected:
        return f"past {whose} ({fmt_duration(expected)})" if times else f"past {whose} {fmt_duration(expected)}"
    return f"about {fmt_duration(left)} left"


def estimate(rows: list[dict], parallel: int) -> tuple[float | None, str, bool]:
    """(seconds left, how they were estimated, whether the estimate is partial): the sum of :func:`job_left` over
    the jobs to go, ``parallel`` jobs at a time. A running job of a column with no done job has no estimate: the
    seconds are then those of the others (partial, and the text names the columns), or None when no job has one."""
    todo = [r for r in rows if r["state"] != "done"]
    if not todo:
        return 0.0, "nothing left", False
    by_col, overall = column_times(rows)
    if not overall:
        return None, "no job done yet", False
    lefts = [(r, job_left(r, by_col, overall)) for r in todo]
    unknown = [r for r, t in lefts if t is None]
    left = sum(t for _, t in lefts if t is not None)
    parallel = max(1, min(parallel, len(todo)))
    plural = "s" if len(todo) > 1 else ""
    how = (f"{len(todo)} job{plural} to go, {parallel} at a time; {sum(overall) / len(overall):.0f} s a job on "
           f"average over {len(overall)} done")
    if unknown:
        cols = list(dict.fromkeys(r["column"] for r in unknown))
        what = f"{len(unknown)} running job{'s' if len(unknown) > 1 else ''}"
        how += f"; not counting {what} of a column with no job done yet ({', '.join(cols)}): time left unknown"
        if len(unknown) == len(todo):
            return None, how, True
    return left / parallel, how, bool(unknown)


def fmt_duration(seconds: float | None) -> str:
    if seconds is None or not math.isfinite(seconds):
        return "unknown"
    seconds = round(seconds)
    if seconds < 90:
        return f"{seconds} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def parallelism(manifest: dict) -> int:
    """Jobs at a time of a sweep (its manifest's ``jobs``; 1 when unknown)."""
    try:
        return max(1, int(manifest.get("jobs") or 1))
    except (TypeError, ValueError):
        return 1


def eta_line(sweep_dir: str | Path) -> str:
    """``about 3 min left (5 jobs to go, 2 at a time; 40 s a job on average over 4 done)``; ``about 3 min left,
    partial (...)`` when a running job's time left is unknown (see :func:`estimate`)."""
    manifest, rows = sweep_jobs(sweep_dir)
    left, how, partial = estimate(rows, parallelism(manifest))
    return f"{_left_text(left, partial)} ({how})"


def _left_text(left: float | None, partial: bool) -> str:
    """``about 3 min left``, ``about 3 min left, partial`` (some job's time left is unknown) or ``time left
    unknown``."""
    if left is None:
        return "time left unknown"
    return f"about {fmt_duration(left)} left{', partial' if partial else ''}"


def data_line(manifest: dict, rows: list[dict]) -> str:
    """The data the done jobs were made on (their records' checksums) beside the dataset on disk now."""
    now = dataset_checksum(manifest.get("dataset_dir")) if manifest.get("dataset_dir") else None
    made: dict = {}
    for r in rows:
        if r["state"] == "done" and r["dir"]:
            made.setdefault(record_checksum(r["dir"]), []).append(r)
    unknown = len(made.pop(None, []))
    parts = []
    for checksum, done in made.items():
        mark = "" if now is None else (" = the dataset on disk" if checksum == now else " (NOT the dataset on disk)")
        parts.append(f"{len(done)} done on {checksum[:12]}…{mark}")
    if unknown:
        parts.append(f"{unknown} done with no recorded checksum (unknown)")
    disk = f"; the dataset on disk: {now[:12]}…" if now and not made else ""
    flag = " — jobs made on different data" if len(made) > 1 else ""
    return f"[status] data: {', '.join(parts) or 'no job done yet'}{disk}{flag}"


def status_lines(sweep_dir: str | Path, planned: dict | None = None) -> list[str]:
    """``status``'s lines of a sweep folder. ``planned`` ({column: seconds a job}, a benchmark part's plan): a running
    job of a column with no done job is given that time less what it has run, not "time left unknown"."""
    manifest, rows = sweep_jobs(sweep_dir)
    counts = {s: sum(r["state"] == s for r in rows) for s in STATES}
    title = manifest.get("name") or Path(sweep_dir).name
    what = (f"env {manifest.get('env')}" if manifest.get("kind") == "rl" else
            f"{manifest.get('dataset', '?')}, profile {manifest.get('profile', '?')}")
    lines = [f"[status] {title} ({what}): {len(rows)} jobs: " + ", ".join(f"{counts[s]} {s}" for s in STATES)]
    if manifest.get("kind") != "rl":
        lines.append(data_line(manifest, rows))
    width = max([len(f"{r['column']} seed {r['seed']}") for r in rows] or [0])
    by_col, overall = column_times(rows)
    for r in rows:
        label = f"{r['column']} seed {r['seed']}".ljust(width)
        if r["state"] == "done":
            extra = f"{r['wall_time_s']:.0f} s" if isinstance(r["wall_time_s"], (int, float)) else ""
        elif r["state"] == "running":
            extra = f"for {fmt_duration(r['elapsed_s'])} (pid {r['pid']}), {running_left(r, by_col, overall, planned)}"
        elif r["state"] == "interrupted":
            extra = (f"{r['reason']}; " if r["reason"] else "") + (
                "resumes from checkpoints/last.ckpt" if r["checkpoint"] else "restarts (no checkpoint)")
        elif r["state"] == "failed":
            extra = str(r["reason"]).splitlines()[0] if r["reason"] else ""
        else:
            extra = ""
        where = f"  {Path(r['dir']).name}" if r["dir"] else ""
        lines.append(f"  {label}  {r['state']:<11} {extra}{where}".rstrip())
    costs = costs_line(rows)
    if costs:
        lines.append(costs)
    left, how, partial = estimate(rows, parallelism(manifest))
    lines.append(f"[status] {_left_text(left, partial)} ({how})")
    return lines
