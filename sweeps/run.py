"""Run a paper table as one Hydra multirun, then collect it.

    python -m sweeps.run table2 profile=cpu seeds=0,1,2 [jobs=2] [hydra overrides ...]
    make table T=2 PROFILE=cpu SEEDS=0,1,2

The first argument is a sweep definition: a name in ``sweeps/`` (table1..table4, smoke) or a path to a
yaml file of the same shape. A definition with ``kind: rl`` (rl_table2, rl_smoke) is an RL table, run by
``sweeps.rl_run`` (its own options: see there); ``kind: ladder`` a severity ladder (``sweeps.ladder``); ``kind:
rl_ladder`` (rl_ladders) RL at points of the ladders (``sweeps.rl_ladder``); ``kind: benchmark`` (``benchmark``:
``python -m sweeps.run benchmark columns=<name>``) columns on every table and the RL table, merged with the
committed results (``sweeps.benchmark``).
Options (``key=value``; anything else is passed to every job as a Hydra override):

  profile=cpu|pretrained|paper  per-profile overrides of the definition (default cpu)
  seeds=0,1,2           default: the definition's seeds
  columns=a,b           a subset of the definition's columns (its order is kept)
  jobs=N                parallel jobs of the local joblib launcher (default: 2 with profile=cpu or pretrained, else 1)
  threads=N             torch threads per job (default: cores // jobs)
  gpus=N                local GPUs: jobs=N by default, each running job holds one GPU (trainer.devices=[i])
  launcher=joblib|slurm|local|basic   joblib (local processes, torch threads capped at cores // jobs), slurm
                        (conf/hydra/launcher/slurm.yaml through submitit), local (submitit's local executor,
                        conf/hydra/launcher/local.yaml: the Slurm path's submission on this machine, all jobs
                        at once), basic (Hydra's sequential one)
  runner=job|srl-train  job (default): sweeps.job, srl-train's run() with failures recorded per job;
                        srl-train: the plain console script (Hydra re-raises the first failure at the end)
  data_root=DIR         where datasets live (also passed to the jobs)
  sweep_dir=DIR         the multirun folder (default multirun/<name>-<profile>-<timestamp>)
  rerun=none|changed|all   a rerun into an existing sweep_dir (the same command again) skips the jobs done
                        with the same config, resumes interrupted ones from their last.ckpt and reruns failed
                        ones; a job done (or interrupted) with another config stops it (exit 2) unless
                        rerun=changed (rerun those, replacing their results); rerun=all reruns every job
  dry_run=true          write sweep.json and print the command, launch nothing

    python -m sweeps.run status sweep_dir=DIR    each job's state and the time left (reads files only)

Order of work: generate the dataset when missing (``srl-generate``, in this process's folder), write
``<sweep dir>/sweep.json`` (what is expected), launch the multirun (its output is echoed and saved to
``<sweep dir>/sweep.log``; ``[sweep]`` lines report progress), then ``sweeps.collect`` writes
``results.csv`` and ``results.md``. Exit status 1 when any expected job is missing or failed.

SIGTERM, SIGINT (Ctrl-C) or SIGHUP (not under nohup) stops every job of the sweep within seconds (each keeps its
last checkpoint, and records ``"status": "interrupted"``; with launcher=slurm or local its submitted jobs are
cancelled through submitit); the exit status is then 128 + the signal's number. A second signal while the jobs
stop is ignored (the stop is not cut short; kill -9 forces), and so is a reader of the output that is gone
(``| head``: ``sweeps.stopping``). Run the same command again to resume.
"""

from __future__ import annotations

import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import threading
import time
from datetime import datetime
from pathlib import Path

import yaml

from srl.files import write_json
from sweeps.common import (
    CONF,
    ROOT,
    SweepError,
    column_file,
    definition_path,
    int_option,
    rerun_option,
    select,
    split_options,
)
from sweeps.folders import (
    PID_FILE,
    dataset_checksum,
    earlier_runs,
    group_alive,
    job_key,
    job_state,
    pid_alive,
    read_pid_file,
    record_checksum,
)
from sweeps.lock import SweepLock
from sweeps.status import eta_line, status_lines
from sweeps.stopping import AGAIN, Stopped, catch_stops, lossy_output, restore

