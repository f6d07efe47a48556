"""Diagnostics of a learned representation, pure numpy (issue #8: what the reference prior does to a
sequence offset).

:func:`reference_offset`: the spread of the per-sequence means of the learned states of the frames at the
reference point, relative to the spread of all states:

    m_e = mean of s_i over the frames i of sequence e at the reference point (sequences with at least one)
    ratio = sqrt( mean_e ‖m_e − mean_e' m_e'‖²  /  mean_i ‖s_i − mean_i' s_i'‖² )

0 when every sequence maps the reference region to the same place; large when each sequence carries its own
offset (the "one cluster per sequence" failure): 1 when the sequence offset is all the states vary by (it
can exceed 1: the frames at the reference are a subset of each sequence).
The same number on the ground truth is the floor set by the size of the reference region (the tolerance):
compare a representation's value with it, and the values before/after training or with four vs five priors.
"""

from __future__ import annotations

import numpy as np

__all__ = ["reference_offset"]


def reference_offset(states, episode, at_reference) -> dict:
    """``{"ratio", "n_sequences", "n_frames"}``; ratio NaN with fewer than 2 sequences at the reference point.

    states: (N, D); episode: (N,) sequence ids; at_reference: (N,) bool (e.g. :func:`srl.priors.pairs.at_reference`).
    """
    s = np.asarray(states, dtype=np.float64)
    if s.ndim == 1:
        s = s[:, None]
    ep = np.asarray(episode).reshape(-1)
    at = np.asarray(at_reference, dtype=bool).reshape(-1)
    if not (len(s) == len(ep) == len(at)):
        raise ValueError(f"states, episode, at_reference: lengths {len(s)}, {len(ep)}, {len(at)} differ")
    seqs = np.unique(ep[at])
    out = {"ratio": float("nan"), "n_sequences": int(len(seqs)), "n_frames": int(at.sum())}
    if len(seqs) < 2:
        return out
    means = np.stack([s[at & (ep == e)].mean(0) for e in seqs])
    between = float(((means - means.mean(0)) ** 2).sum(1).mean())
    total = float(((s - s.mean(0)) ** 2).sum(1).mean())
    out["ratio"] = float(np.sqrt(between / total)) if total > 0 else float("nan")
    return out
