"""Robotic priors as pure loss functions (paper §III-A, Jonschkowski & Brock 2014 + reference point).

Notation: ``s`` is the learned state at time t (shape [B, D]), ``ds`` = Δs_t = s_{t+1} − s_t
(shape [B, D]), ``pairs`` is a LongTensor [P, 2] of batch indices (i, j), and
sim(a, b) = exp(−‖a − b‖²).  Pair selection (same action, reward change, reference point) is done by
:mod:`srl.pairs`; these functions only evaluate the formulas.

Every loss is a mean over transitions or pairs.  When there is nothing to average (no pairs, empty
batch) it returns a zero that is still attached to the autograd graph (``x.sum() * 0``) instead of
NaN, so ``loss.backward()`` always works and yields finite gradients.

The registry :data:`PRIORS` (name -> :class:`Prior`: its loss on one step's states, the pair sets it reads, the
learnt part it needs, if any) is what ``priors.weights.<name>`` refers to: the LightningModule
(:mod:`srl.methods.priors`) evaluates every registered prior with a weight > 0 and the config checks
(:func:`check_weights`) read the names from it. A new prior is a function here with ``@register_prior``
(docs/extending.md). The episode prior's discriminator and gradient-reversal layer are here too: plain PyTorch,
no Lightning or Hydra.

The registry also holds srl-zoo's model-based losses (:mod:`srl.model_losses`: ``inverse``, ``forward``,
``reward``, ``reconstruction``), so that any weighted combination of priors and model losses is
``priors.weights.*``; a learnt head is built from a :class:`HeadContext` (the state size it reads, the dataset's
actions and rewards, the image size). ``priors.split`` (:func:`check_split`) gives named losses their own slice of
the state.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace

import torch
from torch import Tensor, nn

from srl import model_losses as M
from srl.autoencoder import ConvDecoder

__all__ = [
    "PRIORS",
    "EpisodeDiscriminator",
    "HeadContext",
    "Prior",
    "StepStates",
    "causality",
    "check_context",
    "check_split",
    "check_weights",
    "episode_discrimination",
    "proportionality",
    "reference_point",
    "register_prior",
    "repeatability",
    "reverse_gradient",
    "safe_norm",
    "temporal",
]




def safe_norm(x: Tensor, dim: int = -1) -> Tensor:
    """Euclidean norm ‖x‖ along ``dim`` with a finite gradient at x = 0.

    Uses the "double where" trick: the value is exactly ‖x‖ (no eps bias), and where ‖x‖² = 0 the
    square root is evaluated on a dummy 1 whose gradient is masked out, so the gradient there is 0
    (a valid subgradient) instead of the NaN produced by ``torch.linalg.norm`` / ``sqrt`` at 0.
    """
    sq = (x * x).sum(dim)
    nonzero = sq > 0
    root = torch.sqrt(torch.where(nonzero, sq, torch.ones_like(sq)))
    return torch.where(nonzero, root, torch.zeros_like(sq))


def temporal(ds: Tensor) -> Tensor:
    """Temporal coherence: L_temp = E_t[‖Δs_t‖²].

    ds: [B, D] state changes Δs_t.  Returns the mean over the B transitions of the squared norm.
    """
    if ds.shape[0] == 0:
        return M.zero_loss(ds)
    return (ds * ds).sum(-1).mean()


def proportionality(ds: Tensor, pairs: Tensor) -> Tensor:
    """Proportionality: L_prop = E[(‖Δs_j‖ − ‖Δs_i‖)² | a_i = a_j].

    ds: [B, D]; pairs: [P, 2] same-action pairs (i, j).  The norms are unsquared, computed with
    :func:`safe_norm` so that Δs = 0 gives a finite gradient.
    """
    if pairs.shape[0] == 0:
        return M.zero_loss(ds)
    norms = safe_norm(ds)
    diff = norms[pairs[:, 1]] - norms[pairs[:, 0]]
    return (diff * diff).mean()


def repeatability(s: Tensor, ds: Tensor, pairs: Tensor) -> Tensor:
    """Repeatability: L_rep = E[sim(s_j, s_i) · ‖Δs_j − Δs_i‖² | a_i = a_j].

    s: [B, D] states at t; ds: [B, D] Δs; pairs: [P, 2] same-action pairs (i, j).
    """
    if pairs.shape[0] == 0:
        return M.zero_loss(s, ds)
    i, j = pairs[:, 0], pairs[:, 1]
    sim = torch.exp(-((s[j] - s[i]) ** 2).sum(-1))
    return (sim * ((ds[j] - ds[i]) ** 2).sum(-1)).mean()


def causality(s: Tensor, pairs: Tensor) -> Tensor:
    """Causality: L_caus = E[sim(s_j, s_i) | a_i = a_j, r_{i+1} ≠ r_{j+1}].

    s: [B, D] states at t; pairs: [P, 2] same-action pairs whose rewards at t+1 differ
    (see :func:`srl.pairs.causality_mask`).  1 when the two states coincide, → 0 when far apart.
    """
    if pairs.shape[0] == 0:
        return M.zero_loss(s)
    i, j = pairs[:, 0], pairs[:, 1]
    return torch.exp(-((s[j] - s[i]) ** 2).sum(-1)).mean()


def reference_point(s: Tensor, pairs: Tensor) -> Tensor:
    """Reference point: L_ref = E[‖s_i − s_j‖² | ground-truth states of i and j both at s_ref].

    s: [B, D] learned states; pairs: [P, 2] pairs of frames both at the reference point
    (see :func:`srl.pairs.reference_mask`).
    """
    if pairs.shape[0] == 0:
        return M.zero_loss(s)
    i, j = pairs[:, 0], pairs[:, 1]
    return ((s[i] - s[j]) ** 2).sum(-1).mean()


def episode_discrimination(logits: Tensor, same: Tensor) -> Tensor:
    """Episode prior (srl-zoo's answer to per-sequence clustering, after Ganin & Lempitsky 2015): the
    binary cross-entropy of a discriminator that tells whether two states come from the same sequence,

        L_ep = −E[ y log σ(z) + (1 − y) log(1 − σ(z)) ],   z = D(s_i, s_j),  y = 1[episode_i = episode_j].

    logits: [P] discriminator outputs z; same: [P] 0/1 (or bool) labels y.  The discriminator minimises it;
    the encoder, through a gradient-reversal layer (:func:`reverse_gradient`), maximises it, so that states stop
    carrying the sequence's identity.  log 2 for an uninformed discriminator (z = 0).
    """
    if logits.shape[0] == 0:
        return M.zero_loss(logits)
    return torch.nn.functional.binary_cross_entropy_with_logits(logits, same.to(logits.dtype))


# ----------------------------------------------------------------------------------------------
# the episode prior's learnt part
# ----------------------------------------------------------------------------------------------
class _ReverseGradient(torch.autograd.Function):
    """Identity forward; the gradient multiplied by −scale backward (Ganin & Lempitsky 2015)."""

    @staticmethod
    def forward(ctx, x, scale):
        ctx.scale = float(scale)
        return x.view_as(x)

    @staticmethod
    def backward(ctx, grad):
        return -ctx.scale * grad, None


def reverse_gradient(x: Tensor, scale: float = 1.0) -> Tensor:
    """Identity in the forward pass; multiplies the gradient by −``scale`` in the backward pass."""
    return _ReverseGradient.apply(x, scale)


class EpisodeDiscriminator(nn.Module):
    """Logit that two states (s_i, s_j) come from the same sequence: the episode prior's adversary."""

    def __init__(self, state_dim: int, hidden: int = 64):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(2 * state_dim, hidden), nn.ReLU(),
                                 nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, 1))

    def forward(self, s_i: Tensor, s_j: Tensor) -> Tensor:
        return self.net(torch.cat([s_i, s_j], -1))[:, 0]


