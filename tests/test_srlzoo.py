"""srl-zoo's definitions as options (issue 38): each switch against values worked out by hand from srl-zoo's formulas
(araffin/srl-zoo losses/losses.py, models/learner.py, evaluation/knn_images.py) on tiny batches; the missing losses
(the reward prior, the L1/L2 weight penalties); the compat=srlzoo preset and the <column>_srlzoo columns; one-line
errors; a real tiny job of the preset."""

from __future__ import annotations

import json
import math
import random

import numpy as np
import pytest
import torch
from hydra_utils import compose_train

from srl import priors
from srl.errors import user_error_message
from srl.methods.combined import PriorsModule
from srl.methods.encoder import EncoderModule
from srl.metrics.scores import all_metrics, knn_mse, knn_mse_srlzoo, srlzoo_queries
from srl.priors import model_losses as M
from srl.priors import pairs as P
from srl.priors.reward_prior import correlation_matrix, reward_correlation
from srl.run.config import ConfigError, check_config

FAST = ["debug=fast", "evaluate_at_end=false", "callbacks.viewer=false", "priors.reference.tolerance=[0.5,0.5]"]
ANCHORS = ("inverse", "forward_inverse", "reward_inverse", "vae", "split_ae_inverse_reward", "priors5_inverse")


class Fixed(torch.nn.Module):
    """A stand-in head that returns the given logits whatever it reads (a loss's value is then known by hand)."""

    def __init__(self, out):
        super().__init__()
        self.out = torch.as_tensor(out, dtype=torch.float32)

    def forward(self, *args):
        return self.out


# ----------------------------------------------------------------------------------------------------- the VAE
def test_vae_srlzoo_sums_over_the_batch_and_weights_the_reconstruction():
    """Two 1 x 1 x 2 images: squared errors 2 and 4 (sum 6, mean 3); KL ½μ² = 0.5 and 0 (sum 0.5, mean 0.25)."""
    recon, x = torch.zeros(2, 1, 1, 2), torch.tensor([[[[1.0, 1.0]]], [[[2.0, 0.0]]]])
    mu, logvar = torch.tensor([[1.0], [0.0]]), torch.zeros(2, 1)
    ours, rec, kl = M.vae_loss(recon, x, mu, logvar)
    assert (ours.item(), rec.item(), kl.item()) == pytest.approx((3.25, 3.0, 0.25))
    zoo, rec, kl = M.vae_loss(recon, x, mu, logvar, reconstruction_weight=0.5e-6, reduction="sum")
    # srl-zoo: 0.5e-6 * Σ (x̂ - x)² + 1 * (-½ Σ (1 + log σ² - μ² - σ²)), over the batch
    assert zoo.item() == pytest.approx(0.5e-6 * 6 + 0.5) and (rec.item(), kl.item()) == pytest.approx((6.0, 0.5))
    with pytest.raises(ValueError, match="reduction"):
        M.vae_loss(recon, x, mu, logvar, reduction="max")


# --------------------------------------------------------------------------------------------- the reward model
def _step(**kw):
    s = torch.tensor([[0.0, 1.0], [2.0, 3.0]])
    return priors.StepStates(s_all=torch.cat([s, s + 1]), s=s, ds=torch.ones_like(s), **kw)


def test_reward_model_srlzoo_target_is_the_reward_at_t_in_two_classes():
    assert M.srlzoo_reward_classes(torch.tensor([-1.0, 0.0, 1.0, -1.0])).tolist() == [0, 0, 1, 0]
    entry = priors.PRIORS["reward"].definition("srlzoo")
    ctx = priors.HeadContext(state_dim=2, reward_values=(-1.0, 0.0, 1.0))
    assert entry.head(ctx).net[-1].out_features == 2  # ours: 3 classes on these rewards
    assert priors.PRIORS["reward"].head(ctx).net[-1].out_features == 3
    # logits (0, ln 3): p(class 1) = 3/4; rewards at t (1, -1) -> classes (1, 0); those at t+1 are not read
    x = _step(reward=torch.tensor([1.0, -1.0]), reward_next=torch.tensor([-1.0, 1.0]))
    loss, logs = entry.loss(x, Fixed([[0.0, math.log(3)], [0.0, math.log(3)]]))
    assert loss.item() == pytest.approx((-math.log(3 / 4) - math.log(1 / 4)) / 2)
    assert logs["reward_acc"].item() == pytest.approx(0.5)


