"""Throughput of the encoders: images/s for forward + backward (one scalar loss), per precision.

Modes: fp32 (NCHW), fp32 + channels_last, bf16 autocast (NCHW), bf16 autocast + channels_last.
"ratio" is img/s relative to fp32 of the same configuration in the same run. Each cell is the best
of ``--rounds`` interleaved measurements (each at least ``--min-time`` s after ``--warmup`` steps).

    PYTHONPATH=. .venv/bin/python bench/bench_models.py                # CPU, 2 threads
    PYTHONPATH=. .venv/bin/python bench/bench_models.py --device cuda  # on a GPU machine

The numbers depend on how loaded the machine is: compare ratios within one run.
"""

from __future__ import annotations

import argparse
import os
import time

import torch

from srl.backbones import CNNEncoder, ResNetEncoder

CONFIGS = [
    # name, factory, image size, batch
    ("resnet18 freeze=0", lambda: ResNetEncoder(state_dim=3, freeze=0), 64, 64),
    ("resnet18 freeze=3", lambda: ResNetEncoder(state_dim=3, freeze=3), 64, 64),
    ("cnn", lambda: CNNEncoder(state_dim=3), 64, 64),
    ("resnet18 freeze=3", lambda: ResNetEncoder(state_dim=3, freeze=3), 224, 16),
]
MODES = [
    ("fp32", False, False),
    ("fp32+cl", False, True),
    ("bf16", True, False),
    ("bf16+cl", True, True),
]


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def bench_one(factory, size, batch, bf16, channels_last, device, warmup, min_iters, min_time):
    torch.manual_seed(0)
    model = factory().to(device).train()
    x = torch.randn(batch, 3, size, size, device=device)
    if channels_last:
        model = model.to(memory_format=torch.channels_last)
        x = x.contiguous(memory_format=torch.channels_last)
    params = [p for p in model.parameters() if p.requires_grad]

    def step():
        for p in params:
            p.grad = None
        with torch.autocast(device.type, dtype=torch.bfloat16, enabled=bf16):
            y = model(x)
        y.float().square().mean().backward()

    for _ in range(warmup):
        step()
    _sync(device)
    n, t0 = 0, time.perf_counter()
    while n < min_iters or time.perf_counter() - t0 < min_time:
        step()
        n += 1
        _sync(device)
    return n * batch / (time.perf_counter() - t0)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--threads", type=int, default=2, help="torch CPU threads (default 2)")
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--min-iters", type=int, default=4)
    ap.add_argument("--min-time", type=float, default=3.0, help="seconds measured per cell, at least")
    ap.add_argument("--rounds", type=int, default=2, help="interleaved rounds; the best is reported")
    ap.add_argument("--only", default=None, help="substring filter on the configuration name")
    args = ap.parse_args(argv)

    torch.set_num_threads(args.threads)
    device = torch.device(args.device)
    where = torch.cuda.get_device_name(device) if device.type == "cuda" else f"CPU, {args.threads} threads"
    load = f", load avg {os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else ""
    print(f"# encoders, fwd+bwd img/s ({where}, torch {torch.__version__}, best of {args.rounds}{load})")
    header = f"| {'model':<18} | {'px':>3} | {'batch':>5} | " + " | ".join(
        f"{m:>16}" for m, _, _ in MODES
    ) + " |"
    print(header)
    print("|" + "|".join("-" * (len(c) + 0) for c in header.split("|")[1:-1]) + "|")
    for name, factory, size, batch in CONFIGS:
        if args.only and args.only not in name:
            continue
        # Modes are interleaved over rounds and the best round is kept: on a shared machine the
        # best is the least disturbed measurement, and interleaving spreads the disturbance.
        best = [0.0] * len(MODES)
        for _ in range(args.rounds):
            for i, (_, bf16, cl) in enumerate(MODES):
                ips = bench_one(
                    factory, size, batch, bf16, cl, device, args.warmup, args.min_iters, args.min_time
                )
                best[i] = max(best[i], ips)
        cells = [f"{ips:8.0f} ({ips / best[0]:4.2f}x)" for ips in best]
        print(f"| {name:<18} | {size:>3} | {batch:>5} | " + " | ".join(f"{c:>16}" for c in cells) + " |",
              flush=True)
    if hasattr(os, "getloadavg"):
        print(f"# load avg at the end: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