# ----------------------------------------------------------------------------------------------
# the registry
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StepStates:
    """What a prior sees of one training step: ``s_all`` [F, D] the states of the step's distinct frames, ``s``
    [B, D] the states at t and ``ds`` [B, D] = s_{t+1} − s_t of its B transitions, and ``pairs``: name -> [P, 2]
    index pairs (and label vectors) built by the module with :mod:`srl.pairs` (``same_action`` and
    ``causality`` index transitions; ``reference``, ``reference_cross`` and ``episode`` (+ ``episode_same``)
    index distinct frames). The model losses read the transitions' ``action`` [B, A], ``action_id`` [B] (−1 for
    continuous actions) and ``reward_next`` [B] (the reward at t+1), and ``frames`` [F, C, H, W] (the distinct
    frames, normalised as the encoder's input; given only when an enabled loss needs ``"frames"``; ``frame_rows`` [K]
    says which rows of ``s_all`` they are when only K of the F frames are given, None when all are, in order)."""

    s_all: Tensor
    s: Tensor
    ds: Tensor
    pairs: Mapping[str, Tensor] = field(default_factory=dict)
    action: Tensor | None = None
    action_id: Tensor | None = None
    reward_next: Tensor | None = None
    frames: Tensor | None = None
    frame_rows: Tensor | None = None

    @property
    def s1(self) -> Tensor:
        """The states at t+1."""
        return self.s + self.ds

    def columns(self, start: int, stop: int) -> StepStates:
        """The same step with the states cut to dimensions ``start:stop`` (a loss's slice, ``priors.split``)."""
        return replace(self, s_all=self.s_all[:, start:stop], s=self.s[:, start:stop], ds=self.ds[:, start:stop])


