"""method=pretrained_pca (#18): the frozen ImageNet features of EfficientNet-Lite0 reduced by PCA, fitted on the
training frames only, evaluated like any representation; its config errors are one line."""

from __future__ import annotations

import lightning as L
import numpy as np
import pytest
import torch
from hydra_utils import compose_train

from srl.backbones.feature_cache import FP32
from srl.data.datamodule import SRLDataModule
from srl.methods.combined import PriorsModule
from srl.methods.pretrained_pca import PretrainedPCA as _PretrainedPCA
from srl.run.config import ConfigError, check_config
from srl.run.training import run


def PretrainedPCA(state_dim, backbone="efficientnet_lite0", **kw):  # noqa: N802 (the class, with the yaml's backbone)
    return _PretrainedPCA(state_dim, backbone=backbone, **kw)


def test_features_are_the_frozen_imagenet_trunk_and_pca_uses_training_frames_only():
    g = np.random.default_rng(0)
    frames = g.integers(0, 256, size=(12, 64, 64, 3), dtype=np.uint8)
    rep = PretrainedPCA(state_dim=2, batch_size=5)
    assert not any(p.requires_grad for p in rep.encoder.parameters()) and not rep.encoder.training
    f = rep.features(frames)
    assert f.shape == (12, 1280) and np.allclose(f, rep.features(frames[::-1])[::-1], atol=1e-5)
    train = np.arange(8)
    rep.fit(frames, train)
    np.testing.assert_allclose(rep.pca.mean, f[train].mean(0), rtol=1e-4, atol=1e-5)
    z = rep.encode(torch.from_numpy(frames)).numpy()
    assert z.shape == (12, 2)
    np.testing.assert_allclose(z[train].mean(0), 0.0, atol=1e-3)  # centred on the training frames' features
    # the kept features of the fitted frames give the same states as encoding the frames again
    batch = {"frames": torch.from_numpy(frames[[3, 10]]), "index": torch.tensor([3, 10])}
    np.testing.assert_allclose(rep.encode_batch(batch).numpy(), z[[3, 10]], rtol=1e-4, atol=1e-4)
    other = frames.copy()
    other[8:] = 255 - other[8:]  # the validation frames do not move the fit
    np.testing.assert_allclose(PretrainedPCA(state_dim=2).fit(other, train).pca.mean, rep.pca.mean, atol=1e-5)


def test_a_run_evaluates_it(synthetic_dir, tmp_path):
    metrics = run(compose_train(["experiment=cols/pretrained_pca", f"dataset.dir={synthetic_dir}", "state_dim=2",
                                 "debug=fast", "callbacks.viewer=false"], tmp_path))
    assert metrics["status"] == "ok" and metrics["config"]["evaluated"] == "none"
    assert metrics["config"]["precision"] is None and metrics["config"]["machine"]["cores"] >= 1  # nothing trained
    rep = metrics["config"]["representation"]
    assert rep["method"] == "pretrained_pca" and rep["features"] == 1280 and len(rep["explained_variance"]) == 2
    assert metrics["val"]["knn_mse_ratio"] > 0


@pytest.mark.parametrize("override, key", [("method.backbone=cnn", "method.backbone"),
                                           ("method.normalize=nope", "method.normalize")])
def test_bad_config_names_its_key(override, key, tmp_path):
    with pytest.raises(ConfigError, match=f"^{key}: "):
        check_config(compose_train(["method=pretrained_pca", override], tmp_path))


def test_it_reads_the_frozen_trunk_cache_that_a_trained_column_wrote(synthetic_dir, tmp_path, capsys):
    """A trained column with the whole EfficientNet trunk frozen writes the float32 frozen-prefix cache; the
    pretrained_pca fit of the same frames reads that file (the trunk runs on the probe frame only) and gets the
    features it would compute; without a file it writes one; cache_mode=off computes them."""
    store = tmp_path / "prefix_cache"
    module = PriorsModule(weights={"temporal": 1.0, "causality": 1.0}, backbone="efficientnet_lite0", freeze=18,
                          pretrained=True, state_dim=2, normalize="imagenet", channels_last=True, frozen_cache="on",
                          frozen_cache_dir=str(store))
    L.seed_everything(0, verbose=False)
    dm = SRLDataModule(path=str(synthetic_dir), batch_size=16, groups_per_batch=2, seed=0)
    L.Trainer(max_steps=1, limit_val_batches=0, logger=False, enable_checkpointing=False, precision=FP32,
              enable_progress_bar=False, enable_model_summary=False, num_sanity_val_steps=0).fit(module, datamodule=dm)
    assert "written to" in capsys.readouterr().out and len(list(store.glob("*.pt"))) == 1
    frames, train = dm.data.frames, dm.train_frames
    checksum = dm.data.meta["checksums"]["frames.npy"]

    rep = PretrainedPCA(state_dim=2)
    calls = []
    orig = rep.encoder.frozen_prefix
    rep.encoder.frozen_prefix = lambda x: (calls.append(len(x)), orig(x))[1]
    rep.fit(frames, train, cache_dir=store, frames_checksum=checksum)
    assert "read from" in capsys.readouterr().out and calls == [1]
    computed = PretrainedPCA(state_dim=2).fit(frames, train, cache_dir=store, frames_checksum=checksum,
                                              cache_mode="off")
    assert "cache" not in capsys.readouterr().out
    np.testing.assert_allclose(rep._features, computed._features, rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(rep.pca.mean, computed.pca.mean, rtol=1e-4, atol=1e-5)

    fresh = tmp_path / "fresh"
    PretrainedPCA(state_dim=2).fit(frames, train, cache_dir=fresh, frames_checksum=checksum)
    assert "written to" in capsys.readouterr().out
    assert [p.name for p in fresh.glob("*.pt")] == [p.name for p in store.glob("*.pt")]  # the same key
    over = PretrainedPCA(state_dim=2).fit(frames, train, cache_dir=tmp_path / "small", frames_checksum=checksum,
                                          cache_mb=0.001)
    assert "over backbone.frozen_cache_mb" in capsys.readouterr().out and not (tmp_path / "small").exists()
    np.testing.assert_allclose(over._features, computed._features, rtol=1e-5, atol=1e-5)


def test_the_trunk_cache_works_for_every_pretrained_backbone(synthetic_dir, tmp_path):
    """ResNet18 (random weights here: torchvision's cannot be downloaded) through the same cache path."""
    dm = SRLDataModule(path=str(synthetic_dir), batch_size=16, groups_per_batch=2, seed=0)
    dm.setup("fit")
    frames, train = dm.data.frames, dm.train_frames
    torch.manual_seed(0)
    cached = PretrainedPCA(state_dim=2, backbone="resnet18", pretrained=False)
    cached.fit(frames, train, cache_dir=tmp_path, frames_checksum="abc")
    torch.manual_seed(0)
    computed = PretrainedPCA(state_dim=2, backbone="resnet18", pretrained=False).fit(frames, train)
    assert len(list(tmp_path.glob("ResNetEncoder-f8-*.pt"))) == 1 and cached._features.shape[1] == 512
    np.testing.assert_allclose(cached._features, computed._features, rtol=1e-4, atol=1e-4)
