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

NIEQA (Zhang, Ren & Zhang, "A new embedding quality assessment method for manifold learning",
Neurocomputing 2012, arXiv:1108.1636) — our own implementation from the paper's ideas; there is no
reference implementation to compare against, so read this definition as *ours*.

    Anisotropic-scaling-independent measure (ASIM). For two configurations of the same m points,
    X (m, D) from the ground truth and Y (m, d) from the representation, both centred,

        M(X, Y) = min_{L, R} ‖X − Y L R‖²_F / ‖X‖²_F

    where L is a d×d diagonal matrix (an independent scale, of either sign, per *learned* axis) and
    R is a d×D partial isometry (orthonormal rows if d ≤ D, orthonormal columns if d > D). So Y is
    allowed to be the ground truth after a rotation/reflection followed by an arbitrary scaling of
    each learned coordinate (exactly the distortion that normalised embeddings such as LLE/LTSA
    introduce), and translation is removed by centring. M ∈ [0, 1] (L = 0 gives 1), 0 means the
    neighbourhood geometry is preserved up to that class of maps, and it is unchanged by any
    isometry of the ground truth. It is solved per configuration by alternating minimisation:
    L is initialised from the unconstrained least-squares map A (Y A ≈ X; l_j = ‖row j of A‖),
    then R-step = orthogonal Procrustes (SVD of L Yᵀ X), L-step = a d×d linear solve (closed form
    l_j = (Yᵀ X Rᵀ)_jj / (Yᵀ Y)_jj when d ≤ D), repeated until the relative change of the error is
    below 1e-10 or ``n_iter`` steps. The initialisation is exact whenever Y is a rotation followed by
    a per-axis scaling of X, so those cases score ~1e-30. The iteration is batched over all
    neighbourhoods (einsum + stacked SVD).

    Local NIEQA = mean over points i of M(X_i, Y_i), where X_i is the ground-truth neighbourhood of
    i (i itself plus its k nearest neighbours *in the ground truth*, default k = 10, i.e. 11 points)
    and Y_i the learned states of the same frames. Neighbourhoods whose ground truth has zero spread
    (all duplicates) are skipped.

    Global NIEQA = M(Z, Y_r) on a set of representative points r: the symmetrised kNN graph of the
    ground truth (k = ``k`` neighbours, edge weight = Euclidean distance) is restricted to its
    largest connected component; representatives are picked by a greedy cover: visiting the points
    in a seeded random order, a point not yet covered becomes a representative and marks itself and
    its k ground-truth neighbours as covered (≈ N/6 representatives for k = 10 in 3-d); if there are
    more than
    ``max_representatives`` (default 300) a seeded random subset is kept. Geodesic distances
    between representatives are graph shortest paths (Dijkstra, scipy.sparse.csgraph); Z is their
    classical-MDS embedding in D dimensions (negative eigenvalues clipped to 0); Y_r are the learned
    states of the representatives, used as they are (Euclidean).

    Simplifications/differences relative to the paper, honestly: (1) the search corpus available to
    us gave the paper's abstract and framing but not its full equations, so the ASIM above is our
    formulation of "a Procrustes-type measure with a diagonal anisotropic scaling", normalised by
    ‖X‖²; the paper's exact normalisation, its optimiser, and its rules for choosing the
    neighbourhood size and the representative points may differ; (2) the representation side of the
    global measure uses Euclidean coordinates, not geodesics in the learned space; (3) the number of
    representatives is capped for speed. Expected values: 0 for the ground truth itself and for any
    rotation + translation or per-learned-axis scaling of it (global: small but not exactly 0, since
    kNN-graph geodesics overestimate Euclidean distances by a few per cent); a representation
    unrelated to the ground truth scores ≈ 0.75 locally for d = D = 3, k = 10 (a best fit with a few
    free parameters on 11 points always explains some variance by chance) and ≈ 0.99 globally.
    Absolute values therefore depend on k; compare methods at a fixed k.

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

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