@dataclass(frozen=True)
class HeadContext:
    """What a learnt head is built from: ``state_dim`` (the size of the state it reads: its slice with
    ``priors.split``), the dataset's actions (``action_dim`` values a vector; ``n_actions`` ids of a discrete set,
    0 for continuous actions; both 0: a dataset without actions), its sorted distinct ``reward_values`` and the
    ``image_size``."""

    state_dim: int
    action_dim: int = 0
    n_actions: int = 0
    reward_values: tuple[float, ...] = ()
    image_size: int = 64

    @property
    def has_actions(self) -> bool:
        return self.action_dim > 0 or self.n_actions > 0


#: what a prior's loss returns: the scalar loss, or the loss and extra values to log as ``train/<key>``
PriorLoss = Callable[[StepStates, "nn.Module | None"], "Tensor | tuple[Tensor, dict[str, Tensor]]"]
#: what the data must provide for a prior: ``"actions"``, ``"rewards"`` (at least 2 distinct values), ``"frames"``
NEEDS = ("actions", "rewards", "frames")


@dataclass(frozen=True)
class Prior:
    """A registered prior: ``loss(states, head)``, the pair sets it reads (``pairs``; the module builds a set
    only when an enabled prior needs it, except ``same_action`` and ``causality``, always built and logged),
    ``head``: a factory ``head(ctx: HeadContext) -> nn.Module`` of its learnt part (optimised with the encoder), or
    None, and ``needs``: what of the data it reads beyond the states (:data:`NEEDS`)."""

    name: str
    loss: PriorLoss
    pairs: tuple[str, ...] = ()
    head: Callable[[HeadContext], nn.Module] | None = None
    needs: tuple[str, ...] = ()


PRIORS: dict[str, Prior] = {}


def register_prior(name: str, *, pairs: tuple[str, ...] = (), head: Callable[[HeadContext], nn.Module] | None = None,
                   needs: tuple[str, ...] = ()):
    """Function decorator: register ``loss(states: StepStates, head) -> Tensor`` as the prior ``name``
    (``priors.weights.<name>``). Priors are weighted and summed in the order of registration."""
    unknown = set(needs) - set(NEEDS)
    if unknown:
        raise ValueError(f"prior {name!r}: unknown needs {sorted(unknown)}; expected some of {', '.join(NEEDS)}")

    def add(loss: PriorLoss) -> PriorLoss:
        if name in PRIORS and PRIORS[name].loss is not loss:
            raise ValueError(f"prior {name!r} is already registered")
        PRIORS[name] = Prior(name, loss, tuple(pairs), head, tuple(needs))
        return loss

    return add


