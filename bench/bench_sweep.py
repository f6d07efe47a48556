"""Sweep throughput: ``jobs=2`` (2 processes x 1 torch thread) against ``jobs=1`` (1 process x 2 threads).

    PYTHONPATH=. python bench/bench_sweep.py                  # 2 rounds, table2 reduced (see below)
    PYTHONPATH=. python bench/bench_sweep.py --rounds 3 --seeds 100,101,102,103
    make bench-sweep

Runs ``python -m sweeps.run`` (the real multirun: joblib launcher, sweeps.job, collection) on a reduced table:
``--columns`` of table2 x ``--seeds`` (development seeds), each job ``--epochs`` epochs of at most
``--batches`` steps, no end figures, no NIEQA, CPU profile. The variants alternate (jobs=2, jobs=1, jobs=2, ...)
and the throughput ratio is taken per round: wall time jobs=1 ÷ jobs=2 (> 1: two single-thread jobs are faster).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.loop_common import ROOT, load_avg, spread


def run_sweep(jobs: int, args, out: Path) -> float:
    cmd = [sys.executable, "-m", "sweeps.run", "table2", "profile=cpu", f"seeds={args.seeds}",
           f"columns={args.columns}", f"jobs={jobs}", f"data_root={args.data_root}", f"sweep_dir={out}",
           f"epochs={args.epochs}", f"trainer.limit_train_batches={args.batches}", "evaluate_at_end=false",
           "nieqa=false", "trainer.enable_progress_bar=false"]
    t = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    dt = time.perf_counter() - t
    if proc.returncode:
        raise SystemExit(f"bench_sweep: {' '.join(cmd[2:])} failed (exit {proc.returncode}); see {out}/sweep.log")
    return dt


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data-root", default="data")
    ap.add_argument("--columns", default="priors5_freeze3,supervised")
    ap.add_argument("--seeds", default="100,101")
    ap.add_argument("--epochs", type=int, default=1)
    ap.add_argument("--batches", type=int, default=20)
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args(argv)
    times = {2: [], 1: []}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            for jobs in (2, 1):
                times[jobs].append(run_sweep(jobs, args, Path(tmp) / f"r{r}-j{jobs}"))
                print(f"[bench_sweep] round {r + 1}: jobs={jobs}: {times[jobs][-1]:.1f} s", flush=True)
    n = len(args.columns.split(",")) * len(args.seeds.split(","))
    ratio = [a / b for a, b in zip(times[1], times[2], strict=True)]
    print(f"\n# sweep throughput ({n} jobs: {args.columns} x seeds {args.seeds}, {args.epochs} epoch(s) of <= "
          f"{args.batches} steps; load avg {load_avg()})\n")
    print("| variant | wall s (median [min-max]) | jobs/min |\n|---|---|---|")
    for jobs in (2, 1):
        med = statistics.median(times[jobs])
        print(f"| jobs={jobs} x {2 // jobs} thread(s) | {spread(times[jobs])} | {60 * n / med:.2f} |")
    print(f"\njobs=1 wall ÷ jobs=2 wall: {spread(ratio)}")


if __name__ == "__main__":
    main()
