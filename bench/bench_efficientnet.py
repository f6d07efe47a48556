"""Throughput of the EfficientNet-Lite0 encoder (srl/backbones/efficientnet.py) against the small CNN, per freeze depth.

For each image size and ``freeze`` (0 = the whole network trains; 9 = stem + blocks 1-8 frozen; 17 = all but
the head conv frozen; 18 = only the MLP head trains), images/s of

* ``fwd``     - the forward pass in training mode, without autograd graph (as validation does, per image);
* ``fwd+bwd`` - forward, one scalar loss, backward, as a training step.

With ``freeze > 0`` only the trainable part is timed, ``trainable_rest`` on the frozen prefix's outputs computed
once beforehand - what training costs per step with the frozen-prefix cache (srl/backbones/feature_cache.py);
``uncached``
is the training step without the cache (the frozen prefix under ``no_grad``, then the rest's fwd+bwd), so
``fwd+bwd / uncached`` is the cache's speed-up at that depth. The small
CNN (srl.backbones.CNNEncoder, freeze 0) at 64 px is measured in the same run; "x cnn" is the cell's img/s over the
CNN's img/s of the same column. Each cell is the best of ``--rounds`` (interleaved, each at least ``--min-time``
s after ``--warmup`` steps). fp32, or bf16 autocast with ``--bf16`` (what ``precision: auto`` picks where bf16 is
native); ``--channels-last`` for the channels_last memory format.

    PYTHONPATH=. .venv/bin/python bench/bench_efficientnet.py                    # CPU, 2 threads
    PYTHONPATH=. .venv/bin/python bench/bench_efficientnet.py --sizes 64 --freezes 0 --channels-last

The numbers depend on how loaded the machine is (the load average is printed): compare ratios within one run.
On a shared, loaded machine ``--threads 1 --clock cpu`` measures images per CPU-second of this process instead of
wall time, which other processes disturb much less.
"""

from __future__ import annotations

import argparse
import os
import time

import torch

from srl.backbones import CNNEncoder
from srl.backbones.efficientnet import EfficientNetLiteEncoder


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def _load() -> str:
    return f"{os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else "?"


def bench_cell(model, size, batch, mode, channels_last, bf16, device, warmup, min_iters, min_time,
               clock=time.perf_counter) -> float:
    """img/s of ``model.trainable_rest`` on its frozen prefix's output (the whole forward when freeze=0);
    ``mode``: "fwd" (no autograd), "train" (fwd+bwd), "uncached" (the prefix each step, then fwd+bwd)."""
    torch.manual_seed(0)
    model = model.to(device).train()
    x = torch.randn(batch, 3, size, size, device=device)
    if channels_last:
        model = model.to(memory_format=torch.channels_last)
        x = x.contiguous(memory_format=torch.channels_last)
    autocast = lambda: torch.autocast(device.type, dtype=torch.bfloat16, enabled=bf16)  # noqa: E731
    with torch.no_grad(), autocast():
        h = model.frozen_prefix(x)  # = x when nothing is frozen
    params = [p for p in model.parameters() if p.requires_grad]

    def step():
        if mode == "fwd":
            with torch.no_grad(), autocast():
                model.trainable_rest(h)
            return
        for p in params:
            p.grad = None
        with autocast():
            if mode == "uncached":
                with torch.no_grad():
                    hh = model.frozen_prefix(x)
            else:
                hh = h
            loss = model.trainable_rest(hh).float().square().mean()
        loss.backward()

    for _ in range(warmup):
        step()
    _sync(device)
    n, t0 = 0, clock()
    while n < min_iters or clock() - t0 < min_time:
        step()
        n += 1
    _sync(device)
    return n * batch / (clock() - t0)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--threads", type=int, default=2, help="torch CPU threads (default 2)")
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--sizes", type=int, nargs="+", default=[64, 96, 128])
    ap.add_argument("--freezes", type=int, nargs="+", default=[0, 9, 17, 18])
    ap.add_argument("--pool-size", type=int, default=1)
    ap.add_argument("--channels-last", action="store_true")
    ap.add_argument("--bf16", action="store_true", help="bf16 autocast (default fp32)")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="wall time, or this process's CPU time (use with --threads 1 on a loaded machine)")
    ap.add_argument("--warmup", type=int, default=1)
    ap.add_argument("--min-iters", type=int, default=2)
    ap.add_argument("--min-time", type=float, default=1.5, help="seconds measured per cell, at least")
    ap.add_argument("--rounds", type=int, default=2, help="interleaved rounds; the best is reported")
    args = ap.parse_args(argv)

    torch.set_num_threads(args.threads)
    device = torch.device(args.device)
    where = torch.cuda.get_device_name(device) if device.type == "cuda" else f"CPU, {args.threads} threads"
    layout = ("bf16 autocast" if args.bf16 else "fp32") + (" channels_last" if args.channels_last else " NCHW")
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    unit = "img per CPU-s" if args.clock == "cpu" else "img/s"
    print(f"# EfficientNet-Lite0 vs small CNN, {unit}, batch {args.batch}, {layout} ({where}, "
          f"torch {torch.__version__}, best of {args.rounds}, load avg {_load()})")
    kw = dict(batch=args.batch, channels_last=args.channels_last, bf16=args.bf16, device=device, clock=clock,
              warmup=args.warmup,
              min_iters=args.min_iters, min_time=args.min_time)
    rows = [("cnn", 64, 0, lambda: CNNEncoder(state_dim=3))]
    rows += [(f"lite0 freeze={f}", s, f, lambda f=f: EfficientNetLiteEncoder(
        state_dim=3, freeze=f, pretrained=False, pool_size=args.pool_size)) for s in args.sizes for f in args.freezes]
    best = {r[0:2]: [0.0, 0.0, 0.0] for r in rows}
    for _ in range(args.rounds):
        for name, size, f, factory in rows:
            for j, mode in enumerate(("fwd", "train", "uncached")):
                if mode == "uncached" and f == 0:
                    continue
                ips = bench_cell(factory(), size, mode=mode, **kw)
                best[(name, size)][j] = max(best[(name, size)][j], ips)
    ref = best[("cnn", 64)]
    print(f"| {'model':<16} | {'px':>3} | {'fwd img/s':>9} | {'x cnn':>7} | {'fwd+bwd img/s':>13} | {'x cnn':>7} "
          f"| {'uncached img/s':>14} | {'cache gain':>10} |")
    print(f"|{'-' * 18}|{'-' * 5}|{'-' * 11}|{'-' * 9}|{'-' * 15}|{'-' * 9}|{'-' * 16}|{'-' * 12}|")
    for name, size, f, _ in rows:
        fwd, bwd, unc = best[(name, size)]
        extra = f"| {unc:>14.0f} | {bwd / unc:>9.2f}x |" if f else f"| {'-':>14} | {'-':>10} |"
        print(f"| {name:<16} | {size:>3} | {fwd:>9.0f} | {fwd / ref[0]:>7.3f} | {bwd:>13.0f} | {bwd / ref[1]:>7.3f} "
              + extra)
    print(f"# load avg at the end: {_load()}")


if __name__ == "__main__":
    main()
