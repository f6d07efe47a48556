"""The episode prior (#8 §6, after srl-zoo's episodePriorLoss): the pure loss, the balanced pair draw, the
gradient reversal, and a real training run that logs it."""

from __future__ import annotations

import csv
import math

import pytest
import torch
from hydra_utils import compose_train

from srl import priors
from srl.methods.combined import PriorsModule
from srl.priors import pairs as P
from srl.priors import reverse_gradient
from srl.run.training import run


def test_episode_discrimination_loss_analytic():
    same = torch.tensor([1.0, 0.0, 1.0, 0.0])
    assert float(priors.episode_discrimination(torch.zeros(4), same)) == pytest.approx(math.log(2))
    assert float(priors.episode_discrimination(torch.tensor([20.0, -20.0, 20.0, -20.0]), same)) < 1e-8
    z = torch.tensor([1.0, 2.0])  # -[log σ(1) + log(1 − σ(2))] / 2
    expected = -(math.log(1 / (1 + math.exp(-1))) + math.log(1 - 1 / (1 + math.exp(-2)))) / 2
    assert float(priors.episode_discrimination(z, torch.tensor([True, False]))) == pytest.approx(expected)
    empty = torch.zeros(0, requires_grad=True)
    out = priors.episode_discrimination(empty, torch.zeros(0))
    out.backward()
    assert float(out) == 0.0


def test_episode_pairs_are_balanced_and_valid():
    g = torch.Generator().manual_seed(0)
    ep = torch.arange(8).repeat_interleave(25)  # 8 sequences of 25 frames
    pairs, same = P.episode_pairs(ep, generator=g)
    assert pairs.shape == (200, 2) and (pairs[:, 0] != pairs[:, 1]).all()
    assert torch.equal(same, ep[pairs[:, 0]] == ep[pairs[:, 1]])
    assert 0.4 < same.float().mean() < 0.6
    # one sequence only: every partner is from it; a frame alone in its sequence gets another one; -1 is skipped
    pairs, same = P.episode_pairs(torch.tensor([3, 3, 3]))
    assert same.all() and len(pairs) == 3
    pairs, same = P.episode_pairs(torch.tensor([0, 1, 1, -1]))
    assert pairs[:, 0].tolist() == [0, 1, 2] and pairs[0, 1] in (1, 2) and not same[0]
    assert (pairs != 3).all()


def test_gradient_reversal():
    x = torch.tensor([1.0, -2.0], requires_grad=True)
    y = reverse_gradient(x, 0.5)
    assert torch.equal(y, x)
    (y * torch.tensor([3.0, 4.0])).sum().backward()
    assert x.grad.tolist() == [-1.5, -2.0]


def test_discriminator_descends_and_encoder_ascends(tmp_path):
    m = PriorsModule(weights={"temporal": 0.0, "episode": 1.0}, state_dim=2, image_size=64)
    assert isinstance(m.prior_heads["episode"], priors.EpisodeDiscriminator)
    assert "episode" not in PriorsModule(weights={"temporal": 1.0}, state_dim=2).prior_heads
    s_all = torch.randn(6, 2, requires_grad=True)
    pairs = {"episode": torch.tensor([[0, 1], [2, 3], [4, 5]]), "episode_same": torch.tensor([True, False, True])}
    loss = m.prior_losses(s_all, {"idx_t": torch.tensor([0]), "idx_t1": torch.tensor([1])}, pairs)[0]["episode"]
    loss.backward()
    # the discriminator's gradient is that of the loss; the states' is its negative: compare with the plain loss
    s2 = s_all.detach().clone().requires_grad_(True)
    plain = priors.episode_discrimination(m.prior_heads["episode"](s2[[0, 2, 4]], s2[[1, 3, 5]]),
                                          torch.tensor([1.0, 0.0, 1.0]))
    plain.backward()
    assert float(loss) == pytest.approx(float(plain))
    assert torch.allclose(s_all.grad, -s2.grad)


def test_training_logs_the_episode_prior(synthetic_dir, tmp_path):
    run(compose_train(["experiment=cols/priors5_episode", f"dataset.dir={synthetic_dir}", "state_dim=2",
                       "priors.reference.tolerance=[0.5,0.5]", "debug=fast"], tmp_path))
    with open(tmp_path / "csv" / "metrics.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r.get("train/episode")]
    assert rows
    for r in rows:
        assert 0 < float(r["train/episode"]) < 5 and 0 <= float(r["train/episode_discriminator_acc"]) <= 1
        assert 0 < float(r["pairs/episode_same"]) < float(r["pairs/episode"])