def test_reward_model_srlzoo_refuses_rewards_it_has_no_class_for():
    """The mobile robot's {-1, 0, 10}: srl-zoo's two-output head cannot be used; one line naming the key."""
    settings = priors.PriorSettings.parse({"reward": 1.0}, 2, definitions={"reward": "srlzoo"})
    with pytest.raises(ValueError, match=r"^priors\.definitions\.reward: srl-zoo's reward model has two classes") as e:
        settings.check_data(priors.HeadContext(state_dim=2, reward_values=(-1.0, 0.0, 10.0)))
    assert "\n" not in str(e.value) and "[10.0]" in str(e.value)
    settings.check_data(priors.HeadContext(state_dim=2, reward_values=(-1.0, 0.0, 1.0)))
    priors.PriorSettings.parse({"reward": 1.0}, 2).check_data(  # ours: any rewards
        priors.HeadContext(state_dim=2, reward_values=(-1.0, 0.0, 10.0)))


# -------------------------------------------------------------------------------------------- the episode prior
def test_uniform_episode_pairs_are_a_permutation_with_self_pairs():
    ep = torch.tensor([0, 0, 1, 1, 2])
    pairs, same = P.uniform_episode_pairs(ep, generator=torch.Generator().manual_seed(3))
    perm = torch.randperm(5, generator=torch.Generator().manual_seed(3))
    assert pairs[:, 0].tolist() == [0, 1, 2, 3, 4] and pairs[:, 1].tolist() == perm.tolist()
    assert same.tolist() == (ep == ep[perm]).tolist()
    # a row paired with itself is labelled same (srl-zoo's permutation has fixed points)
    g = torch.Generator().manual_seed(0)
    draws = [P.uniform_episode_pairs(torch.arange(4), generator=g) for _ in range(50)]
    fixed = [(p[:, 0] == p[:, 1]) for p, _ in draws]
    assert any(f.any() for f in fixed) and all((s == f).all() for (_, s), f in zip(draws, fixed, strict=True))


def test_uniform_episode_pairs_are_same_sequence_about_one_in_n_sequences():
    """4 sequences of 25: P(π(i) in i's sequence) = 25/100 exactly, self-pairs included; ours: 1/2."""
    ep, g = torch.arange(100) // 25, torch.Generator().manual_seed(1)
    frac = np.mean([P.uniform_episode_pairs(ep, generator=g)[1].float().mean().item() for _ in range(100)])
    assert frac == pytest.approx(0.25, abs=0.015)  # the mean of 100 draws: sd 0.0043
    ours = np.mean([P.episode_pairs(ep, generator=g)[1].float().mean().item() for _ in range(20)])
    assert ours == pytest.approx(0.5, abs=0.05)  # sd 0.011


def test_episode_srlzoo_sums_the_bce_over_the_transitions_states():
    entry = priors.PRIORS["episode"].definition("srlzoo")
    assert entry.pairs == ("episode_uniform",) and "episode_uniform" in priors.PAIR_SETS
    batch = {"episode": torch.tensor([0, 0, 1]), "idx_t": torch.tensor([0, 1, 2]), "idx_t1": torch.tensor([3, 4, 5])}
    built = priors.PAIR_SETS["episode_uniform"].build(batch, priors.PairContext(), {})
    assert built["episode_uniform"].shape == (3, 2) and built["episode_uniform_same"].shape == (3,)
    pr, same = torch.tensor([[0, 1], [1, 2], [2, 2]]), torch.tensor([True, False, True])
    s = torch.zeros(3, 2, requires_grad=True)
    x = priors.StepStates(s_all=torch.zeros(6, 2), s=s, ds=torch.zeros(3, 2),
                          pairs={"episode_uniform": pr, "episode_uniform_same": same})
    z = [0.0, math.log(3), -math.log(3)]  # σ(z) = 1/2, 3/4, 1/4
    loss, logs = entry.loss(x, Fixed(z))
    # Σ -[y log σ + (1 - y) log(1 - σ)] = ln 2 + (-ln 1/4) + (-ln 1/4)
    assert loss.item() == pytest.approx(math.log(2) + 2 * math.log(4))
    assert logs["episode_discriminator_acc"].item() == pytest.approx(0.0)  # z > 0 only for the "different" pair
    ours = priors.episode_discrimination(torch.tensor(z), same)
    assert ours.item() == pytest.approx(loss.item() / 3)  # ours: the mean
    # through the module, with the variant chosen, the step builds the uniform pairs, not the balanced ones
    settings = priors.PriorSettings.parse({"episode": 1.0}, 2, definitions={"episode": "srlzoo"})
    assert settings.pair_sets == ("episode_uniform",)
    assert priors.PriorSettings.parse({"episode": 1.0}, 2).pair_sets == ("episode",)