__all__ = [
    "knn_indices",
    "knn_mse",
    "asim",
    "nieqa_local",
    "nieqa_global",
    "nieqa",
    "gt_correlation",
    "linear_probe_r2",
    "sequence_clustering_index",
    "all_metrics",
]


# ----------------------------------------------------------------------------------------- helpers


def _as_2d(x, name: str) -> np.ndarray:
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


def _check_k(k, n: int, what: str = "k") -> int:
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
        raise ValueError(f"{what} must be an integer, got {k!r}")
    k = int(k)
    if k < 1:
        raise ValueError(f"{what} must be >= 1, got {k}")
    if n <= k:
        raise ValueError(f"need more points than neighbours: N={n} <= {what}={k}")
    return k


def _check_same_n(*pairs: tuple[str, np.ndarray]) -> int:
    n = pairs[0][1].shape[0]
    for name, a in pairs[1:]:
        if a.shape[0] != n:
            raise ValueError(f"{pairs[0][0]} and {name} must have the same number of rows, got {n} and {a.shape[0]}")
    return n


def _knn(points: np.ndarray, k: int, workers: int = 1) -> np.ndarray:
    """Exact k nearest neighbours of every row of ``points`` among the others (self excluded by index)."""
    n = points.shape[0]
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


# ------------------------------------------------------------------------------------------ KNN-MSE


def knn_indices(states, k: int = 5, workers: int = 1) -> np.ndarray:
    """Indices (N, k) of each point's k exact nearest neighbours in ``states``, nearest first.

    The query point is excluded by index (not by position in the result): duplicates of it at
    distance 0 are kept as neighbours. Uses a kd-tree (scipy cKDTree), suitable for N up to ~1e6 at
    dimensions 2-5. ``workers`` is passed to cKDTree.query (-1 = all cores).
    """
    x = _as_2d(states, "states")
    k = _check_k(k, x.shape[0])
    return _knn(x, k, workers=workers)


def knn_mse(states, ground_truth, k: int = 5, workers: int = 1) -> float:
    """KNN-MSE (paper eq. 6): mean over queries i of (1/k) Σ_{j ∈ kNN_learned(i)} ‖s_i − s_j‖².

    Neighbours are the k exact nearest neighbours of i in the learned ``states`` (i excluded by
    index); distances between ground-truth states are squared Euclidean. Lower is better; the
    floor is ``knn_mse(ground_truth, ground_truth, k)``.
    """
    x = _as_2d(states, "states")
    g = _as_2d(ground_truth, "ground_truth")
    n = _check_same_n(("states", x), ("ground_truth", g))
    k = _check_k(k, n)
    nbr = _knn(x, k, workers=workers)
    diff = g[nbr] - g[:, None, :]
    return float(np.einsum("nkd,nkd->", diff, diff) / (n * k))


# -------------------------------------------------------------------------------------------- NIEQA


def _asim_batch(x: np.ndarray, y: np.ndarray, n_iter: int = 100, tol: float = 1e-10) -> np.ndarray:
    """Batched ASIM: x (B, m, D), y (B, m, d) -> (B,) values in [0, 1]; NaN where x has no spread."""
    x = x - x.mean(axis=1, keepdims=True)
    y = y - y.mean(axis=1, keepdims=True)
    xx = np.einsum("bmi,bmi->b", x, x)
    yy = np.einsum("bmi,bmi->b", y, y)
    out = np.ones(x.shape[0])  # a representation with no spread explains nothing: M = 1
    out[xx <= 1e-24 * max(float(xx.max(initial=0.0)), 1e-300)] = np.nan
    ok = np.isfinite(out) & (yy > 1e-24 * max(float(yy.max(initial=0.0)), 1e-300))
    if ok.any():
        out[ok] = _asim_core(x[ok], y[ok], n_iter, tol)
    return out


