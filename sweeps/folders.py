"""Reading sweep folders: which (column, seed) a job folder is, its status and metrics, and the manifests of
the pieces of one table. Files only (json, yaml): the collectors (``sweeps.collect``, ``sweeps.collect_rl``)
build on it."""

from __future__ import annotations

import json
import os
import socket
import time
from pathlib import Path

import yaml

from sweeps.common import SWEEPS


def _overrides(job_dir: Path) -> list[str]:
    f = job_dir / ".hydra" / "overrides.yaml"
    try:
        return [str(x) for x in (yaml.safe_load(f.read_text()) or [])]
    except (OSError, yaml.YAMLError):
        return []


def job_key(job_dir: Path) -> tuple[str | None, int | None]:
    """(column, seed) of a job folder: from its overrides, else from its saved config."""
    column = seed = None
    for o in _overrides(job_dir):
        key, _, value = o.lstrip("+~").partition("=")
        if key == "experiment" and value.startswith("cols/"):
            column = value[len("cols/"):]
        elif key == "seed":
            try:
                seed = int(value)
            except ValueError:
                pass
    if column is None or seed is None:
        try:
            cfg = yaml.safe_load((job_dir / ".hydra" / "config.yaml").read_text()) or {}
        except (OSError, yaml.YAMLError):
            cfg = {}
        column = column or cfg.get("column")
        if seed is None and isinstance(cfg.get("seed"), int):
            seed = cfg["seed"]
    return column, seed


def read_job(job_dir: Path) -> dict:
    """{"dir", "column", "seed", "status": ok|failed|missing, "error", "metrics"}."""
    column, seed = job_key(job_dir)
    job = {"dir": str(job_dir), "column": column, "seed": seed, "status": "missing", "error": None,
           "metrics": None}
    path = job_dir / "metrics.json"
    if not path.exists():
        job["error"] = "no metrics.json (the job did not finish: see sweep.log and the job's train.log)"
        return job
    try:
        m = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        job.update(status="failed", error=f"unreadable metrics.json: {e}")
        return job
    if m.get("status") == "ok":
        job.update(status="ok", metrics=m)
    else:
        job.update(status="failed", error=m.get("error") or f"metrics.json status {m.get('status')!r}")
    return job


def dataset_checksum(dataset_dir: str | Path | None) -> str | None:
    """The data checksum ``dataset.json`` records for the dataset folder (never re-hashed), or None."""
    try:
        meta = json.loads((Path(dataset_dir) / "dataset.json").read_text())
    except (OSError, ValueError, TypeError):
        return None
    return (meta.get("checksums") or {}).get("data") if isinstance(meta, dict) else None


def record_checksum(job_dir: str | Path, result: str = "metrics.json") -> str | None:
    """The data checksum a job's record names: an ok metrics.json's ``config.data_checksum``, an interruption
    record's ``data_checksum``; None for a record written before results named their data (unknown)."""
    try:
        record = json.loads((Path(job_dir) / result).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict):
        return None
    return (record.get("config") or {}).get("data_checksum") or record.get("data_checksum")


def find_jobs(sweep_dirs: Path | list[Path]) -> list[dict]:
    sweep_dirs = [Path(sweep_dirs)] if isinstance(sweep_dirs, (str, Path)) else [Path(d) for d in sweep_dirs]
    dirs = sorted({p.parent.parent for d in sweep_dirs for p in d.glob("**/.hydra/overrides.yaml")}
                  - set(sweep_dirs))
    jobs = [read_job(d) for d in dirs]
    # the same (column, seed) twice (a rerun into the same folder, or in two pieces): the newest ok one wins
    rank = {"ok": 2, "failed": 1, "missing": 0}
    best: dict = {}
    for j in jobs:
        k = (j["column"], j["seed"])
        mtime = Path(j["dir"]).stat().st_mtime
        if k not in best or (rank[j["status"]], mtime) > (rank[best[k][0]["status"]], best[k][1]):
            best[k] = (j, mtime)
    return [v[0] for v in best.values()]


class CollectError(ValueError):
    """The user's: folders that are not pieces of one table (one line, no traceback)."""


MANIFEST_KEYS = ("name", "table", "dataset", "profile")  # what pieces of one table must agree on


