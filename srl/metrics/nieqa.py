"""NIEQA, the embedding-quality measure of the paper's §III-C (local and global), in plain NumPy/SciPy.

Same conventions as :mod:`srl.metrics.scores` (array-likes (N, dim), float64; nothing here imports torch,
Lightning or Hydra); ``ground_truth`` comes first in the NIEQA signatures.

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

Not computable: on too little data (fewer than 3 representative points, or only duplicated ground-truth
states) :func:`nieqa_global` / :func:`nieqa_local` raise :class:`NotComputable` (a ValueError with the
reason); :func:`srl.metrics.scores.all_metrics` records such a metric as ``None`` with the reason under
``not_computable``.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph

from srl.metrics.neighbours import as_2d, check_k, check_same_n, knn

__all__ = ["NotComputable", "asim", "nieqa_local", "nieqa_global", "nieqa"]


class NotComputable(ValueError):
    """The measure is undefined on these data (too few points for it); the message says why."""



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
    xa = as_2d(x, "x")
    ya = as_2d(y, "y")
    check_same_n(("x", xa), ("y", ya))
    return float(_asim_batch(xa[None], ya[None], n_iter=n_iter)[0])


def nieqa_local(ground_truth, states, k: int = 10, n_iter: int = 100, chunk: int = 20000) -> float:
    """Local NIEQA: mean over points of ASIM between each ground-truth kNN neighbourhood (the point
    and its k nearest ground-truth neighbours) and the learned states of the same frames. 0 = perfect."""
    g = as_2d(ground_truth, "ground_truth")
    x = as_2d(states, "states")
    n = check_same_n(("ground_truth", g), ("states", x))
    if isinstance(k, (int, np.integer)) and not isinstance(k, bool) and 1 <= k and n <= k:
        raise NotComputable(f"{n} frames: needs more frames than neighbours (k={k})")
    k = check_k(k, n)
    nb = np.concatenate([np.arange(n)[:, None], knn(g, k)], axis=1)
    vals = np.concatenate(
        [_asim_batch(g[nb[i : i + chunk]], x[nb[i : i + chunk]], n_iter=n_iter) for i in range(0, n, chunk)]
    )
    if np.all(np.isnan(vals)):
        raise NotComputable("every ground-truth neighbourhood has zero spread (all points duplicated)")
    return float(np.nanmean(vals))


def _representatives(g: np.ndarray, k: int, max_representatives: int, seed: int):
    """kNN graph of ``g`` (largest component), greedy-cover representatives, geodesic distances."""
    n = g.shape[0]
    nbr = knn(g, k)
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
    from scipy.linalg import eigh  # lazy: scipy.linalg and threadpoolctl, only for the MDS of the global NIEQA

    try:  # small dense problem: a multithreaded BLAS only adds overhead (10x on a busy 2-core box)
        from threadpoolctl import (
            threadpool_limits,  # lazy: scipy.linalg and threadpoolctl, only for the MDS of the global NIEQA
        )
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
    g = as_2d(ground_truth, "ground_truth")
    x = as_2d(states, "states")
    n = check_same_n(("ground_truth", g), ("states", x))
    if isinstance(k, (int, np.integer)) and not isinstance(k, bool) and 1 <= k and n <= k:
        raise NotComputable(f"{n} frames: needs more frames than neighbours (k={k})")
    k = check_k(k, n)
    if max_representatives < 3:
        raise ValueError(f"max_representatives must be >= 3, got {max_representatives}")
    reps, geo = _representatives(g, k, max_representatives, seed)
    if reps.size < 3:
        raise NotComputable(f"only {reps.size} representative points among {n} frames (k={k}); "
                            "needs >= 3: more frames or a smaller k")
    z = _classical_mds(geo, g.shape[1])
    val = _asim_batch(z[None], x[reps][None], n_iter=n_iter)[0]
    return float(val) if np.isfinite(val) else float("nan")


def nieqa(ground_truth, states, k: int = 10, max_representatives: int = 300, seed: int = 0) -> dict:
    """Both NIEQA measures: ``{"local": nieqa_local(...), "global": nieqa_global(...)}``."""
    return {
        "local": nieqa_local(ground_truth, states, k=k),
        "global": nieqa_global(ground_truth, states, k=k, max_representatives=max_representatives, seed=seed),
    }