def _asim_core(x: np.ndarray, y: np.ndarray, n_iter: int, tol: float) -> np.ndarray:
    """Alternating minimisation for centred configurations with non-zero spread on both sides."""
    b, _, dx = x.shape
    dy = y.shape[2]
    xx = np.einsum("bmi,bmi->b", x, x)
    gram = np.einsum("bmi,bmj->bij", y, y)  # Yᵀ Y  (B, d, d)
    cross = np.einsum("bmi,bmj->bij", y, x)  # Yᵀ X  (B, d, D)
    scale = np.trace(gram, axis1=1, axis2=2)
    gram_reg = gram + (1e-12 * scale)[:, None, None] * np.eye(dy)
    # initial L from the unconstrained least-squares map A (Y A ≈ X); exact for rotate-then-scale.
    a = np.linalg.solve(gram_reg, cross)
    lam = np.linalg.norm(a, axis=2)  # (B, d)
    gdiag = np.maximum(np.einsum("bii->bi", gram), 1e-300)
    err = xx.copy()
    err_prev = np.full(b, np.inf)
    active = np.arange(b)  # configurations not yet converged: only these are updated
    for _ in range(n_iter):
        c_a, lam_a = cross[active], lam[active]
        u, _, vt = np.linalg.svd(lam_a[:, :, None] * c_a, full_matrices=False)
        r = u @ vt  # (B', d, D) partial isometry
        bvec = np.einsum("bjk,bjk->bj", c_a, r)
        if dy <= dx:
            lam_a = bvec / gdiag[active]
            quad = np.einsum("bj,bj,bj->b", lam_a, lam_a, gdiag[active])
        else:
            h = gram_reg[active] * (r @ np.swapaxes(r, 1, 2))
            lam_a = (np.linalg.pinv(h, rcond=1e-12, hermitian=True) @ bvec[:, :, None])[:, :, 0]
            quad = np.einsum("bi,bij,bj->b", lam_a, h, lam_a)
        e_a = xx[active] - 2.0 * np.einsum("bj,bj->b", lam_a, bvec) + quad
        lam[active] = lam_a
        err[active] = e_a
        done = np.abs(err_prev[active] - e_a) <= tol * np.maximum(xx[active], 1e-300)
        err_prev[active] = e_a
        active = active[~done]
        if active.size == 0:
            break
    return np.clip(err / xx, 0.0, 1.0)


def asim(x, y, n_iter: int = 100) -> float:
    """Anisotropic-scaling-independent measure M(X, Y) of two configurations of the same points.

    ``x`` (m, D) ground truth, ``y`` (m, d) representation; see the module docstring. 0 = Y is a
    rotation/reflection + translation of X followed by a per-learned-axis scaling; ≤ 1 always.
    """
    xa = _as_2d(x, "x")
    ya = _as_2d(y, "y")
    _check_same_n(("x", xa), ("y", ya))
    return float(_asim_batch(xa[None], ya[None], n_iter=n_iter)[0])


def nieqa_local(ground_truth, states, k: int = 10, n_iter: int = 100, chunk: int = 20000) -> float:
    """Local NIEQA: mean over points of ASIM between each ground-truth kNN neighbourhood (the point
    and its k nearest ground-truth neighbours) and the learned states of the same frames. 0 = perfect."""
    g = _as_2d(ground_truth, "ground_truth")
    x = _as_2d(states, "states")
    n = _check_same_n(("ground_truth", g), ("states", x))
    k = _check_k(k, n)
    nb = np.concatenate([np.arange(n)[:, None], _knn(g, k)], axis=1)
    vals = np.concatenate(
        [_asim_batch(g[nb[i : i + chunk]], x[nb[i : i + chunk]], n_iter=n_iter) for i in range(0, n, chunk)]
    )
    if np.all(np.isnan(vals)):
        raise ValueError("every ground-truth neighbourhood has zero spread (all points duplicated)")
    return float(np.nanmean(vals))