# -------------------------------------------------------------------------------------------- the reconstruction
def _frames():
    """Three 1 x 2 x 2 frames of constant value 1, 2, 0 against a zero reconstruction: e_f = 1, 4, 0."""
    return torch.stack([torch.full((1, 2, 2), v) for v in (1.0, 2.0, 0.0)])


def test_reconstruction_srlzoo_is_mse_of_obs_plus_mse_of_next_obs():
    """Transitions 0 -> 1 and 1 -> 2: mse(obs) = (1 + 4)/2, mse(next_obs) = (4 + 0)/2, total 4.5."""
    x = _frames()
    counts = torch.tensor([1, 2, 1])
    assert M.reconstruction_pair_mse(torch.zeros_like(x), x, counts, 2, 3).item() == pytest.approx(4.5)
    assert M.reconstruction_mse(torch.zeros_like(x), x).item() == pytest.approx(5 / 3)  # ours: the frames' mean
    # a random 2 of the 3 frames: (3/2) Σ c_f e_f / B over the pair; its mean over the 3 pairs is 4.5 (unbiased)
    values = [M.reconstruction_pair_mse(torch.zeros(2, 1, 2, 2), x[list(r)], counts[list(r)], 2, 3).item()
              for r in ((0, 1), (0, 2), (1, 2))]
    assert values == pytest.approx([6.75, 0.75, 6.0]) and np.mean(values) == pytest.approx(4.5)


def test_reconstruction_srlzoo_entry_counts_each_transitions_frames():
    entry = priors.PRIORS["reconstruction"].definition("srlzoo")
    x = _frames()
    s_all = torch.zeros(3, 2)
    step = priors.StepStates(s_all=s_all, s=s_all[:2], ds=torch.zeros(2, 2), frames=x,
                             idx_t=torch.tensor([0, 1]), idx_t1=torch.tensor([1, 2]))
    assert entry.loss(step, Fixed(torch.zeros_like(x))).item() == pytest.approx(4.5)
    sub = priors.StepStates(s_all=s_all, s=s_all[:2], ds=torch.zeros(2, 2), frames=x[[1, 2]],
                            frame_rows=torch.tensor([1, 2]), idx_t=torch.tensor([0, 1]), idx_t1=torch.tensor([1, 2]))
    assert entry.loss(sub, Fixed(torch.zeros(2, 1, 2, 2))).item() == pytest.approx(6.0)


# ----------------------------------------------------------------------------------------- weights and variants
def test_weights_when_on_change_only_the_losses_that_are_on():
    w = priors.check_weights({"inverse": 1, "forward": 1, "causality": 0})
    out = priors.check_weights_when_on(w, {"inverse": 2, "causality": 1})
    assert (out["inverse"], out["forward"], out["causality"]) == (2.0, 1.0, 0.0)
    assert priors.check_weights_when_on(w, None) == w
    with pytest.raises(ValueError, match=r"^priors\.weights_when_on\.nope: unknown prior"):
        priors.check_weights_when_on(w, {"nope": 1})
    with pytest.raises(ValueError, match=r"^priors\.weights_when_on\.inverse: weights must be >= 0"):
        priors.check_weights_when_on(w, {"inverse": -1})


def test_definitions_are_checked_against_the_registry():
    assert priors.check_definitions({"reward": "srlzoo", "episode": None}) == {"reward": "srlzoo"}
    with pytest.raises(ValueError, match=r"^priors\.definitions\.nope: unknown prior"):
        priors.check_definitions({"nope": "srlzoo"})
    with pytest.raises(ValueError, match=r"^priors\.definitions\.reward: unknown definition 'x'; known: srlzoo"):
        priors.check_definitions({"reward": "x"})
    with pytest.raises(ValueError, match=r"^priors\.definitions\.temporal: .* it has only ours"):
        priors.check_definitions({"temporal": "srlzoo"})
    with pytest.raises(ValueError, match="variant 'v' of a prior that is not registered"):
        priors.register_prior("not_registered", variant="v")(lambda x, head=None: x.s.sum())


# ---------------------------------------------------------------------------------------------- the reward prior
def test_reward_prior_is_one_minus_the_mean_abs_correlation_row():
    r = torch.tensor([1.0, 2.0, 3.0, 4.0])
    # D = 1, s = r: both |ρ| = var/(var + 1e-8) ≈ 1 -> ≈ 0
    assert reward_correlation(r[:, None], r).item() == pytest.approx(0.0, abs=1e-6)
    # D = 2, s_1 = -r (|ρ| counts), s_2 uncorrelated with r: 1 - (1 + 0 + 1)/3
    s2 = torch.tensor([1.0, -1.0, -1.0, 1.0])  # Σ (r - r̄)(s2 - s̄2) = -1.5 + 0.5 - 0.5 + 1.5 = 0
    assert reward_correlation(torch.stack([-r, s2], 1), r).item() == pytest.approx(1 / 3, abs=1e-6)
    # a constant reward over the batch: ρ = 0 everywhere (even with itself): 1, with a finite zero gradient
    s = torch.randn(4, 3, requires_grad=True)
    loss = reward_correlation(s, torch.ones(4))
    loss.backward()
    assert loss.item() == pytest.approx(1.0) and torch.isfinite(s.grad).all()
    assert reward_correlation(torch.zeros(1, 2), torch.ones(1)).item() == 0.0  # one transition: a finite 0


