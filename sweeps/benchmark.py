"""The benchmark: a column on every paper table (and the RL table), merged with the committed results, one command.

    python -m sweeps.run benchmark columns=<name>[,<name>...] [profile=cpu|pretrained] [seeds=0,1,2] [rl=true]
                                   [sweep_dir=DIR] [data_root=DIR] [jobs=N] [publish=true] [dry_run=true]
                                   [parts=table1,...,rl] [hydra overrides given to every job ...]
    python -m sweeps.run benchmark columns=all profile=cpu rl=true     # = make benchmark PROFILE=cpu
    python -m sweeps.run status sweep_dir=DIR                          # every part's jobs and the time left

A benchmark definition (``sweeps/benchmark.yaml``, ``kind: benchmark``) names the table definitions (``tables``:
names in ``sweeps/`` or paths relative to the yaml), the RL definition of each profile (``rl``), the folder of the
committed CSVs (``results``) and the documented job times (``times``: ``sweeps/benchmark_times.yaml``). A test points
one at tiny tables (``tests/fixtures/benchmark/``).

Each table is one table sweep of its own (``sweeps.run`` on a definition written to ``<sweep dir>/table<N>.yaml``,
folder ``<sweep dir>/table<N>``: resumable, locked and checked like any table sweep), run in a subprocess, one after
the other (SIGTERM / SIGINT are forwarded to the running one, which stops its jobs; the same command resumes);
``rl=true`` adds the RL table (``<sweep dir>/rl``, ``sweeps.rl_run`` on the profile's RL definition restricted to the
asked columns, each an ``obs: learned`` column trained as the table column of the same name; its encoders are the
runs of the representations' table part of this benchmark: ``reuse=<sweep dir>/table2``). ``columns=all``: every
column of every table definition (the paper's and the anchors') and every column of the RL definition.

**The floor.** Every job computes its KNN-MSE ratio against the floor of its own frames (``srl.metrics.scores``:
the ground truth's KNN-MSE on the same split), so a new column's cells need no floor row to be numbers. Whether they
are comparable with the committed rows is another matter: those rows record no data checksum (the long CSVs have no
place for one; the new jobs' ``metrics.json`` record ``config.data_checksum``), so the same data cannot be shown by
the checksums. The table's floor column (``floor: true``, the ground truth: seconds a job) therefore runs beside the
new columns on every table, and its KNN-MSE (which depends only on the frames' true states and the seed's split) is
compared, seed by seed and split by split, with the committed floor's. Equal (relative difference at most
:data:`FLOOR_TOLERANCE`): the new rows are marked ``new`` (same states and split as the committed rows; the images
themselves are not compared). Different, or a table with no committed floor: ``new, other data`` (treat them as run
on another machine or data), and the leaderboard's note names the checksum. The floor's own rows join the merged
table only where the committed results have no floor of that table (a table the committed folder lacks).

**The estimate** printed before the start (and kept in ``benchmark.json``): per job to run, the mean of the
committed ``wall_time_s`` rows of that (profile, table, column), else the documented time of that column
(``benchmark_times.yaml``: the pages' hand-measured times), else the table's mean job by the same sources (a column
with no time of its own: the line says so), else unknown; summed and divided by the jobs at a time (2 by default).
Done jobs of a resumed part count 0; the plan keeps each part's seconds a job per column (``job_s``). ``status``
gives each part's time left (its jobs to go at their column's done jobs' mean, else at ``job_s``; the planned
estimate for a part with none done yet), their sum, and where the done jobs' time went (the costliest columns).

**Pieces.** ``parts=`` runs only the named parts (``table1`` ... ``table4``, ``rl``) this time; the plan, the estimate
and ``status`` stay the whole benchmark's. Every run of the command (complete, stopped or a ``parts=`` piece) adds an
entry to ``benchmark.json``'s ``pieces`` (start, end, wall seconds, parts run, exit status, host, machine: CPU,
cores, native bf16): the benchmark's measured wall time is their sum, which ``status`` prints. While it runs, the
piece is also ``<sweep dir>/piece.json``, rewritten every minute (``sweeps.wallclock``): a run killed without a
word (kill -9, the end of a session) is counted by the next run of the command to its last beat, ``"rc":
"killed"``. A piece that ran on another machine (a new machine starts bare) is a part of its own: a part's wall time
is its piece's. ``parts=rl`` without its table part, on a folder that lacks the RL table's encoders (a new machine),
trains them first with that table part's sweep (its ``train`` columns x the RL seeds, into its folder; the estimate
says so): the RL part needs no earlier piece on the same machine.

**The merge** (the committed CSVs are not touched): each new column's rows go to ``<sweep dir>/table<N>-<profile>-
<column>.csv`` (long format; RL: ``rl-table2-<column>.csv``), and ``<sweep dir>/leaderboard/`` gets copies of the
committed CSVs (without the rows of the columns this benchmark ran again), the new files, ``new-rows.json`` (the marks,
the new RL columns' table columns, the notes; with those of rows published before, the committed folder's own
``new-rows.json``) and the pages of ``sweeps.leaderboard`` (``leaderboard.md``, ``leaderboard.png``, ``claims.md``):
``python -m sweeps.leaderboard <sweep dir>/leaderboard`` regenerates them. ``publish=true`` also copies the new CSVs
and that ``new-rows.json`` into the committed folder (refused when a CSV is there already) and regenerates its pages:
the published rows stay marked (*new*, *other data*), and an RL column that no RL definition names keeps its row.
After the merge, ``sweeps.reproduce`` writes ``<sweep dir>/reproduce.md``: each column run beside its committed rows.
"""