def _representatives(g: np.ndarray, k: int, max_representatives: int, seed: int):
    """kNN graph of ``g`` (largest component), greedy-cover representatives, geodesic distances."""
    n = g.shape[0]
    nbr = _knn(g, k)
    dist = np.linalg.norm(g[nbr] - g[:, None, :], axis=2)
    rows = np.repeat(np.arange(n), k)
    graph = sparse.coo_matrix((dist.ravel(), (rows, nbr.ravel())), shape=(n, n)).tocsr()
    graph = graph.maximum(graph.T)
    # zero-length edges between duplicates would vanish from a sparse graph; keep them as tiny weights
    graph.data = np.maximum(graph.data, 1e-12 * max(float(graph.data.max(initial=0.0)), 1e-300))
    _, labels = csgraph.connected_components(graph, directed=False)
    main = np.argmax(np.bincount(labels))
    in_main = labels == main
    rng = np.random.default_rng(seed)
    covered = ~in_main
    reps = []
    for i in rng.permutation(n):
        if covered[i]:
            continue
        reps.append(i)
        covered[i] = True
        covered[nbr[i]] = True
    reps = np.asarray(reps, dtype=np.int64)
    if reps.size > max_representatives:
        reps = np.sort(rng.choice(reps, size=max_representatives, replace=False))
    geo = csgraph.dijkstra(graph, directed=False, indices=reps)[:, reps]
    return reps, geo


def _classical_mds(dist: np.ndarray, dim: int) -> np.ndarray:
    """Classical MDS: coordinates (m, dim) from a distance matrix (negative eigenvalues -> 0)."""
    from scipy.linalg import eigh

    try:  # small dense problem: a multithreaded BLAS only adds overhead (10x on a busy 2-core box)
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - threadpoolctl ships with scikit-learn
        threadpool_limits = None
    if threadpool_limits is not None:
        with threadpool_limits(limits=1, user_api="blas"):
            return _classical_mds_impl(dist, dim, eigh)
    return _classical_mds_impl(dist, dim, eigh)


def _classical_mds_impl(dist: np.ndarray, dim: int, eigh) -> np.ndarray:
    m = dist.shape[0]
    d2 = dist**2
    b = -0.5 * (d2 - d2.mean(axis=0, keepdims=True) - d2.mean(axis=1, keepdims=True) + d2.mean())
    dim = min(dim, m)
    w, v = eigh((b + b.T) / 2, subset_by_index=[m - dim, m - 1], driver="evx")
    order = np.argsort(w)[::-1]
    return v[:, order] * np.sqrt(np.clip(w[order], 0.0, None))


def nieqa_global(
    ground_truth,
    states,
    k: int = 10,
    max_representatives: int = 300,
    seed: int = 0,
    n_iter: int = 100,
) -> float:
    """Global NIEQA: ASIM between the classical-MDS embedding of ground-truth geodesic distances
    (kNN-graph shortest paths) among representative points and their learned states. 0 = perfect.
    Representatives: greedy cover of the ground-truth kNN neighbourhoods (seeded), capped at
    ``max_representatives``; see the module docstring."""
    g = _as_2d(ground_truth, "ground_truth")
    x = _as_2d(states, "states")
    n = _check_same_n(("ground_truth", g), ("states", x))
    k = _check_k(k, n)
    if max_representatives < 3:
        raise ValueError(f"max_representatives must be >= 3, got {max_representatives}")
    reps, geo = _representatives(g, k, max_representatives, seed)
    if reps.size < 3:
        raise ValueError(f"only {reps.size} representative points; use more points or a smaller k")
    z = _classical_mds(geo, g.shape[1])
    val = _asim_batch(z[None], x[reps][None], n_iter=n_iter)[0]
    return float(val) if np.isfinite(val) else float("nan")


def nieqa(ground_truth, states, k: int = 10, max_representatives: int = 300, seed: int = 0) -> dict:
    """Both NIEQA measures: ``{"local": nieqa_local(...), "global": nieqa_global(...)}``."""
    return {
        "local": nieqa_local(ground_truth, states, k=k),
        "global": nieqa_global(ground_truth, states, k=k, max_representatives=max_representatives, seed=seed),
    }


