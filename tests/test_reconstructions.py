"""The autoencoder's reconstruction figure (plots/reconstructions.png), written at the end of training and by
srl-evaluate (#8 §5)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hydra_utils import compose_train
from omegaconf import OmegaConf

from srl.evaluate import main as evaluate_main
from srl.evaluation import to_image
from srl.models import preprocess
from srl.plots import reconstruction_figure
from srl.training import run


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
