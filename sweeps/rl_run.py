"""An RL table (a sweep definition with ``kind: rl``, e.g. ``sweeps/rl_table2.yaml``), run by ``sweeps.run``:

    python -m sweeps.run rl_table2 [seeds=0,1,2] [columns=a,b] [total_steps=N] [reuse=DIR] [profile=cpu]
                                   [jobs=N] [data_root=DIR] [sweep_dir=DIR] [dry_run=true] [srl-rl overrides ...]
    make rl-table

Options (``key=value``; anything else is an srl-rl Hydra override given to every job):

  seeds=0,1,2       default: the definition's seeds
  columns=a,b       a subset of the definition's columns (its order is kept)
  total_steps=N     the PPO budget of every job (default: the definition's ``total_steps``)
  reuse=DIR         a results sweep folder of the representations' sweep (``python -m sweeps.run table2``):
                    the learned columns' encoders are its srl-train runs of the same seed; refused (exit 2)
                    when a needed (column, seed) has no ok run there
  profile=cpu       stage 1's profile (without reuse; default: the definition's representations.profile, else cpu)
  jobs=N            srl-rl jobs at once (default: the definition's ``jobs``, else 1; each job runs n_envs=2 env
                    processes, and two jobs fill the cores while the other one's PPO update runs)
  data_root=DIR     where stage 1's datasets live
  sweep_dir=DIR     the sweep folder (default multirun/<name>-<timestamp>)
  rerun=none|changed|all   see "Resume" below
  dry_run=true      write sweep.json and print the jobs, launch nothing

Stage 1 (only when a column has ``obs: learned``): without ``reuse``, the representations' sweep
``python -m sweeps.run <representations.sweep> columns=<train columns> seeds=<seeds>`` trains them into
``<sweep dir>/representations`` (skipped when that folder already holds every needed ok run: a rerun into
the same ``sweep_dir`` resumes; a definition's ``representations.from``, a list of folders, names runs trained
already, e.g. a ladder level's: those are used and stage 1 trains the rest). Stage 2: one ``srl-rl`` job per
column x seed in ``<i>_<column>_s<seed>``, run seed by seed (every column of the first seed, then the next
seed: a sweep stopped early leaves whole rows of seeds; its output in ``job.log``; a job whose folder already
has an ok ``rl.json`` with the same overrides is kept).
Resume: running the same command again into the same ``sweep_dir`` keeps every job whose folder has an ok
``rl.json`` with the same overrides, and reruns failed and interrupted ones. An interrupted PPO job *restarts*
from step 0: stable-baselines3 can save the model and its step count, but not the rollout buffer, the
environments' states and the random generators' states, so a resumed run would not give the numbers of an
uninterrupted one (and a job is minutes long). A done job whose overrides changed stops the sweep (one line,
exit 2) unless ``rerun=changed`` (rerun those) or ``rerun=all``. SIGTERM, SIGINT or SIGHUP ends every running srl-rl job
(and stage 1's sweep, which stops its own jobs) within seconds; their folders record ``"status":
"interrupted"``; the exit status is 128 + the signal's number; a second signal while they stop is ignored (kill -9
forces). ``python -m sweeps.run status sweep_dir=DIR`` shows each job's state.
Then ``sweeps.collect_rl`` writes ``rl-results.csv`` / ``rl-results.md`` and ``sweeps.rl_figures``
``rl-learning_curves.png``. Progress lines start with ``[rl-sweep]``. Exit status 1 when any expected job is
missing or failed (stage 1 included), 2 for the user's mistakes (one line).
"""

from __future__ import annotations

import json
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from datetime import datetime
from pathlib import Path

import yaml

from srl.files import write_json
from sweeps.common import CONF, ROOT, SweepError, rerun_option, select, split_options
from sweeps.folders import PID_FILE, find_jobs, group_alive, rl_job_dirs, write_pid_file
from sweeps.lock import SweepLock
from sweeps.status import eta_line
from sweeps.stopping import AGAIN, Stopped, catch_stops, restore

OPTIONS = ("seeds", "columns", "total_steps", "reuse", "profile", "jobs", "data_root", "sweep_dir", "rerun",
           "dry_run")
STOP_GRACE_S = 20.0  # longer than sweeps.run's own (10 s): stage 1's sweeps.run ends its jobs before it could be killed
_children: dict[int, subprocess.Popen] = {}  # the running srl-rl jobs and stage 1 (each its own process group)
_stopping = threading.Event()


