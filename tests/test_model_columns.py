"""issue 19's columns (srl-zoo's model losses, the S-RL Toolbox's split state, the VAE) trained for real on the
synthetic datasets (debug=fast), discrete and continuous actions; their checkpoints load back; the bad combinations
are one line naming the key."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
import torch
from hydra_utils import compose_train
from synthetic import make_synthetic

from srl.errors import user_error_message
from srl.methods.combined import PriorsModule
from srl.methods.vae import VAEModule
from srl.run.config import ConfigError, check_config
from srl.run.training import run

FAST = ["debug=fast", "evaluate_at_end=false", "callbacks.viewer=false", "priors.reference.tolerance=[0.5,0.5]"]
#: column -> the train/* values its run logs
COLUMNS = {
    "inverse": ["inverse", "inverse_acc"],
    "forward_inverse": ["forward", "inverse"],
    "reward_inverse": ["reward", "reward_acc", "inverse"],
    "split_ae_inverse_reward": ["reconstruction", "inverse", "reward"],
    "priors5_inverse": ["temporal", "causality", "reference_point", "inverse"],
    "vae": ["reconstruction", "kl"],
}


@pytest.fixture(scope="module")
def continuous_dir(tmp_path_factory):
    return make_synthetic(tmp_path_factory.mktemp("data") / "continuous-64px", episodes=5, steps=20,
                          actions="continuous")


def _train(col, data, run_dir, *extra):
    metrics = run(compose_train([f"experiment=cols/{col}", f"dataset.dir={data}", "state_dim=2", *FAST, *extra],
                                run_dir))
    with open(run_dir / "csv" / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return metrics, rows


@pytest.mark.parametrize("col", list(COLUMNS))
def test_column_trains(col, synthetic_dir, tmp_path):
    metrics, rows = _train(col, synthetic_dir, tmp_path)
    assert metrics["status"] == "ok" and np.isfinite(metrics["val"]["knn_mse"])
    assert np.load(tmp_path / "states.npz")["states"].shape[1] == 2  # the whole state (the VAE's: μ)
    for key in COLUMNS[col]:
        values = [float(r[f"train/{key}"]) for r in rows if r.get(f"train/{key}")]
        assert values and all(math.isfinite(v) for v in values), key
    if col == "inverse":  # 8 discrete actions: the cross-entropy starts near log 8
        first = float(next(r["train/inverse"] for r in rows if r.get("train/inverse")))
        assert 0.5 * math.log(8) < first < 2 * math.log(8)
    # the checkpoint loads back with its heads (built from the hyper-parameters)
    cls = VAEModule if col == "vae" else PriorsModule
    module = cls.load_from_checkpoint(tmp_path / "checkpoints" / "last.ckpt", map_location="cpu")
    assert module.encode(torch.zeros(3, 64, 64, 3, dtype=torch.uint8)).shape == (3, 2)


def test_split_on_two_dimensions_shares_a_slice(synthetic_dir, tmp_path):
    """Dataset 1's split (state_dim 2): the reconstruction on dimension 0, the inverse and reward models on 1."""
    cfg = compose_train(["experiment=cols/split_ae_inverse_reward", "dataset=mobile_robot"], tmp_path)
    assert dict(cfg.priors.split) == {"reconstruction": 1, "inverse": 1, "reward": "inverse"}
    metrics, _ = _train("split_ae_inverse_reward", synthetic_dir, tmp_path)
    assert metrics["config"]["priors_split"] == {"reconstruction": [0, 1], "inverse": [1, 2], "reward": [1, 2]}
    m = PriorsModule.load_from_checkpoint(tmp_path / "checkpoints" / "last.ckpt", map_location="cpu")
    assert m.slices == {"reconstruction": (0, 1), "inverse": (1, 2), "reward": (1, 2)}
    assert m.head("inverse").net.in_features == 2 and m.head("reconstruction").state_dim == 1


def test_split_on_three_dimensions(synthetic_dir, tmp_path):
    """The Toolbox's 1/1/1 split (datasets 2-4's state_dim 3), on a 2-D ground truth."""
    metrics, _ = _train("split_ae_inverse_reward", synthetic_dir, tmp_path, "state_dim=3")
    assert metrics["status"] == "ok"
    m = PriorsModule.load_from_checkpoint(tmp_path / "checkpoints" / "last.ckpt", map_location="cpu")
    assert m.slices == {"reconstruction": (0, 1), "inverse": (1, 2), "reward": (2, 3)}


