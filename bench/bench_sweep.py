"""Sweep throughput: ``jobs=2`` (2 processes x 1 torch thread) against ``jobs=1`` (1 process x 2 threads).

    PYTHONPATH=. python bench/bench_sweep.py                  # 2 rounds, table2 reduced (see below)
    PYTHONPATH=. python bench/bench_sweep.py --rounds 3 --seeds 100,101,102,103
    make bench-sweep

Runs ``python -m sweeps.run`` (the real multirun: joblib launcher, sweeps.job, collection) on a reduced table:
``--columns`` of table2 x ``--seeds`` (development seeds), each job ``--epochs`` epochs of at most
``--batches`` steps, no end figures and no NIEQA unless ``--full``, CPU profile. The variants alternate
(jobs=2, jobs=1, jobs=2, ...) and the throughput ratio is taken per round: wall time jobs=1 ÷ jobs=2 (> 1: two
single-thread jobs are faster).

``--threads-only``: instead, the thread scaling of one job's training loop (CNN, five priors, 64 px), 1 vs 2 torch
threads interleaved in one process: on an otherwise idle 2-core machine two 1-thread jobs give 2 x fps(1) against
fps(2) for one 2-thread job, so 2 x fps(1) / fps(2) > 1 favours jobs=2 (the start-up and evaluation of each job,
single-threaded Python mostly, favour it further).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import torch

from bench.loop_common import ROOT, build, load_avg, spread, time_loop


def run_sweep(jobs: int, args, out: Path) -> float:
    cmd = [sys.executable, "-m", "sweeps.run", "table2", "profile=cpu", f"seeds={args.seeds}",
           f"columns={args.columns}", f"jobs={jobs}", f"data_root={args.data_root}", f"sweep_dir={out}",
           f"epochs={args.epochs}", f"trainer.limit_train_batches={args.batches}", "trainer.enable_progress_bar=false"]
    if not args.full:
        cmd += ["evaluate_at_end=false", "nieqa=false"]
    t = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    dt = time.perf_counter() - t
    if proc.returncode:
        raise SystemExit(f"bench_sweep: {' '.join(cmd[2:])} failed (exit {proc.returncode}); see {out}/sweep.log")
    return dt


def thread_scaling(args) -> None:
    fps = {1: [], 2: []}
    for _ in range(args.rounds):
        for t in (1, 2):
            torch.set_num_threads(t)
            cfg, dm, module = build(["dataset=static_button_distractors", "priors=five", "backbone=cnn"],
                                    f"{args.data_root}/static_button_distractors-64px")
            fps[t].append(time_loop(cfg, dm, module, args.batches, 2)["fps"])
    ratio = [2 * a / b for a, b in zip(fps[1], fps[2], strict=True)]
    print(f"# one job's loop, 1 vs 2 torch threads ({args.rounds} rounds, load avg {load_avg()})\n")
    print(f"| threads | loop frames/s |\n|---|---|\n| 1 | {spread(fps[1])} |\n| 2 | {spread(fps[2])} |\n")
    print(f"2 x fps(1 thread) ÷ fps(2 threads): {spread(ratio)} (> 1 favours 2 jobs x 1 thread)")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data-root", default="data")
    ap.add_argument("--columns", default="priors5_freeze3,supervised")
    ap.add_argument("--seeds", default="100,101")
    ap.add_argument("--epochs", type=int, default=1)
    ap.add_argument("--batches", type=int, default=20)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--full", action="store_true",
                    help="keep each job's end-of-run evaluation (NIEQA, probes, figures), as in a real table sweep")
    ap.add_argument("--threads-only", action="store_true", help="only the 1- vs 2-thread loop of one job")
    args = ap.parse_args(argv)
    if args.threads_only:
        return thread_scaling(args)
    times = {2: [], 1: []}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            for jobs in (2, 1):
                times[jobs].append(run_sweep(jobs, args, Path(tmp) / f"r{r}-j{jobs}"))
                print(f"[bench_sweep] round {r + 1}: jobs={jobs}: {times[jobs][-1]:.1f} s", flush=True)
    n = len(args.columns.split(",")) * len(args.seeds.split(","))
    ratio = [a / b for a, b in zip(times[1], times[2], strict=True)]
    print(f"\n# sweep throughput ({n} jobs: {args.columns} x seeds {args.seeds}, {args.epochs} epoch(s) of <= "
          f"{args.batches} steps, end evaluation {'on' if args.full else 'off'}; load avg {load_avg()})\n")
    print("| variant | wall s (median [min-max]) | jobs/min |\n|---|---|---|")
    for jobs in (2, 1):
        med = statistics.median(times[jobs])
        print(f"| jobs={jobs} x {2 // jobs} thread(s) | {spread(times[jobs])} | {60 * n / med:.2f} |")
    print(f"\njobs=1 wall ÷ jobs=2 wall: {spread(ratio)}")


if __name__ == "__main__":
    main()
