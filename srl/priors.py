"""Robotic priors as pure loss functions (paper §III-A, Jonschkowski & Brock 2014 + reference point).

Notation: ``s`` is the learned state at time t (shape [B, D]), ``ds`` = Δs_t = s_{t+1} − s_t
(shape [B, D]), ``pairs`` is a LongTensor [P, 2] of batch indices (i, j), and
sim(a, b) = exp(−‖a − b‖²).  Pair selection (same action, reward change, reference point) is done by
:mod:`srl.pairs`; these functions only evaluate the formulas.

Every loss is a mean over transitions or pairs.  When there is nothing to average (no pairs, empty
batch) it returns a zero that is still attached to the autograd graph (``x.sum() * 0``) instead of
NaN, so ``loss.backward()`` always works and yields finite gradients.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from torch import Tensor

__all__ = [
    "PRIORS",
    "causality",
    "episode_discrimination",
    "prior_losses",
    "proportionality",
    "reference_point",
    "repeatability",
    "safe_norm",
    "temporal",
]


def _zero(*tensors: Tensor) -> Tensor:
    """A scalar 0 that depends on every input, so backward() works and gives zero gradients."""
    return sum(t.sum() for t in tensors) * 0.0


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
        return _zero(ds)
    return (ds * ds).sum(-1).mean()


def proportionality(ds: Tensor, pairs: Tensor) -> Tensor:
    """Proportionality: L_prop = E[(‖Δs_j‖ − ‖Δs_i‖)² | a_i = a_j].

    ds: [B, D]; pairs: [P, 2] same-action pairs (i, j).  The norms are unsquared, computed with
    :func:`safe_norm` so that Δs = 0 gives a finite gradient.
    """
    if pairs.shape[0] == 0:
        return _zero(ds)
    norms = safe_norm(ds)
    diff = norms[pairs[:, 1]] - norms[pairs[:, 0]]
    return (diff * diff).mean()


def repeatability(s: Tensor, ds: Tensor, pairs: Tensor) -> Tensor:
    """Repeatability: L_rep = E[sim(s_j, s_i) · ‖Δs_j − Δs_i‖² | a_i = a_j].

    s: [B, D] states at t; ds: [B, D] Δs; pairs: [P, 2] same-action pairs (i, j).
    """
    if pairs.shape[0] == 0:
        return _zero(s, ds)
    i, j = pairs[:, 0], pairs[:, 1]
    sim = torch.exp(-((s[j] - s[i]) ** 2).sum(-1))
    return (sim * ((ds[j] - ds[i]) ** 2).sum(-1)).mean()


def causality(s: Tensor, pairs: Tensor) -> Tensor:
    """Causality: L_caus = E[sim(s_j, s_i) | a_i = a_j, r_{i+1} ≠ r_{j+1}].

    s: [B, D] states at t; pairs: [P, 2] same-action pairs whose rewards at t+1 differ
    (see :func:`srl.pairs.causality_mask`).  1 when the two states coincide, → 0 when far apart.
    """
    if pairs.shape[0] == 0:
        return _zero(s)
    i, j = pairs[:, 0], pairs[:, 1]
    return torch.exp(-((s[j] - s[i]) ** 2).sum(-1)).mean()


def reference_point(s: Tensor, pairs: Tensor) -> Tensor:
    """Reference point: L_ref = E[‖s_i − s_j‖² | ground-truth states of i and j both at s_ref].

    s: [B, D] learned states; pairs: [P, 2] pairs of frames both at the reference point
    (see :func:`srl.pairs.reference_mask`).
    """
    if pairs.shape[0] == 0:
        return _zero(s)
    i, j = pairs[:, 0], pairs[:, 1]
    return ((s[i] - s[j]) ** 2).sum(-1).mean()


def episode_discrimination(logits: Tensor, same: Tensor) -> Tensor:
    """Episode prior (srl-zoo's answer to per-sequence clustering, after Ganin & Lempitsky 2015): the
    binary cross-entropy of a discriminator that tells whether two states come from the same sequence,

        L_ep = −E[ y log σ(z) + (1 − y) log(1 − σ(z)) ],   z = D(s_i, s_j),  y = 1[episode_i = episode_j].

    logits: [P] discriminator outputs z; same: [P] 0/1 (or bool) labels y.  The discriminator minimises it;
    the encoder, through a gradient-reversal layer (:mod:`srl.module`), maximises it, so that states stop
    carrying the sequence's identity.  log 2 for an uninformed discriminator (z = 0).
    """
    if logits.shape[0] == 0:
        return _zero(logits)
    return torch.nn.functional.binary_cross_entropy_with_logits(logits, same.to(logits.dtype))


# name -> function; the argument lists differ, see prior_losses for a uniform entry point.
PRIORS: dict[str, Callable[..., Tensor]] = {
    "temporal": temporal,
    "proportionality": proportionality,
    "repeatability": repeatability,
    "causality": causality,
    "reference_point": reference_point,
}


def prior_losses(
    s: Tensor,
    s_next: Tensor,
    same_action_pairs: Tensor,
    causality_pairs: Tensor,
    reference_pairs: Tensor | None = None,
    names: tuple[str, ...] | list[str] | None = None,
) -> dict[str, Tensor]:
    """Evaluate the requested priors (default: all five, ``reference_point`` only if pairs are given).

    s, s_next: [B, D] learned states at t and t+1.  Returns {name: scalar loss}; weighting is the
    caller's business.
    """
    if names is None:
        names = [n for n in PRIORS if n != "reference_point" or reference_pairs is not None]
    ds = s_next - s
    empty = torch.zeros(0, 2, dtype=torch.long, device=s.device)
    out: dict[str, Tensor] = {}
    for name in names:
        if name == "temporal":
            out[name] = temporal(ds)
        elif name == "proportionality":
            out[name] = proportionality(ds, same_action_pairs)
        elif name == "repeatability":
            out[name] = repeatability(s, ds, same_action_pairs)
        elif name == "causality":
            out[name] = causality(s, causality_pairs)
        elif name == "reference_point":
            out[name] = reference_point(s, reference_pairs if reference_pairs is not None else empty)
        else:
            raise ValueError(f"unknown prior {name!r}; expected one of {sorted(PRIORS)}")
    return out
