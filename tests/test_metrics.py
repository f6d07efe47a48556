"""Known-answer tests for srl.metrics.scores (pure NumPy; no torch/lightning needed)."""

import numpy as np
import pytest

from srl.metrics.nieqa import NotComputable, asim, nieqa, nieqa_global, nieqa_local
from srl.metrics.scores import (
    all_metrics,
    gt_correlation,
    knn_indices,
    knn_mse,
    linear_probe_r2,
    sequence_clustering_index,
)


def _rotation(rng, d):
    q, r = np.linalg.qr(rng.normal(size=(d, d)))
    return q * np.sign(np.diag(r))


def _brute_knn_mse(states, gt, k):
    n = len(states)
    total = 0.0
    for i in range(n):
        d = [(float(np.sum((states[i] - states[j]) ** 2)), j) for j in range(n) if j != i]
        d.sort()
        total += sum(float(np.sum((gt[i] - gt[j]) ** 2)) for _, j in d[:k]) / k
    return total / n


def _grid(n_side=12):
    ax = np.linspace(0.0, 1.0, n_side)
    return np.stack(np.meshgrid(ax, ax, ax, indexing="ij"), axis=-1).reshape(-1, 3)


# ------------------------------------------------------------------------------------------ KNN-MSE


@pytest.mark.parametrize("k", [1, 3, 5])
def test_knn_mse_matches_brute_force_with_duplicates(k):
    rng = np.random.default_rng(k)
    states = rng.normal(size=(60, 3))
    gt = rng.normal(size=(60, 2))
    # duplicate rows (in both arrays, so tie-breaking cannot change the answer): pairs and triples,
    # exercising queries whose duplicates at distance 0 crowd the query out of its own k+1 results
    dup = np.r_[0, 0, 1, 1, 1, 2, 3, 3, 3, 3]
    states = np.concatenate([states, states[dup]])
    gt = np.concatenate([gt, gt[dup]])
    perm = rng.permutation(len(states))
    states, gt = states[perm], gt[perm]
    assert knn_mse(states, gt, k=k) == pytest.approx(_brute_knn_mse(states, gt, k), rel=1e-12)


def test_knn_indices_exclude_self_by_index_keep_duplicates():
    pts = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [5.0, 5.0], [9.0, 9.0]])
    idx = knn_indices(pts, k=2)
    assert idx.shape == (5, 2)
    for i in range(3):  # each of the three copies gets the two other copies (distance 0)
        assert i not in idx[i]
        assert set(idx[i]) == {0, 1, 2} - {i}
    assert np.all(idx != np.arange(5)[:, None])
    assert idx[4, 0] == 3


def test_knn_mse_ground_truth_is_floor_and_random_is_much_worse():
    gt = _grid(12)
    rng = np.random.default_rng(0)
    floor = knn_mse(gt, gt, k=5)
    spacing = 1.0 / 11
    # interior grid points have 6 neighbours at one spacing; edges/corners fall back to diagonals
    assert spacing**2 <= floor < 1.05 * spacing**2
    rot = gt @ _rotation(rng, 3) * 3.0 + 1.0
    assert knn_mse(rot, gt, k=5) == pytest.approx(floor, rel=1e-9)
    rand = rng.normal(size=gt.shape)
    assert knn_mse(rand, gt, k=5) > 5 * floor


def test_knn_validation_errors():
    x = np.zeros((5, 2))
    with pytest.raises(ValueError, match="same number of rows"):
        knn_mse(x, np.zeros((4, 2)))
    with pytest.raises(ValueError, match="more points than neighbours"):
        knn_mse(x, x, k=5)
    with pytest.raises(ValueError, match=">= 1"):
        knn_mse(x, x, k=0)
    with pytest.raises(ValueError, match="integer"):
        knn_indices(x, k=2.5)
    bad = x.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        knn_mse(bad, x, k=2)
    with pytest.raises(ValueError, match="1-D or 2-D"):
        knn_mse(np.zeros((5, 2, 2)), x, k=2)
    # 1-D input is a single dimension
    assert knn_mse(np.arange(6.0), np.arange(6.0), k=1) == pytest.approx(1.0)


# -------------------------------------------------------------------------------------------- NIEQA


@pytest.fixture(scope="module")
def cloud():
    rng = np.random.default_rng(1)
    return rng.uniform(size=(2000, 3))


