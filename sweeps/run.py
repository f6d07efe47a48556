"""Run a paper table as one Hydra multirun, then collect it.

    python -m sweeps.run table2 profile=cpu seeds=0,1,2 [jobs=2] [hydra overrides ...]
    make table T=2 PROFILE=cpu SEEDS=0,1,2

The first argument is a sweep definition: a name in ``sweeps/`` (table1..table4, smoke) or a path to a
yaml file of the same shape. A definition with ``kind: rl`` (rl_table2, rl_smoke) is an RL table, run by
``sweeps.rl_run`` (its own options: see there). Options (``key=value``; anything else is passed to every job
as a Hydra override):

  profile=cpu|paper     per-profile overrides of the definition (default cpu)
  seeds=0,1,2           default: the definition's seeds
  columns=a,b           a subset of the definition's columns (its order is kept)
  jobs=N                parallel jobs of the local joblib launcher (default: 2 with profile=cpu, else 1)
  gpus=N                local GPUs: jobs=N by default, each running job holds one GPU (trainer.devices=[i])
  launcher=joblib|slurm|local|basic   joblib (local processes, torch threads capped at cores // jobs), slurm
                        (conf/hydra/launcher/slurm.yaml through submitit), local (submitit's local executor,
                        conf/hydra/launcher/local.yaml: the Slurm path's submission on this machine, all jobs
                        at once), basic (Hydra's sequential one)
  runner=job|srl-train  job (default): sweeps.job, srl-train's run() with failures recorded per job;
                        srl-train: the plain console script (Hydra re-raises the first failure at the end)
  data_root=DIR         where datasets live (also passed to the jobs)
  sweep_dir=DIR         the multirun folder (default multirun/<name>-<profile>-<timestamp>)
  dry_run=true          write sweep.json and print the command, launch nothing

Order of work: generate the dataset when missing (``srl-generate``, in this process's folder), write
``<sweep dir>/sweep.json`` (what is expected), launch the multirun (its output is echoed and saved to
``<sweep dir>/sweep.log``; ``[sweep]`` lines report progress), then ``sweeps.collect`` writes
``results.csv`` and ``results.md``. Exit status 1 when any expected job is missing or failed.
"""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
import threading
import time
from datetime import datetime
from pathlib import Path

import yaml

from sweeps.collect import collect

SWEEPS = Path(__file__).resolve().parent
ROOT = SWEEPS.parent
CONF = ROOT / "conf"
OPTIONS = ("profile", "seeds", "columns", "jobs", "gpus", "launcher", "runner", "data_root", "sweep_dir", "dry_run")
SUBDIR = "${hydra.job.num}_${column}_s${seed}"


class SweepError(Exception):
    """The user's mistake (an unknown definition, column or option, a config that does not compose): ``main``
    prints one line ``sweeps.run: error: ...`` and exits 2."""


def definition_path(name: str) -> Path:
    path = Path(name)
    if not (path.suffix in (".yaml", ".yml") and path.exists()):
        path = SWEEPS / f"{name}.yaml"
    if not path.exists():
        known = ", ".join(sorted(p.stem for p in SWEEPS.glob("*.yaml")))
        raise SweepError(f"no sweep definition {name!r} (known: {known}; or a path to a .yaml)")
    return path


def load_definition(name: str) -> dict:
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
        if not (CONF / "experiment" / "cols" / f"{c['column']}.yaml").exists():
            raise SweepError(f"{path}: column {c['column']!r} has no conf/experiment/cols/"
                             f"{c['column']}.yaml")
    d["path"] = str(path)
    return d


def select(d: dict, opts: dict) -> tuple[list[int], list[dict]]:
    """The seeds (``seeds=`` or the definition's) and columns (``columns=``, in the definition's order) to run."""
    seeds = [int(s) for s in (opts["seeds"].split(",") if opts.get("seeds") else d["seeds"])]
    columns = d["columns"]
    if opts.get("columns"):
        wanted = opts["columns"].split(",")
        unknown = set(wanted) - {c["column"] for c in columns}
        if unknown:
            raise SweepError(f"columns not in {d['name']}: {', '.join(sorted(unknown))}")
        columns = [c for c in columns if c["column"] in wanted]
    return seeds, columns


