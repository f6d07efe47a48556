"""docs/extending.md's recipes, each followed once through its registry alone: a prior, a prior with a pair set of
its own, a method and a backbone added by a test (nothing else in the project names them), then a real training job
that uses it."""

from __future__ import annotations

import csv
import json

import pytest
import torch
from hydra_utils import compose_train
from torch import nn

from srl.backbones import BACKBONES, FreezableEncoder, register_backbone
from srl.backbones.base import mlp_head
from srl.methods import METHODS, Method, register_method
from srl.priors import PAIR_SETS, PRIORS, register_pair_set, register_prior
from srl.run.training import run


def _rows(run_dir):
    with open(run_dir / "csv" / "metrics.csv", newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture
def toy_prior():
    # recipe 1: a prior is a pure loss of the step's states, registered by name
    @register_prior("toy_origin")
    def toy_origin(x, head=None):
        return (x.s_all ** 2).sum(-1).mean()  # pull every state to the origin

    yield toy_origin
    del PRIORS["toy_origin"]


def test_recipe_prior(toy_prior, synthetic_dir, tmp_path):
    s = torch.tensor([[1.0, 2.0], [0.0, 0.0]])
    from srl.priors import StepStates
    assert float(PRIORS["toy_origin"].loss(StepStates(s_all=s, s=s, ds=s), None)) == pytest.approx(2.5)
    run(compose_train([f"dataset.dir={synthetic_dir}", "state_dim=2", "debug=fast", "priors=four",
                       "+priors.weights.toy_origin=2.0"], tmp_path))
    rows = [r for r in _rows(tmp_path) if r.get("train/toy_origin")]
    assert rows and all(float(r["train/toy_origin"]) >= 0 for r in rows)
    assert json.loads((tmp_path / "metrics.json").read_text())["status"] == "ok"


@pytest.fixture
def toy_pair_set():
    # recipe 1b: a prior that needs a new kind of pair: the pair set, registered by name with its builder, then the
    # prior naming it
    @register_pair_set("toy_across")
    def toy_across(batch, ctx, built):
        """Each transition's frame t with the next transition's frame t+1, when they are of two sequences."""
        t, t1, ep = batch["idx_t"], batch["idx_t1"], batch["episode"]
        pairs = torch.stack([t[:-1], t1[1:]], 1)
        return {"toy_across": pairs[ep[:-1] != ep[1:]]}

    @register_prior("toy_apart", pairs=("toy_across",))
    def toy_apart(x, head=None):
        pr = x.pairs["toy_across"]
        if len(pr) == 0:
            return x.s_all.sum() * 0.0
        return torch.exp(-((x.s_all[pr[:, 0]] - x.s_all[pr[:, 1]]) ** 2).sum(-1)).mean()  # push them apart

    yield toy_apart
    del PRIORS["toy_apart"], PAIR_SETS["toy_across"]


def test_recipe_prior_with_a_pair_set(toy_pair_set, synthetic_dir, tmp_path):
    run(compose_train([f"dataset.dir={synthetic_dir}", "state_dim=2", "debug=fast", "priors=four",
                       "+priors.weights.toy_apart=1.0", "callbacks.viewer=false"], tmp_path))
    rows = _rows(tmp_path)
    pairs = [float(r["pairs/toy_across"]) for r in rows if r.get("pairs/toy_across")]
    losses = [float(r["train/toy_apart"]) for r in rows if r.get("train/toy_apart")]
    assert pairs and all(p > 0 for p in pairs) and losses and all(0 <= v <= 1 for v in losses)
    assert json.loads((tmp_path / "metrics.json").read_text())["status"] == "ok"


class _MeanColour:
    """A representation with no training: the image's mean colour (3 values)."""

    def fit(self, frames, train_index):
        return self

    def eval(self):
        return self

    def encode(self, frames):
        return frames.float().mean(dim=(1, 2)) / 255.0


@pytest.fixture
def toy_method():
    # recipe 2: a method is its builder, what it trains on and whether it trains
    register_method(Method("toy_mean_colour", data="frames", trains=False,
                           build=lambda cfg, dm, encoder, settings: _MeanColour(), refit=True))
    yield
    del METHODS["toy_mean_colour"]


def test_recipe_method(toy_method, synthetic_dir, tmp_path):
    metrics = run(compose_train([f"dataset.dir={synthetic_dir}", "state_dim=3", "debug=fast",
                                 "method.name=toy_mean_colour"], tmp_path))
    assert metrics["status"] == "ok" and metrics["config"]["method"] == "toy_mean_colour"
    assert metrics["config"]["evaluated"] == "none" and metrics["val"]["knn_mse"] > 0


@pytest.fixture
def toy_backbone():
    # recipe 3: a backbone is a FreezableEncoder subclass, registered with the number of children freeze counts
    @register_backbone("toy_two_conv", depth=2, children="conv1, conv2")
    class TwoConv(FreezableEncoder):
        def __init__(self, state_dim=3, freeze=0, hidden=16, **kw):
            super().__init__()
            self.state_dim, self.freeze = state_dim, freeze
            self.convs = nn.ModuleList([nn.Sequential(nn.Conv2d(3, 8, 3, 4, 1), nn.ReLU()),
                                        nn.Sequential(nn.Conv2d(8, 8, 3, 4, 1), nn.ReLU())])
            self.head = mlp_head(8, hidden, state_dim)
            for p in (q for m in self._frozen_modules() for q in m.parameters()):
                p.requires_grad_(False)

        def _frozen_modules(self):
            return list(self.convs[: self.freeze])

        def trainable_rest(self, h):
            for m in self.convs[self.freeze:]:
                h = m(h)
            return self.head(h.mean(dim=(2, 3)))

        def forward(self, x):
            return self.trainable_rest(self.frozen_prefix(x))

    yield TwoConv
    del BACKBONES["toy_two_conv"]


def test_recipe_backbone(toy_backbone, synthetic_dir, tmp_path):
    from srl.run.config import ConfigError, check_config

    with pytest.raises(ConfigError, match=r"backbone\.freeze: 3 is outside 0\.\.2 for toy_two_conv \(conv1, conv2\)"):
        check_config(compose_train(["backbone.name=toy_two_conv", "backbone.freeze=3"], tmp_path))
    metrics = run(compose_train([f"dataset.dir={synthetic_dir}", "state_dim=2", "debug=fast",
                                 "backbone.name=toy_two_conv", "backbone.freeze=1", "backbone.frozen_cache=on"],
                                tmp_path))
    assert metrics["status"] == "ok" and metrics["config"]["backbone"] == "toy_two_conv"
    # freeze=1 froze conv1 only
    state = torch.load(tmp_path / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=False)["state_dict"]
    assert "encoder.convs.0.0.weight" in state and "encoder.head.2.weight" in state