def test_inverse_on_continuous_actions_regresses_the_action(continuous_dir, tmp_path):
    metrics, rows = _train("forward_inverse", continuous_dir, tmp_path, "dataset.action_match=round",
                           "dataset.action_precision=0.04")
    assert metrics["status"] == "ok"
    assert [r for r in rows if r.get("train/inverse")] and not [r for r in rows if r.get("train/inverse_acc")]
    m = PriorsModule.load_from_checkpoint(tmp_path / "checkpoints" / "last.ckpt", map_location="cpu")
    assert not m.head("inverse").discrete and m.head("inverse").net.out_features == 2  # the vector
    assert m.head("forward").net.in_features == 2 + 2


def test_bad_combinations_are_one_line(tmp_path):
    cases = [
        (["experiment=cols/split_ae_inverse_reward", "priors.split={inverse: 4}"],
         "priors.split.inverse: 4 is larger than state_dim 3"),
        (["experiment=cols/split_ae_inverse_reward", "priors.split={reconstruction: 1, inverse: 1}"],
         "priors.split: the sizes sum to 2, not state_dim 3"),
        (["experiment=cols/split_ae_inverse_reward", "state_dim=5"], "priors.split: expected a mapping"),
        (["experiment=cols/inverse", "priors.weights.inverse=-1"], "priors.weights.inverse: weights must be >= 0"),
        (["experiment=cols/vae", "method.beta=-2"], "method.beta: must be >= 0"),
        (["experiment=cols/split_ae_inverse_reward", "priors.reconstruction_frames=0"],
         "priors.reconstruction_frames: expected null or an integer >= 1"),
    ]
    for overrides, message in cases:
        with pytest.raises(ConfigError) as info:
            check_config(compose_train(overrides, tmp_path))
        assert user_error_message(info.value).startswith(message), overrides


def test_inverse_model_on_a_dataset_without_actions(tmp_path):
    data = make_synthetic(tmp_path / "no_actions-64px", episodes=3, steps=8, actions="none")
    with pytest.raises(ConfigError) as info:
        run(compose_train(["experiment=cols/inverse", f"dataset.dir={data}", "state_dim=2", *FAST], tmp_path / "r"))
    assert user_error_message(info.value) == "priors.weights.inverse: needs actions; this dataset has none"


def test_reconstruction_of_a_subset_of_the_frames(synthetic_dir, tmp_path):
    """priors.reconstruction_frames=K: the decoder sees K of the step's distinct frames, and the loss is the MSE of
    exactly those rows against exactly those frames; null decodes them all."""
    from srl.data.datamodule import SRLDataModule
    from srl.priors.model_losses import reconstruction_mse

    dm = SRLDataModule(path=str(synthetic_dir), batch_size=16, groups_per_batch=2, seed=0)
    dm.setup("fit")
    batch = next(iter(dm.train_dataloader()))
    n = len(batch["frames"])
    for k, want in ((None, n), (5, 5), (10 * n, n)):
        torch.manual_seed(0)
        m = PriorsModule(weights={"reconstruction": 1.0}, state_dim=2, reconstruction_frames=k)
        seen = []
        m.head("reconstruction").register_forward_hook(lambda mod, inp, out, seen=seen: seen.append(inp[0].shape[0]))
        frames, rows = m.frame_targets(batch["frames"])
        assert len(frames) == want and (rows is None) == (want == n)
        s_all = m.encode(batch["frames"])
        losses, _ = m.prior_losses(s_all, batch, {}, frames, rows)
        assert seen == [want]
        picked = s_all if rows is None else s_all[rows]
        target = m.prepare(batch["frames"] if rows is None else batch["frames"][rows])
        want_loss = reconstruction_mse(m.head("reconstruction")(picked), target)
        torch.testing.assert_close(losses["reconstruction"], want_loss)
    with pytest.raises(ValueError, match="priors.reconstruction_frames"):
        PriorsModule(weights={"reconstruction": 1.0}, state_dim=2, reconstruction_frames=0)
