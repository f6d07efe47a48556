"""Exact k-nearest-neighbour search and the argument checks shared by the metrics (:mod:`srl.metrics.scores`) and
NIEQA (:mod:`srl.metrics.nieqa`): a kd-tree at low dimension, brute force (chunked) above :data:`BRUTE_FORCE_DIM`.
Pure numpy / scipy."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["BRUTE_FORCE_DIM", "as_2d", "check_k", "check_same_n", "knn", "knn_brute"]



def as_2d(x, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2:
        raise ValueError(f"{name} must be 1-D or 2-D (N, dim), got shape {a.shape}")
    if a.shape[1] == 0:
        raise ValueError(f"{name} has zero dimensions (shape {a.shape})")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return a


def check_k(k, n: int, what: str = "k") -> int:
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
        raise ValueError(f"{what} must be an integer, got {k!r}")
    k = int(k)
    if k < 1:
        raise ValueError(f"{what} must be >= 1, got {k}")
    if n <= k:
        raise ValueError(f"need more points than neighbours: N={n} <= {what}={k}")
    return k


def check_same_n(*pairs: tuple[str, np.ndarray]) -> int:
    n = pairs[0][1].shape[0]
    for name, a in pairs[1:]:
        if a.shape[0] != n:
            raise ValueError(f"{pairs[0][0]} and {name} must have the same number of rows, got {n} and {a.shape[0]}")
    return n


BRUTE_FORCE_DIM = 16  # above this a kd-tree degenerates (pixels' 768-d states: > 10 min at 18 750 frames)


def knn_brute(points: np.ndarray, k: int, chunk: int = 1024) -> np.ndarray:
    """Exact kNN by chunked distance products (float64): ‖a‖² + ‖b‖² − 2a·b per chunk of queries, self excluded
    by index, neighbours sorted by (distance, index). For high-dimensional states, where a kd-tree is slower."""
    x = np.asarray(points, dtype=np.float64)
    n = x.shape[0]
    sq = np.einsum("ij,ij->i", x, x)
    out = np.empty((n, k), dtype=np.int64)
    for start in range(0, n, chunk):
        q = slice(start, min(start + chunk, n))
        d = sq[q, None] + sq[None, :] - 2.0 * (x[q] @ x.T)
        np.maximum(d, 0.0, out=d)
        rows = np.arange(q.stop - q.start)
        d[rows, rows + start] = np.inf
        part = np.argpartition(d, k - 1, axis=1)[:, :k]
        dist = np.take_along_axis(d, part, axis=1)
        order = np.lexsort((part, dist), axis=1)
        out[q] = np.take_along_axis(part, order, axis=1)
    return out


def knn(points: np.ndarray, k: int, workers: int = 1) -> np.ndarray:
    """Exact k nearest neighbours of every row of ``points`` among the others (self excluded by index)."""
    n = points.shape[0]
    if points.shape[1] > BRUTE_FORCE_DIM:
        return knn_brute(points, k)
    tree = cKDTree(points)
    # Queries in the tree's leaf order: consecutive queries walk the same nodes, which stay in cache (measured
    # 1.5x faster at 100k points, ~3x at 1M, docs/benchmarks.md); each query's result does not depend on the order.
    order = tree.indices
    _, idx_sorted = tree.query(points[order], k=k + 1, workers=workers)
    idx = np.empty((n, k + 1), dtype=np.int64)
    idx[order] = np.asarray(idx_sorted, dtype=np.int64).reshape(n, k + 1)
    drop = idx == np.arange(n)[:, None]
    # with ties at distance 0 (duplicates), the query may not be among its own k+1 results:
    # then all k+1 are valid neighbours and the farthest (last) one is dropped instead.
    missing = ~drop.any(axis=1)
    drop[missing, -1] = True
    return idx[~drop].reshape(n, k)