from __future__ import annotations

import json
import math
import shlex
import shutil
import statistics
from datetime import datetime
from pathlib import Path

import yaml

from srl.files import write_json, write_text
from srl.machine import describe, machine
from sweeps.committed import rl_sources
from sweeps.common import (
    ROOT,
    SWEEPS,
    SweepError,
    column_file,
    floor_column,
    int_list,
    record_stop,
    run_part,
    split_options,
    user_errors,
)
from sweeps.folders import CollectError
from sweeps.lock import SweepLock
from sweeps.rows import FIELDS, JOB_SPLIT, WALL_TIME, read_rows
from sweeps.rows import pieces as csv_pieces
from sweeps.status import column_times, costs_text, fmt_duration, job_costs, parallelism, sweep_jobs
from sweeps.status import estimate as status_estimate
from sweeps.status import status_lines as part_status
from sweeps.wallclock import PIECE, PieceClock, adopt, live_line
from sweeps.wallclock import machines as piece_machines

PART_OPTIONS = ("profile", "jobs", "threads", "launcher", "runner", "data_root", "rerun")
OPTIONS = (*PART_OPTIONS, "columns", "seeds", "rl", "sweep_dir", "dry_run", "publish", "results", "parts")
MANIFEST = "benchmark.json"
BOARD = "leaderboard"
FLOOR_TOLERANCE = 1e-6
DEFAULT_PROFILE = "cpu"
RL_STEM = "rl-table2"  # the committed RL table's files (sweeps.rows.rl_files)


def _true(opts: dict, key: str) -> bool:
    return str(opts.get(key, "false")).lower() in ("1", "true", "yes")


def resolve(name: str, base: Path) -> Path:
    """A definition named in a benchmark yaml: a path (relative to ``base``, the yaml's folder) or a name in
    ``sweeps/``."""
    for cand in (Path(name), base / name, SWEEPS / f"{name}.yaml"):
        if cand.suffix in (".yaml", ".yml") and cand.is_file():
            return cand.resolve()
    raise SweepError(f"no sweep definition {name!r} (a name in sweeps/ or a .yaml path relative to {base})")


def load_benchmark(path: Path) -> dict:
    """The benchmark definition at ``path`` with its table and RL definitions loaded (one-line SweepError)."""
    path = Path(path).resolve()
    d = yaml.safe_load(path.read_text()) or {}
    for key in ("tables", "results"):
        if key not in d:
            raise SweepError(f"{path}: missing key {key!r}")
    d.setdefault("name", path.stem)
    d["path"] = str(path)
    base = path.parent
    d["tables"] = [_load_table(resolve(t, base)) for t in d["tables"]]
    d["rl"] = {p: resolve(n, base) for p, n in (d.get("rl") or {}).items()}
    d["results"] = (base / d["results"]).resolve()
    d["times"] = (base / d["times"]).resolve() if d.get("times") else None
    return d


def _load_table(path: Path) -> dict:
    t = yaml.safe_load(path.read_text()) or {}
    for key in ("dataset", "columns", "seeds", "profiles", "table"):
        if t.get(key) is None:
            raise SweepError(f"{path}: missing key {key!r} (a benchmark's table needs its number, `table:`)")
    t.setdefault("name", path.stem)
    t["columns"] = [c if isinstance(c, dict) else {"column": c, "paper": None} for c in t["columns"]]
    t["path"] = str(path)
    return t


# ------------------------------------------------------------------------------------------ times
def committed_times(results: Path, stem: str) -> dict[str, list[float]]:
    """{column: the wall_time_s rows of its jobs} of the committed ``<stem>.csv`` and its pieces."""
    out: dict = {}
    for f in [results / f"{stem}.csv", *sorted(results.glob(f"{stem}-*.csv"))]:
        if f.is_file():
            for r in read_rows(f, named=""):
                if r["split"] == JOB_SPLIT and r["metric"] == WALL_TIME and math.isfinite(r["value"]):
                    out.setdefault(r["column"], []).append(r["value"])
    return out


def _jobs_of(path: Path) -> int:
    """The (column, seed) pairs of a committed long CSV (the jobs of the sweep it was collected from)."""
    return len({(r["column"], r["seed"]) for r in read_rows(path, named="")}) if path.is_file() else 0


def _columns_of(path: Path) -> set[str]:
    return {r["column"] for r in read_rows(path, named="")} if path.is_file() else set()


