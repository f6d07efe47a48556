"""The fixed baselines (srl/methods/fixed.py): raw pixels and PCA of the training images, with analytic answers,
and their run folders through srl-train and srl-evaluate on the synthetic dataset."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from hydra_utils import compose_train
from omegaconf import OmegaConf

from srl.methods.fixed import PCA, FixedRepresentation, downsample, downsample_chunked
from srl.run.cli import evaluate_main
from srl.run.training import run


def test_downsample_is_a_block_mean():
    img = np.zeros((1, 4, 4, 3), np.uint8)
    img[0, :2, :2] = 255  # top-left 2x2 block white
    img[0, 0, 2] = 255  # one pixel of the top-right block
    z = downsample(img, 2).reshape(2, 2, 3)
    assert z[0, 0] == pytest.approx([1, 1, 1]) and z[0, 1] == pytest.approx([0.25] * 3)
    assert z[1] == pytest.approx(np.zeros((2, 3)))
    assert downsample(img, 4).reshape(4, 4, 3)[0, 2] == pytest.approx([1, 1, 1])  # full size: unchanged
    frames = np.random.default_rng(0).integers(0, 256, (7, 8, 8, 3), dtype=np.uint8)
    assert np.array_equal(downsample_chunked(frames, 4, [5, 1, 2], chunk=2), downsample(frames[[5, 1, 2]], 4))
    with pytest.raises(ValueError, match="method.resolution: 3 does not divide"):
        downsample(img, 3)


def test_pixels_of_identical_frames_are_at_zero_distance():
    rng = np.random.default_rng(1)
    a, b = rng.integers(0, 256, (2, 1, 16, 16, 3), dtype=np.uint8)
    rep = FixedRepresentation("pixels", state_dim=3, resolution=8).fit(np.concatenate([a, b]), [0, 1])
    s = rep.encode(torch.from_numpy(np.concatenate([a, a, b])))
    assert s.shape == (3, 8 * 8 * 3)
    assert torch.equal(s[0], s[1]) and float((s[0] - s[2]).abs().sum()) > 0


@pytest.mark.parametrize("n", [200, 8])  # features < frames (covariance) and features > frames (Gram matrix)
def test_pca_recovers_a_3d_subspace(n):
    rng = np.random.default_rng(2)
    d = 40
    basis, _ = np.linalg.qr(rng.normal(size=(d, 3)))  # orthonormal columns
    z = rng.normal(size=(n, 3)) * [5.0, 2.0, 1.0]
    x = z @ basis.T + rng.normal(size=d)  # data on a shifted 3-d subspace
    pca = PCA(3).fit(x)
    y = pca.transform(x).astype(np.float64)
    # the components span the subspace: projecting on them reconstructs the data exactly
    assert np.allclose(y @ pca.components + pca.mean, x, atol=1e-4)
    assert np.allclose(pca.components @ pca.components.T, np.eye(3), atol=1e-8)
    # the variances are those of the centred coordinates, in decreasing order
    zc = z - z.mean(0)
    true_var = np.sort(np.linalg.eigvalsh(zc.T @ zc / (n - 1)))[::-1]
    assert np.allclose(pca.explained_variance, true_var, rtol=1e-6)
    # pairwise distances are preserved (an isometry of the subspace)
    dist = lambda a: np.linalg.norm(a[:, None] - a[None], axis=-1)  # noqa: E731
    assert np.allclose(dist(y), dist(z), atol=1e-4)


def test_pca_is_fitted_on_the_training_frames_only():
    frames = np.zeros((6, 4, 4, 3), np.uint8)
    frames[:4, 0, 0, 0] = [0, 100, 200, 50]  # training frames vary in one pixel
    frames[4:] = 255  # validation frames: a different image, must not move the fit
    rep = FixedRepresentation("pca", state_dim=1, resolution=4).fit(frames, np.arange(4))
    loading = rep.pca.components[0]
    assert abs(loading[0]) == pytest.approx(1.0) and np.abs(loading[1:]).max() == pytest.approx(0.0)
    assert rep.pca.mean[0] == pytest.approx(87.5 / 255)
    s = rep.encode(torch.from_numpy(frames)).numpy()[:, 0]
    assert s[:4] == pytest.approx((np.array([0, 100, 200, 50]) - 87.5) / 255, abs=1e-6)
    assert s[4] == pytest.approx(1 - 87.5 / 255, abs=1e-6)  # applied to unseen frames with the training fit


@pytest.mark.parametrize("method", ["pixels", "pca"])
def test_baseline_run_folder_and_srl_evaluate(method, synthetic_dir, tmp_path):
    overrides = [f"method={method}", f"dataset.dir={synthetic_dir}", "state_dim=2", "debug=fast", "nieqa=true"]
    run_dir = tmp_path / method
    metrics = run(compose_train(overrides, run_dir))
    assert metrics["status"] == "ok" and metrics["config"]["method"] == method
    assert not (run_dir / "checkpoints").exists()  # nothing trained
    rep = metrics["config"]["representation"]
    assert rep["resolution"] == {"pixels": 16, "pca": 32}[method]
    states = np.load(run_dir / "states.npz")["states"]
    assert states.shape[1] == (16 * 16 * 3 if method == "pixels" else 2)
    assert ("nieqa_local" in metrics["val"]) == (method == "pca")  # NIEQA is skipped for 768-d pixels
    assert (metrics["nieqa_skipped"] is None) == (method == "pca")
    for split in ("val", "train", "all"):
        assert metrics[split]["knn_mse_ratio"] > 0
    (run_dir / ".hydra").mkdir()
    OmegaConf.save(compose_train(overrides, run_dir), run_dir / ".hydra" / "config.yaml")
    assert evaluate_main([str(run_dir)]) == 0  # srl-evaluate refits the same representation
    again = json.loads((run_dir / "metrics.json").read_text())
    assert again["val"]["knn_mse"] == pytest.approx(metrics["val"]["knn_mse"], rel=1e-6)