OPTIONS = ("profile", "seeds", "columns", "jobs", "threads", "gpus", "launcher", "runner", "data_root", "sweep_dir",
           "rerun", "dry_run")
SUBDIR = "${hydra.job.num}_${column}_s${seed}"
PLAN = ".plan.json"  # what each job of a rerun does (skip, resume, fresh), read by sweeps.job
# not part of a job's config when a rerun compares it: parallelism and memory budgets, which change no computed value
IGNORED_KEYS = ("threads", "backbone.frozen_cache_mb")
STOP_GRACE_S = 10.0  # after SIGTERM, the jobs get this long to record themselves before SIGKILL


def load_definition(name: str, overrides: list[str] | tuple[str, ...] = ()) -> dict:
    """The table definition ``name`` (checked: every column has its yaml in ``conf/experiment/cols/`` or in a folder
    that a ``hydra.searchpath`` override among ``overrides`` names)."""
    path = definition_path(name)
    d = yaml.safe_load(path.read_text())
    for key in ("dataset", "columns", "seeds", "profiles"):
        if key not in d:
            raise SweepError(f"{path}: missing key {key!r}")
    d.setdefault("name", path.stem)
    d.setdefault("table", None)
    d.setdefault("overrides", [])
    d["columns"] = [c if isinstance(c, dict) else {"column": c, "paper": c} for c in d["columns"]]
    for c in d["columns"]:
        if column_file(c["column"], overrides) is None:
            raise SweepError(f"{path}: column {c['column']!r} has no conf/experiment/cols/"
                             f"{c['column']}.yaml")
    d["path"] = str(path)
    return d


def definition_name(argv: list[str]) -> str:
    """The sweep's name (``argv[0]``); the usage and exit status 2 without one (0 for -h / --help)."""
    if not argv or "=" in argv[0] or argv[0] in ("-h", "--help"):
        print(__doc__)
        raise SystemExit(0 if argv and argv[0] in ("-h", "--help") else 2)
    return argv[0]


def compose_job_config(overrides: list[str]):
    """srl-train's config for these overrides (Hydra's compose API: no torch), to find the dataset folder."""
    from hydra import (  # lazy: Hydra and OmegaConf stay out of `status` (fast)
        compose,
        initialize_config_dir,
    )
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
            return compose("train", overrides=overrides)
    except (HydraException, OmegaConfBaseException) as e:  # a bad override or config option: the user's
        raise SweepError(" ".join(str(e).split())) from e


def generate_dataset_if_missing(cfg, data_root: str | None, extra: list[str]) -> None:
    """Run ``srl-generate`` once, in this process, when the dataset folder has no ``dataset.json`` (no lock and
    no staleness check: the jobs' own ``srl.run.build.ensure_dataset`` checks staleness)."""
    folder = Path(str(cfg.dataset.dir))
    if (folder / "dataset.json").exists():
        print(f"[sweep] dataset {folder} present")
        return
    cmd = [sys.executable, "-m", "sim.generate", f"dataset={cfg.dataset.name}", f"image_size={cfg.image_size}"]
    if data_root:
        cmd.append(f"data_root={data_root}")
    cmd += [o for o in extra if o.lstrip("+~").startswith("dataset.")]  # e.g. dataset.episodes=...: the recording
    print(f"[sweep] generating the dataset: srl-generate {' '.join(cmd[3:])}", flush=True)
    subprocess.run(cmd, check=True)


# ------------------------------------------------------------------------------------------ resume
def _flat(x, prefix: str = "") -> dict:
    if isinstance(x, dict):
        out = {}
        for k, v in x.items():
            out.update(_flat(v, f"{prefix}{k}."))
        return out if out or not prefix else {prefix[:-1]: {}}
    return {prefix[:-1]: x}


def _ignored(key: str) -> bool:
    """Whether a dotted key is, or lies under, one of ``IGNORED_KEYS``."""
    return any(key == k or key.startswith(k + ".") for k in IGNORED_KEYS)


def config_diff(old: dict, new: dict) -> list[str]:
    """The keys whose values differ between two job configs (unresolved, as Hydra saves them), ``key: old ->
    new``; the keys of ``IGNORED_KEYS`` are left out. A key absent on one side and null on the other is no change
    (a key added with a null default keeps the behaviour the code had without it)."""
    a, b = _flat(old), _flat(new)
    keys = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k) and not _ignored(k))
    return [f"{k}: {a.get(k, '<absent>')} -> {b.get(k, '<absent>')}" for k in keys]