def documented_times(times: Path | None, results: Path, profile: str, table: int | None) -> tuple[dict, float | None]:
    """({column: documented seconds a job}, the documented mean job of the table or None), from
    ``benchmark_times.yaml``; ``table=None``: the RL table's. A column of a documented table sweep's file with no
    time of its own is documented at that sweep's mean job (more specific than a mean over the table's other
    columns)."""
    if times is None or not times.is_file():
        return {}, None
    doc = yaml.safe_load(times.read_text()) or {}
    per, mean = {}, None
    for e in doc.get("columns" if table is not None else "rl", []):
        if e.get("profile") == profile and e.get("table") == table and e.get("columns"):
            for c in e["columns"]:
                per[c] = statistics.fmean(e["job_s"])
    if table is not None:
        for e in doc.get("tables", []):
            if e.get("profile") == profile and e.get("table") == table:
                jobs = _jobs_of(results / e["file"])
                mean = e["sweep_s"] * e.get("parallel", 1) / jobs if jobs else None
                if mean is not None:  # the sweep's own columns: its mean job, before any table-wide mean
                    for c in _columns_of(results / e["file"]):
                        per.setdefault(c, mean)
    else:
        for e in doc.get("rl", []):
            if e.get("profile") == profile and e.get("sweep_s"):
                mean = e["sweep_s"] * e.get("parallel", 1) / e["jobs"]
    return per, mean


def documented_machines(times: Path | None, profile: str) -> list[str]:
    """The machines the documented times of ``profile`` were measured on (``benchmark_times.yaml``'s ``machines``,
    by the pages its entries cite), in the file's order."""
    if times is None or not times.is_file():
        return []
    doc = yaml.safe_load(times.read_text()) or {}
    pages = {e["page"] for key in ("tables", "columns", "rl") for e in doc.get(key, []) if e.get("profile") == profile}
    return list(dict.fromkeys(m["said"] for m in doc.get("machines", []) if m["page"] in pages))


def job_seconds(column: str, measured: dict, documented: dict, doc_mean: float | None) -> tuple[float | None, str]:
    """(seconds one job of ``column`` takes, where that came from)."""
    if measured.get(column):
        return statistics.fmean(measured[column]), "wall_time_s rows"
    if column in documented:
        return documented[column], "documented"
    every = [t for ts in measured.values() for t in ts]
    if every:
        return statistics.fmean(every), "the table's mean job (wall_time_s rows)"
    if doc_mean is not None:
        return doc_mean, "the table's mean job (documented sweep time)"
    return None, "unknown"


# ------------------------------------------------------------------------------------------ the plan
def rl_column(column: str, profile: str) -> str:
    """The RL table's name of a new column's RL row: the column's own under the default profile, else
    ``<column>_<profile>`` (as the committed ``priors5_pretrained``)."""
    return column if profile == DEFAULT_PROFILE else f"{column}_{profile}"


def _done_jobs(folder: Path) -> set:
    if not (folder / "sweep.json").is_file():
        return set()
    _manifest, rows = sweep_jobs(folder)
    return {(r["column"], r["seed"]) for r in rows if r["state"] == "done"}


def plan(d: dict, opts: dict, extra: list[str], root: Path) -> dict:
    """What the benchmark runs: one part per table (and the RL table), each with its columns, seeds, command and
    estimate. Refuses (SweepError) an unknown column, a profile a table lacks, rl=true without an RL definition."""
    profile = opts.get("profile", DEFAULT_PROFILE)
    if not opts.get("columns"):
        raise SweepError("benchmark needs columns=<name>[,<name>...] (a conf/experiment/cols/<name>.yaml) or "
                         "columns=all (every committed column)")
    every = opts["columns"] == "all"
    asked = [] if every else list(dict.fromkeys(opts["columns"].split(",")))
    for c in asked:
        if column_file(c, extra) is None:
            raise SweepError(f"columns={opts['columns']}: {c!r} has no conf/experiment/cols/{c}.yaml")
    seeds = int_list("seeds", opts["seeds"]) if opts.get("seeds") else None
    jobs = table_jobs(opts, profile)
    passed = [f"{k}={opts[k]}" for k in PART_OPTIONS if k in opts]
    results = Path(opts.get("results") or d["results"]).resolve()
    parts = []
    for t in d["tables"]:
        if profile not in t["profiles"]:
            raise SweepError(f"{t['path']}: no profile {profile!r} (has {', '.join(t['profiles'])})")
        floor = floor_column(t["columns"])
        stem = f"table{t['table']}-{profile}"
        names = committed_columns(t, results, stem) if every else asked
        if floor and floor not in names:
            names = [floor, *names]  # the floor's KNN-MSE: the check of the data (module docstring)
        known = {c["column"]: c for c in t["columns"]}
        columns = [known.get(c, {"column": c, "paper": None}) for c in names]
        if floor and floor in known:
            columns = [dict(c, floor=c["column"] == floor) for c in columns]
        part_seeds = seeds or [int(s) for s in t["seeds"]]
        name = f"table{t['table']}"
        folder = root / name
        measured = committed_times(results, stem)
        documented, doc_mean = documented_times(d["times"], results, profile, int(t["table"]))
        done = _done_jobs(folder)
        todo, unknown, how, job_s = _part_estimate(names, part_seeds, done, measured, documented, doc_mean)
        parts.append({"name": name, "kind": "table", "table": int(t["table"]), "definition": t["path"],
                      "definition_name": t["name"], "dataset": t["dataset"], "columns": columns,
                      "new": names if every else asked, "floor": floor, "seeds": part_seeds, "dir": str(folder),
                      "estimate_s": todo / jobs if not unknown or todo else None, "unknown_jobs": unknown,
                      "jobs_left": sum((c, s) not in done for c in names for s in part_seeds),
                      "how": how, "job_s": job_s,
                      "args": [str(root / f"{name}.yaml"), f"sweep_dir={folder}",
                               f"seeds={','.join(map(str, part_seeds))}", *passed, *extra]})
    if _true(opts, "rl"):
        if profile not in d["rl"]:
            raise SweepError(f"{d['path']}: no RL definition for profile {profile!r} (rl: has "
                             f"{', '.join(d['rl']) or 'none'})")
        parts.append(_rl_part(d, d["rl"][profile], profile, every, asked, seeds, parts, root, results, opts))
    return {"profile": profile, "columns": "all" if every else asked, "results": str(results), "parts": parts,
            "jobs": jobs, "documented_on": documented_machines(d["times"], profile)}


