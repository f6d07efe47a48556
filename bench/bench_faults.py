"""The kill -9 battery (issue 36): a smoke sweep killed whole at random instants, then resumed.

    python bench/bench_faults.py [--instants 20] [--seed 0] [--data-root DIR] [--out DIR]   (about 15-25 min)

First the smoke sweep runs uninterrupted (the reference). Then, for each of ``--instants`` random instants in
(0, its wall time), the same sweep starts into a fresh folder and is killed whole at that instant: SIGKILL to
``sweeps.run``'s session and to every process that names the folder (the multirun, its joblib workers, every job
named by a ``job.pid``), so nothing can record anything. Then:

1. no partial result file: every ``metrics.json``, ``sweep.json``, ``.plan.json`` and ``results.csv`` in the folder
   parses, every ``*.ckpt`` loads, and no ``states.npz`` is truncated;
2. the same command resumes it to the end (exit 0), taking over the lock when the killed sweep held it;
3. its ``results.csv`` equals the reference value for value.

Prints one row per instant and a summary; exit status 1 if any instant failed a check.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SWEEP = ["smoke", "jobs=2", "epochs=5"]  # the smoke sweep with a few epochs: time to be killed half-way


def _env() -> dict:
    return dict(os.environ, OMP_NUM_THREADS="1", WANDB_MODE="offline", PYTHONUNBUFFERED="1")


def _cmd(data_root: Path, folder: Path) -> list[str]:
    return [sys.executable, "-m", "sweeps.run", *SWEEP, f"data_root={data_root}", f"sweep_dir={folder}"]


def _results(folder: Path) -> dict:
    with open(folder / "results.csv", newline="") as f:
        return {(r["column"], r["seed"], r["split"], r["metric"]): r["value"] for r in csv.DictReader(f)}


def _naming(folder: Path) -> list[int]:
    """Every process whose command line names the folder (the multirun, its workers, the jobs)."""
    pids, mark = [], str(folder).encode()
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit() and int(proc.name) != os.getpid():
            try:
                if mark in (proc / "cmdline").read_bytes():
                    pids.append(int(proc.name))
            except OSError:
                continue
    return pids


def kill_whole(p: subprocess.Popen, folder: Path) -> None:
    """SIGKILL to the sweep's session and to everything naming its folder, until nothing is left."""
    for _ in range(50):
        targets = _naming(folder)
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        for pid in targets:
            try:
                os.killpg(os.getpgid(pid), signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        p.poll()
        if not targets and p.returncode is not None:
            return
        time.sleep(0.1)


def partial_files(folder: Path) -> list[str]:
    """The result files that do not read whole."""
    import torch  # the checkpoints: the only heavy reader, kept out of the parent's start-up

    bad = []
    for path in folder.rglob("*"):
        if not path.is_file() or ".tmp-" in path.name:
            continue  # a temporary of a killed write is not a result file (it never took the name)
        try:
            if path.name in ("metrics.json", "sweep.json", ".plan.json", "rl.json"):
                json.loads(path.read_text())
            elif path.name == "results.csv":
                with open(path, newline="") as f:
                    list(csv.DictReader(f))
            elif path.suffix == ".ckpt":
                torch.load(path, map_location="cpu", weights_only=False)
            elif path.name == "states.npz":
                with zipfile.ZipFile(path) as z:
                    if z.testzip() is not None:
                        raise ValueError("a damaged member")
        except Exception as e:  # noqa: BLE001 (anything that does not read is the finding)
            bad.append(f"{path.relative_to(folder)}: {type(e).__name__}")
    return bad


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instants", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--data-root", default=None, help="where the tiny dataset is (generated there when missing)")
    ap.add_argument("--out", default=None, help="the sweep folders (default: a temporary folder)")
    args = ap.parse_args(argv)
    out = Path(args.out or tempfile.mkdtemp(prefix="bench-faults-")).resolve()
    data_root = Path(args.data_root).resolve() if args.data_root else out / "data"
    rng = random.Random(args.seed)

    t_all = time.time()
    subprocess.run([sys.executable, "-m", "sim.generate", "dataset=tiny_button", f"data_root={data_root}", "workers=1"],
                   cwd=ROOT, env=_env(), check=True, capture_output=True)  # first: the instants fall in the sweep
    t0 = time.time()
    ref = subprocess.run(_cmd(data_root, out / "reference"), cwd=ROOT, env=_env(), capture_output=True, text=True)
    if ref.returncode != 0:
        print(ref.stdout[-3000:], ref.stderr[-3000:])
        return 1
    wall = time.time() - t0
    reference = _results(out / "reference")
    print(f"[faults] reference: {len(reference)} values, {wall:.0f} s uninterrupted; {args.instants} instants "
          f"in (0, {wall:.0f}) s, folders under {out}", flush=True)
    print("| instant | killed at | partial files | resumed | lock taken over | results equal |")
    print("|---|---|---|---|---|---|")
    failed = 0
    for i in range(args.instants):
        folder = out / f"kill{i:02d}"
        at = rng.uniform(0.5, wall)
        p = subprocess.Popen(_cmd(data_root, folder), cwd=ROOT, env=_env(), stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, start_new_session=True)
        time.sleep(at)
        kill_whole(p, folder)
        bad = partial_files(folder) if folder.exists() else []
        held = (folder / ".sweep.lock").exists() and bool((folder / ".sweep.lock").read_text())
        res = subprocess.run(_cmd(data_root, folder), cwd=ROOT, env=_env(), capture_output=True, text=True)
        took_over = "took over the lock" in res.stdout
        equal = res.returncode == 0 and _results(folder) == reference
        ok = not bad and res.returncode == 0 and equal and (took_over or not held)
        failed += not ok
        print(f"| {i} | {at:.1f} s | {', '.join(bad) or 'none'} | exit {res.returncode} | "
              f"{'yes' if took_over else ('not held' if not held else 'NO')} | {'yes' if equal else 'NO'} |",
              flush=True)
        if res.returncode != 0:
            print(res.stdout[-2000:], res.stderr[-2000:], file=sys.stderr)
    print(f"[faults] {args.instants - failed}/{args.instants} instants: no partial file, resumed, lock taken over "
          f"where held, results equal to the uninterrupted sweep; {time.time() - t_all:.0f} s in all")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