def _stop_children(grace: float = STOP_GRACE_S) -> None:
    """SIGTERM to every child's process group (an srl-rl job and its env processes; stage 1's sweeps.run, which
    stops its own jobs), also to a job registered while stopping; SIGKILL to the groups with a process left after
    ``grace`` seconds. A child is gone when it has exited (reaped here or by its job's thread) and its group is
    empty."""
    _stopping.set()
    signalled: dict[int, subprocess.Popen] = {}
    t0 = time.time()
    while True:
        for pid, p in list(_children.items()):
            if pid not in signalled:
                signalled[pid] = p
                try:
                    os.killpg(pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass
        if all(p.poll() is not None and not group_alive(pid) for pid, p in signalled.items()):
            return
        if time.time() - t0 > grace:
            break
        time.sleep(0.1)
    for pid in signalled:
        try:
            os.killpg(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def say(msg: str) -> None:
    print(f"[rl-sweep] {msg}", flush=True)


def load(path: Path) -> dict:
    d = yaml.safe_load(path.read_text())
    for key in ("env", "columns", "seeds", "total_steps"):
        if key not in d:
            raise SweepError(f"{path}: missing key {key!r}")
    d.setdefault("name", path.stem)
    d.setdefault("overrides", [])
    if not (CONF / "env" / f"{d['env']}.yaml").exists():
        raise SweepError(f"{path}: env {d['env']!r} has no conf/env/{d['env']}.yaml")
    for c in d["columns"]:
        c.setdefault("overrides", [])
        if not (CONF / "obs" / f"{c.get('obs')}.yaml").exists():
            raise SweepError(f"{path}: column {c.get('column')!r}: obs {c.get('obs')!r} has no conf/obs/ file")
        if (c["obs"] == "learned") != bool(c.get("train")):
            raise SweepError(f"{path}: column {c['column']!r}: obs=learned needs train=<column of "
                             f"the representations' sweep>, and only obs=learned takes one")
    if any(c["obs"] == "learned" for c in d["columns"]) and not (d.get("representations") or {}).get("sweep"):
        raise SweepError(f"{path}: learned columns need representations.sweep (e.g. table2)")
    d["path"] = str(path)
    return d


def find_runs(folder: Path, needed: list[tuple[str, int]]) -> tuple[dict, list[tuple[str, int]]]:
    """({(train column, seed): run folder} of the ok srl-train runs under ``folder``, the needed ones missing)."""
    ok = {(j["column"], j["seed"]): Path(j["dir"]) for j in find_jobs(folder) if j["status"] == "ok"}
    return ok, [k for k in needed if k not in ok]


def runs_from(d: dict, needed: list[tuple[str, int]]) -> dict:
    """{(train column, seed): run folder} of the needed runs already trained in the folders the definition's
    ``representations.from`` names (e.g. an RL point's ladder level: ``sweeps.rl_ladder``), the first folder that has
    one winning; stage 1 trains only the others."""
    found: dict = {}
    for folder in (d.get("representations") or {}).get("from", []):
        if Path(folder).is_dir():
            ok, _ = find_runs(Path(folder), needed)
            found.update({k: v for k, v in ok.items() if k in needed and k not in found})
    return found


def stage1_command(d: dict, folder: Path, needed: list[tuple[str, int]], profile: str,
                   data_root: str | None) -> list[str]:
    """The representations' sweep (``python -m sweeps.run <representations.sweep> ...``) into ``folder``."""
    cols = list(dict.fromkeys(c for c, _ in needed))
    seeds = sorted({s for _, s in needed})
    cmd = [sys.executable, "-m", "sweeps.run", str(d["representations"]["sweep"]), f"columns={','.join(cols)}",
           f"seeds={','.join(map(str, seeds))}", f"profile={profile}", f"sweep_dir={folder}",
           *d["representations"].get("overrides", [])]
    return cmd + ([f"data_root={data_root}"] if data_root else [])


def job_overrides(d: dict, col: dict, seed: int, total: int, run: Path | None, extra: list[str]) -> list[str]:
    return [f"env={d['env']}", f"obs={col['obs']}", *([f"run={run}"] if run else []), f"seed={seed}",
            f"total_steps={total}", f"column={col['column']}", "progress_bar=false", *d["overrides"],
            *col["overrides"], *extra]


def _previous(job: dict) -> tuple[str | None, list | None]:
    """(status of the job folder's rl.json or None, the overrides it ran with or None)."""
    rl, ov = Path(job["dir"]) / "rl.json", Path(job["dir"]) / ".hydra" / "overrides.yaml"
    try:
        status = json.loads(rl.read_text()).get("status")
    except (OSError, ValueError):
        status = None
    try:
        overrides = yaml.safe_load(ov.read_text())
    except (OSError, yaml.YAMLError):
        overrides = None
    return status, overrides


def _done(job: dict) -> bool:
    """The job's folder already holds an ok rl.json of exactly these overrides (a resumed sweep)."""
    status, overrides = _previous(job)
    return status == "ok" and overrides == job["overrides"] and not job.get("rerun")


def check_rerun(todo: list[dict], rerun: str) -> None:
    """A done job whose overrides changed is not reused silently: refused unless ``rerun=changed|all`` (then its
    job reruns); ``rerun=all`` reruns every job."""
    changed = []
    for j in todo:
        status, overrides = _previous(j)
        if rerun == "all" and status is not None:
            j["rerun"] = True
        elif status == "ok" and overrides is not None and overrides != j["overrides"]:
            diff = sorted(set(map(str, j["overrides"])) ^ set(map(str, overrides)))
            changed.append(f"{Path(j['dir']).name} ({', '.join(diff[:4])})")
            j["rerun"] = True
    if changed and rerun == "none":
        raise SweepError(f"{len(changed)} done job(s) ran with other overrides: {'; '.join(changed)}; pass "
                         "rerun=changed to rerun them (their results are replaced), or use another sweep_dir")


def run_job(job: dict, i: int, n: int) -> str:
    """One srl-rl job as a subprocess; a job that wrote no rl.json (a refused config, a crash before the job
    started) gets a failed one with the last line of its output. Returns ok | failed."""
    label, out = f"{job['column']} seed {job['seed']}", Path(job["dir"])
    if _done(job):
        say(f"job {i}/{n} already done: {label} ({out})")
        return "ok"
    if _stopping.is_set():
        return "stopped"
    out.mkdir(parents=True, exist_ok=True)
    (out / "rl.json").unlink(missing_ok=True)
    was = "restarted from step 0" if (out / "job.log").exists() else "started"
    say(f"job {i}/{n} {was}: {label} -> {out}")
    t0 = time.time()
    cmd = [sys.executable, "-m", "srl.rl.cli", *job["overrides"], f"hydra.run.dir={out}"]
    with open(out / "job.log", "w") as log:
        proc = subprocess.Popen(cmd, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
                                env=dict(os.environ, PYTHONUNBUFFERED="1"))
        _children[proc.pid] = proc
        write_pid_file(out, proc.pid)
        if _stopping.is_set():  # the sweep began to stop while this job was being started: it does not run on
            try:
                os.killpg(proc.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        try:
            rc = proc.wait()
        finally:
            _children.pop(proc.pid, None)
            (out / PID_FILE).unlink(missing_ok=True)
    if _stopping.is_set() and rc != 0:
        write_json(out / "rl.json", {
            "status": "interrupted", "signal": "SIGTERM", "column": job["column"], "seed": job["seed"],
            "error": "interrupted (restarts from step 0 when the sweep's command is run again)",
            "wall_time_s": round(time.time() - t0, 2)}, "the interruption record")
        say(f"job {i}/{n} interrupted: {label}")
        return "stopped"
    lines = (out / "job.log").read_text(errors="replace").strip().splitlines()
    try:
        rl = json.loads((out / "rl.json").read_text())
    except (OSError, ValueError):
        rl = {"status": "failed", "error": f"srl-rl exited with {rc}: {lines[-1] if lines else 'no output'}",
              "column": job["column"], "seed": job["seed"], "wall_time_s": round(time.time() - t0, 2)}
        write_json(out / "rl.json", rl, "the failure record")
    if rl.get("status") == "ok" and rc == 0:
        say(f"job {i}/{n} ok: {label}: success rate {rl['success_rate']:.2f}, mean return {rl['mean_return']:.1f} "
            f"({rl['budget']['steps_done']} steps, {rl['steps_per_s']:.0f} steps/s, {time.time() - t0:.0f} s); "
            f"{eta_line(out.parent)}")
        return "ok"
    say(f"job {i}/{n} FAILED: {label}: {rl.get('error')} (see {out / 'job.log'})")
    return "failed"


def rl_sweep(path: Path, argv: list[str]) -> int:
    d = load(path)
    opts, extra = split_options(argv, OPTIONS)
    seeds, columns = select(d, opts)
    rerun = rerun_option(opts)
    try:
        total, jobs = int(opts.get("total_steps", d["total_steps"])), int(opts.get("jobs", d.get("jobs", 1)))
    except ValueError as e:
        raise SweepError(f"total_steps and jobs must be integers ({e})") from None
    if total < 1 or jobs < 1:
        raise SweepError("total_steps and jobs must be >= 1")
    dry = opts.get("dry_run", "false").lower() in ("1", "true", "yes")
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    sweep_dir = Path(opts.get("sweep_dir") or ROOT / "multirun" / f"{d['name']}-{stamp}").resolve()
    needed = list(dict.fromkeys((c["train"], s) for c in columns if c["obs"] == "learned" for s in seeds))
    elsewhere = {} if opts.get("reuse") else runs_from(d, needed)  # representations.from: trained already
    train = [k for k in needed if k not in elsewhere]  # what stage 1 trains (without reuse)
    runs: dict = dict(elsewhere)
    reps = Path(opts["reuse"]).resolve() if opts.get("reuse") else sweep_dir / "representations"
    if opts.get("reuse") and needed:  # refused before any work
        if not reps.is_dir():
            raise SweepError(f"reuse={opts['reuse']}: no such folder")
        runs, missing = find_runs(reps, needed)
        if missing:
            raise SweepError(f"reuse={opts['reuse']}: no ok srl-train run of "
                             f"{', '.join(f'{c} seed {s}' for c, s in missing)} in that folder")
    with SweepLock(sweep_dir, "python -m sweeps.run " + shlex.join([str(path), *argv])) as lock:  # one writer
        note = lock.acquire()
        if note:
            say(f"{sweep_dir}: {note}")
        there = rl_job_dirs(sweep_dir)  # a job run before under other seeds= keeps its folder (another index)
        expected = [{"column": c["column"], "seed": s, "obs": c["obs"], "train": c.get("train"),
                     "dir": str(there.get((c["column"], s)) or sweep_dir / f"{i * len(seeds) + k}_{c['column']}_s{s}")}
                    for i, c in enumerate(columns) for k, s in enumerate(seeds)]
        manifest = {"name": d["name"], "kind": "rl", "env": d["env"], "definition": d["path"], "total_steps": total,
                    "columns": [c["column"] for c in columns], "seeds": seeds, "expected": expected,
                    "representations": {"folder": str(reps), "reused": bool(opts.get("reuse")),
                                        "needed": [{"column": c, "seed": s} for c, s in needed]},
                    "jobs": jobs, "extra": extra, "cwd": os.getcwd(),
                    "started": datetime.now().isoformat(timespec="seconds")}
        sweep_dir.mkdir(parents=True, exist_ok=True)

        def write():
            write_json(sweep_dir / "sweep.json", manifest)

        write()
        say(f"{d['name']} (env {d['env']}): {len(columns)} columns x {len(seeds)} seeds = {len(expected)} srl-rl jobs "
            f"of {total} steps, {jobs} at a time; folder {sweep_dir}")
        stage1 = stage1_command(d, reps, train, opts.get("profile", d["representations"].get("profile", "cpu")),
                                opts.get("data_root")) if train else []
        manifest["representations"]["from"] = {f"{c}_s{s}": str(p) for (c, s), p in elsewhere.items()}
        if elsewhere:
            say(f"representations already trained ({', '.join(f'{c} s{s}' for c, s in elsewhere)}): "
                f"{', '.join(sorted({str(p.parent) for p in elsewhere.values()}))}")
        if train:
            say(f"representations ({', '.join(f'{c} s{s}' for c, s in train)}): "
                + (f"reused from {reps}" if opts.get("reuse") else
                   f"stage 1 trains them into {reps}: python {shlex.join(stage1[1:])}"))
            if not opts.get("reuse"):
                manifest["representations"]["command"] = "python " + shlex.join(stage1[1:])
                write()
        order = [c["column"] for c in columns]
        by_seed = sorted(expected, key=lambda j: (seeds.index(j["seed"]), order.index(j["column"])))
        if dry:
            for j in by_seed:
                run = runs.get((j["train"], j["seed"])) if j["train"] else None
                shown = f"run=<{j['train']} seed {j['seed']}>" if j["train"] and not run else ""
                col = next(c for c in columns if c["column"] == j["column"])
                ov = job_overrides(d, col, j["seed"], total, run, extra)
                say(f"job {Path(j['dir']).name}: srl-rl {shlex.join(ov)} {shown}".rstrip())
            return 0

        t0 = time.time()
        for j in by_seed:  # the rerun check first: a refused rerun does no work
            col = next(c for c in columns if c["column"] == j["column"])
            j["overrides"] = job_overrides(d, col, j["seed"], total, None, extra)
        check_rerun([j for j in by_seed if not j["train"]], rerun)
        handlers = catch_stops()
        _stopping.clear()
        try:
            return _run_stages(d, opts, columns, seeds, total, extra, train, reps, runs, stage1, manifest, write,
                               expected, by_seed, rerun, sweep_dir, t0)
        except Stopped as e:
            say(f"{e}: stopping every job (their folders record it; run the same command again to rerun them; {AGAIN})")
            _stop_children()
            manifest.update(finished=datetime.now().isoformat(timespec="seconds"), stopped=str(e),
                            wall_time_s=round(time.time() - t0, 1))
            write()
            say(f"stopped by {e}; {eta_line(sweep_dir)}")
            return 128 + e.signum
        finally:
            restore(handlers)


def _run_stages(d, opts, columns, seeds, total, extra, needed, reps, runs, stage1, manifest, write, expected, by_seed,
                rerun, sweep_dir, t0) -> int:
    if needed and not opts.get("reuse"):  # needed: what representations.from did not already have
        elsewhere = runs
        runs, missing = find_runs(reps, needed) if reps.is_dir() else ({}, needed)
        runs.update(elsewhere)
        if missing:
            say("stage 1: training the representations")
            proc = subprocess.Popen(stage1, cwd=ROOT, env=dict(os.environ, PYTHONUNBUFFERED="1"),
                                    start_new_session=True)
            _children[proc.pid] = proc
            rc = proc.wait()
            _children.pop(proc.pid, None)
            runs, missing = find_runs(reps, needed)
            runs.update(elsewhere)
            manifest["representations"]["returncode"] = rc
        else:
            say(f"stage 1: every needed run is already in {reps}")
        for c, s in missing:
            say(f"stage 1: no ok srl-train run of {c} seed {s}: its RL jobs are skipped (failed)")
    wanted = {(n["column"], n["seed"]) for n in manifest["representations"]["needed"]}
    manifest["representations"]["runs"] = {f"{c}_s{s}": str(p) for (c, s), p in runs.items() if (c, s) in wanted}
    todo = []
    for j in by_seed:
        col = next(c for c in columns if c["column"] == j["column"])
        run = runs.get((j["train"], j["seed"])) if j["train"] else None
        j["overrides"] = job_overrides(d, col, j["seed"], total, run, extra)
        if j["train"] and run is None:
            Path(j["dir"]).mkdir(parents=True, exist_ok=True)
            write_json(Path(j["dir"]) / "rl.json", {
                "status": "failed", "column": j["column"], "seed": j["seed"],
                "error": f"stage 1 gave no ok srl-train run of {j['train']} seed {j['seed']} (see {reps})"},
                "the failure record")
        else:
            todo.append(j)
    check_rerun([j for j in todo if j["train"]], rerun)  # the learned columns' overrides name their encoder
    write()
    say(f"stage 2: {len(todo)} srl-rl jobs")
    pool = ThreadPoolExecutor(max_workers=int(manifest["jobs"]))
    try:
        futures = [pool.submit(run_job, j, i + 1, len(todo)) for i, j in enumerate(todo)]
        for f in futures:
            while not f.done():  # a short wait: the main thread stays ready for SIGTERM / SIGINT
                time.sleep(0.2)
    finally:
        pool.shutdown(wait=False, cancel_futures=True)
    manifest.update(finished=datetime.now().isoformat(timespec="seconds"),
                    wall_time_s=round(time.time() - t0, 1))
    write()

    from sweeps.collect_rl import write_results  # lazy: matplotlib, only when the sweep collects its results
    from sweeps.rl_figures import sweep_figure

    rows, problems, md = write_results(sweep_dir)
    print(md)
    fig = sweep_figure(sweep_dir, order=[c["column"] for c in columns], title=f"{d['name']}: env {d['env']}")
    # this run's jobs: the folder may hold other seeds' rows too (a sweep resumed with other seeds=)
    ok = len({(r["column"], r["seed"]) for r in rows} & {(j["column"], j["seed"]) for j in expected})
    say(f"{ok}/{len(expected)} jobs ok in {time.time() - t0:.0f} s; {sweep_dir / 'rl-results.md'}, "
        f"{sweep_dir / 'rl-results.csv'}{f', {fig}' if fig else ''}")
    rc1 = manifest["representations"].get("returncode", 0)
    return 0 if not problems and not rc1 else 1