def asked_parts(opts: dict) -> list[str] | None:
    """The parts ``parts=`` names, in its order; None when it is not given (every part runs)."""
    return opts["parts"].split(",") if opts.get("parts") else None


def part_named(p: dict, name: str) -> dict:
    """The plan's part called ``name``."""
    return next(x for x in p["parts"] if x["name"] == name)


def table_jobs(opts: dict, profile: str) -> int:
    """A table part's jobs at a time: ``jobs=``, else 2 under the CPU profiles, else 1."""
    return int(opts.get("jobs") or 0) or (2 if profile in ("cpu", "pretrained") else 1)


def _rl_part(d, path: Path, profile, every, asked, seeds, parts, root, results, opts) -> dict:
    rl = yaml.safe_load(path.read_text()) or {}
    reps = (rl.get("representations") or {}).get("sweep")
    source = next((p for p in parts if p["definition_name"] == reps), None)
    if source is None:
        raise SweepError(f"{path}: its representations' sweep {reps!r} is not a table of {d['path']}")
    if every:
        columns = rl["columns"]
    else:
        floor = source["floor"]  # the true state is an observation of its own (conf/obs/), the others are learned
        columns = [{"column": rl_column(c, profile), "obs": c} if c == floor else
                   {"column": rl_column(c, profile), "obs": "learned", "train": c} for c in asked]
    part_seeds = seeds or [int(s) for s in rl["seeds"]]
    missing = sorted({s for s in part_seeds} - set(source["seeds"]))
    if missing and any(c.get("train") for c in columns):
        raise SweepError(f"rl=true: the RL seeds {missing} are not among table {source['table']}'s seeds "
                         f"({source['seeds']}): its runs are the RL table's encoders")
    folder = root / "rl"
    ran = asked_parts(opts)
    encoders = (encoders_left(columns, part_seeds, source, table_jobs(opts, profile))
                if ran is not None and source["name"] not in ran else None)  # else the table part runs first
    measured = committed_times(results, RL_STEM)
    documented, doc_mean = documented_times(d["times"], results, profile, None)
    done = _done_jobs(folder)
    total, unknown, how, job_s = _part_estimate([c["column"] for c in columns], part_seeds, done, measured,
                                                documented, doc_mean)
    jobs = int(rl.get("jobs", 1))
    return {"name": "rl", "kind": "rl", "definition": str(path), "definition_name": rl.get("name", path.stem),
            "rl": {**rl, "columns": columns, "name": rl.get("name", path.stem)}, "columns": columns,
            "new": [c["column"] for c in columns],
            "sources": {} if every else {c["column"]: c.get("train") or c["obs"] for c in columns},
            "source": source["name"], "encoders": encoders,
            "seeds": part_seeds, "dir": str(folder), "estimate_s": total / jobs if not unknown or total else None,
            "unknown_jobs": unknown, "jobs_left": sum((c["column"], s) not in done for c in columns
                                                       for s in part_seeds), "how": how, "job_s": job_s,
            "args": [str(root / "rl.yaml"), f"sweep_dir={folder}", f"reuse={source['dir']}",
                     f"seeds={','.join(map(str, part_seeds))}",
                     *([f"data_root={opts['data_root']}"] if opts.get("data_root") else [])]}


def encoders_left(columns: list[dict], seeds: list[int], source: dict, jobs: int) -> dict | None:
    """The RL part's encoders (its ``obs: learned`` columns' ``train`` runs) that its table part's folder lacks, when
    that part does not run first (``parts=rl`` on a new machine, which starts bare): ``{columns, seeds, jobs_left,
    estimate_s, unknown_jobs}`` (the estimate at the table part's seconds a job, ``jobs`` at a time), else None."""
    done = _done_jobs(Path(source["dir"]))
    missing = list(dict.fromkeys((c["train"], s) for c in columns if c.get("train") for s in seeds
                                 if (c["train"], s) not in done))
    if not missing:
        return None
    secs = [source["job_s"].get(c) for c, _ in missing]
    return {"columns": list(dict.fromkeys(c for c, _ in missing)), "seeds": sorted({s for _, s in missing}),
            "jobs_left": len(missing), "estimate_s": sum(x or 0.0 for x in secs) / jobs,
            "unknown_jobs": sum(x is None for x in secs)}


def encoder_args(source: dict, encoders: dict) -> list[str]:
    """The table part's sweep restricted to the RL part's missing encoders (its columns x seeds; done ones skip)."""
    definition, folder, _seeds, *rest = source["args"]
    return [definition, folder, f"seeds={','.join(map(str, encoders['seeds']))}",
            f"columns={','.join(encoders['columns'])}", *rest]