def _clear(job_dir: Path, keep_checkpoints: bool) -> None:
    """Empty a job folder for a rerun (all but Hydra's ``.hydra``), or, resuming, drop its interruption record
    (``metrics.json``, ``error.txt``, ``job.pid``) and keep everything else."""
    for p in job_dir.iterdir():
        if p.name == ".hydra":
            continue
        if keep_checkpoints and p.name not in ("metrics.json", "error.txt", PID_FILE):
            continue
        shutil.rmtree(p) if p.is_dir() else p.unlink()


def plan_rerun(sweep_dir: Path, columns: list[dict], seeds: list[int], compose_column, rerun: str,
               data_checksum: str | None = None) -> dict:
    """What each (column, seed) does when the sweep folder already holds job folders (a rerun of the command):

    - ``skip``: done (an ok metrics.json) with the same config: untouched, its job returns at once;
    - ``resume``: interrupted (SIGTERM/SIGINT record, or no record and no live process) with a
      ``checkpoints/last.ckpt``, same config: srl-train's resume (``ckpt_path=<its last.ckpt>``);
    - ``fresh``: not started, failed, interrupted before its first checkpoint, or (``rerun=changed|all``) run with
      another config: trained from scratch (its folder emptied).

    Refused (SweepError): a job whose process still runs; a done or interrupted job whose config changed, or whose
    record names other data than ``data_checksum`` (the dataset on disk now), unless ``rerun=changed``. A record that
    names no data (written before results did) is kept: its entry says ``"data": "unknown"``.
    ``compose_column(column)`` gives the column's new config (a plain dict, seed 0)."""
    folders: dict = {}
    for ov in sweep_dir.glob("*/.hydra/overrides.yaml"):
        d = ov.parent.parent
        folders.setdefault(job_key(d), []).append(d)
    rank = {"done": 4, "running": 3, "interrupted": 2, "failed": 1}
    plan, changed, other_data, running, composed = {}, [], [], [], {}
    for c in columns:
        col = c["column"]
        for s in seeds:
            entry = {"action": "fresh", "dir": None, "state": "not started"}
            plan[f"{col}|{s}"] = entry
            states = [(job_state(d), d) for d in folders.get((col, s), [])]
            if not states:
                continue
            st, d = max(states, key=lambda x: (rank[x[0]["state"]], x[1].stat().st_mtime))
            entry.update(dir=str(d), state=st["state"])
            if st["state"] == "running":
                running.append(f"{d.name} (pid {st['pid']})")
                continue
            if rerun == "all" or st["state"] == "failed":
                continue
            if col not in composed:
                composed[col] = compose_column(col)
            new = dict(composed[col], seed=s)
            try:
                old = yaml.safe_load((d / ".hydra" / "config.yaml").read_text()) or {}
            except (OSError, yaml.YAMLError):
                old = {}
            diff = config_diff(old, new)
            if diff:
                changed.append(f"{d.name} ({'; '.join(diff[:3])}{'; ...' if len(diff) > 3 else ''})")
                continue  # fresh (rerun=changed)
            made_on = record_checksum(d)
            if made_on is None:
                entry["data"] = "unknown"
            elif data_checksum is not None and made_on != data_checksum:
                other_data.append(f"{d.name} (made on data {made_on[:12]}…, the dataset on disk is "
                                  f"{data_checksum[:12]}…)")
                continue  # fresh (rerun=changed)
            if st["state"] == "done":
                entry["action"] = "skip"
            elif st["checkpoint"]:
                entry["action"] = "resume"
    if running:
        raise SweepError(f"sweep_dir={sweep_dir}: job(s) still running: {', '.join(running)}; another sweep uses "
                         "this folder (stop it first, or wait for it)")
    if other_data and rerun != "changed":
        raise SweepError(f"sweep_dir={sweep_dir}: {len(other_data)} job(s) were made on other data than the dataset "
                         f"on disk: {', '.join(other_data)}; pass rerun=changed to rerun them on it (their results are "
                         "replaced), or use another sweep_dir")
    if changed and rerun != "changed":
        raise SweepError(f"sweep_dir={sweep_dir}: {len(changed)} job(s) ran with another config: "
                         f"{', '.join(changed)}; pass rerun=changed to rerun them with the new one (their results are "
                         "replaced), or use another sweep_dir")
    return plan


