"""The reference prior diagnosed (#8 §3): cross-sequence reference pairs logged per step, and the
reference-offset spread written to metrics.json for every method."""

from __future__ import annotations

import csv
import math

import pytest
import torch
from hydra_utils import compose_train

from srl.methods.combined import PriorsModule
from srl.run.training import run

FAST = ["debug=fast", "callbacks.plot=end"]


def test_batch_pairs_count_the_cross_sequence_reference_pairs():
    m = PriorsModule(weights={"temporal": 1.0, "reference_point": 1.0}, reference_point=[0.0, 0.0],
                     reference_tolerance=[0.1, 0.1], state_dim=2, image_size=64)
    # frames 0, 1 (sequence 0) and 3 (sequence 1) lie at the reference point; frame 2 (sequence 0) and 4 do not
    batch = {"frame_state": torch.tensor([[0.0, 0.0], [0.05, 0.0], [0.5, 0.5], [0.0, -0.05], [1.0, 1.0]]),
             "idx_t": torch.tensor([0, 1, 3]), "idx_t1": torch.tensor([1, 2, 4]), "episode": torch.tensor([0, 0, 1]),
             "action": torch.zeros(3, 2), "action_id": torch.tensor([0, 0, 1]), "reward_next": torch.zeros(3)}
    pairs = m.batch_pairs(batch)
    assert pairs["reference"].tolist() == [[0, 1], [0, 3], [1, 3]]
    assert pairs["reference_cross"].tolist() == [[0, 3], [1, 3]]


@pytest.mark.parametrize("priors", ["five", "four"])
def test_reference_logging_and_offset_in_metrics(priors, synthetic_dir, tmp_path):
    # a wide reference region, so that several training sequences of the small synthetic set reach it
    tol = ["priors.reference.tolerance=[0.5,0.5]"] if priors == "five" else []
    m = run(compose_train([f"priors={priors}", f"dataset.dir={synthetic_dir}", "state_dim=2", *tol, *FAST], tmp_path))
    with open(tmp_path / "csv" / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    if priors == "five":
        steps = [r for r in rows if r.get("pairs/reference")]
        assert steps, "no pairs/reference logged"
        for r in steps:
            assert 0 <= float(r["pairs/reference_cross"]) <= float(r["pairs/reference"])
    else:  # no reference prior: nothing logged, the diagnostic is still computed
        assert "pairs/reference_cross" not in rows[0]
    # the run's own reference region (five: the override) or the dataset's (four, every other method)
    assert m["reference_points"]["button"]["tolerance"] == pytest.approx([0.5, 0.5] if tol else [0.12, 0.12])
    learned, gt = m["train"]["reference_offset_button"], m["train"]["reference_offset_button_gt"]
    if priors == "five":
        assert math.isfinite(learned) and learned >= 0 and 0 <= gt < 1, (learned, gt)
    # with the dataset's small region, fewer than 2 sequences of the synthetic set reach it: NaN, never an error
    for split in ("val", "train"):
        assert "reference_offset_button" in m[split] and "reference_offset_button_gt" in m[split]