def rl_job_dirs(sweep_dir: Path) -> dict[tuple[str, int], Path]:
    """{(column, seed): folder} of an RL sweep's job folders (``<i>_<column>_s<seed>``; the column and seed of its
    ``rl.json`` when it has one). The index ``<i>`` depends on the seeds a run asked for, so a run of other
    seeds= into the same folder finds its jobs by (column, seed); of two folders of one job the one with an ok
    ``rl.json`` wins, then the newest."""
    found: dict[tuple[str, int], tuple[tuple, Path]] = {}
    for d in sweep_dir.glob("*_s*") if sweep_dir.is_dir() else []:
        index, _, rest = d.name.partition("_")
        column, _, seed = rest.rpartition("_s")
        if not d.is_dir() or not index.isdigit() or not column or not seed.isdigit():
            continue
        try:
            rl = json.loads((d / "rl.json").read_text())
        except (OSError, ValueError):
            rl = {}
        rl = rl if isinstance(rl, dict) else {}  # a half-written or hand-made record: the folder's name decides
        try:
            named_seed = int(rl["seed"])
        except (KeyError, TypeError, ValueError):
            named_seed = int(seed)
        key = (str(rl.get("column") or column), named_seed)
        rank = (rl.get("status") == "ok", d.stat().st_mtime)
        if key not in found or rank > found[key][0]:
            found[key] = (rank, d)
    return {k: d for k, (_, d) in found.items()}


def expected_jobs(manifest: dict) -> list[tuple[str, int]]:
    """The (column, seed) pairs a manifest expects: its ``expected`` list (``sweeps.run`` writes
    ``{"column", "seed"}`` records), else its columns × seeds."""
    if manifest.get("expected") is not None:
        return [(e["column"], e["seed"]) for e in manifest["expected"]]
    return [(c["column"], s) for c in manifest.get("columns", []) for s in manifest.get("seeds") or []]


def merge_manifests(manifests: list[dict]) -> dict:
    """One manifest for the pieces of one table (e.g. seeds 0-2 and 3-4 run as two sweeps): the same name,
    table, dataset and profile; columns in the first piece's order (then new ones); ``seeds`` the union;
    ``expected`` the (column, seed) pairs each piece expected, as ``sweeps.run`` writes them."""
    present = [m for m in manifests if m]
    if not present:
        return {}
    for key in MANIFEST_KEYS:
        values = {json.dumps(m.get(key)) for m in present}
        if len(values) > 1:
            raise CollectError(f"the sweep folders disagree on {key!r} ({', '.join(sorted(values))}): collect "
                               "only the pieces of one table")
    merged = {k: present[0].get(k) for k in MANIFEST_KEYS}
    merged["started"] = ", ".join(str(m.get("started", "?")) for m in present)
    merged["definition"] = next((m["definition"] for m in present if m.get("definition")), None)
    columns, seeds, expected = [], [], []
    for m in present:
        for c in m.get("columns", []):
            if c["column"] not in {x["column"] for x in columns}:
                columns.append(dict(c))
        for s in m.get("seeds") or []:
            if s not in seeds:
                seeds.append(s)
        for column, seed in expected_jobs(m):
            if {"column": column, "seed": seed} not in expected:
                expected.append({"column": column, "seed": seed})
    merged.update(columns=columns, seeds=sorted(seeds), expected=expected)
    return merged


def definition_columns(name: str | None, definition: str | None = None) -> list[dict]:
    """The column entries of the sweep definition in its order ([] when there is none). ``definition`` is the
    manifest's path to the yaml (a definition passed by path: ``python -m sweeps.run path/to/mine.yaml``); where that
    file is gone (another machine), ``sweeps/<name>.yaml``."""
    paths = [Path(p) for p in (definition, name and SWEEPS / f"{name}.yaml") if p]
    path = next((p for p in paths if p.is_file()), None)
    if path is None:
        return []
    d = yaml.safe_load(path.read_text()) or {}
    return [c for c in d.get("columns") or [] if isinstance(c, dict) and "column" in c]


def definition_order(name: str | None, definition: str | None = None) -> list[str]:
    """The columns of the sweep definition in its order ([] when there is none): how the pieces of a table (folders,
    ``--rows`` files) are laid out, whichever piece came first."""
    return [c["column"] for c in definition_columns(name, definition)]


# ------------------------------------------------------------------ job processes and states (files and /proc only)
PID_FILE = "job.pid"  # written by a job when it starts (sweeps.job, sweeps.rl_run), removed when it ends
LAST_CKPT = Path("checkpoints") / "last.ckpt"


def _start_ticks(pid: int) -> int | None:
    """The process's start time (clock ticks since boot, /proc/<pid>/stat field 22): tells a pid reused by
    another process apart. None where /proc is missing or the process is gone or a zombie."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = stat[stat.rindex(")") + 2:].split()  # after "pid (comm) ": state, ppid, ...
    if fields[0] in ("Z", "X"):
        return None
    return int(fields[19])


def group_alive(pgid: int) -> bool:
    """Whether any process of the process group ``pgid`` is alive (signal 0)."""
    try:
        os.killpg(pgid, 0)
        return True
    except (ProcessLookupError, PermissionError):
        return False


def write_pid_file(job_dir: Path, pid: int | None = None) -> Path:
    """``<job dir>/job.pid``: {"pid", "start_ticks", "host", "started" (epoch seconds)} of the job's process."""

    pid = os.getpid() if pid is None else pid
    path = Path(job_dir) / PID_FILE
    path.write_text(json.dumps({"pid": pid, "start_ticks": _start_ticks(pid), "host": socket.gethostname(),
                                "started": time.time()}))
    return path


