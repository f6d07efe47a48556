"""Assessment metrics for learned state representations (paper §III-C), in plain NumPy/SciPy/sklearn.

Every function takes array-likes of shape (N, dim) (1-D inputs are treated as (N, 1)); torch tensors
work too (they are converted with ``np.asarray``, so detach/move them to the CPU first). All
computations are done in float64. Nothing here imports torch, Lightning or Hydra.

Conventions: ``states`` is the learned representation ŝ (N, d); ``ground_truth`` is the true state
s (N, D); ``episode`` (N,) labels the sequence each frame belongs to.

KNN-MSE (paper eq. 6)
    For each query frame i, take its k nearest neighbours in the *learned* space (exact Euclidean
    neighbours, the query itself excluded by index, so exact duplicates of the query at distance 0
    remain eligible), average the *squared* Euclidean ground-truth distance ‖s_i − s_j‖² over those
    k neighbours, then average over all queries. ``knn_mse(ground_truth, ground_truth)`` is the
    floor (the best any representation can do on this sampling); report both.

KNN-MSE as srl-zoo computes it (:func:`knn_mse_srlzoo`)
    srl-zoo's script (araffin/srl-zoo ``evaluation/knn_images.py``) averages over a random sample of query
    frames (Python's ``random.sample`` with its seed 1; its pipeline asks for 2 000) instead of every frame, and
    takes each query's k + 1 nearest states and drops the first returned one as "the query itself": with exact
    duplicates of the query's state, the first returned may be a duplicate, and the query is then kept as its own
    neighbour (ground-truth distance 0). Here the k + 1 are ordered by (distance, index), so that the dropped one is
    defined: the query, or its duplicate of lowest index when that index is lower.

NIEQA (local and global): see :mod:`srl.metrics.nieqa`.

GT correlation
    For each ground-truth dimension, the maximum over learned dimensions of |Pearson r|; the mean of
    those. Unlike srl-zoo's variant, ground-truth dimensions are never compared with each other.
    A constant column has correlation 0 with everything.

Linear probe
    Ridge regression (inputs standardised on the training split) from learned state to ground truth,
    fitted on the training split; R² on the held-out split, averaged over ground-truth dimensions.

Sequence clustering index
    The fraction of a frame's k nearest neighbours (self excluded by index) that come from the same
    sequence, averaged over frames, computed in the learned space ("learned") and in the ground-truth
    space ("ground_truth"); ratio = learned / ground_truth. A ratio near 1 means the representation
    mixes sequences as much as the true state does; a ratio clearly above 1 is the paper's failure
    mode (Fig. 4) where each sequence is clustered into its own small subspace.
"""

from __future__ import annotations

import random

import numpy as np

from srl.metrics.neighbours import BRUTE_FORCE_DIM, as_2d, check_k, check_same_n, knn
from srl.metrics.nieqa import NotComputable, nieqa_global, nieqa_local

__all__ = [
    "SRLZOO_KNN_SEED",
    "knn_indices",
    "knn_mse",
    "knn_mse_srlzoo",
    "srlzoo_queries",
    "gt_correlation",
    "linear_probe_r2",
    "sequence_clustering_index",
    "all_metrics",
]


# ------------------------------------------------------------------------------------------ KNN-MSE


def knn_indices(states, k: int = 5, workers: int = 1) -> np.ndarray:
    """Indices (N, k) of each point's k exact nearest neighbours in ``states``, nearest first.

    The query point is excluded by index (not by position in the result): duplicates of it at
    distance 0 are kept as neighbours. Uses a kd-tree (scipy cKDTree), suitable for N up to ~1e6 at
    dimensions 2-5; above ``BRUTE_FORCE_DIM`` dimensions (the pixels baseline) chunked distance products.
    ``workers`` is passed to cKDTree.query (-1 = all cores).
    """
    x = as_2d(states, "states")
    k = check_k(k, x.shape[0])
    return knn(x, k, workers=workers)