def test_asim_known_cases():
    rng = np.random.default_rng(2)
    x = rng.normal(size=(15, 3))
    q = _rotation(rng, 3)
    assert asim(x, x @ q + 4.0) < 1e-12
    assert asim(x, (x @ q) * [0.1, 3.0, 30.0]) < 1e-12  # rotation then per-learned-axis scaling
    assert asim(x, np.zeros((15, 3))) == pytest.approx(1.0)
    assert 0.0 <= asim(x, rng.normal(size=(15, 3))) <= 1.0
    # more learned dims than ground-truth dims (extra constant and duplicated columns)
    assert asim(x, np.c_[x, np.ones(15), x[:, 0]]) < 1e-9


def test_nieqa_isometry_and_scaling_are_zero(cloud):
    rng = np.random.default_rng(3)
    iso = cloud @ _rotation(rng, 3) + rng.normal(size=3) * 10
    scaled = cloud * np.array([0.01, 1.0, 50.0])
    for rep in (cloud, iso, scaled):
        assert nieqa_local(cloud, rep) < 1e-6
        assert nieqa_global(cloud, rep) < 0.02  # kNN-graph geodesics are a few % off Euclidean


def test_nieqa_random_is_near_top(cloud):
    rand = np.random.default_rng(4).normal(size=cloud.shape)
    res = nieqa(cloud, rand)
    assert set(res) == {"local", "global"}
    assert res["local"] > 0.65  # ~0.75 at k=10, d=D=3
    assert res["global"] > 0.9
    assert nieqa_local(cloud, rand, k=20) > res["local"]  # chance fit shrinks with more points


def test_nieqa_decreases_with_noise(cloud):
    rng = np.random.default_rng(5)
    noise = rng.normal(size=cloud.shape)
    levels = [0.3, 0.1, 0.03, 0.01, 0.0]
    loc = [nieqa_local(cloud, cloud + s * noise) for s in levels]
    glo = [nieqa_global(cloud, cloud + s * noise) for s in levels]
    assert all(a > b for a, b in zip(loc, loc[1:], strict=False)), loc
    assert all(a > b for a, b in zip(glo, glo[1:], strict=False)), glo


def test_nieqa_validation():
    with pytest.raises(ValueError, match="same number of rows"):
        nieqa_local(np.zeros((20, 3)), np.zeros((19, 3)))
    with pytest.raises(ValueError, match="zero spread"):
        nieqa_local(np.zeros((20, 3)), np.random.default_rng(0).normal(size=(20, 3)), k=5)


# --------------------------------------------------------------------------- correlation / probes


def test_gt_correlation_permuted_negated_and_constant():
    rng = np.random.default_rng(6)
    gt = rng.normal(size=(500, 3))
    states = np.c_[-gt[:, 2] * 5, gt[:, 0] + 3, -gt[:, 1]]
    res = gt_correlation(states, gt)
    assert res["per_dim"] == pytest.approx([1.0, 1.0, 1.0])
    assert res["mean"] == pytest.approx(1.0)
    res = gt_correlation(np.c_[gt[:, 0], np.ones(500)], np.c_[gt[:, 0], np.zeros(500)])
    assert res["per_dim"] == pytest.approx([1.0, 0.0])
    assert not np.isnan(res["mean"])
    # GT dims are not compared with each other: one learned copy of dim 0 explains only dim 0
    res = gt_correlation(gt[:, :1], gt)
    assert res["per_dim"][0] == pytest.approx(1.0)
    assert max(res["per_dim"][1:]) < 0.2


def test_linear_probe_r2():
    rng = np.random.default_rng(7)
    gt = rng.normal(size=(400, 3))
    states = gt @ rng.normal(size=(3, 4)) + 2.0
    r2 = linear_probe_r2(states[:300], gt[:300], states[300:], gt[300:])
    assert r2 == pytest.approx(1.0, abs=1e-4)
    rand = rng.normal(size=(400, 4))
    assert linear_probe_r2(rand[:300], gt[:300], rand[300:], gt[300:]) < 0.1