def compose_plain(overrides: list[str]) -> dict:
    """A job's config as Hydra saves it (``.hydra/config.yaml``: unresolved), as plain data."""
    from omegaconf import (
        OmegaConf,  # lazy: Hydra and OmegaConf stay out of `status` (fast)
    )

    return yaml.safe_load(OmegaConf.to_yaml(compose_job_config(overrides))) or {}


# ------------------------------------------------------------------------------------------ stopping


def _job_pids(sweep_dir: Path) -> list[int]:
    pids = []
    for f in sweep_dir.glob(f"*/{PID_FILE}"):
        info = read_pid_file(f.parent)
        if pid_alive(info) and info.get("host") in (None, os.uname().nodename):
            pids.append(int(info["pid"]))
    return pids


def submitted_jobs(sweep_dir: Path, since: float | None = None) -> list[str]:
    """The ids of the jobs submitit submitted into ``<sweep dir>/.submitit`` (since ``since``, epoch seconds:
    this launch's, not an earlier run's) that have no result yet: queued or running. submitit names each job's
    folder and pickles by its id (``<id>/<id>_submitted.pkl``, ``<id>_<task>_result.pkl`` once it returned): a Slurm
    job id (``<array id>_<index>`` in an array), or, with the local executor, the pid of the job's controller."""
    ids = []
    for pkl in sorted((sweep_dir / ".submitit").glob("*/*_submitted.pkl")):
        job_id = pkl.name[: -len("_submitted.pkl")]
        try:
            recent = since is None or pkl.stat().st_mtime >= since - 1.0
        except OSError:
            continue
        if recent and pkl.parent.name == job_id and not list(pkl.parent.glob(f"{job_id}_*_result.pkl")):
            ids.append(job_id)
    return ids


def _local_controller(job_id: str, sweep_dir: Path) -> int | None:
    """The pid of a live submitit local-executor controller of this sweep (its job id), else None (gone, or the
    pid is another process's now)."""
    try:
        cmdline = Path(f"/proc/{int(job_id)}/cmdline").read_bytes().decode(errors="replace").split("\0")
    except (ValueError, OSError):
        return None
    return int(job_id) if "submitit.local._local" in cmdline and str(sweep_dir) in " ".join(cmdline) else None


