"""srl/metrics/reference_offset.py: the reference-offset spread on states with known per-sequence offsets."""

from __future__ import annotations

import numpy as np
import pytest

from srl.metrics.reference_offset import reference_offset


def _sequences(offsets):
    """Each sequence: x in {-1, 0, 1} (the frame at x = 0 is at the reference point), y = its offset."""
    states, episode, at = [], [], []
    for e, d in enumerate(offsets):
        for x in (-1.0, 0.0, 1.0):
            states.append([x, d])
            episode.append(e)
            at.append(x == 0.0)
    return np.array(states), np.array(episode), np.array(at)


def test_per_sequence_shifted_copies_give_the_known_ratio():
    s, ep, at = _sequences([1.0, -1.0])
    # means at the reference: (0, ±1) -> between-sequence spread 1; all states: Var x 2/3 + Var y 1
    r = reference_offset(s, ep, at)
    assert r["ratio"] == pytest.approx(np.sqrt(1.0 / (2.0 / 3.0 + 1.0)))
    assert r["n_sequences"] == 2 and r["n_frames"] == 2
    # invariant to a global scale and translation of the states
    assert reference_offset(3.0 * s + 7.0, ep, at)["ratio"] == pytest.approx(r["ratio"])


def test_no_offset_gives_zero_and_one_sequence_nan():
    s, ep, at = _sequences([0.5, 0.5, 0.5])
    assert reference_offset(s, ep, at)["ratio"] == pytest.approx(0.0)
    assert np.isnan(reference_offset(s, ep, at & (ep == 0))["ratio"])
    with pytest.raises(ValueError, match="lengths"):
        reference_offset(s, ep[:-1], at)


def test_offset_is_all_the_states_vary_by():
    ep = np.repeat(np.arange(4), 5)
    s = np.repeat(np.array([[0.0], [1.0], [2.0], [5.0]]), 5, axis=0)  # constant within each sequence
    assert reference_offset(s, ep, np.ones(len(ep), bool))["ratio"] == pytest.approx(1.0)