def check_weights(weights: Mapping[str, object]) -> dict[str, float]:
    """``priors.weights`` as {registered prior: float weight} (missing ones 0); a ValueError naming the key for
    an unknown prior, a weight that is not a number >= 0, or all weights 0."""
    out = {name: 0.0 for name in PRIORS}
    for key, value in weights.items():
        if key not in PRIORS:
            raise ValueError(f"priors.weights.{key}: unknown prior; known priors: {', '.join(PRIORS)}")
        try:
            w = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"priors.weights.{key}: expected a number, got {value!r}") from None
        if not w >= 0:  # also NaN
            raise ValueError(f"priors.weights.{key}: weights must be >= 0, got {value}")
        out[key] = w
    if not any(w > 0 for w in out.values()):
        raise ValueError("priors.weights: all weights are 0: enable at least one prior")
    return out


def check_split(split: Mapping[str, object] | None, weights: Mapping[str, float], state_dim: int
                ) -> dict[str, tuple[int, int]]:
    """``priors.split`` -> {loss: (start, stop)}: the slice of the state each named loss sees (the others see the
    whole state). Values are sizes (integers >= 1), laid out in the split's order, or the name of another entry,
    whose slice the loss then shares; the sizes must sum to ``state_dim``. A ValueError naming the key for an
    unknown or disabled loss, a bad size, a size larger than ``state_dim``, or sizes that do not sum to it."""
    if not split:
        return {}
    if not isinstance(split, Mapping):
        raise ValueError(f"priors.split: expected a mapping {{loss: size}}, got {split!r}")
    sizes: dict[str, int] = {}
    shared: dict[str, str] = {}
    for key, value in split.items():
        if key not in PRIORS:
            raise ValueError(f"priors.split.{key}: unknown loss; known: {', '.join(PRIORS)}")
        if not float(weights.get(key, 0) or 0) > 0:
            raise ValueError(f"priors.split.{key}: the loss is off (priors.weights.{key} is 0)")
        if isinstance(value, str) and not value.strip().isdigit():
            shared[key] = value
            continue
        if isinstance(value, bool) or not str(value).strip().isdigit() or int(value) < 1:
            raise ValueError(f"priors.split.{key}: expected a size >= 1 or the name of another entry, got {value!r}")
        if int(value) > state_dim:
            raise ValueError(f"priors.split.{key}: {value} is larger than state_dim {state_dim}")
        sizes[key] = int(value)
    for key, other in shared.items():
        if other not in sizes:
            raise ValueError(f"priors.split.{key}: {other!r} is not an entry of priors.split with a size")
    if sum(sizes.values()) != state_dim:
        raise ValueError(f"priors.split: the sizes sum to {sum(sizes.values())}, not state_dim {state_dim}")
    slices, start = {}, 0
    for key, n in sizes.items():
        slices[key] = (start, start + n)
        start += n
    return {key: slices[shared.get(key, key)] for key in split}


def check_context(weights: Mapping[str, float], ctx: HeadContext) -> None:
    """A ValueError naming ``priors.weights.<name>`` for an enabled prior whose data the dataset lacks (actions;
    at least two distinct rewards)."""
    for name, w in weights.items():
        needs = PRIORS[name].needs if name in PRIORS else ()
        if not float(w or 0) > 0:
            continue
        if "actions" in needs and not ctx.has_actions:
            raise ValueError(f"priors.weights.{name}: needs actions; this dataset has none")
        if "rewards" in needs and len(ctx.reward_values) < 2:
            raise ValueError(f"priors.weights.{name}: needs at least 2 distinct rewards; this dataset has "
                             f"{list(ctx.reward_values)}")