def knn_mse(states, ground_truth, k: int = 5, workers: int = 1) -> float:
    """KNN-MSE (paper eq. 6): mean over queries i of (1/k) Σ_{j ∈ kNN_learned(i)} ‖s_i − s_j‖².

    Neighbours are the k exact nearest neighbours of i in the learned ``states`` (i excluded by
    index); distances between ground-truth states are squared Euclidean. Lower is better; the
    floor is ``knn_mse(ground_truth, ground_truth, k)``.
    """
    x = as_2d(states, "states")
    g = as_2d(ground_truth, "ground_truth")
    n = check_same_n(("states", x), ("ground_truth", g))
    k = check_k(k, n)
    nbr = knn(x, k, workers=workers)
    diff = g[nbr] - g[:, None, :]
    return float(np.einsum("nkd,nkd->", diff, diff) / (n * k))


#: srl-zoo's ``knn-seed`` (its ``configs/default.json``): the seed of its sample of query frames
SRLZOO_KNN_SEED = 1


def srlzoo_queries(n: int, n_samples: int = 2000, seed: int = SRLZOO_KNN_SEED) -> np.ndarray:
    """The query frames of srl-zoo's KNN-MSE among ``n``: ``random.seed(seed); random.sample(..., min(n,
    n_samples))`` picks the same positions of any sequence of length n (Python 3's ``random.sample`` depends only
    on the length), so these are the frames srl-zoo's script would score on the same ordering of frames."""
    return np.asarray(random.Random(seed).sample(range(n), min(int(n), int(n_samples))), dtype=np.int64)


