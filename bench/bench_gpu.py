"""The loop benchmarks on a CUDA GPU: the loop ÷ bare ratio (bench_loop.py) and the paper profile's epoch time.

    PYTHONPATH=. python bench/bench_gpu.py                    # needs CUDA; a 64 px and a 224 px dataset
    PYTHONPATH=. python bench/bench_gpu.py --data DIR64 --paper-data DIR224
    make bench-gpu

1. loop ÷ bare fwd+bwd+Adam, CNN and ResNet18 at 64 px, as bench_loop.py but on ``cuda`` (bare modes fp32,
   fp32+cl, bf16, bf16+cl; the loop with the config's defaults unless ``--loop-overrides``);
2. the paper profile (``profile=paper``: 224 px ResNet18 freeze 3, batch 10, bf16-mixed, five priors) on
   static_button_distractors: epoch time = fit start -> first step + steps per epoch × measured ms per step.
   ``backbone.pretrained=false`` (same network, no download; the weights' values do not change the speed).
   A missing ``--paper-data`` folder is generated first (``--gen-workers`` processes).

Without CUDA it stops with a one-line message, unless ``--allow-cpu`` (a smoke run of the same code on the CPU,
what tests/test_bench.py does with tiny step counts).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch

from bench.bench_loop import parse as parse_loop
from bench.bench_loop import report, run_backbone
from bench.loop_common import build, time_loop
from srl.run.build import resolve_precision

PAPER_DATA = "data/static_button_distractors-224px"


def pick_device(allow_cpu: bool) -> str:
    """"cuda" when available; "cpu" only with ``allow_cpu``; otherwise a one-line SystemExit."""
    if torch.cuda.is_available():
        return "cuda"
    if allow_cpu:
        return "cpu"
    raise SystemExit("bench_gpu: no CUDA device (torch.cuda.is_available() is False); run it on a GPU machine, "
                     "or pass --allow-cpu for a CPU smoke run")


def ensure_paper_data(path: str, workers: int) -> str:
    if (Path(path) / "dataset.json").exists():
        return path
    from sim.record import generate_dataset

    print(f"[bench_gpu] generating {path} (static_button_distractors, 224 px, {workers} workers)", flush=True)
    generate_dataset(scene="static_button_distractors", out_dir=Path(path), episodes=53, steps=90, image_size=224,
                     seed=0, workers=workers, name="static_button_distractors", quiet=True)
    return path


def paper_epoch(data: str, device: str, steps: int, warmup: int, extra: list[str]) -> str:
    ov = ["dataset=static_button_distractors", "profile=paper", "priors=five", "backbone.pretrained=false", *extra]
    cfg, dm, module = build(ov, data)
    n = len(dm.train_sampler())
    loop = time_loop(cfg, dm, module, steps, warmup, device)
    epoch = loop["first_step_s"] + n * loop["ms"]["step"] / 1e3
    prec = resolve_precision(cfg.precision, device)
    return (f"| paper profile ({cfg.backbone.name} freeze={cfg.backbone.freeze}, {dm.data.frames.shape[1]} px, batch "
            f"{cfg.batch_size}, {prec}) | {n} | {loop['ms']['step']:.1f} | {loop['fps']:.0f} | "
            f"{loop['first_step_s']:.1f} | {epoch:.1f} | {epoch * int(cfg.epochs) / 60:.1f} |")


def main(argv=None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    own = argparse.ArgumentParser(add_help=False)
    own.add_argument("--allow-cpu", action="store_true")
    own.add_argument("--paper-data", default=PAPER_DATA)
    own.add_argument("--paper-steps", type=int, default=30)
    own.add_argument("--paper-overrides", nargs="*", default=[])
    own.add_argument("--gen-workers", type=int, default=8)
    own.add_argument("--skip-loop", action="store_true")
    mine, rest = own.parse_known_args(argv)
    args = parse_loop(rest)
    device = pick_device(mine.allow_cpu)
    args.device = device
    where = torch.cuda.get_device_name(0) if device == "cuda" else f"CPU smoke run, {torch.get_num_threads()} threads"
    if device == "cpu":
        torch.set_num_threads(args.threads)
    if not mine.skip_loop:
        results = [run_backbone(b, args, device) for b in args.backbones.split(",")]
        print(report(results, args, where))
    data = ensure_paper_data(mine.paper_data, mine.gen_workers)
    print(f"\n# paper profile epoch ({where})\n")
    print("| run | steps/epoch | ms/step | frames/s | fit start→1st step (s) | epoch (s) | 15 epochs (min) |")
    print("|---|---|---|---|---|---|---|")
    print(paper_epoch(data, device, mine.paper_steps, args.warmup, mine.paper_overrides), flush=True)


if __name__ == "__main__":
    main()