def read_pid_file(job_dir: Path) -> dict | None:
    try:
        return json.loads((Path(job_dir) / PID_FILE).read_text())
    except (OSError, ValueError):
        return None


def pid_alive(info: dict | None) -> bool:
    """Whether the process of a pid file still runs (on this host; a job on another host counts as running)."""

    if not info or not isinstance(info.get("pid"), int):
        return False
    if info.get("host") not in (None, socket.gethostname()):
        return True  # another machine's job (Slurm): cannot be checked from here
    ticks = _start_ticks(info["pid"])
    return ticks is not None and (info.get("start_ticks") is None or ticks == info["start_ticks"])


def earlier_runs(job_dir: Path) -> list[float]:
    """The seconds of a job's earlier runs, read from its interruption record (``metrics.json`` with ``"status":
    "interrupted"``): ``wall_time_segments_s`` when it was resumed before, else its one ``wall_time_s``. A job that
    resumes from its ``last.ckpt`` adds them to its own time, so that its ``wall_time_s`` is what the job cost,
    not its last run's. Empty for any other record (a run killed by kill -9 records nothing: its time is lost)."""

    try:
        record = json.loads((Path(job_dir) / "metrics.json").read_text())
    except (OSError, ValueError):
        return []
    if not isinstance(record, dict) or record.get("status") != "interrupted":
        return []
    runs = record.get("wall_time_segments_s")
    if runs is None:
        runs = [] if record.get("wall_time_s") is None else [record["wall_time_s"]]
    return [float(x) for x in runs]


def with_earlier_runs(record: dict, earlier: list[float]) -> dict:
    """``record`` (a job's metrics.json: ok or interrupted) with ``wall_time_s`` the sum over ``earlier`` and its
    own run, and ``wall_time_segments_s`` the list of them; unchanged when there were no earlier runs."""

    if not earlier:
        return record
    runs = [*earlier, float(record.get("wall_time_s") or 0.0)]
    return {**record, "wall_time_s": round(sum(runs), 2), "wall_time_segments_s": runs}


def job_state(job_dir: Path, result: str = "metrics.json") -> dict:
    """One job folder's state, from files and /proc only: {"state": done | running | interrupted | failed,
    "reason", "wall_time_s" (done jobs), "elapsed_s" (running jobs), "checkpoint" (has checkpoints/last.ckpt),
    "pid"}. ``result`` is the job's record: ``metrics.json`` (srl-train) or ``rl.json`` (srl-rl).

    running: its pid file names a live process. done / failed / interrupted: its record says ok / failed /
    interrupted (a job stopped by SIGTERM or SIGINT records that). A folder with neither a live process nor a
    record was killed without a chance to write one (kill -9, a crash): interrupted too."""

    job_dir = Path(job_dir)
    out = {"state": None, "reason": None, "wall_time_s": None, "elapsed_s": None,
           "checkpoint": (job_dir / LAST_CKPT).is_file(), "pid": None}
    info = read_pid_file(job_dir)
    if pid_alive(info):
        out.update(state="running", pid=info["pid"],
                   elapsed_s=max(0.0, time.time() - float(info.get("started") or time.time())))
        return out
    try:
        record = json.loads((job_dir / result).read_text())
    except OSError:
        record = None
    except ValueError as e:
        out.update(state="failed", reason=f"unreadable {result}: {e}")
        return out
    status = (record or {}).get("status")
    if status == "ok":
        out.update(state="done", wall_time_s=record.get("wall_time_s"))
    elif status == "interrupted" or record is None:
        out.update(state="interrupted", reason=(record or {}).get("signal") and f"by {record['signal']}" or
                   "killed (no record, no live process: kill -9 or a crash)")
    else:
        out.update(state="failed", reason=record.get("error") or f"{result} status {status!r}")
    return out


def shown_path(path: str | Path) -> str:
    """``path`` relative to the project root (else to the working directory), as the collectors' markdown shows
    it: a committed table does not carry the folder of the machine it ran on."""
    path = Path(path).resolve()
    for base in (Path(__file__).resolve().parent.parent, Path.cwd()):
        if path.is_relative_to(base.resolve()):
            return str(path.relative_to(base.resolve()))
    return path.name or str(path)  # outside both: the folder's name alone, not the machine's path