def knn_mse_srlzoo(states, ground_truth, k: int = 5, n_samples: int = 2000, seed: int = SRLZOO_KNN_SEED,
                   chunk: int = 256) -> float:
    """KNN-MSE as srl-zoo's ``evaluation/knn_images.py`` computes it: over the query frames :func:`srlzoo_queries`,
    the k + 1 nearest states of each (Euclidean, the query among them, ordered by (distance, index)), the first of
    them dropped, then the mean over queries and the k remaining neighbours of ‖s_q − s_j‖² in the ground truth.

    Equal to :func:`knn_mse` when ``n_samples`` >= N and no two states coincide; with duplicated states the dropped
    one may be the query's duplicate (the query then counts as its own neighbour, at distance 0)."""
    x = as_2d(states, "states")
    g = as_2d(ground_truth, "ground_truth")
    n = check_same_n(("states", x), ("ground_truth", g))
    k = check_k(k, n)
    if isinstance(n_samples, bool) or int(n_samples) < 1:
        raise ValueError(f"n_samples must be >= 1, got {n_samples!r}")
    q = srlzoo_queries(n, n_samples, seed)
    exact = x.shape[1] <= BRUTE_FORCE_DIM  # differences (duplicates at exactly 0); above, the Gram expansion
    sq = None if exact else np.einsum("ij,ij->i", x, x)
    step = max(1, min(int(chunk), (1 << 24) // max(1, n * (x.shape[1] if exact else 1))))
    total = 0.0
    for start in range(0, len(q), step):
        rows = q[start:start + step]
        if exact:
            diff = x[rows, None, :] - x[None, :, :]
            d = np.einsum("qnd,qnd->qn", diff, diff)
        else:
            d = np.maximum(sq[rows, None] + sq[None, :] - 2.0 * (x[rows] @ x.T), 0.0)
            d[np.arange(len(rows)), rows] = 0.0
        nbr = _nearest_by_distance_then_index(d, k + 1)[:, 1:]  # the first returned is taken for the query
        diff = g[nbr] - g[rows, None, :]
        total += float(np.einsum("nkd,nkd->", diff, diff))
    return total / (len(q) * k)


def _nearest_by_distance_then_index(d: np.ndarray, m: int) -> np.ndarray:
    """[Q, m] column indices of each row's m smallest ``d``, ordered by (distance, index): only the candidates at
    or below each row's m-th smallest distance (ties included) are sorted."""
    kth = np.partition(d, m - 1, axis=1)[:, m - 1:m]
    row, col = np.nonzero(d <= kth)
    order = np.lexsort((col, d[row, col], row))
    row, col = row[order], col[order]
    starts = np.searchsorted(row, np.arange(d.shape[0]))
    return col[starts[:, None] + np.arange(m)[None, :]]


# ----------------------------------------------------------------------------- correlation / probes


def gt_correlation(states, ground_truth) -> dict:
    """For each ground-truth dim, max over learned dims of |Pearson r|; ``{"per_dim": [...], "mean": m}``.

    Constant columns (either side) have correlation 0, never NaN.
    """
    x = as_2d(states, "states")
    g = as_2d(ground_truth, "ground_truth")
    n = check_same_n(("states", x), ("ground_truth", g))
    if n < 2:
        raise ValueError("need at least 2 points for a correlation")

    def _z(a: np.ndarray) -> np.ndarray:
        a = a - a.mean(axis=0)
        sd = np.sqrt((a**2).mean(axis=0))
        ok = sd > 1e-12 * np.maximum(np.abs(a).max(axis=0), 1e-300)
        out = np.zeros_like(a)
        out[:, ok] = a[:, ok] / sd[ok]
        return out

    corr = np.clip(np.abs(_z(g).T @ _z(x) / n), 0.0, 1.0)  # (D, d)
    per_dim = corr.max(axis=1)
    return {"per_dim": [float(v) for v in per_dim], "mean": float(per_dim.mean())}


def linear_probe_r2(train_states, train_gt, test_states, test_gt, alpha: float = 1e-3) -> float:
    """Held-out R² (averaged over ground-truth dims) of a ridge regression state -> ground truth.

    Inputs are standardised with the training split's mean/std; ridge penalty ``alpha``.
    """
    from sklearn.linear_model import Ridge  # lazy: scikit-learn (a slow import), only for the linear probe
    from sklearn.metrics import r2_score
    from sklearn.preprocessing import StandardScaler

    xtr = as_2d(train_states, "train_states")
    gtr = as_2d(train_gt, "train_gt")
    xte = as_2d(test_states, "test_states")
    gte = as_2d(test_gt, "test_gt")
    check_same_n(("train_states", xtr), ("train_gt", gtr))
    check_same_n(("test_states", xte), ("test_gt", gte))
    if xtr.shape[1] != xte.shape[1] or gtr.shape[1] != gte.shape[1]:
        raise ValueError("train and test splits must have the same dimensions")
    if xte.shape[0] < 2:
        raise ValueError("need at least 2 test points for R²")
    scaler = StandardScaler().fit(xtr)
    model = Ridge(alpha=alpha).fit(scaler.transform(xtr), gtr)
    pred = model.predict(scaler.transform(xte)).reshape(gte.shape)
    return float(np.mean(r2_score(gte, pred, multioutput="raw_values")))


def sequence_clustering_index(states, ground_truth, episode, k: int = 10) -> dict:
    """Same-sequence fraction of k nearest neighbours in the learned vs the ground-truth space.

    Returns ``{"learned": f_l, "ground_truth": f_gt, "ratio": f_l / f_gt}`` (ratio NaN when
    f_gt = 0). > 1 means the representation groups frames by sequence more than the true state does.
    The ratio's ceiling is 1 / f_gt (f_l = 1: every neighbour of every frame from its own sequence); on the arm
    datasets' validation frames that is about 2.5, so a ratio saturates there rather than growing without bound.
    """
    x = as_2d(states, "states")
    g = as_2d(ground_truth, "ground_truth")
    ep = np.asarray(episode).reshape(-1)
    n = check_same_n(("states", x), ("ground_truth", g), ("episode", ep[:, None]))
    k = check_k(k, n)
    f_l = float(np.mean(ep[knn(x, k)] == ep[:, None]))
    f_g = float(np.mean(ep[knn(g, k)] == ep[:, None]))
    ratio = f_l / f_g if f_g > 0 else float("nan")
    return {"learned": f_l, "ground_truth": f_g, "ratio": ratio}


# -------------------------------------------------------------------------------------- convenience


def all_metrics(
    states,
    ground_truth,
    episode,
    k: int = 5,
    nieqa: bool = True,
    nieqa_k: int = 10,
    nieqa_max_points: int = 5000,
    nieqa_max_representatives: int = 300,
    seq_k: int = 10,
    seed: int = 0,
    probe_split: tuple | None = None,
    probe_alpha: float = 1e-3,
    knn_srlzoo: int | None = None,
) -> dict:
    """All metrics as one flat dict of floats.

    Keys: knn_mse, knn_mse_floor (ground truth as the representation), knn_mse_ratio,
    nieqa_local, nieqa_global (only when ``nieqa``; ``None`` when not computable on these data, with the
    reason in ``not_computable[key]``, see :mod:`srl.metrics.nieqa`), gt_corr_mean, seq_cluster_learned,
    seq_cluster_gt, seq_cluster_ratio, and linear_probe_r2 when ``probe_split`` is given.

    NIEQA is computed on a seeded random subsample of ``nieqa_max_points`` points (default 5000)
    when N is larger (subsampling lowers the sampling density, so NIEQA values are comparable only at
    the same subsample size). ``probe_split`` = (train_states, train_gt): the probe is fitted on
    that split and scored on ``states``/``ground_truth`` (the held-out split). ``knn_srlzoo`` (a number of query
    frames): also knn_mse_srlzoo, its floor knn_mse_srlzoo_floor (the ground truth scored the same way) and
    knn_mse_srlzoo_ratio (:func:`knn_mse_srlzoo`).
    """
    x = as_2d(states, "states")
    g = as_2d(ground_truth, "ground_truth")
    ep = np.asarray(episode).reshape(-1)
    n = check_same_n(("states", x), ("ground_truth", g), ("episode", ep[:, None]))
    out: dict = {}
    out["knn_mse"] = knn_mse(x, g, k=k)
    out["knn_mse_floor"] = knn_mse(g, g, k=k)
    floor = out["knn_mse_floor"]
    out["knn_mse_ratio"] = out["knn_mse"] / floor if floor > 0 else float("nan")
    if knn_srlzoo is not None:
        out["knn_mse_srlzoo"] = knn_mse_srlzoo(x, g, k=k, n_samples=knn_srlzoo)
        out["knn_mse_srlzoo_floor"] = knn_mse_srlzoo(g, g, k=k, n_samples=knn_srlzoo)
        zoo_floor = out["knn_mse_srlzoo_floor"]
        out["knn_mse_srlzoo_ratio"] = out["knn_mse_srlzoo"] / zoo_floor if zoo_floor > 0 else float("nan")
    if nieqa:
        if n > nieqa_max_points:
            sub = np.sort(np.random.default_rng(seed).choice(n, size=nieqa_max_points, replace=False))
            gs, xs = g[sub], x[sub]
        else:
            gs, xs = g, x

        for key, fn, kw in (("nieqa_local", nieqa_local, {}),
                            ("nieqa_global", nieqa_global, {"max_representatives": nieqa_max_representatives,
                                                            "seed": seed})):
            try:
                out[key] = fn(gs, xs, k=nieqa_k, **kw)
            except NotComputable as e:  # too little data for this measure: recorded, not raised
                out[key] = None
                out.setdefault("not_computable", {})[key] = str(e)
    out["gt_corr_mean"] = gt_correlation(x, g)["mean"]
    sci = sequence_clustering_index(x, g, ep, k=seq_k)
    out["seq_cluster_learned"] = sci["learned"]
    out["seq_cluster_gt"] = sci["ground_truth"]
    out["seq_cluster_ratio"] = sci["ratio"]
    if probe_split is not None:
        train_states, train_gt = probe_split
        out["linear_probe_r2"] = linear_probe_r2(train_states, train_gt, x, g, alpha=probe_alpha)
    return out