def committed_columns(t: dict, results: Path, stem: str) -> list[str]:
    """The columns of table definition ``t`` that the committed results have under this profile (``<stem>.csv`` and
    its pieces), in the definition's order; all of its columns when none is committed."""
    have = {r["column"] for f in csv_pieces(results, stem) for r in read_rows(f, named="")}
    names = [c["column"] for c in t["columns"]]
    return [c for c in names if c in have] or names


def _part_estimate(names, seeds, done, measured, documented, doc_mean) -> tuple[float, int, str, dict]:
    """(seconds of the jobs to go, one after the other; how many have no time; the sources, grouped; {column:
    seconds a job, None when unknown})."""
    total, unknown, groups, per = 0.0, 0, {}, {}
    for c in names:
        secs, source = job_seconds(c, measured, documented, doc_mean)
        per[c] = secs
        n = sum((c, s) not in done for s in seeds)
        unknown += n if secs is None else 0
        total += (secs or 0.0) * n
        groups.setdefault(source, []).append(f"{c} {fmt_duration(secs)}" if secs is not None else c)
    return total, unknown, "; ".join(f"{src}: {', '.join(cs)}" for src, cs in groups.items()), per


def estimate_lines(p: dict, run: list[str] | None = None) -> list[str]:
    """The estimate, part by part and in all (the whole benchmark's jobs to go); with ``run`` (the parts that
    ``parts=`` names) also the time of this run alone, and the parts it leaves are marked."""
    lines = []
    total, unknown = 0.0, 0
    this, this_unknown = 0.0, 0
    for part in p["parts"]:
        left = part["estimate_s"]
        extra = f", {part['unknown_jobs']} job(s) of unknown time" if part["unknown_jobs"] else ""
        skipped = run is not None and part["name"] not in run
        lines.append(f"[benchmark] estimate {part['name']}: {fmt_duration(left)} for {part['jobs_left']} job(s) to "
                     f"go{extra} ({part['how']}){'; not in this run' if skipped else ''}")
        seconds, jobs = (left or 0.0), part["unknown_jobs"]
        enc = part.get("encoders")
        if enc:
            extra = f", {enc['unknown_jobs']} of unknown time" if enc["unknown_jobs"] else ""
            lines.append(f"[benchmark] estimate {part['name']}'s encoders: {fmt_duration(enc['estimate_s'])} for "
                         f"{enc['jobs_left']} {part['source']} job(s) first{extra} ({', '.join(enc['columns'])} x "
                         f"seeds {','.join(map(str, enc['seeds']))}: not in {part['source']}'s folder)")
            seconds, jobs = seconds + enc["estimate_s"], jobs + enc["unknown_jobs"]
        total, unknown = total + seconds, unknown + jobs
        if not skipped:
            this, this_unknown = this + seconds, this_unknown + jobs

    def said(seconds: float, jobs: int, where: str) -> str:
        more = f", not counting {jobs} job(s) of unknown time" if jobs else ""
        return (f"about {fmt_duration(seconds)}" if seconds or not jobs else "unknown") + where + more

    lines.append(f"[benchmark] estimate: {said(total, unknown, ' in all')}, {p['jobs']} jobs at a time "
                 "(from the committed wall_time_s rows, else the documented times of sweeps/benchmark_times.yaml)")
    if run is not None:
        lines.append(f"[benchmark] estimate: {said(this, this_unknown, ' for this run')} (parts={','.join(run)})")
    if p.get("documented_on") and any("documented" in part["how"] for part in p["parts"]):
        lines.append(f"[benchmark] the documented times were measured on {'; '.join(p['documented_on'])}; this "
                     f"machine: {describe(machine())} (another CPU or precision moves them: "
                     "docs/results/benchmark-cpu.md#the-machines)")
    return lines