@register_prior("temporal")
def _temporal(x: StepStates, head=None) -> Tensor:
    return temporal(x.ds)


@register_prior("proportionality", pairs=("same_action",))
def _proportionality(x: StepStates, head=None) -> Tensor:
    return proportionality(x.ds, x.pairs["same_action"])


@register_prior("repeatability", pairs=("same_action",))
def _repeatability(x: StepStates, head=None) -> Tensor:
    return repeatability(x.s, x.ds, x.pairs["same_action"])


@register_prior("causality", pairs=("causality",))
def _causality(x: StepStates, head=None) -> Tensor:
    return causality(x.s, x.pairs["causality"])


@register_prior("reference_point", pairs=("reference",))
def _reference_point(x: StepStates, head=None) -> Tensor:
    return reference_point(x.s_all, x.pairs["reference"])


@register_prior("episode", pairs=("episode",), head=lambda ctx: EpisodeDiscriminator(ctx.state_dim))
def _episode(x: StepStates, head: nn.Module) -> tuple[Tensor, dict[str, Tensor]]:
    """The discriminator descends the loss; the encoder, through the reversed gradient, ascends it."""
    pr, same = x.pairs["episode"], x.pairs["episode_same"]
    r = reverse_gradient(x.s_all)
    logits = head(r[pr[:, 0]], r[pr[:, 1]])
    # 0.5: the states no longer tell the discriminator which sequence they come from
    logs = {"episode_discriminator_acc": ((logits > 0) == same).float().mean()} if len(pr) else {}
    return episode_discrimination(logits, same), logs


# ----------------------------------------------------------------------------------------------
# srl-zoo's model losses (srl.model_losses), beside the priors
# ----------------------------------------------------------------------------------------------
@register_prior("inverse", head=lambda ctx: M.InverseModel(ctx.state_dim, ctx.n_actions, ctx.action_dim),
                needs=("actions",))
def _inverse(x: StepStates, head: M.InverseModel) -> tuple[Tensor, dict[str, Tensor]]:
    """Inverse model: a_t from (s_t, s_{t+1}); cross-entropy over the action ids, or MSE on continuous actions."""
    pred = head(x.s, x.s1)
    logs = {"inverse_acc": (pred.argmax(-1) == x.action_id).float().mean()} if head.discrete and len(pred) else {}
    return head.loss(pred, x.action, x.action_id), logs


@register_prior("forward", head=lambda ctx: M.ForwardModel(ctx.state_dim, ctx.n_actions, ctx.action_dim),
                needs=("actions",))
def _forward(x: StepStates, head: M.ForwardModel) -> Tensor:
    """Forward model: Δs_t from (s_t, a_t), MSE."""
    return M.forward_mse(head(x.s, x.action, x.action_id), x.ds)


@register_prior("reward", head=lambda ctx: M.RewardModel(ctx.state_dim, ctx.reward_values), needs=("rewards",))
def _reward(x: StepStates, head: M.RewardModel) -> tuple[Tensor, dict[str, Tensor]]:
    """Reward model: the class of r_{t+1} from (s_t, s_{t+1}), cross-entropy."""
    logits, target = head(x.s, x.s1), head.classes(x.reward_next)
    logs = {"reward_acc": (logits.argmax(-1) == target).float().mean()} if len(logits) else {}
    return M.reward_cross_entropy(logits, target), logs


@register_prior("reconstruction", head=lambda ctx: ConvDecoder(ctx.state_dim, ctx.image_size), needs=("frames",))
def _reconstruction(x: StepStates, head: ConvDecoder) -> Tensor:
    """Autoencoder: each distinct frame of the step decoded from its state (5 transposed convolutions, as
    ``method=autoencoder``'s decoder, no input noise), MSE to the normalised frame; with
    ``priors.reconstruction_frames`` a random subset of them (``frame_rows``)."""
    return M.reconstruction_mse(head(x.s_all if x.frame_rows is None else x.s_all[x.frame_rows]), x.frames)