# ----------------------------------------------------------------------------- correlation / probes


def gt_correlation(states, ground_truth) -> dict:
    """For each ground-truth dim, max over learned dims of |Pearson r|; ``{"per_dim": [...], "mean": m}``.

    Constant columns (either side) have correlation 0, never NaN.
    """
    x = _as_2d(states, "states")
    g = _as_2d(ground_truth, "ground_truth")
    n = _check_same_n(("states", x), ("ground_truth", g))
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
    from sklearn.linear_model import Ridge
    from sklearn.metrics import r2_score
    from sklearn.preprocessing import StandardScaler

    xtr = _as_2d(train_states, "train_states")
    gtr = _as_2d(train_gt, "train_gt")
    xte = _as_2d(test_states, "test_states")
    gte = _as_2d(test_gt, "test_gt")
    _check_same_n(("train_states", xtr), ("train_gt", gtr))
    _check_same_n(("test_states", xte), ("test_gt", gte))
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
    """
    x = _as_2d(states, "states")
    g = _as_2d(ground_truth, "ground_truth")
    ep = np.asarray(episode).reshape(-1)
    n = _check_same_n(("states", x), ("ground_truth", g), ("episode", ep[:, None]))
    k = _check_k(k, n)
    f_l = float(np.mean(ep[_knn(x, k)] == ep[:, None]))
    f_g = float(np.mean(ep[_knn(g, k)] == ep[:, None]))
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
) -> dict:
    """All metrics as one flat dict of floats.

    Keys: knn_mse, knn_mse_floor (ground truth as the representation), knn_mse_ratio,
    nieqa_local, nieqa_global (only when ``nieqa``), gt_corr_mean, seq_cluster_learned,
    seq_cluster_gt, seq_cluster_ratio, and linear_probe_r2 when ``probe_split`` is given.

    NIEQA is computed on a seeded random subsample of ``nieqa_max_points`` points (default 5000)
    when N is larger (subsampling lowers the sampling density, so NIEQA values are comparable only at
    the same subsample size). ``probe_split`` = (train_states, train_gt): the probe is fitted on
    that split and scored on ``states``/``ground_truth`` (the held-out split).
    """
    x = _as_2d(states, "states")
    g = _as_2d(ground_truth, "ground_truth")
    ep = np.asarray(episode).reshape(-1)
    n = _check_same_n(("states", x), ("ground_truth", g), ("episode", ep[:, None]))
    out: dict[str, float] = {}
    out["knn_mse"] = knn_mse(x, g, k=k)
    out["knn_mse_floor"] = knn_mse(g, g, k=k)
    floor = out["knn_mse_floor"]
    out["knn_mse_ratio"] = out["knn_mse"] / floor if floor > 0 else float("nan")
    if nieqa:
        if n > nieqa_max_points:
            sub = np.sort(np.random.default_rng(seed).choice(n, size=nieqa_max_points, replace=False))
            gs, xs = g[sub], x[sub]
        else:
            gs, xs = g, x
        out["nieqa_local"] = nieqa_local(gs, xs, k=nieqa_k)
        out["nieqa_global"] = nieqa_global(gs, xs, k=nieqa_k, max_representatives=nieqa_max_representatives, seed=seed)
    out["gt_corr_mean"] = gt_correlation(x, g)["mean"]
    sci = sequence_clustering_index(x, g, ep, k=seq_k)
    out["seq_cluster_learned"] = sci["learned"]
    out["seq_cluster_gt"] = sci["ground_truth"]
    out["seq_cluster_ratio"] = sci["ratio"]
    if probe_split is not None:
        train_states, train_gt = probe_split
        out["linear_probe_r2"] = linear_probe_r2(train_states, train_gt, x, g, alpha=probe_alpha)
    return out
