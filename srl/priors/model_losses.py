"""The model-based SRL losses of srl-zoo / the S-RL Toolbox (Raffin et al. 2018), as pure functions of tensors,
and the small learnt heads that make their predictions. Plain PyTorch: no Lightning or Hydra.

Notation as in :mod:`srl.priors.robotic`: ``s`` = s_t and ``s1`` = s_{t+1} [B, D] learned states, Δs = s_{t+1} − s_t.

- inverse model: predict a_t from (s_t, s_{t+1}); :func:`action_cross_entropy` over the action ids for a discrete
  action set (datasets 1–2), :func:`action_mse` on the action vector for continuous actions (datasets 3–4);
- forward model: predict Δs_t from (s_t, a_t); :func:`forward_mse`;
- reward model: classify r_{t+1} among the dataset's distinct reward values from (s_t, s_{t+1});
  :func:`reward_classes` (value -> class index), :func:`reward_cross_entropy`;
- reconstruction (autoencoder): :func:`reconstruction_mse` of a decoded image against the normalised input;
- VAE / β-VAE: :func:`gaussian_kl` (KL of a diagonal Gaussian to N(0, I)) and :func:`vae_loss`
  (reconstruction + β·KL; srl-zoo's sums and reconstruction weight as options);
- srl-zoo's definitions (``priors.definitions.<name>: srlzoo``): the reward model's two classes of the reward at t
  (:func:`srlzoo_reward_classes`), the reconstruction of both frames of each transition
  (:func:`reconstruction_pair_mse`);
- weight penalties (``l1_reg``, ``l2_reg``; srl-zoo's ``l1Loss``, ``l2Loss``): :func:`l1_penalty`,
  :func:`l2_penalty`, functions of parameters, applied by the encoder's optimiser step, not priors.

Every loss is a mean; with nothing to average (an empty batch) it is a zero still attached to the graph, as the
priors are. The registry entries at the end put these losses beside the priors (``priors.weights.inverse``,
``forward``, ``reward``, ``reconstruction``).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from srl.priors.decoder import ConvDecoder
from srl.priors.registry import HeadContext, StepStates, register_prior, zero_loss

__all__ = [
    "ForwardModel",
    "InverseModel",
    "RewardModel",
    "action_cross_entropy",
    "action_mse",
    "forward_mse",
    "gaussian_kl",
    "l1_penalty",
    "l2_penalty",
    "one_hot_actions",
    "perceptual_vae_loss",
    "reconstruction_mse",
    "reconstruction_pair_mse",
    "reward_classes",
    "reward_cross_entropy",
    "srlzoo_reward_classes",
    "vae_loss",
    "zero_loss",
]

#: ``method.reduction`` of the VAE: ``mean`` over the batch's frames (ours), ``sum`` over them (srl-zoo's)
REDUCTIONS = ("mean", "sum")
#: srl-zoo's reward classes: its rewards with −1 mapped to 0, as class indices of a two-output head
SRLZOO_REWARDS = (-1.0, 0.0, 1.0)


# ----------------------------------------------------------------------------------------------
# losses
# ----------------------------------------------------------------------------------------------
def action_cross_entropy(logits: Tensor, action_id: Tensor) -> Tensor:
    """Inverse model, discrete actions: −E[log softmax(logits)[a_t]]. logits [B, K]; action_id [B] in 0..K−1.
    log K for an uninformed head (zero logits)."""
    if logits.shape[0] == 0:
        return zero_loss(logits)
    return F.cross_entropy(logits.float(), action_id.long())


def action_mse(pred: Tensor, action: Tensor) -> Tensor:
    """Inverse model, continuous actions: E‖â_t − a_t‖² / A (the mean over the B × A components)."""
    if pred.shape[0] == 0:
        return zero_loss(pred)
    return F.mse_loss(pred.float(), action.float())


def forward_mse(ds_pred: Tensor, ds: Tensor) -> Tensor:
    """Forward model: the mean over the B × D components of (Δŝ_t − Δs_t)². Both sides carry gradients (srl-zoo's
    choice): alone it is minimised by a constant state, which is why it is combined with an inverse model."""
    if ds.shape[0] == 0:
        return zero_loss(ds_pred, ds)
    return F.mse_loss(ds_pred.float(), ds.float())


def reward_classes(reward: Tensor, values: Tensor) -> Tensor:
    """Class index of each reward among the sorted distinct ``values`` (the nearest value: float rewards read
    back from a file match exactly)."""
    return (reward.float()[:, None] - values.float()[None, :]).abs().argmin(-1)


def reward_cross_entropy(logits: Tensor, reward_class: Tensor) -> Tensor:
    """Reward model: −E[log softmax(logits)[c(r_{t+1})]]. logits [B, C]; reward_class [B]. A head predicting the
    empirical class distribution p of the batch gives its entropy H(p)."""
    if logits.shape[0] == 0:
        return zero_loss(logits)
    return F.cross_entropy(logits.float(), reward_class.long())


def reconstruction_mse(recon: Tensor, x: Tensor) -> Tensor:
    """Autoencoder: the mean over pixels and channels of (x̂ − x)², x the normalised input image (as
    ``method=autoencoder``)."""
    if x.shape[0] == 0:
        return zero_loss(recon, x)
    return F.mse_loss(recon.float(), x.float())


def srlzoo_reward_classes(reward: Tensor) -> Tensor:
    """srl-zoo's reward-model target (``SRL4robotics.learn``, araffin/srl-zoo ``models/learner.py``): the reward with
    −1 mapped to 0, as a class index of a two-output head: −1 -> 0, 0 -> 0, 1 -> 1. Rewards outside
    :data:`SRLZOO_REWARDS` have no class there (the mobile robot's 10)."""
    r = reward.float()
    return torch.where(r == -1.0, torch.zeros_like(r), r).long()


def reconstruction_pair_mse(recon: Tensor, x: Tensor, counts: Tensor, n_transitions: int, n_frames: int) -> Tensor:
    """srl-zoo's reconstruction (``autoEncoderLoss``: ``reconstructionLoss(obs, ·) + reconstructionLoss(next_obs, ·)``,
    araffin/srl-zoo ``losses/losses.py``) from a step's distinct frames: with e_f the mean of (x̂ − x)² over frame f's
    pixels and c_f the number of times f is a transition's frame t or t+1 (``counts``),

        L = Σ_f c_f e_f / B,   B = ``n_transitions``,

    which is mse(obs) + mse(next_obs) exactly. ``recon``, ``x`` and ``counts`` are the K decoded frames of the
    step's ``n_frames`` (K < ``n_frames``: a random subset, ``priors.reconstruction_frames``); the sum is then
    scaled by ``n_frames`` / K, an unbiased estimate of the same value."""
    if x.shape[0] == 0 or n_transitions == 0:
        return zero_loss(recon, x)
    e = ((recon.float() - x.float()) ** 2).flatten(1).mean(-1)
    return (counts.to(e.dtype) * e).sum() * (float(n_frames) / x.shape[0]) / float(n_transitions)


def gaussian_kl(mu: Tensor, logvar: Tensor) -> Tensor:
    """KL(N(μ, diag σ²) ‖ N(0, I)) = ½ Σ_d (μ_d² + σ_d² − log σ_d² − 1), summed over the D dimensions and averaged
    over the batch (Kingma & Welling 2014, appendix B). 0 at μ = 0, log σ² = 0."""
    if mu.shape[0] == 0:
        return zero_loss(mu, logvar)
    mu, logvar = mu.float(), logvar.float()
    return 0.5 * (mu * mu + logvar.exp() - logvar - 1.0).sum(-1).mean()


def vae_loss(recon: Tensor, x: Tensor, mu: Tensor, logvar: Tensor, beta: float = 1.0,
             reconstruction_weight: float = 1.0, reduction: str = "mean") -> tuple[Tensor, Tensor, Tensor]:
    """(β-)VAE loss: w · the squared reconstruction error summed over the image (a Gaussian likelihood, as
    srl-zoo's ``generationLoss``) + β · :func:`gaussian_kl`, both averaged over the batch (``reduction="mean"``,
    ours) or summed over it (``"sum"``: srl-zoo's ``generationLoss`` and ``kullbackLeiblerLoss``, which sum over
    the batch and both frames of its transitions); w = ``reconstruction_weight`` (ours 1, srl-zoo's 0.5e-6). Returns
    (loss, reconstruction term, KL term), the terms unweighted. β = 1: the VAE; β > 1: the β-VAE (Higgins et al.
    2017)."""
    if reduction not in REDUCTIONS:
        raise ValueError(f"reduction: expected {' or '.join(REDUCTIONS)}, got {reduction!r}")
    if x.shape[0] == 0:
        z = zero_loss(recon, x, mu, logvar)
        return z, z, z
    rec = ((recon.float() - x.float()) ** 2).flatten(1).sum(-1).mean()
    kl = gaussian_kl(mu, logvar)
    if reduction == "sum":
        rec, kl = rec * x.shape[0], kl * x.shape[0]
    return float(reconstruction_weight) * rec + float(beta) * kl, rec, kl


def perceptual_vae_loss(z_real: Tensor, z_recon: Tensor, mu: Tensor, logvar: Tensor, beta: float = 1.0,
                        perceptual_weight: float = 1.0, reduction: str = "mean") -> tuple[Tensor, Tensor, Tensor]:
    """DARLA's VAE loss (Higgins et al. 2017; srl-zoo's ``perceptualSimilarityLoss`` in place of its
    ``generationLoss``): w · the squared distance between a frozen denoising autoencoder's encodings of the frame
    (``z_real``) and of the VAE's reconstruction (``z_recon``), summed over the encoding + β · :func:`gaussian_kl`;
    both averaged over the batch (``reduction="mean"``) or summed over it (``"sum"``, srl-zoo's ``reduction='sum'``).
    Returns (loss, perceptual term, KL term), the terms unweighted: :func:`vae_loss` with the encodings in place of
    the images (its squared error is summed over every dimension after the batch's)."""
    return vae_loss(z_recon, z_real, mu, logvar, beta=beta, reconstruction_weight=perceptual_weight,
                    reduction=reduction)


def l1_penalty(params) -> Tensor:
    """srl-zoo's L1 regularisation (``l1Loss``, araffin/srl-zoo ``losses/losses.py``): Σ_p Σ_i |p_i| over the
    parameter tensors ``params`` (srl-zoo's: every trainable one but the biases)."""
    params = list(params)
    return sum(p.abs().sum() for p in params) if params else torch.zeros(())


def l2_penalty(params) -> Tensor:
    """srl-zoo's L2 regularisation (``l2Loss``): the mean over the P parameter tensors of their (unsquared)
    Euclidean norms, (1/P) Σ_p ‖p‖₂; not weight decay's ½ Σ_p ‖p‖₂²."""
    params = list(params)
    return sum(torch.linalg.vector_norm(p.flatten()) for p in params) / len(params) if params else torch.zeros(())


# ----------------------------------------------------------------------------------------------
# heads
# ----------------------------------------------------------------------------------------------
def one_hot_actions(action: Tensor, action_id: Tensor, n_actions: int) -> Tensor:
    """What the forward model reads of a_t: the one-hot action id for a discrete set (``n_actions`` > 0), else the
    action vector."""
    if n_actions > 0:
        return F.one_hot(action_id.long().clamp(min=0), n_actions).float()
    return action.float()


class InverseModel(nn.Module):
    """(s_t, s_{t+1}) -> action logits [B, K] for a discrete set of K = ``n_actions`` actions, else the action
    vector [B, ``action_dim``]: one linear layer, as srl-zoo's, so that the state itself has to carry the action's
    effect. ``discrete`` says which."""

    def __init__(self, state_dim: int, n_actions: int, action_dim: int):
        super().__init__()
        self.discrete = int(n_actions) > 0
        self.net = nn.Linear(2 * int(state_dim), int(n_actions) if self.discrete else int(action_dim))

    def forward(self, s: Tensor, s1: Tensor) -> Tensor:
        return self.net(torch.cat([s, s1], -1))

    def loss(self, pred: Tensor, action: Tensor, action_id: Tensor) -> Tensor:
        return action_cross_entropy(pred, action_id) if self.discrete else action_mse(pred, action)


class ForwardModel(nn.Module):
    """(s_t, a_t) -> Δŝ_t: one linear layer on the state and the action (:func:`one_hot_actions`)."""

    def __init__(self, state_dim: int, n_actions: int, action_dim: int):
        super().__init__()
        self.n_actions = int(n_actions)
        self.net = nn.Linear(int(state_dim) + (self.n_actions or int(action_dim)), int(state_dim))

    def forward(self, s: Tensor, action: Tensor, action_id: Tensor) -> Tensor:
        return self.net(torch.cat([s, one_hot_actions(action, action_id, self.n_actions).to(s.dtype)], -1))


class RewardModel(nn.Module):
    """(s_t, s_{t+1}) -> logits of the class of r_{t+1} among the sorted distinct ``reward_values``: a small MLP
    (the reward is not linear in the state: the button is a region)."""

    def __init__(self, state_dim: int, reward_values, hidden: tuple[int, int] = (32, 16)):
        super().__init__()
        values = torch.as_tensor(sorted(float(v) for v in reward_values), dtype=torch.float32)
        self.register_buffer("values", values, persistent=False)
        self.net = nn.Sequential(nn.Linear(2 * int(state_dim), hidden[0]), nn.ReLU(),
                                 nn.Linear(hidden[0], hidden[1]), nn.ReLU(), nn.Linear(hidden[1], len(values)))

    def forward(self, s: Tensor, s1: Tensor) -> Tensor:
        return self.net(torch.cat([s, s1], -1))

    def classes(self, reward: Tensor) -> Tensor:
        return reward_classes(reward, self.values)


# ----------------------------------------------------------------------------------------------
# the registry entries: srl-zoo's model losses beside the priors
# ----------------------------------------------------------------------------------------------
@register_prior("inverse", head=lambda ctx: InverseModel(ctx.state_dim, ctx.n_actions, ctx.action_dim),
                needs=("actions",))
def _inverse(x: StepStates, head: InverseModel) -> tuple[Tensor, dict[str, Tensor]]:
    """Inverse model: a_t from (s_t, s_{t+1}); cross-entropy over the action ids, or MSE on continuous actions."""
    pred = head(x.s, x.s1)
    logs = {"inverse_acc": (pred.argmax(-1) == x.action_id).float().mean()} if head.discrete and len(pred) else {}
    return head.loss(pred, x.action, x.action_id), logs


@register_prior("forward", head=lambda ctx: ForwardModel(ctx.state_dim, ctx.n_actions, ctx.action_dim),
                needs=("actions",))
def _forward(x: StepStates, head: ForwardModel) -> Tensor:
    """Forward model: Δs_t from (s_t, a_t), MSE."""
    return forward_mse(head(x.s, x.action, x.action_id), x.ds)


@register_prior("reward", head=lambda ctx: RewardModel(ctx.state_dim, ctx.reward_values), needs=("rewards",))
def _reward(x: StepStates, head: RewardModel) -> tuple[Tensor, dict[str, Tensor]]:
    """Reward model: the class of r_{t+1} from (s_t, s_{t+1}), cross-entropy."""
    logits, target = head(x.s, x.s1), head.classes(x.reward_next)
    logs = {"reward_acc": (logits.argmax(-1) == target).float().mean()} if len(logits) else {}
    return reward_cross_entropy(logits, target), logs


def _srlzoo_rewards(ctx: HeadContext) -> str | None:
    extra = sorted(set(ctx.reward_values) - set(SRLZOO_REWARDS))
    if extra:
        return (f"srl-zoo's reward model has two classes (-1 and 0 -> 0, 1 -> 1); this dataset's rewards "
                f"{list(ctx.reward_values)} include {extra}")
    return None


@register_prior("reward", variant="srlzoo", head=lambda ctx: RewardModel(ctx.state_dim, (0.0, 1.0)),
                needs=("rewards",), check=_srlzoo_rewards)
def _reward_srlzoo(x: StepStates, head: RewardModel) -> tuple[Tensor, dict[str, Tensor]]:
    """srl-zoo's reward model: the class of the reward at t (−1 -> 0: two classes) from (s_t, s_{t+1})."""
    logits, target = head(x.s, x.s1), srlzoo_reward_classes(x.reward)
    logs = {"reward_acc": (logits.argmax(-1) == target).float().mean()} if len(logits) else {}
    return reward_cross_entropy(logits, target), logs


@register_prior("reconstruction", head=lambda ctx: ConvDecoder(ctx.state_dim, ctx.image_size), needs=("frames",))
def _reconstruction(x: StepStates, head: ConvDecoder) -> Tensor:
    """Autoencoder: each distinct frame of the step decoded from its state (5 transposed convolutions, as
    ``method=autoencoder``'s decoder, no input noise), MSE to the normalised frame; with
    ``priors.reconstruction_frames`` a random subset of them (``frame_rows``)."""
    return reconstruction_mse(head(x.s_all if x.frame_rows is None else x.s_all[x.frame_rows]), x.frames)


@register_prior("reconstruction", variant="srlzoo", head=lambda ctx: ConvDecoder(ctx.state_dim, ctx.image_size),
                needs=("frames",))
def _reconstruction_srlzoo(x: StepStates, head: ConvDecoder) -> Tensor:
    """srl-zoo's autoencoder loss: the reconstruction MSE of every transition's frame t plus that of its frame t+1
    (:func:`reconstruction_pair_mse`, from the step's distinct frames)."""
    counts = torch.bincount(torch.cat([x.idx_t, x.idx_t1]), minlength=len(x.s_all))
    if x.frame_rows is not None:
        counts = counts[x.frame_rows]
    rows = x.s_all if x.frame_rows is None else x.s_all[x.frame_rows]
    return reconstruction_pair_mse(head(rows), x.frames, counts, len(x.idx_t), len(x.s_all))