# ------------------------------------------------------------------------------------------ running
@user_errors(CollectError)
def benchmark_sweep(path: Path, argv: list[str]) -> int:
    d = load_benchmark(path)
    opts, extra = split_options(argv, OPTIONS)
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    profile = opts.get("profile", DEFAULT_PROFILE)
    root = Path(opts.get("sweep_dir") or ROOT / "multirun" / f"{d['name']}-{profile}-{stamp}").resolve()
    p = plan(d, opts, extra, root)
    cmd = "python -m sweeps.run " + shlex.join([d["name"] if Path(path).parent == SWEEPS else str(path), *argv])
    what = "every committed column" if p["columns"] == "all" else ", ".join(p["columns"])
    print(f"[benchmark] {d['name']}: {what} on {len([x for x in p['parts'] if x['kind'] == 'table'])} tables"
          f"{' and the RL table' if any(x['kind'] == 'rl' for x in p['parts']) else ''}, profile {profile}; "
          f"folder {root}", flush=True)
    names = [x["name"] for x in p["parts"]]
    run = asked_parts(opts) or names
    unknown = [x for x in run if x not in names]
    if unknown:
        raise SweepError(f"parts={opts['parts']}: {', '.join(unknown)} not among this benchmark's parts "
                         f"({', '.join(names)})")
    for line in estimate_lines(p, asked_parts(opts)):
        print(line, flush=True)
    if _true(opts, "dry_run"):
        for part in p["parts"]:
            if part["name"] not in run:
                print(f"[benchmark] {part['name']}: not in parts={opts['parts']}", flush=True)
                continue
            if part.get("encoders"):
                source = part_named(p, part["source"])
                print(f"[benchmark] {part['name']}: first its encoders: python -m sweeps.run "
                      f"{shlex.join(encoder_args(source, part['encoders']))}", flush=True)
            print(f"[benchmark] {part['name']}: {', '.join(c['column'] for c in part['columns'])} x seeds "
                  f"{','.join(map(str, part['seeds']))}: python -m sweeps.run {shlex.join(part['args'])}", flush=True)
        return 0
    with SweepLock(root, cmd) as lock:
        note = lock.acquire()
        if note:
            print(f"[benchmark] {root}: {note}", flush=True)
        manifest_path = root / MANIFEST
        manifest = json.loads(manifest_path.read_text()) if manifest_path.is_file() else {}
        if manifest and (manifest.get("name"), manifest.get("profile"), manifest.get("columns")) != (
                d["name"], profile, p["columns"]):
            raise SweepError(f"sweep_dir={root}: holds the benchmark {manifest.get('name')!r} of columns "
                             f"{manifest.get('columns')!r} (profile {manifest.get('profile')!r}); use another "
                             "sweep_dir")
        manifest.update(kind="benchmark", name=d["name"], definition=d["path"], command=cmd, **p,
                        planned_s=sum(x["estimate_s"] or 0.0 for x in p["parts"]))
        manifest.setdefault("started", datetime.now().isoformat(timespec="seconds"))
        killed = adopt(root / PIECE, manifest.get("pieces") or [])
        if killed:  # a run that could not record itself (kill -9, its machine gone): counted to its last beat
            manifest.setdefault("pieces", []).append(killed)
            print(f"[benchmark] a run of {killed['started']} was killed: {fmt_duration(killed['wall_s'])} "
                  f"({'+'.join(killed['parts']) or 'no part'}) to its last beat ({killed['ended']}), counted as a "
                  "piece", flush=True)
        write_json(manifest_path, manifest)
        worst, ran, status = 0, [], 2
        clock = PieceClock(root / PIECE, ran).start()  # this run's wall time on disk while it runs
        try:  # status: the exit status (2 until known: a refusal raised on the way is the user's)
            for part in p["parts"]:
                if part["name"] not in run:
                    continue
                ran.append(part["name"])
                if part["kind"] == "table":
                    _write_table(root, part)
                else:
                    source = part_named(p, part["source"])
                    enc = encoders_left(part["columns"], part["seeds"], source, p["jobs"]) if part.get(
                        "encoders") else None  # read again: the folder may have them by now
                    if enc:
                        print(f"[benchmark] {part['name']}: {source['dir']} lacks {enc['jobs_left']} of its encoders "
                              f"({', '.join(enc['columns'])} x seeds {','.join(map(str, enc['seeds']))}): training "
                              f"them first with {source['name']}'s sweep", flush=True)
                        _write_table(root, source)
                        rc = run_part("sweeps.run", encoder_args(source, enc))
                        if rc >= 128:
                            status = rc
                            return record_stop(manifest, manifest_path, rc, "benchmark", f"in {part['name']}")
                        if rc:
                            print(f"[benchmark] {part['name']}: its encoders' sweep ended with exit status {rc}: "
                                  "the RL part does not start", flush=True)
                            worst = max(worst, rc)
                            continue
                    write_text(root / "rl.yaml", yaml.safe_dump(part["rl"], sort_keys=False))
                print(f"[benchmark] {part['name']}: {', '.join(c['column'] for c in part['columns'])} -> "
                      f"{part['dir']}", flush=True)
                rc = run_part("sweeps.run", part["args"])
                if rc >= 128:
                    status = rc
                    return record_stop(manifest, manifest_path, rc, "benchmark", f"in {part['name']}")
                worst = max(worst, rc)
            board = merge(root, manifest, publish=_true(opts, "publish"))
            from sweeps import reproduce  # lazy: as the merge's leaderboard

            # this run is a piece too, recorded in the finally below: the page names its machine already
            page, said = reproduce.write(root, {**manifest, "pieces": [*manifest.get("pieces", []), clock.record]})
            print(f"[benchmark] does the rerun give the committed numbers: {said} ({page})", flush=True)
            if run == names:
                manifest["finished"] = datetime.now().isoformat(timespec="seconds")
            manifest.pop("stopped", None)
            status = worst
            print(f"[benchmark] the leaderboard with the new rows: {board / 'leaderboard.md'}", flush=True)
            return worst
        finally:  # this run's wall time: the benchmark's measured total is the sum of its pieces
            manifest.setdefault("pieces", []).append(clock.stop(status))
            write_json(manifest_path, manifest)
            clock.remove()


def _write_table(root: Path, part: dict) -> None:
    """A table part's definition, restricted to its columns: ``<sweep dir>/table<N>.yaml``."""
    t = yaml.safe_load(Path(part["definition"]).read_text())
    t.update(name=part["definition_name"], columns=part["columns"])
    write_text(root / f"{part['name']}.yaml", yaml.safe_dump(t, sort_keys=False))


# ------------------------------------------------------------------------------------------ merging
def _write_rows(path: Path, rows: list[dict]) -> None:
    lines = [",".join(FIELDS)] + [f"{r['column']},{r['seed']},{r['split']},{r['metric']},{r['value']!r}"
                                   for r in rows]
    write_text(path, "\n".join(lines) + "\n", "the benchmark's rows")


