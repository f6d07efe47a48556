"""The fifth prior's reference region: priors.reference.tolerance > the dataset preset's reference_tolerance >
the point's own tolerance in dataset.json (the priors settings' reference_tolerance,
srl.data.datamodule.resolve_reference)."""

from __future__ import annotations

import numpy as np
from hydra_utils import compose_train

from srl.data.datamodule import resolve_reference
from srl.run.config import method_settings


def reference_tolerance(cfg):
    tol = method_settings(cfg).reference_tolerance
    return None if tol is None else list(tol)


def test_mobile_robot_preset_uses_the_papers_region():
    cfg = compose_train(["dataset=mobile_robot", "priors=five"])
    assert reference_tolerance(cfg) == [0.1, 0.1]
    cfg = compose_train(["dataset=mobile_robot", "priors=five", "priors.reference.tolerance=[0.3,0.3]"])
    assert reference_tolerance(cfg) == [0.3, 0.3]
    cfg = compose_train(["dataset=complex_3d", "priors=five"])
    assert reference_tolerance(cfg) is None  # the arm scenes' own ±0.04


def test_resolve_reference_applies_the_override():
    meta = {"reference_points": {"corner": {"point": [-0.7, 0.7], "tolerance": [0.2, 0.2]}}}
    states = np.zeros((5, 2), dtype=np.float32)
    assert np.allclose(resolve_reference(meta, "corner", "adhoc", states, 0).tolerance, [0.2, 0.2])
    assert np.allclose(resolve_reference(meta, "corner", "adhoc", states, 0, [0.1, 0.1]).tolerance, [0.1, 0.1])
    assert np.allclose(resolve_reference(meta, "corner", "random", states, 0, [0.1, 0.1]).tolerance, [0.1, 0.1])
