"""Time the assessment metrics on CPU and print a table.

    PYTHONPATH=. python bench/bench_metrics.py [--n 100000] [--brute-n 5000] [--nieqa-n 5000]

Rows:
- knn_mse (cKDTree, exact) at N points, dim 3, k = 5;
- brute force with torch.cdist + topk (float32, torch's default threads) on a subsample of
  ``--brute-n`` queries against all N points, scaled up linearly to N queries (the cost is linear
  in the number of queries); its KNN-MSE on the subsample is checked against the tree's;
- NIEQA local, global and both at ``--nieqa-n`` points (3-d ground truth, noisy representation).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from srl.metrics.nieqa import nieqa_global, nieqa_local
from srl.metrics.scores import knn_indices, knn_mse


def _timed(fn, repeat: int = 1):
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--dim", type=int, default=3)
    ap.add_argument("--k", type=int, default=5)
    ap.add_argument("--brute-n", type=int, default=5_000, help="queries for the torch.cdist baseline")
    ap.add_argument("--nieqa-n", type=int, default=5_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    rng = np.random.default_rng(0)
    gt = rng.uniform(size=(args.n, args.dim))
    states = gt @ rng.normal(size=(args.dim, args.dim)) + 0.05 * rng.normal(size=gt.shape)
    rows = []

    t_tree, val = _timed(lambda: knn_mse(states, gt, k=args.k), args.repeat)
    rows.append((f"knn_mse cKDTree (N={args.n}, d={args.dim}, k={args.k})", t_tree, f"{val:.5g}"))

    try:
        import torch
    except ImportError:
        torch = None
    if torch is not None:
        xs = torch.from_numpy(states.astype(np.float32))  # float32, as a GPU/torch user would
        q = rng.choice(args.n, size=min(args.brute_n, args.n), replace=False)

        def brute():
            out = []
            for start in range(0, len(q), 1000):
                qi = torch.from_numpy(q[start : start + 1000])
                d = torch.cdist(xs[qi], xs)
                d[torch.arange(len(qi)), qi] = float("inf")  # self excluded by index
                out.append(torch.topk(d, args.k, largest=False).indices)
            return torch.cat(out).numpy()

        t_b, nbr = _timed(brute, 1)
        brute_val = float(np.mean(np.sum((gt[nbr] - gt[q, None, :]) ** 2, axis=2)))
        tree_nbr = knn_indices(states, k=args.k)[q]
        tree_val = float(np.mean(np.sum((gt[tree_nbr] - gt[q, None, :]) ** 2, axis=2)))
        scaled = t_b * args.n / len(q)
        rows.append(
            (
                f"brute torch.cdist ({len(q)} queries, scaled to {args.n})",
                scaled,
                f"{brute_val:.5g} (tree on same queries {tree_val:.5g})",
            )
        )
        rows.append(("  speed-up of the tree", scaled / t_tree, "x"))

    m = min(args.nieqa_n, args.n)
    g5, s5 = gt[:m], states[:m]
    t_l, loc = _timed(lambda: nieqa_local(g5, s5), args.repeat)
    t_g, glo = _timed(lambda: nieqa_global(g5, s5), args.repeat)
    rows.append((f"nieqa_local (N={m}, k=10)", t_l, f"{loc:.4f}"))
    rows.append((f"nieqa_global (N={m}, 300 representatives)", t_g, f"{glo:.4f}"))
    rows.append((f"nieqa local + global (N={m})", t_l + t_g, ""))

    width = max(len(r[0]) for r in rows)
    print(f"{'what':<{width}}  {'seconds':>9}  value")
    print("-" * (width + 30))
    for name, sec, value in rows:
        print(f"{name:<{width}}  {sec:>9.3f}  {value}")


if __name__ == "__main__":
    main()