def floor_check(new: list[dict], committed: list[dict], floor: str, seeds: list[int]) -> tuple[bool, str]:
    """Whether the new floor rows' KNN-MSE equal the committed floor's on every seed and split of both, and why."""
    def values(rows):
        return {(r["seed"], r["split"]): r["value"] for r in rows
                if r["column"] == floor and r["metric"] == "knn_mse" and r["seed"] in seeds}

    now, then = values(new), values(committed)
    if not then:
        return False, "the committed results have no floor rows of these seeds"
    if not now:
        return False, "the floor did not run here"
    common = sorted(set(now) & set(then))
    worst = max((abs(now[k] - then[k]) / max(abs(then[k]), 1e-12) for k in common), default=math.inf)
    if common and worst <= FLOOR_TOLERANCE:
        return True, f"the floor's KNN-MSE equals the committed one on {len(common)} (seed, split) pairs"
    return False, (f"the floor's KNN-MSE differs from the committed one (largest relative difference {worst:.3g} over "
                   f"{len(common)} pairs)")


def merge(root: Path, manifest: dict, publish: bool = False) -> Path:
    """The new rows as CSVs of their own in ``root``, the committed ones copied beside them into
    ``root/leaderboard`` (less the columns run again), ``new-rows.json`` and the regenerated pages (module
    docstring). Returns that folder."""
    from sweeps import leaderboard  # lazy: claims, collect and matplotlib, only once there is something to merge

    profile, results = manifest["profile"], Path(manifest["results"])
    board = root / BOARD
    board.mkdir(parents=True, exist_ok=True)
    for old in board.glob("*.csv"):
        old.unlink()
    written, replaced, marks, notes, rl_new = [], {}, {}, [], {}
    for part in manifest["parts"]:
        folder = Path(part["dir"])
        csv_name = "rl-results.csv" if part["kind"] == "rl" else "results.csv"
        rows = read_rows(folder / csv_name, named="") if (folder / csv_name).is_file() else []
        if part["kind"] == "rl":
            stem = RL_STEM
            committed = []
        else:
            stem = f"table{part['table']}-{profile}"
            committed = [r for f in csv_pieces(results, stem) for r in read_rows(f, named="")]
        sweep = json.loads((folder / "sweep.json").read_text()) if (folder / "sweep.json").is_file() else {}
        checksum = (sweep.get("data_checksum") or "?")[:12]
        same, why = (True, "")
        if part["kind"] == "table" and part["floor"]:
            same, why = floor_check(rows, committed, part["floor"], part["seeds"])
            has_floor = any(r["column"] == part["floor"] for r in committed)
            verdict = ("same ground truth and split as the committed rows" if same else
                       "other data than the committed rows (or another machine): compare with care")
            notes.append(f"- T{part['table']} {profile} (`{part['dataset']}`, data checksum {checksum}…): {why}; "
                         f"{verdict}.")
        else:
            has_floor = True
        floor = part.get("floor")
        new = [*part["new"], *([floor] if floor and not has_floor and floor not in part["new"] else [])]
        replaced.setdefault(stem, set()).update(new)
        main = results / f"{stem}.csv"
        for col in new:
            mine = [r for r in rows if r["column"] == col]
            if not mine:
                continue
            # the table's own file when the committed results have none (its profile is found by that name)
            name = f"{stem}.csv" if col == floor and not main.is_file() else f"{stem}-{col}.csv"
            _write_rows(root / name, mine)
            written.append(root / name)
            key = col
            if part["kind"] == "rl":
                source = part["sources"].get(col)
                if source is not None:  # a column of no committed RL definition: the leaderboard learns its row
                    c = next(x for x in part["columns"] if x["column"] == col)
                    rl_new[col] = {"profile": profile, "train": source, "obs": c["obs"]}
                    key = source
                else:  # a committed RL column: its row is the table column it names, or an RL-only row
                    src = rl_sources().get(col)
                    key = src[1] if src else f"rl:{col}"
            m = marks.setdefault(key, ["new"])
            if not same and "other data" not in m:
                m.append("other data")
    for stem, cols in replaced.items():  # the committed files, less the columns run again
        for f in csv_pieces(results, stem):
            keep = [r for r in read_rows(f, named="") if r["column"] not in cols]
            _write_rows(board / f.name, keep)
    for f in [*results.glob("table*-*.csv"), *results.glob(f"{RL_STEM}*.csv")]:  # the others, as they are
        if not (board / f.name).exists():
            shutil.copyfile(f, board / f.name)
    for f in written:
        shutil.copyfile(f, board / f.name)
    notes.append("- *new*: a row this benchmark ran (`sweeps.run benchmark`); *other data*: on some table its floor "
                 "did not match the committed one, so it may have run on other data or another machine.")
    # the marks of rows published into the results folder before (its new-rows.json), then this benchmark's
    before = leaderboard.new_rows(results)
    write_json(board / leaderboard.NEW_ROWS, {
        "columns": {**(before.get("columns") or {}), **{c: {"marks": m} for c, m in marks.items()}},
        "rl": {**(before.get("rl") or {}), **rl_new},
        "notes": list(dict.fromkeys([*(before.get("notes") or []), *notes]))})
    for out, text in leaderboard.outputs(board).items():
        write_text(out, text, "the leaderboard's pages")
    leaderboard.figure(leaderboard.gather(board), board / leaderboard.FIGURE)
    if publish:
        _publish([*written, board / leaderboard.NEW_ROWS], results)
    return board