def cancel_submitted(sweep_dir: Path, launcher: str, since: float | None = None) -> list[int]:
    """Cancel the jobs a submitit launcher submitted and that have not returned (:func:`submitted_jobs`):
    ``slurm``: ``scancel`` through submitit (``SlurmJob.cancel``: Slurm drops the queued ones and sends SIGTERM to
    the running ones, whose ``sweeps.job`` records the interruption); ``local``: SIGTERM to each job's controller
    (it passes the signal to its job). Returns the local controllers' pids, for the caller to wait for."""
    if launcher not in ("slurm", "local"):
        return []
    ids = submitted_jobs(sweep_dir, since)
    if launcher == "slurm":
        if ids:
            from submitit import (
                SlurmJob,  # lazy: submitit, only when a launcher=slurm sweep is stopped
            )

            print(f"[sweep] cancelling {len(ids)} Slurm job(s): scancel {' '.join(ids)}", flush=True)
            for job_id in ids:
                SlurmJob(folder=sweep_dir / ".submitit" / "%j", job_id=job_id).cancel(check=False)
        return []
    pids = [pid for pid in (_local_controller(i, sweep_dir) for i in ids) if pid is not None]
    for pid in pids:
        try:
            os.kill(pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    return pids


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:  # a zombie (exited, its parent not told yet) is gone
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except OSError:
        return True


def stop_jobs(proc: subprocess.Popen | None, sweep_dir: Path, grace: float = STOP_GRACE_S, launcher: str = "joblib",
              since: float | None = None) -> float:
    """End every process of the sweep: SIGTERM to the multirun's process group (its own session: the launcher
    and its joblib workers or submitit's local jobs), to every job named by a live ``job.pid`` (a job records
    itself as interrupted and exits; its last.ckpt, written at the end of each epoch, is kept), also one that
    writes its ``job.pid`` while the others stop (a job that was starting), and, with a submitit launcher, cancel
    its submitted jobs (:func:`cancel_submitted`: ``scancel`` on Slurm); SIGKILL whatever is left here after
    ``grace`` seconds. Returns the seconds it took."""
    t0 = time.time()
    pgid = proc.pid if proc is not None else None
    signalled = set(_job_pids(sweep_dir))
    for pid in signalled:
        try:
            os.kill(pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    if pgid is not None and proc.poll() is None:
        try:
            os.killpg(pgid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    controllers = cancel_submitted(sweep_dir, launcher, since)
    while time.time() - t0 < grace:
        if proc is not None:
            proc.poll()
        pids = _job_pids(sweep_dir)
        for pid in set(pids) - signalled:  # started meanwhile (e.g. a submitit job that was starting)
            signalled.add(pid)
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        if not (pgid is not None and group_alive(pgid)) and not pids and not any(map(_alive, controllers)):
            break
        time.sleep(0.1)
    else:
        for pid in [*_job_pids(sweep_dir), *filter(_alive, controllers)]:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        if pgid is not None and group_alive(pgid):
            try:
                os.killpg(pgid, signal.SIGKILL)
            except ProcessLookupError:
                pass
    if proc is not None:
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            pass
    return time.time() - t0


# ------------------------------------------------------------------------------------------ the sweep
def progress_monitor(sweep_dir: Path, total: int, stop: threading.Event, seen: set[Path], done: int) -> None:
    """Print a line each time a job folder gets a new metrics.json (``seen``: those there before the launch;
    ``done``: the jobs skipped as done), with the estimate of the time left (``sweeps.status``)."""
    while True:
        stopping = stop.wait(3.0)
        for m in sorted(sweep_dir.glob("*/metrics.json")):
            if m in seen:
                continue
            try:
                status = json.loads(m.read_text()).get("status", "?")
            except (OSError, ValueError):
                continue  # being written: next round
            seen.add(m)
            if status == "interrupted":
                continue
            done += 1
            print(f"[sweep] {done}/{total} finished: {m.parent.name} ({status}); {eta_line(sweep_dir)}", flush=True)
        if stopping:
            return


def main(argv: list[str] | None = None) -> int:
    try:
        return sweep(argv)
    except SweepError as e:
        print(f"sweeps.run: error: {e}", file=sys.stderr, flush=True)
        return 2


def status(argv: list[str]) -> int:
    """``python -m sweeps.run status sweep_dir=DIR`` (or ``status DIR``)."""
    dirs = [a.partition("=")[2] if a.startswith("sweep_dir=") else a for a in argv]
    if len(dirs) != 1 or not dirs[0]:
        raise SweepError("status needs one sweep folder: python -m sweeps.run status sweep_dir=DIR")
    folder = Path(dirs[0])
    if not folder.is_dir():
        raise SweepError(f"sweep_dir={folder}: no such folder")
    if (folder / "ladder.json").is_file():  # a ladder: each level's sweep
        from sweeps.ladder import (
            status_lines as ladder_status,  # lazy: only for a ladder folder
        )

        print("\n".join(ladder_status(folder)), flush=True)
        return 0
    if (folder / "rl_ladder.json").is_file():  # RL at ladder points: each point's RL sweep
        from sweeps.rl_ladder import (
            status_lines as rl_ladder_status,  # lazy: only for an RL-ladder folder
        )

        print("\n".join(rl_ladder_status(folder)), flush=True)
        return 0
    if (folder / "benchmark.json").is_file():  # a benchmark: each table's sweep and the RL table's
        from sweeps.benchmark import (
            status_lines as benchmark_status,  # lazy: only for a benchmark folder
        )

        print("\n".join(benchmark_status(folder)), flush=True)
        return 0
    if not (folder / "sweep.json").is_file():
        raise SweepError(f"sweep_dir={folder}: not a sweep folder (no sweep.json, which sweeps.run writes first)")
    print("\n".join(status_lines(folder)), flush=True)
    return 0


def sweep(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "status":
        return status(argv[1:])
    name = definition_name(argv)
    kind = (yaml.safe_load(definition_path(name).read_text()) or {}).get("kind")
    if kind == "rl":  # an RL table: sweeps.rl_run
        from sweeps.rl_run import (
            rl_sweep,  # lazy: the RL sweep's modules, only for an RL definition
        )

        return rl_sweep(definition_path(name), argv[1:])
    if kind == "ladder":  # a severity ladder: one table sweep per level, each a `python -m sweeps.run` of its own
        from sweeps.ladder import (
            ladder_sweep,  # lazy: only for a ladder definition
        )

        return ladder_sweep(definition_path(name), argv[1:])
    if kind == "rl_ladder":  # RL at points of the severity ladders: one RL sweep per point (sweeps.rl_ladder)
        from sweeps.rl_ladder import (
            rl_ladder_sweep,  # lazy: only for an RL-ladder definition
        )

        return rl_ladder_sweep(definition_path(name), argv[1:])
    if kind == "benchmark":  # columns on every table (+ the RL table), each table a `python -m sweeps.run` of its own
        from sweeps.benchmark import (
            benchmark_sweep,  # lazy: only for a benchmark definition
        )

        return benchmark_sweep(definition_path(name), argv[1:])
    opts, extra = split_options(argv[1:], OPTIONS)  # a table sweep's (each other kind splits its own)
    d = load_definition(name, extra)
    profile = opts.get("profile", "cpu")
    if profile not in d["profiles"]:
        raise SweepError(f"{d['name']} has no profile {profile!r} (has {', '.join(d['profiles'])})")
    seeds, columns = select(d, opts)
    rerun = rerun_option(opts)
    launcher = opts.get("launcher", "joblib")
    if launcher not in ("joblib", "slurm", "local", "basic"):
        raise SweepError(f"launcher must be joblib, slurm, local or basic, got {launcher!r}")
    runner = opts.get("runner", "job")
    if runner not in ("job", "srl-train"):
        raise SweepError(f"runner must be job or srl-train, got {runner!r}")
    gpus = int_option(opts, "gpus", 0)
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    jobs = int_option(opts, "jobs") or gpus or (2 if profile in ("cpu", "pretrained") else 1)  # the CPU profiles
    if jobs < 1 or gpus < 0:
        raise SweepError(f"jobs={jobs} gpus={gpus}: jobs must be >= 1 and gpus >= 0")
    jobs = max(1, min(jobs, len(columns) * len(seeds)))
    if launcher == "local":  # submitit's local executor starts every job at once
        jobs = len(columns) * len(seeds)
    asked_threads = int_option(opts, "threads")  # threads=N on the command line wins over cores // jobs
    if asked_threads is not None and asked_threads < 1:
        raise SweepError(f"threads={asked_threads}: must be an integer >= 1 (torch threads per job)")
    data_root = opts.get("data_root")
    sweep_name = f"{d['name']}-{profile}"
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    sweep_dir = Path(opts.get("sweep_dir") or ROOT / "multirun" / f"{sweep_name}-{stamp}").resolve()
    dry = opts.get("dry_run", "false").lower() in ("1", "true", "yes")
    with SweepLock(sweep_dir, "python -m sweeps.run " + shlex.join(argv)) as lock:  # one writer per folder
        note = lock.acquire()
        if note:
            print(f"[sweep] {sweep_dir}: {note}", flush=True)

        common = [f"dataset={d['dataset']}", *d["profiles"][profile], *d.get("overrides", []), *extra]
        if data_root:
            common.append(f"data_root={data_root}")
        # hydra.launcher.* and the like are the multirun's overrides, not the job config's (but for hydra.searchpath:
        # where the config groups are, e.g. a column's yaml kept outside conf/)
        job_overrides = [o for o in common if not o.lstrip("+~").startswith("hydra")
                         or o.lstrip("+~").startswith("hydra.searchpath=")]
        cfg = compose_job_config([*job_overrides, f"experiment=cols/{columns[0]['column']}", f"seed={seeds[0]}"])
        data_dir = Path(str(cfg.dataset.dir)).resolve()

        threads = asked_threads or (max(1, cores // jobs) if launcher != "slurm" else None)
        cmd = [sys.executable, "-m", "sweeps.job" if runner == "job" else "srl.run.cli", "-m",
               "experiment=" + ",".join(f"cols/{c['column']}" for c in columns),
               "seed=" + ",".join(map(str, seeds)), *common, f"sweep_name={sweep_name}",
               f"hydra.sweep.dir={sweep_dir}", f"hydra.sweep.subdir={SUBDIR}", "hydra.job.name=train"]
        if launcher == "joblib":
            cmd += ["hydra/launcher=joblib", f"hydra.launcher.n_jobs={jobs}"]
        elif launcher in ("slurm", "local"):
            cmd += [f"hydra/launcher={launcher}"]
        if threads:
            cmd.append(f"threads={threads}")
        shown = ("srl-train " if runner == "srl-train" else "python -m sweeps.job ") + shlex.join(cmd[3:])
        total = len(columns) * len(seeds)

        previous = None
        if (sweep_dir / "sweep.json").is_file():  # a rerun into the same folder: the same table, resumed
            try:
                previous = json.loads((sweep_dir / "sweep.json").read_text())
            except ValueError:
                previous = {}
            for key, value in (("name", d["name"]), ("dataset", d["dataset"]), ("profile", profile)):
                if previous.get(key) != value:
                    raise SweepError(f"sweep_dir={sweep_dir}: holds a sweep of another {key} ({previous.get(key)!r}, "
                                     f"not {value!r}); use another sweep_dir")
        plan = {}
        if previous is not None and not dry:
            if runner != "job":
                raise SweepError(f"sweep_dir={sweep_dir} holds a sweep already: resuming needs runner=job")
            pinned = [*job_overrides, f"sweep_name={sweep_name}"]
            plan = plan_rerun(sweep_dir, columns, seeds,
                              lambda col: compose_plain([*pinned, f"experiment=cols/{col}", "seed=0"]), rerun,
                              data_checksum=dataset_checksum(data_dir))
            unknown = [Path(e["dir"]).name for e in plan.values() if e.get("data") == "unknown"]
            if unknown:
                more = ", ..." if len(unknown) > 4 else ""
                print(f"[sweep] {len(unknown)} done job(s) record no dataset checksum (written before results named "
                      f"their data): kept, their data unknown ({', '.join(unknown[:4])}{more})", flush=True)

        sweep_dir.mkdir(parents=True, exist_ok=True)
        manifest = {"name": d["name"], "table": d["table"], "dataset": d["dataset"], "profile": profile,
                    "dataset_dir": str(data_dir), "data_checksum": dataset_checksum(data_dir),
                    "definition": d["path"], "columns": columns, "seeds": seeds,
                    "expected": [{"column": c["column"], "seed": s} for c in columns for s in seeds],
                    "launcher": launcher, "jobs": jobs if launcher in ("joblib", "local") else None,
                    "threads": threads,
                    "runner": runner, "command": shown, "argv": cmd[1:], "cwd": os.getcwd(),
                    "started": datetime.now().isoformat(timespec="seconds")}
        if previous:
            manifest["earlier_runs"] = [*previous.get("earlier_runs", []),
                                        {k: previous.get(k) for k in ("started", "finished", "returncode", "stopped")}]
        write_json(sweep_dir / "sweep.json", manifest)
        print(f"[sweep] {d['name']} ({d['dataset']}, profile {profile}): {len(columns)} columns x {len(seeds)} seeds "
              f"= {total} jobs, {launcher}{f' x{jobs}' if launcher == 'joblib' else ''}"
              f"{f', {threads} torch threads each' if threads else ''}; folder {sweep_dir}")
        print(f"[sweep] {shown}", flush=True)
        if dry:
            return 0

        actions = [e["action"] for e in plan.values()]
        if plan:
            for e in plan.values():
                if e["dir"] and e["action"] != "skip":
                    if e["action"] == "resume":  # its record goes; the job adds its earlier runs' time to its own
                        e["earlier_s"] = earlier_runs(Path(e["dir"]))
                    _clear(Path(e["dir"]), keep_checkpoints=e["action"] == "resume")
            write_json(sweep_dir / PLAN, {"jobs": plan})
            print(f"[sweep] resuming {sweep_dir}: {actions.count('skip')} done (kept), {actions.count('resume')} "
                  f"resumed from their last.ckpt, {actions.count('fresh')} (re)started", flush=True)
            for e in plan.values():
                if e["action"] == "fresh" and e["state"] != "not started":
                    print(f"[sweep]   rerun from scratch: {Path(e['dir']).name} (was {e['state']})", flush=True)
        else:
            (sweep_dir / PLAN).unlink(missing_ok=True)

        t0 = time.time()
        proc = None
        handlers = catch_stops()
        stop = threading.Event()
        monitor = None
        rc = None
        try:
            try:
                generate_dataset_if_missing(cfg, data_root, [*d.get("overrides", []), *extra])
            except subprocess.CalledProcessError as e:
                manifest["error"] = f"dataset generation failed: {shlex.join(e.cmd)} exited with {e.returncode}"
                write_json(sweep_dir / "sweep.json", manifest)
                print(f"[sweep] {manifest['error']}", file=sys.stderr)
                return 1
            if manifest["data_checksum"] is None:  # generated just now: the data the jobs will read
                manifest["data_checksum"] = dataset_checksum(data_dir)
                write_json(sweep_dir / "sweep.json", manifest)
            if plan and actions.count("skip") == len(actions):
                print("[sweep] every job is done already: nothing to launch", flush=True)
                rc = 0
            else:
                env = dict(os.environ, SRL_SWEEP_TOTAL=str(total), PYTHONUNBUFFERED="1")
                env["SRL_SWEEP_PLAN"] = str(sweep_dir / PLAN) if plan else ""
                if gpus:
                    env["SRL_SWEEP_GPUS"] = str(gpus)
                if threads:
                    env.setdefault("OMP_NUM_THREADS", str(threads))
                seen = set(sweep_dir.glob("*/metrics.json"))
                monitor = threading.Thread(target=progress_monitor, daemon=True,
                                           args=(sweep_dir, total, stop, seen, actions.count("skip")))
                monitor.start()
                with open(sweep_dir / "sweep.log", "a" if previous else "w") as log:
                    # its own session: a signal to this process's group does not reach the jobs half-way; stop_jobs
                    # ends them all (the launcher, its workers, every job.pid) and waits for them
                    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                                            bufsize=1, start_new_session=True)
                    assert proc.stdout is not None
                    for line in proc.stdout:
                        sys.stdout.write(line)
                        log.write(line)
                    rc = proc.wait()
        except Stopped as e:
            print(f"\n[sweep] {e}: stopping every job of the sweep (each keeps its last checkpoint; {AGAIN})",
                  flush=True)
            if proc is not None and proc.stdout is not None:  # keep draining the jobs' output while they stop
                threading.Thread(target=lambda: [sys.stdout.write(x) for x in proc.stdout], daemon=True).start()
            took = stop_jobs(proc, sweep_dir, launcher=launcher, since=t0)
            stop.set()
            manifest.update(finished=datetime.now().isoformat(timespec="seconds"), returncode=None, stopped=str(e),
                            wall_time_s=round(time.time() - t0, 1))
            write_json(sweep_dir / "sweep.json", manifest)
            print(f"[sweep] stopped by {e} ({took:.1f} s to end the jobs); {eta_line(sweep_dir)}; run the same command "
                  f"again to resume (python -m sweeps.run status sweep_dir={sweep_dir})", flush=True)
            return 128 + e.signum
        finally:
            restore(handlers)
        stop.set()
        if monitor is not None:
            monitor.join()
        manifest.update(finished=datetime.now().isoformat(timespec="seconds"), returncode=rc,
                        wall_time_s=round(time.time() - t0, 1))
        write_json(sweep_dir / "sweep.json", manifest)
        if rc:
            print(f"[sweep] the multirun exited with status {rc} (see {sweep_dir / 'sweep.log'}); collecting anyway")
        from sweeps.collect import (
            collect,  # lazy: matplotlib, only once there is something to collect
        )

        summary = collect(sweep_dir)
        print(Path(summary["results_md"]).read_text())
        print(f"[sweep] {summary['ok']}/{summary['expected']} jobs ok in {time.time() - t0:.0f} s; "
              f"{summary['results_md']}, {summary['results_csv']}")
        return 0 if rc == 0 and not summary["failed"] else 1


if __name__ == "__main__":
    lossy_output()  # the output is a courtesy: a reader gone (`| head`) does not cut a sweep or its stop short
    sys.exit(main())
