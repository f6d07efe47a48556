"""The autoencoder's reconstruction figure (plots/reconstructions.png), written at the end of training and by
srl-evaluate (#8 §5)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hydra_utils import compose_train
from omegaconf import OmegaConf

from srl.backbones import preprocess
from srl.report.evaluation import to_image
from srl.report.plots import reconstruction_figure
from srl.run.cli import evaluate_main
from srl.run.training import run


@pytest.mark.parametrize("mode", ["simple", "imagenet"])
def test_to_image_inverts_preprocess(mode):
    frames = torch.from_numpy(np.random.default_rng(0).integers(0, 256, (3, 8, 8, 3), dtype=np.uint8))
    back = to_image(preprocess(frames, mode=mode), mode)
    assert back.shape == (3, 8, 8, 3)
    assert np.allclose(back, frames.numpy() / 255.0, atol=1e-5)


def test_reconstruction_figure(tmp_path):
    inputs = np.random.default_rng(1).integers(0, 256, (4, 16, 16, 3), dtype=np.uint8)
    path = reconstruction_figure(inputs, inputs / 255.0 + 0.3, tmp_path / "r.png", labels=list("abcd"))
    assert path.stat().st_size > 1000
    with pytest.raises(ValueError, match="must both be"):
        reconstruction_figure(inputs, np.zeros((4, 8, 8, 3)), tmp_path / "bad.png")


def test_autoencoder_run_and_srl_evaluate_write_the_figure(synthetic_dir, tmp_path):
    overrides = ["method=autoencoder", f"dataset.dir={synthetic_dir}", "state_dim=2", "debug=fast"]
    run(compose_train(overrides, tmp_path))
    fig = tmp_path / "plots" / "reconstructions.png"
    assert fig.stat().st_size > 1000
    fig.unlink()
    (tmp_path / ".hydra").mkdir()
    OmegaConf.save(compose_train(overrides, tmp_path), tmp_path / ".hydra" / "config.yaml")
    assert evaluate_main([str(tmp_path)]) == 0
    assert fig.stat().st_size > 1000


def test_no_reconstruction_figure_for_the_priors(synthetic_dir, tmp_path):
    run(compose_train([f"dataset.dir={synthetic_dir}", "state_dim=2", "debug=fast"], tmp_path))
    assert (tmp_path / "plots" / "neighbours.png").exists()
    assert not (tmp_path / "plots" / "reconstructions.png").exists()


def test_pixel_weights_favour_the_pixels_that_change():
    from srl.methods.fixed import pixel_weights

    frames = np.full((4, 2, 2, 3), 128, np.uint8)
    frames[:, 0, 0, :] = [[0] * 3, [255] * 3, [0] * 3, [255] * 3]  # one pixel alternates black/white: σ = 0.5
    frames[3, 1, 1, :] = 0  # a validation frame's change must not count
    w = pixel_weights(frames, [0, 1, 2], floor=0.02)
    assert w.shape == (3, 2, 2) and np.mean(w * w) == pytest.approx(1.0)
    sigma = np.std([0.0, 1.0, 0.0])
    ratio = (sigma + 0.02) / (0 + 0.02)  # changing pixel vs constant pixel
    assert w[0, 0, 0] / w[0, 1, 1] == pytest.approx(ratio, rel=1e-5) and w[0, 0, 0] > w[0, 0, 1]


def test_autoencoder_pixel_weighting_option(synthetic_dir, tmp_path):
    from srl.methods.autoencoder import AutoencoderModule

    overrides = ["method=autoencoder", "method.pixel_weighting=true", f"dataset.dir={synthetic_dir}", "state_dim=2",
                 "debug=fast", "evaluate_at_end=false"]
    run(compose_train(overrides, tmp_path))
    m = AutoencoderModule.load_from_checkpoint(tmp_path / "checkpoints" / "last.ckpt", map_location="cpu")
    assert m.pixel_weight is not None and m.pixel_weight.shape == (3, 64, 64)
    assert float(m.pixel_weight.std()) > 0  # the weights of the training frames, restored from the checkpoint
    plain = AutoencoderModule(state_dim=2, image_size=64)
    assert plain.pixel_weight is None