def _publish(written: list[Path], results: Path) -> None:
    """Copy the new CSVs into the committed folder and regenerate its pages (refused: a file or column there). The
    last of ``written`` is the board's ``new-rows.json`` (the published rows' marks and the RL columns' table columns,
    with those of earlier publications): it replaces the folder's, so the leaderboard keeps the marks."""
    from sweeps import leaderboard  # lazy: as in merge

    for f in written:
        if f.name != leaderboard.NEW_ROWS and (results / f.name).exists():
            raise SweepError(f"publish=true: {results / f.name} exists already (the committed files are not replaced)")
    for f in written:
        shutil.copyfile(f, results / f.name)
    rc = leaderboard.main([str(results)])
    if rc:
        raise SweepError(f"publish=true: python -m sweeps.leaderboard {results} exited with {rc}")


# ------------------------------------------------------------------------------------------ status
def part_left(rows: list[dict], planned: dict, parallel: int) -> tuple[float | None, bool]:
    """(seconds a started part has left, whether some job's time is unknown): each job to go at the mean wall time
    of its column's done jobs, or, for a column with none done yet, at the plan's seconds for it (``planned``: the
    part's ``job_s``), less what a running job has run; ``parallel`` jobs at a time. Unlike a lone sweep's
    estimate it never prices a column by the others' done jobs: the first done columns of a table (the ground
    truth, a few seconds) say nothing of the autoencoder's minutes."""
    todo = [r for r in rows if r["state"] != "done"]
    if not todo:
        return 0.0, False
    by_col, _every = column_times(rows)
    left, partial = 0.0, False
    for r in todo:
        times = by_col.get(r["column"])
        per = statistics.fmean(times) if times else planned.get(r["column"])
        if per is None:
            partial = True
            continue
        left += max(0.0, per - (r["elapsed_s"] or 0.0)) if r["state"] == "running" else per
    if partial and not left:
        return None, True
    return left / max(1, min(parallel, len(todo))), partial


def status_lines(root: Path) -> list[str]:
    """``status`` of a benchmark folder: a line for the benchmark, each part's table-sweep status, the time left."""
    manifest = json.loads((Path(root) / MANIFEST).read_text())
    cols = manifest.get("columns")
    what = "every committed column" if cols == "all" else ", ".join(cols)
    lines = [f"[status] benchmark {manifest.get('name')} ({what}; profile {manifest.get('profile')}): "
             f"{len(manifest.get('parts', []))} parts"]
    total, partial = 0.0, False
    spent: list[tuple[str, int, float]] = []  # (part/column, done jobs, job seconds) over every part
    for part in manifest.get("parts", []):
        folder = Path(part["dir"])
        if not (folder / "sweep.json").is_file():
            left = part.get("estimate_s")
            lines.append(f"[status] part {part['name']}: not started (estimate {fmt_duration(left)})")
        else:
            lines.append(f"[status] part {part['name']}:")
            own = part_status(folder, part.get("job_s"))
            m, rows = sweep_jobs(folder)
            spent += [(f"{part['name']} {c}", n, t) for c, n, t in job_costs(rows)[2]]
            if "job_s" in part:  # the plan's seconds for the columns with no done job yet
                left, part_partial = part_left(rows, part["job_s"], parallelism(m))
                if all(r["state"] == "done" for r in rows):
                    own[-1] = "[status] nothing left"
                else:
                    own[-1] = (f"[status] {'time left unknown' if left is None else f'about {fmt_duration(left)} left'}"
                               f"{', partial' if part_partial and left is not None else ''} (each job to go at its "
                               "column's done jobs' mean, else at the plan's time for the column)")
            else:  # a folder planned before job_s was recorded: the sweep's own estimate
                left, _how, part_partial = status_estimate(rows, parallelism(m))
            lines += ["  " + x for x in own]
            if left is None:  # no job done yet there: the planned estimate
                left = part.get("estimate_s")
            partial = partial or part_partial
        if left is None:
            partial = True
        total += left or 0.0
    board = Path(root) / BOARD / "leaderboard.md"
    lines.append(f"[status] benchmark: about {fmt_duration(total)} left{', partial' if partial else ''}"
                 + (f"; merged: {board}" if board.is_file() else ""))
    if spent:
        spent.sort(key=lambda x: (-x[2], x[0]))
        job_s, parts = sum(x[2] for x in spent), len({x[0].split()[0] for x in spent})
        lines.append(f"[status] benchmark job time so far: {job_s:.0f} s over {sum(x[1] for x in spent)} done jobs "
                     f"in {parts} part(s); costliest: {costs_text(spent, job_s, top=5)}")
    pieces = manifest.get("pieces") or []
    if pieces:
        where = piece_machines(pieces)
        each = ", ".join(f"{fmt_duration(x['wall_s'])}: {'+'.join(x['parts']) or 'no part'}"
                         + (" (killed)" if x.get("rc") == "killed" else "") for x in pieces)
        lines.append(f"[status] benchmark measured so far: {fmt_duration(sum(x['wall_s'] for x in pieces))} over "
                     f"{len(pieces)} run(s) of the command ({each}; {'; '.join(where)})")
    live = live_line(Path(root) / PIECE)
    if live:
        lines.append(live)
    return lines
