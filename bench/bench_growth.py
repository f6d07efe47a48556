"""How the costs grow: dataset frames (1x, 2x, 4x), image size (64, 128, 224 px), KNN-MSE points (10k, 100k, 1M).

    PYTHONPATH=. python bench/bench_growth.py                 # all three tables, a few minutes on 2 cores
    PYTHONPATH=. python bench/bench_growth.py --only knn
    make bench-growth

- *frames*: the 64 px static_button_distractors dataset tiled 1x, 2x, 4x (its episodes copied under new episode
  ids; ``sim.format`` folders in a temporary directory). Per size: the datamodule set-up and sampler build, one
  whole epoch of the sampler (every batch's indices) and of the data fetch (``dataset[batch]``, what the
  DataLoader does), and ``--steps`` real loop steps (CNN, five priors). Epoch time = set-up + sampler + fetch +
  steps per epoch × (model part of a step). Linear means the last columns per frame stay flat.
- *image size*: bare fwd + bwd + Adam of the CNN and ResNet18 (freeze 3) at batch 64, in the default mode of
  each encoder (fp32 channels_last); cost per image ∝ pixels is linear.
- *KNN-MSE*: ``srl.metrics.scores.knn_mse`` on random 3-d states, k = 5 (cKDTree): n log n is expected.
Generation at 1 and 2 workers is bench/bench_sim.py (``make bench-sim``).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from bench.loop_common import DEFAULT_DATA, build, load_avg, time_loop
from sim.dataset_reader import load_dataset
from sim.dataset_writer import write_dataset
from srl.backbones import CNNEncoder, ResNetEncoder, preprocess
from srl.metrics.scores import knn_mse


def tile_dataset(src: str, factor: int, out: Path) -> Path:
    d = load_dataset(src)
    frames = np.concatenate([np.asarray(d.frames)] * factor)
    n_ep = int(d.arrays["episode"].max()) + 1
    arrays = {k: np.concatenate([v] * factor) for k, v in d.arrays.items()}
    arrays["episode"] = np.concatenate([d.arrays["episode"] + i * n_ep for i in range(factor)])
    meta = dict(d.meta, name=f"{d.meta.get('name', 'data')}-x{factor}")
    meta.pop("num_frames", None)
    meta.pop("num_episodes", None)
    return write_dataset(out, frames, arrays, meta)


def frames_table(args) -> list[str]:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for f in (1, 2, 4):
            path = tile_dataset(args.data, f, Path(tmp) / f"x{f}-64px")
            t = time.perf_counter()
            cfg, dm, module = build(["dataset=static_button_distractors", "priors=five", "backbone=cnn"], str(path))
            sampler = dm.train_sampler()
            setup = time.perf_counter() - t
            t = time.perf_counter()
            batches = list(sampler)
            t_sampler = time.perf_counter() - t
            ds = dm.train_dataloader().dataset
            t = time.perf_counter()
            for b in batches:
                ds[b]
            t_fetch = time.perf_counter() - t
            loop = time_loop(cfg, dm, module, args.steps, 2)
            model_ms = loop["ms"]["step"] - loop["ms"]["between"]
            epoch = setup + t_sampler + t_fetch + len(batches) * model_ms / 1e3
            n = len(dm.data.frames)
            rows.append(f"| {f}x | {n} | {len(batches)} | {setup:.2f} | {t_sampler:.3f} | {t_fetch:.2f} | "
                        f"{model_ms:.0f} | {epoch:.1f} | {1e3 * (setup + t_sampler + t_fetch) / n:.3f} | "
                        f"{1e3 * epoch / n:.2f} |")
            del dm, module
    return ["| frames | N | steps/epoch | set-up + sampler build (s) | sampler epoch (s) | fetch epoch (s) | "
            "model ms/step | epoch (s) | data ms/frame | epoch ms/frame |", "|---|---|---|---|---|---|---|---|---|---|",
            *rows]


def bare_ips(enc, size: int, batch: int, steps: int) -> float:
    enc = enc.train().to(memory_format=torch.channels_last)
    frames = torch.randint(0, 256, (batch, size, size, 3), dtype=torch.uint8)
    x = preprocess(frames, channels_last=True)
    opt = torch.optim.Adam([p for p in enc.parameters() if p.requires_grad])
    times = []
    for i in range(steps + 1):
        t = time.perf_counter()
        opt.zero_grad(set_to_none=True)
        enc(x).square().mean().backward()
        opt.step()
        if i:  # the first step warms up
            times.append(time.perf_counter() - t)
    return batch / statistics.median(times)


def size_table(args) -> list[str]:
    rows = []
    for name, factory in (("cnn", lambda: CNNEncoder(state_dim=3)), ("resnet18 freeze=3",
                                                                      lambda: ResNetEncoder(state_dim=3, freeze=3))):
        base = None
        for size in (64, 128, 224):
            torch.manual_seed(0)
            ips = bare_ips(factory(), size, 64 if size == 64 else 16, args.steps)
            us_per_kpx = 1e6 / ips / (size * size / 1000)
            base = base or us_per_kpx
            rows.append(f"| {name} | {size} | {ips:.1f} | {us_per_kpx:.2f} | {us_per_kpx / base:.2f} |")
    return ["| encoder | px | img/s (fwd+bwd+Adam) | µs per 1000 px | ÷ 64 px |", "|---|---|---|---|---|", *rows]


def _unsorted_queries(s: np.ndarray) -> None:
    """The neighbour search as srl.metrics.scores did it before (queries in input order): the comparison column."""
    from scipy.spatial import cKDTree

    cKDTree(s).query(s, k=6)


def knn_table(args) -> list[str]:
    rows, rng = [], np.random.default_rng(0)
    base = None
    for n in (10_000, 100_000, 1_000_000):
        g = rng.normal(size=(n, 3)).astype(np.float32)
        s = g + 0.1 * rng.normal(size=(n, 3)).astype(np.float32)
        dt, old = [], []
        for _ in range(2):  # interleaved: knn_mse (tree-ordered queries), then the unsorted search alone
            t = time.perf_counter()
            knn_mse(s, g, k=5)
            dt.append(time.perf_counter() - t)
            t = time.perf_counter()
            _unsorted_queries(s)
            old.append(time.perf_counter() - t)
        per = 1e6 * min(dt) / n
        base = base or per
        rows.append(f"| {n} | {min(dt):.3f} | {per:.2f} | {per / base:.2f} | {min(old):.3f} |")
    return ["| points | KNN-MSE s (best of 2) | µs per point | ÷ 10k | neighbour search alone, unsorted queries (s) |",
            "|---|---|---|---|---|", *rows]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default=DEFAULT_DATA)
    ap.add_argument("--only", default="frames,size,knn")
    ap.add_argument("--steps", type=int, default=4, help="timed loop / bare steps per measurement")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    tables = {"frames": frames_table, "size": size_table, "knn": knn_table}
    for name in args.only.split(","):
        print(f"\n# growth: {name} (CPU {args.threads} threads, load avg {load_avg()})\n")
        print("\n".join(tables[name](args)), flush=True)


if __name__ == "__main__":
    main()