def test_sequence_clustering_index():
    rng = np.random.default_rng(8)
    n_ep, t = 10, 60
    episode = np.repeat(np.arange(n_ep), t)
    gt = np.cumsum(rng.normal(scale=0.05, size=(n_ep, t, 2)), axis=1).reshape(-1, 2)
    gt += rng.uniform(-0.2, 0.2, size=(n_ep, 1, 2)).repeat(t, axis=0).reshape(-1, 2)
    same = sequence_clustering_index(gt, gt, episode, k=10)
    assert same["ratio"] == pytest.approx(1.0)
    assert same["learned"] == pytest.approx(same["ground_truth"])
    offset = gt + 100.0 * np.repeat(np.arange(n_ep), t)[:, None]
    sep = sequence_clustering_index(offset, gt, episode, k=10)
    assert sep["learned"] == pytest.approx(1.0)
    assert sep["ratio"] > 1.2
    assert sep["ratio"] == pytest.approx(1.0 / sep["ground_truth"])  # the ceiling: no representation clusters more
    with pytest.raises(ValueError, match="same number of rows"):
        sequence_clustering_index(gt, gt, episode[:-1])


def test_all_metrics_keys_and_subsampling():
    rng = np.random.default_rng(9)
    gt = rng.uniform(size=(1200, 3))
    episode = np.repeat(np.arange(12), 100)
    states = gt @ _rotation(rng, 3)
    res = all_metrics(states, gt, episode, k=5, nieqa_max_points=500, probe_split=(states[:600], gt[:600]))
    expected = {
        "knn_mse",
        "knn_mse_floor",
        "knn_mse_ratio",
        "nieqa_local",
        "nieqa_global",
        "gt_corr_mean",
        "seq_cluster_learned",
        "seq_cluster_gt",
        "seq_cluster_ratio",
        "linear_probe_r2",
    }
    assert set(res) == expected
    assert all(isinstance(v, float) for v in res.values())
    assert res["knn_mse_ratio"] == pytest.approx(1.0)
    assert res["nieqa_local"] < 1e-6
    assert res["seq_cluster_ratio"] == pytest.approx(1.0)
    assert res["linear_probe_r2"] == pytest.approx(1.0, abs=1e-4)
    res2 = all_metrics(states, gt, episode, nieqa=False)
    assert "nieqa_local" not in res2 and "linear_probe_r2" not in res2


def test_nieqa_global_not_computable_on_too_few_points():
    """A handful of frames gives fewer than 3 representatives: NotComputable with the reason; all_metrics
    records it as None under not_computable and still returns every other metric."""
    rng = np.random.default_rng(100)
    g = rng.normal(size=(12, 3))
    s = g @ _rotation(rng, 3)
    with pytest.raises(NotComputable, match="representative points"):
        nieqa_global(g, s, k=10)
    with pytest.raises(NotComputable, match="more frames than neighbours"):
        nieqa_local(g[:8], s[:8], k=10)
    m = all_metrics(s, g, np.repeat(np.arange(3), 4), k=3)
    assert m["nieqa_global"] is None and "representative points" in m["not_computable"]["nieqa_global"]
    assert "nieqa_local" not in m["not_computable"] and 0.0 <= m["nieqa_local"] < 1e-6
    assert np.isfinite(m["knn_mse"]) and np.isfinite(m["gt_corr_mean"]) and np.isfinite(m["seq_cluster_ratio"])
    assert "not_computable" not in all_metrics(s, g, np.repeat(np.arange(3), 4), k=3, nieqa=False)


def test_high_dimensional_knn_is_exact_and_matches_the_kd_tree():
    """States above BRUTE_FORCE_DIM dimensions (the pixels baseline) use chunked distance products: the same
    neighbours as the kd-tree, nearest first, self excluded, duplicates kept."""
    from scipy.spatial import cKDTree

    from srl.metrics.neighbours import BRUTE_FORCE_DIM, knn_brute
    from srl.metrics.scores import knn_indices

    rng = np.random.default_rng(0)
    x = rng.normal(size=(300, BRUTE_FORCE_DIM + 8))
    got = knn_indices(x, k=5)
    _, want = cKDTree(x).query(x, k=6)
    np.testing.assert_array_equal(got, want[:, 1:])
    np.testing.assert_array_equal(knn_brute(x, 5, chunk=7), got)  # chunking does not matter
    dup = np.vstack([x[:1], x[:1], x[1:50]])
    idx = knn_indices(dup, k=3)
    assert idx[0, 0] == 1 and idx[1, 0] == 0  # the duplicate at distance 0 is the nearest, the query itself is not