def parse_argv(argv: list[str]) -> tuple[str, dict, list[str]]:
    if not argv or "=" in argv[0] or argv[0] in ("-h", "--help"):
        print(__doc__)
        raise SystemExit(0 if argv and argv[0] in ("-h", "--help") else 2)
    opts, extra = {}, []
    for a in argv[1:]:
        key, sep, value = a.partition("=")
        if sep and key in OPTIONS:
            opts[key] = value
        else:
            extra.append(a)
    return argv[0], opts, extra


def compose_job_config(overrides: list[str]):
    """srl-train's config for these overrides (Hydra's compose API: no torch), to find the dataset folder."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
            return compose("train", overrides=overrides)
    except (HydraException, OmegaConfBaseException) as e:  # a bad override or config option: the user's
        raise SweepError(" ".join(str(e).split())) from e


def ensure_dataset(cfg, data_root: str | None, extra: list[str]) -> None:
    folder = Path(str(cfg.dataset.dir))
    if (folder / "dataset.json").exists():
        print(f"[sweep] dataset {folder} present")
        return
    cmd = [sys.executable, "-m", "sim.generate", f"dataset={cfg.dataset.name}", f"image_size={cfg.image_size}"]
    if data_root:
        cmd.append(f"data_root={data_root}")
    cmd += [o for o in extra if o.startswith("dataset.")]  # e.g. dataset.episodes=... changes the recording
    print(f"[sweep] generating the dataset: srl-generate {' '.join(cmd[3:])}", flush=True)
    subprocess.run(cmd, check=True)


def progress_monitor(sweep_dir: Path, total: int, stop: threading.Event) -> None:
    """Print a line each time a job folder gets its metrics.json."""
    seen: set[Path] = set()
    while True:
        done = stop.wait(3.0)
        for m in sorted(sweep_dir.glob("*/metrics.json")):
            if m in seen:
                continue
            seen.add(m)
            try:
                status = json.loads(m.read_text()).get("status", "?")
            except ValueError:
                continue  # being written: next round
            print(f"[sweep] {len(seen)}/{total} finished: {m.parent.name} ({status})", flush=True)
        if done:
            return


def main(argv: list[str] | None = None) -> int:
    try:
        return sweep(argv)
    except SweepError as e:
        print(f"sweeps.run: error: {e}", file=sys.stderr, flush=True)
        return 2


def sweep(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    name, opts, extra = parse_argv(argv)
    if (yaml.safe_load(definition_path(name).read_text()) or {}).get("kind") == "rl":  # an RL table: sweeps.rl_run
        from sweeps.rl_run import rl_sweep

        return rl_sweep(definition_path(name), argv[1:])
    d = load_definition(name)
    profile = opts.get("profile", "cpu")
    if profile not in d["profiles"]:
        raise SweepError(f"{d['name']} has no profile {profile!r} (has {', '.join(d['profiles'])})")
    seeds, columns = select(d, opts)
    launcher = opts.get("launcher", "joblib")
    if launcher not in ("joblib", "slurm", "local", "basic"):
        raise SweepError(f"launcher must be joblib, slurm, local or basic, got {launcher!r}")
    runner = opts.get("runner", "job")
    if runner not in ("job", "srl-train"):
        raise SweepError(f"runner must be job or srl-train, got {runner!r}")
    gpus = int(opts.get("gpus", 0))
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    jobs = int(opts.get("jobs") or gpus or (2 if profile == "cpu" else 1))
    jobs = max(1, min(jobs, len(columns) * len(seeds)))
    if launcher == "local":  # submitit's local executor starts every job at once
        jobs = len(columns) * len(seeds)
    data_root = opts.get("data_root")
    sweep_name = f"{d['name']}-{profile}"
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
    sweep_dir = Path(opts.get("sweep_dir") or ROOT / "multirun" / f"{sweep_name}-{stamp}").resolve()

    common = [f"dataset={d['dataset']}", *d["profiles"][profile], *d.get("overrides", []), *extra]
    if data_root:
        common.append(f"data_root={data_root}")
    # hydra.launcher.* and the like are the multirun's overrides, not the job config's
    job_overrides = [o for o in common if not o.lstrip("+~").startswith("hydra")]
    cfg = compose_job_config([*job_overrides, f"experiment=cols/{columns[0]['column']}", f"seed={seeds[0]}"])

    threads = max(1, cores // jobs) if launcher != "slurm" else None
    cmd = [sys.executable, "-m", "sweeps.job" if runner == "job" else "srl.train", "-m",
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

    sweep_dir.mkdir(parents=True, exist_ok=True)
    manifest = {"name": d["name"], "table": d["table"], "dataset": d["dataset"], "profile": profile,
                "definition": d["path"], "columns": columns, "seeds": seeds,
                "expected": [{"column": c["column"], "seed": s} for c in columns for s in seeds],
                "launcher": launcher, "jobs": jobs if launcher == "joblib" else None, "threads": threads,
                "runner": runner, "command": shown, "argv": cmd[1:], "cwd": os.getcwd(),
                "started": datetime.now().isoformat(timespec="seconds")}
    (sweep_dir / "sweep.json").write_text(json.dumps(manifest, indent=2))
    print(f"[sweep] {d['name']} ({d['dataset']}, profile {profile}): {len(columns)} columns x {len(seeds)} seeds "
          f"= {total} jobs, {launcher}{f' x{jobs}' if launcher == 'joblib' else ''}"
          f"{f', {threads} torch threads each' if threads else ''}; folder {sweep_dir}")
    print(f"[sweep] {shown}", flush=True)
    if opts.get("dry_run", "false").lower() in ("1", "true", "yes"):
        return 0

    try:
        ensure_dataset(cfg, data_root, extra)
    except subprocess.CalledProcessError as e:
        manifest["error"] = f"dataset generation failed: {shlex.join(e.cmd)} exited with {e.returncode}"
        (sweep_dir / "sweep.json").write_text(json.dumps(manifest, indent=2))
        print(f"[sweep] {manifest['error']}", file=sys.stderr)
        return 1
    env = dict(os.environ, SRL_SWEEP_TOTAL=str(total), PYTHONUNBUFFERED="1")
    if gpus:
        env["SRL_SWEEP_GPUS"] = str(gpus)
    if threads:
        env.setdefault("OMP_NUM_THREADS", str(threads))
    t0 = time.time()
    stop = threading.Event()
    monitor = threading.Thread(target=progress_monitor, args=(sweep_dir, total, stop), daemon=True)
    monitor.start()
    with open(sweep_dir / "sweep.log", "w") as log:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                                bufsize=1)
        assert proc.stdout is not None
        for line in proc.stdout:
            sys.stdout.write(line)
            log.write(line)
        rc = proc.wait()
    stop.set()
    monitor.join()
    manifest.update(finished=datetime.now().isoformat(timespec="seconds"), returncode=rc,
                    wall_time_s=round(time.time() - t0, 1))
    (sweep_dir / "sweep.json").write_text(json.dumps(manifest, indent=2))
    if rc:
        print(f"[sweep] the multirun exited with status {rc} (see {sweep_dir / 'sweep.log'}); collecting anyway")
    summary = collect(sweep_dir)
    print(Path(summary["results_md"]).read_text())
    print(f"[sweep] {summary['ok']}/{summary['expected']} jobs ok in {time.time() - t0:.0f} s; "
          f"{summary['results_md']}, {summary['results_csv']}")
    return 0 if rc == 0 and not summary["failed"] else 1


if __name__ == "__main__":  # through the imported module, so that sweeps.rl_run raises this same SweepError
    from sweeps.run import main as _main

    sys.exit(_main())
