"""Frozen-prefix cache: training epoch time with ÷ without, per ResNet18 freeze depth (64 px, five priors).

    PYTHONPATH=. python bench/bench_cache.py                     # freeze 3, 5, 6, 7; 2 rounds
    PYTHONPATH=. python bench/bench_cache.py --freeze 6 --rounds 3
    make bench-cache

For every depth the loop runs with ``backbone.frozen_cache=off`` and ``=on``, interleaved (off, on, off, on ...),
for ``--warmup + --steps`` steps each. Epoch time = (``Trainer.fit`` start -> first step: Lightning set-up and,
with the cache, building it over every frame of the dataset) + steps per epoch (the sampler's length) × the
measured ms per step. The steps are timed, not whole epochs (so the script runs in minutes); validation, which
also reads the cache, is not included. The ratios are taken within each round: median [min-max]; the last column
spreads the one-off cache build over a whole run (``--epochs``, 15 as in the configs).
"""

from __future__ import annotations

import argparse
import statistics

import torch

from bench.loop_common import DEFAULT_DATA, build, load_avg, spread, time_loop, use_cpu_clock


def epoch_s(loop: dict, steps_per_epoch: int, epochs: int = 1) -> float:
    """Training time of the first ``epochs`` epochs: the one-off start (and cache build) + their steps."""
    return loop["first_step_s"] + epochs * steps_per_epoch * loop["ms"]["step"] / 1e3


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default=DEFAULT_DATA)
    ap.add_argument("--freeze", default="3,5,6,7")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--epochs", type=int, default=15, help="run length for the last column (the cache is built once)")
    ap.add_argument("--steps", type=int, default=8)
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--cpu-time", action="store_true", help="rates per CPU second of this process (use with "
                    "--threads 1 on a shared machine) instead of per wall second")
    ap.add_argument("--overrides", nargs="*", default=[], help="more srl-train overrides")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    use_cpu_clock(args.cpu_time)
    rows = []
    for f in (int(x) for x in args.freeze.split(",")):
        per = {"off": [], "on": []}
        for _ in range(args.rounds):
            for mode in ("off", "on"):
                ov = ["dataset=static_button_distractors", "priors=five", "backbone=resnet18",
                      f"backbone.freeze={f}", f"backbone.frozen_cache={mode}", *args.overrides]
                cfg, dm, module = build(ov, args.data)
                n_epoch = len(dm.train_sampler())
                loop = time_loop(cfg, dm, module, args.steps, args.warmup)
                per[mode].append((loop, n_epoch))
        ratio = [epoch_s(*on) / epoch_s(*off) for off, on in zip(per["off"], per["on"], strict=True)]
        run = [epoch_s(*on, args.epochs) / epoch_s(*off, args.epochs)
               for off, on in zip(per["off"], per["on"], strict=True)]
        med = {m: statistics.median(epoch_s(*x) for x in v) for m, v in per.items()}
        step = {m: statistics.median(x[0]["ms"]["step"] for x in v) for m, v in per.items()}
        setup = {m: statistics.median(x[0]["first_step_s"] for x in v) for m, v in per.items()}
        rows.append(f"| {f} | {per['off'][0][1]} | {step['off']:.0f} | {step['on']:.0f} | {setup['off']:.1f} | "
                    f"{setup['on']:.1f} | {med['off']:.1f} | {med['on']:.1f} | {spread(ratio)} | {spread(run)} |")
    print(f"# frozen-prefix cache, ResNet18 64 px, CPU {args.threads} threads, "
          f"{'CPU' if args.cpu_time else 'wall'} seconds, torch {torch.__version__}, "
          f"{args.rounds} rounds, load avg {load_avg()}\n")
    print("| freeze | steps/epoch | ms/step off | ms/step on | fit start→1st step off (s) | ... on (s) "
          f"| epoch off (s) | epoch on (s) | first epoch on ÷ off | {args.epochs}-epoch run on ÷ off |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
