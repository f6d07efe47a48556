"""The five robotic priors (paper §III-A: Jonschkowski & Brock 2014's four, and the reference point) as pure loss
functions, and their registry entries (``priors.weights.temporal`` ... ``reference_point``).

Notation: ``s`` is the learned state at time t (shape [B, D]), ``ds`` = Δs_t = s_{t+1} − s_t
(shape [B, D]), ``pairs`` is a LongTensor [P, 2] of batch indices (i, j), and
sim(a, b) = exp(−‖a − b‖²).  Pair selection (same action, reward change, reference point) is done by
:mod:`srl.priors.pairs`; these functions only evaluate the formulas.

Every loss is a mean over transitions or pairs.  When there is nothing to average (no pairs, empty
batch) it returns a zero that is still attached to the autograd graph (``x.sum() * 0``) instead of
NaN, so ``loss.backward()`` always works and yields finite gradients.
"""

from __future__ import annotations

import torch
from torch import Tensor

from srl.priors.registry import StepStates, register_prior, zero_loss

__all__ = ["causality", "proportionality", "reference_point", "repeatability", "safe_norm", "temporal"]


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
        return zero_loss(ds)
    return (ds * ds).sum(-1).mean()


def proportionality(ds: Tensor, pairs: Tensor) -> Tensor:
    """Proportionality: L_prop = E[(‖Δs_j‖ − ‖Δs_i‖)² | a_i = a_j].

    ds: [B, D]; pairs: [P, 2] same-action pairs (i, j).  The norms are unsquared, computed with
    :func:`safe_norm` so that Δs = 0 gives a finite gradient.
    """
    if pairs.shape[0] == 0:
        return zero_loss(ds)
    norms = safe_norm(ds)
    diff = norms[pairs[:, 1]] - norms[pairs[:, 0]]
    return (diff * diff).mean()


def repeatability(s: Tensor, ds: Tensor, pairs: Tensor) -> Tensor:
    """Repeatability: L_rep = E[sim(s_j, s_i) · ‖Δs_j − Δs_i‖² | a_i = a_j].

    s: [B, D] states at t; ds: [B, D] Δs; pairs: [P, 2] same-action pairs (i, j).
    """
    if pairs.shape[0] == 0:
        return zero_loss(s, ds)
    i, j = pairs[:, 0], pairs[:, 1]
    sim = torch.exp(-((s[j] - s[i]) ** 2).sum(-1))
    return (sim * ((ds[j] - ds[i]) ** 2).sum(-1)).mean()


def causality(s: Tensor, pairs: Tensor) -> Tensor:
    """Causality: L_caus = E[sim(s_j, s_i) | a_i = a_j, r_{i+1} ≠ r_{j+1}].

    s: [B, D] states at t; pairs: [P, 2] same-action pairs whose rewards at t+1 differ
    (see :func:`srl.priors.pairs.causality_mask`).  1 when the two states coincide, → 0 when far apart.
    """
    if pairs.shape[0] == 0:
        return zero_loss(s)
    i, j = pairs[:, 0], pairs[:, 1]
    return torch.exp(-((s[j] - s[i]) ** 2).sum(-1)).mean()


def reference_point(s: Tensor, pairs: Tensor) -> Tensor:
    """Reference point: L_ref = E[‖s_i − s_j‖² | ground-truth states of i and j both at s_ref].

    s: [B, D] learned states; pairs: [P, 2] pairs of frames both at the reference point
    (see :func:`srl.priors.pairs.reference_mask`).
    """
    if pairs.shape[0] == 0:
        return zero_loss(s)
    i, j = pairs[:, 0], pairs[:, 1]
    return ((s[i] - s[j]) ** 2).sum(-1).mean()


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