def test_correlation_matrix_is_numpys_corrcoef():
    x = torch.randn(4, 30, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    assert np.allclose(correlation_matrix(x, eps=0.0).numpy(), np.corrcoef(x.numpy()), atol=1e-6)


def test_reward_prior_entry_reads_the_rewards_at_t(synthetic_dir, tmp_path):
    entry = priors.PRIORS["reward_prior"]
    assert entry.needs == ("rewards",) and entry.head is None
    r = torch.tensor([1.0, 2.0])
    x = _step(reward=r, reward_next=-r)
    assert entry.loss(x, None).item() == pytest.approx(reward_correlation(x.s, r).item())
    cfg = compose_train([f"dataset.dir={synthetic_dir}"], tmp_path)
    assert cfg.priors.weights.reward_prior is None and check_config(cfg).weights["reward_prior"] == 0.0
    cfg = compose_train([f"dataset.dir={synthetic_dir}", "priors.weights.reward_prior=10"], tmp_path)
    assert check_config(cfg).weights["reward_prior"] == 10.0


# -------------------------------------------------------------------------------------------- weight penalties
def test_weight_penalties_by_hand():
    a, b = torch.tensor([1.0, -2.0]), torch.tensor([[3.0]])
    assert M.l1_penalty([a, b]).item() == pytest.approx(6.0)  # |1| + |-2| + |3|
    assert M.l2_penalty([a, b]).item() == pytest.approx((math.sqrt(5) + 3) / 2)  # the mean of the norms
    assert M.l1_penalty([]).item() == 0.0 and M.l2_penalty([]).item() == 0.0


def test_weight_penalty_gradient_is_added_before_the_optimizer_step():
    m = EncoderModule(state_dim=2, l1_reg=0.1, l2_reg=0.0)
    names = dict(m.named_parameters())
    penalised = {id(p) for p in m.penalised_parameters()}
    assert penalised and all(id(p) not in penalised for n, p in names.items() if n.endswith("bias"))
    for p in m.parameters():
        p.grad = torch.zeros_like(p)
    m.on_before_optimizer_step(None)
    for n, p in names.items():
        want = 0.1 * torch.sign(p.detach()) if id(p) in penalised else torch.zeros_like(p)
        assert torch.allclose(p.grad, want), n
    m = EncoderModule(state_dim=2, l2_reg=0.5)
    params = m.penalised_parameters()
    for p in m.parameters():
        p.grad = None
    m.on_before_optimizer_step(None)  # d/dp 0.5 (1/P) Σ ‖p‖ = 0.5 p / (P ‖p‖)
    p = params[0]
    assert torch.allclose(p.grad, 0.5 * p.detach() / (len(params) * p.detach().norm()), atol=1e-7)
    assert EncoderModule(state_dim=2).weight_penalty() is None


def test_weight_penalty_leaves_the_episode_discriminator_out():
    m = PriorsModule(weights={"temporal": 1.0, "episode": 1.0}, state_dim=2, l1_reg=1.0)
    disc = {id(p) for p in m.head("episode").parameters()}
    assert disc and not disc & {id(p) for p in m.penalised_parameters()}


# ------------------------------------------------------------------------------------------------ KNN-MSE
def test_knn_mse_srlzoo_by_hand_without_duplicates_is_ours():
    """1-D states 0, 1, 3, 6 -> nearest 1, 0, 1, 3; ground truth 0, 1, 5, 6: (1 + 1 + 16 + 1)/4."""
    x, g = np.array([0.0, 1.0, 3.0, 6.0]), np.array([0.0, 1.0, 5.0, 6.0])
    assert knn_mse_srlzoo(x, g, k=1, n_samples=10) == pytest.approx(19 / 4) == knn_mse(x, g, k=1)


def test_knn_mse_srlzoo_drops_the_first_returned_even_when_it_is_a_duplicate():
    """States 0, 0, 5 (frames 0 and 1 duplicated), ground truth 0, 2, 9, k = 1. Query 1's two nearest are frame 0 then
    itself (distance 0, by index): frame 0 is dropped and the query kept, its error 0; query 0 keeps frame 1 (4); query
    2 frame 0 (81): 85/3. Ours excludes each query by index: 4 + 4 + (81 or 49)."""
    x, g = np.array([0.0, 0.0, 5.0]), np.array([0.0, 2.0, 9.0])
    assert knn_mse_srlzoo(x, g, k=1, n_samples=3) == pytest.approx(85 / 3)
    assert knn_mse(x, g, k=1) in (pytest.approx(89 / 3), pytest.approx(57 / 3))


def test_knn_mse_srlzoo_queries_are_srl_zoos_random_sample():
    """srl-zoo: random.seed(1); random.sample(list(zip(paths, neighbours, distances, indices)), n): the same
    positions as a sample of range(N) (Python's sample depends on the length only)."""
    n = 50
    random.seed(1)
    rows = random.sample(list(zip([f"f{i}.jpg" for i in range(n)], range(n), range(n), range(n), strict=True)), 7)
    assert srlzoo_queries(n, 7).tolist() == [r[3] for r in rows]
    assert sorted(srlzoo_queries(5, 2000).tolist()) == [0, 1, 2, 3, 4]  # min(N, n_samples)
    # on a sample: the mean of the sampled queries' errors (1-D example above: errors 1, 1, 16, 1)
    x, g = np.array([0.0, 1.0, 3.0, 6.0]), np.array([0.0, 1.0, 5.0, 6.0])
    q = srlzoo_queries(4, 2)
    assert knn_mse_srlzoo(x, g, k=1, n_samples=2) == pytest.approx(np.mean([[1, 1, 16, 1][i] for i in q]))


def test_knn_mse_srlzoo_high_dimensional_states_and_all_metrics():
    rng = np.random.default_rng(0)
    x, g, ep = rng.normal(size=(60, 40)), rng.normal(size=(60, 2)), np.repeat(np.arange(3), 20)
    assert knn_mse_srlzoo(x, g, k=3, n_samples=100) == pytest.approx(knn_mse(x, g, k=3))  # the Gram path
    m = all_metrics(x[:, :3], g, ep, k=3, nieqa=False, knn_srlzoo=20)
    assert m["knn_mse_srlzoo_ratio"] == pytest.approx(m["knn_mse_srlzoo"] / m["knn_mse_srlzoo_floor"])
    assert "knn_mse_srlzoo" not in all_metrics(x[:, :3], g, ep, k=3, nieqa=False)


# ------------------------------------------------------------------------------------ DARLA's perceptual VAE loss
def test_perceptual_vae_loss_by_hand():
    z_real = torch.tensor([[0.0, 0.0], [1.0, 1.0]])
    z_recon = torch.tensor([[1.0, 0.0], [1.0, 3.0]])  # squared distances 1 and 4
    mu, logvar = torch.tensor([[1.0, 0.0], [0.0, 0.0]]), torch.zeros(2, 2)  # KL 0.5 and 0
    loss, per, kl = M.perceptual_vae_loss(z_real, z_recon, mu, logvar)
    assert (per.item(), kl.item(), loss.item()) == (2.5, 0.25, 2.75)
    loss, per, kl = M.perceptual_vae_loss(z_real, z_recon, mu, logvar, beta=2.0, perceptual_weight=1e-6,
                                          reduction="sum")  # srl-zoo's: F.mse_loss(reduction='sum') x 1e-6 + KL
    assert (per.item(), kl.item()) == (5.0, 0.5) and loss.item() == pytest.approx(5e-6 + 1.0)
    with pytest.raises(ValueError, match="reduction"):
        M.perceptual_vae_loss(z_real, z_recon, mu, logvar, reduction="max")


@pytest.mark.slow
def test_darla_trains_through_a_frozen_dae(synthetic_dir, tmp_path):
    """A tiny autoencoder, then a VAE whose reconstruction is measured in its encoding (method.perceptual_dae):
    the perceptual term logged, the DAE's weights unchanged, its weights not in the VAE's checkpoint, which loads."""
    from srl.methods.vae import PERCEPTUAL, VAEModule
    from srl.run.training import run

    common = [f"dataset.dir={synthetic_dir}", "state_dim=3", "batch_size=16", *FAST]
    dae_dir = tmp_path / "dae"
    assert run(compose_train(["method=autoencoder", "method.min_steps=0", *common], dae_dir))["status"] == "ok"
    ckpt = dae_dir / "checkpoints" / "last.ckpt"
    before = {k: v.clone() for k, v in torch.load(ckpt, map_location="cpu", weights_only=False)["state_dict"].items()
              if k.startswith("dae.encoder.")}
    vae_dir = tmp_path / "vae"
    cfg = compose_train(["method=vae", "method.min_steps=0", f"method.perceptual_dae={dae_dir}",
                         "method.perceptual_weight=0.5", *common], vae_dir)
    assert run(cfg)["status"] == "ok"
    rows = (vae_dir / "csv" / "metrics.csv").read_text()
    assert "train/perceptual" in rows and "train/reconstruction" not in rows
    saved = torch.load(vae_dir / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=False)
    assert not any(k.startswith(PERCEPTUAL) for k in saved["state_dict"])
    m = VAEModule.load_from_checkpoint(vae_dir / "checkpoints" / "last.ckpt", map_location="cpu")
    assert m.perceptual is None and m.hparams.perceptual_weight == 0.5
    from srl.methods.vae import perceptual_encoder

    frozen = perceptual_encoder(dae_dir, image_size=int(m.hparams.image_size)).state_dict()
    assert all(torch.equal(frozen[k[len("dae.encoder."):]], v) for k, v in before.items())
    resumed = VAEModule(**m.hparams)  # a resumed DARLA run: the builder's DAE stands in for the missing weights
    resumed.set_perceptual(perceptual_encoder(dae_ckpt := ckpt, image_size=int(m.hparams.image_size)))
    resumed.on_load_checkpoint(saved)
    resumed.load_state_dict(saved["state_dict"], strict=True)
    assert resumed.training is True and resumed.train().perceptual.training is False
    from srl.errors import CheckpointError

    with pytest.raises(CheckpointError, match="trained on"):
        perceptual_encoder(dae_ckpt, image_size=int(m.hparams.image_size) * 2)


def test_darla_refuses_what_is_not_a_dae_checkpoint(tmp_path):
    from srl.errors import CheckpointError
    from srl.methods.vae import perceptual_encoder

    cfg = compose_train(["method=vae", f"method.perceptual_dae={tmp_path / 'nope'}"], tmp_path)
    with pytest.raises(CheckpointError) as e:
        check_config(cfg)
    assert user_error_message(e.value).startswith("method.perceptual_dae:") and "\n" not in user_error_message(e.value)
    other = tmp_path / "other.ckpt"  # a checkpoint whose weights are not an autoencoder's
    torch.save({"state_dict": {"encoder.head.weight": torch.zeros(3, 4)}, "hyper_parameters": {"state_dim": 3}}, other)
    with pytest.raises(CheckpointError, match="not a method=autoencoder checkpoint"):
        perceptual_encoder(other, image_size=64)


# ------------------------------------------------------------------------------ the denoising autoencoder's masks
def test_occlusion_boxes_side_has_srl_zoos_mean_by_hand():
    """L = 4, p = 0.5: c1 uniform in {0..3}, c2 uniform in [max(0, c1 - 2), min(c1 + 2, 4)); the side |c2 - c1| has
    mean (1/4)(1/2 + 2/3 + 1 + 1) = 19/24 (c1 = 0: c2 in {0, 1}; 1: {0, 1, 2}; 2: {0..3}; 3: {1, 2, 3})."""
    from srl.priors.decoder import occlusion_boxes

    g = torch.Generator().manual_seed(0)
    b = occlusion_boxes(200_000, 4, 4, 0.5, generator=g)
    rows, cols = (b[:, 1] - b[:, 0]).double(), (b[:, 3] - b[:, 2]).double()
    assert abs(rows.mean().item() - 19 / 24) < 0.01 and abs(cols.mean().item() - 19 / 24) < 0.01
    assert bool((b[:, 0] <= b[:, 1]).all()) and bool((b[:, 2] <= b[:, 3]).all())
    assert b.min() >= 0 and b[:, 1].max() <= 3 and b[:, 3].max() <= 3  # c2 < L: row L-1 is never inside a box
    big = occlusion_boxes(5000, 64, 48, 0.25, generator=g)  # |c2 - c1| < L p (the range's open end)
    assert (big[:, 1] - big[:, 0]).max() <= 16 and (big[:, 3] - big[:, 2]).max() <= 12
    empty = occlusion_boxes(100, 8, 8, 0.0, generator=g)
    assert bool((empty[:, 0] == empty[:, 1]).all()) and bool((empty[:, 2] == empty[:, 3]).all())
    with pytest.raises(ValueError, match="occlusion_percentage"):
        occlusion_boxes(1, 4, 4, 1.5)


def test_occlude_zeroes_each_images_box_in_every_channel():
    from srl.priors.decoder import occlude

    x = torch.ones(2, 3, 4, 5)
    y = occlude(x, torch.tensor([[1, 3, 0, 2], [0, 0, 1, 4]]))
    assert torch.equal(x, torch.ones(2, 3, 4, 5))  # a copy
    want = torch.ones(2, 3, 4, 5)
    want[0, :, 1:3, 0:2] = 0  # rows 1-2, columns 0-1; the second box is empty
    assert torch.equal(y, want) and int((y == 0).sum()) == 12


def test_dae_with_occlusion_corrupts_only_in_training(tmp_path):
    from srl.backbones.cnn import CNNEncoder
    from srl.methods.autoencoder import AutoencoderModule, _options
    from srl.priors.decoder import ConvDecoder, DenoisingAutoencoder

    enc = CNNEncoder(state_dim=3, channels=(8, 8, 8, 8, 8), hidden=16)
    dae = DenoisingAutoencoder(enc, ConvDecoder(state_dim=3, image_size=32, channels=(8, 8, 8, 8, 8)),
                               noise_std=0.5, corruption="occlusion", occlusion_percentage=0.5)
    x = torch.full((64, 3, 32, 32), 0.25)
    seen = []
    enc.register_forward_pre_hook(lambda mod, args: seen.append(args[0].detach().clone()))
    dae.eval()(x)
    assert torch.equal(seen[-1], x)
    dae.train()(x)
    changed = seen[-1] != x
    assert bool((seen[-1][changed] == 0).all())  # only zeros, no Gaussian noise
    assert changed.any() and bool((changed.all(dim=1) == changed.any(dim=1)).all())  # the box spans the channels
    with pytest.raises(ValueError, match="corruption"):
        DenoisingAutoencoder(enc, dae.decoder, corruption="blur")
    cfg = compose_train(["method=autoencoder", "method.corruption=occlusion"], tmp_path)
    check_config(cfg)
    assert _options(cfg) == {"corruption": "occlusion", "occlusion_percentage": 0.5}
    assert _options(compose_train(["method=autoencoder"], tmp_path)) == {"corruption": "gaussian",
                                                                        "occlusion_percentage": 0.5}
    m = AutoencoderModule(state_dim=3, image_size=32, **_options(cfg))
    assert m.dae.corruption == "occlusion" and m.hparams.occlusion_percentage == 0.5


# ------------------------------------------------------------------------------------- the preset and the columns
def test_compat_preset_sets_srl_zoos_switches(tmp_path):
    cfg = compose_train(["compat=srlzoo"], tmp_path)
    s = check_config(cfg)
    assert dict(s.definitions) == {"episode": "srlzoo", "reward": "srlzoo", "reconstruction": "srlzoo"}
    assert {k: v for k, v in s.weights.items() if v} == {"temporal": 1.0, "proportionality": 1.0,
                                                          "repeatability": 1.0, "causality": 1.0,
                                                          "reference_point": 1.0}
    assert cfg.knn_srlzoo == 2000 and "reconstruction_weight" not in cfg.method
    vae = compose_train(["compat=srlzoo", "method=vae"], tmp_path)
    assert (vae.method.reconstruction_weight, vae.method.reduction) == (0.5e-6, "sum")
    assert vae.method.perceptual_weight == 1e-6 and vae.method.perceptual_dae is None  # DARLA's weight, off
    plain = compose_train(["method=vae"], tmp_path)
    assert plain.method.reconstruction_weight is None and plain.method.reduction is None
    from srl.methods.vae import VAEModule, _options

    assert _options(plain) == {"reconstruction_weight": 1.0, "reduction": "mean"}  # ours
    assert plain.method.perceptual_dae is None and plain.method.perceptual_weight is None
    module = VAEModule(state_dim=2, **_options(vae))  # what the VAE's builder hands it
    assert (module.hparams.reconstruction_weight, module.hparams.reduction) == (0.5e-6, "sum")
    for key in ("definitions", "weights_when_on"):
        assert compose_train([], tmp_path).priors[key] is None
    assert all(compose_train([], tmp_path)[k] is None for k in ("l1_reg", "l2_reg", "knn_srlzoo"))


@pytest.mark.parametrize("col", ANCHORS)
def test_srlzoo_columns_are_the_anchor_columns_with_the_preset(col, tmp_path):
    base = compose_train([f"experiment=cols/{col}"], tmp_path)
    zoo = compose_train([f"experiment=cols/{col}_srlzoo"], tmp_path)
    assert zoo.column == f"{col}_srlzoo" and zoo.method.name == base.method.name and zoo.knn_srlzoo == 2000
    assert zoo.backbone.freeze == base.backbone.freeze
    if base.method.name == "vae":
        assert zoo.method.reduction == "sum" and base.method.reduction is None
        return
    on = {k for k, v in base.priors.weights.items() if v}
    s = check_config(zoo)
    assert {k for k, v in s.weights.items() if v} == on  # the same losses, srl-zoo's weights
    want = {"inverse": 2.0, "forward": 1.0, "reward": 1.0, "reconstruction": 1.0, "temporal": 1.0,
            "proportionality": 1.0, "repeatability": 1.0, "causality": 1.0, "reference_point": 1.0}
    assert {k: s.weights[k] for k in on} == {k: want[k] for k in on}
    assert s.split == (dict(base.priors.split) if base.priors.split else None)


@pytest.mark.parametrize("overrides, key", [
    (["l1_reg=-1"], "l1_reg"), (["l2_reg=x"], "l2_reg"), (["knn_srlzoo=0"], "knn_srlzoo"),
    (["method=vae", "method.reduction=max"], "method.reduction"),
    (["method=vae", "method.reconstruction_weight=-1"], "method.reconstruction_weight"),
    (["priors.definitions={reward: nope}"], "priors.definitions.reward"),
    (["priors.weights_when_on={nope: 1}"], "priors.weights_when_on.nope"),
    (["priors.definitions=3"], "priors.definitions"),
    (["method=autoencoder", "method.corruption=blur"], "method.corruption"),
    (["method=autoencoder", "method.corruption=occlusion", "method.occlusion_percentage=1.5"],
     "method.occlusion_percentage"),
])
def test_bad_switches_are_one_line_naming_the_key(overrides, key, tmp_path):
    cfg = compose_train(overrides, tmp_path)
    with pytest.raises(ConfigError) as e:
        check_config(cfg)
    message = user_error_message(e.value)
    assert message.startswith(f"{key}:") and "\n" not in message


def test_preset_trains_a_real_tiny_job(synthetic_dir, tmp_path):
    """split_ae_inverse_reward_srlzoo (reconstruction of frame t + t+1, two reward classes, inverse 2) with the
    episode prior's srl-zoo definition and both weight penalties, on the synthetic data: finite losses, the
    weight penalty logged, srl-zoo's KNN-MSE in metrics.json; the checkpoint loads with the variants' heads."""
    from srl.run.training import run

    metrics = run(compose_train(["experiment=cols/split_ae_inverse_reward_srlzoo", f"dataset.dir={synthetic_dir}",
                                 "state_dim=3", "priors.weights.episode=1", "l1_reg=1e-6", "l2_reg=1e-4",
                                 "knn_srlzoo=50", "batch_size=16", *FAST], tmp_path))
    assert metrics["status"] == "ok"
    v = metrics["val"]
    assert np.isfinite(v["knn_mse_srlzoo"]) and v["knn_mse_srlzoo_floor"] > 0
    rows = (tmp_path / "csv" / "metrics.csv").read_text()
    for key in ("train/weight_penalty", "train/episode", "train/reward_acc", "pairs/episode_uniform"):
        assert key in rows, key
    m = PriorsModule.load_from_checkpoint(tmp_path / "checkpoints" / "last.ckpt", map_location="cpu")
    assert m.settings.definitions["reward"] == "srlzoo" and m.head("reward").net[-1].out_features == 2
    assert m.weights["inverse"] == 2.0 and m.hparams.l2_reg == pytest.approx(1e-4)
    assert json.loads((tmp_path / "metrics.json").read_text())["val"]["knn_mse_srlzoo"] == v["knn_mse_srlzoo"]


def test_srl_evaluate_reports_srlzoo_knn_beside_ours(synthetic_dir, tmp_path, capsys):
    from omegaconf import OmegaConf

    from srl.run.cli import evaluate_main
    from srl.run.training import run

    overrides = [f"dataset.dir={synthetic_dir}", "state_dim=2", "method=ground_truth", *FAST]  # no training
    run(compose_train(overrides, tmp_path))
    (tmp_path / ".hydra").mkdir()
    OmegaConf.save(compose_train(overrides, tmp_path), tmp_path / ".hydra" / "config.yaml")
    assert "knn_mse_srlzoo" not in json.loads((tmp_path / "metrics.json").read_text())["val"]
    assert evaluate_main([str(tmp_path), "--no-nieqa", "--no-viewer", "--srlzoo-knn", "30"]) == 0
    v = json.loads((tmp_path / "metrics.json").read_text())["val"]
    assert {"knn_mse", "knn_mse_srlzoo", "knn_mse_srlzoo_floor", "knn_mse_srlzoo_ratio"} <= set(v)
    assert v["knn_mse_srlzoo"] == v["knn_mse_srlzoo_floor"] and v["knn_mse_srlzoo_ratio"] == 1.0  # the floor row
    assert "srl-zoo's KNN-MSE" in capsys.readouterr().out
