"""The pair-set registry (srl.priors.registry.PAIR_SETS, srl.priors.pair_sets) and the priors config read once
(srl.priors.settings.PriorSettings): the sets are built from their registry alone, exactly those the enabled priors
read, and a misspelt pair-set name is refused when the prior is registered."""

from __future__ import annotations

import pytest
import torch
from hydra_utils import compose_train

from srl.priors import PAIR_SETS, PRIORS, PairContext, PriorSettings, build_pairs, pair_set_closure, register_prior
from srl.priors import pairs as P


def _batch(seed: int = 0, b: int = 24):
    g = torch.Generator().manual_seed(seed)
    action_id = torch.randint(0, 3, (b,), generator=g)
    base = torch.tensor([[0.05, 0.0, 0.0], [0.0, -0.05, 0.0], [0.0, 0.0, 0.05]])
    idx_t = torch.arange(b)
    return {"action": base[action_id], "action_id": action_id, "episode": torch.randint(0, 3, (b,), generator=g),
            "reward_next": torch.randint(-1, 2, (b,), generator=g).float(), "idx_t": idx_t, "idx_t1": idx_t + b,
            "frame_state": torch.rand(2 * b, 3, generator=g)}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_causality_pairs_are_the_rows_of_the_causality_mask(seed):
    """Filtering the same-action pairs by a reward change gives the same rows, in the same order, as the mask."""
    b = _batch(seed)
    same = P.same_action_mask(b["action"], b["action_id"])
    want = P.mask_to_pairs(P.causality_mask(same, b["reward_next"]))
    got = P.differing_pairs(P.mask_to_pairs(same), b["reward_next"])
    assert want.shape[0] > 0 and torch.equal(got, want)
    assert P.differing_pairs(torch.zeros(0, 2, dtype=torch.long), b["reward_next"]).shape == (0, 2)


def test_closure_adds_what_a_set_is_built_from_in_registration_order():
    assert list(PAIR_SETS)[:4] == ["same_action", "causality", "reference", "episode"]
    assert pair_set_closure(["causality"]) == ("same_action", "causality")
    assert pair_set_closure(["episode", "same_action"]) == ("same_action", "episode")
    assert pair_set_closure([]) == ()


def test_the_settings_name_exactly_the_sets_their_priors_read():
    four = PriorSettings.parse({"temporal": 1, "proportionality": 1, "repeatability": 1, "causality": 1}, 3)
    assert four.pair_sets == ("same_action", "causality") and not four.uses_reference
    five = PriorSettings.parse({"causality": 1, "reference_point": 1}, 3)
    assert five.pair_sets == ("same_action", "causality", "reference") and five.reference_priors == ("reference_point",)
    models = PriorSettings.parse({"inverse": 1, "reward": 1, "reconstruction": 1}, 3,
                                 split={"reconstruction": 1, "inverse": 1, "reward": 1})
    assert models.pair_sets == () and models.needs_frames and models.slices["reward"] == (2, 3)
    ctx = PairContext(reference_point=torch.zeros(3), reference_tolerance=torch.ones(3))
    assert build_pairs(models.pair_sets, _batch(), ctx) == {}
    built = build_pairs(five.pair_sets, _batch(), ctx)
    assert set(built) == {"same_action", "causality", "reference", "reference_cross"}


def test_the_settings_checks_name_their_key():
    with pytest.raises(ValueError, match=r"^priors\.reference\.mode: expected adhoc or random, got 'nope'"):
        PriorSettings.parse({"temporal": 1}, 3, reference_mode="nope")
    with pytest.raises(ValueError, match=r"^priors\.reconstruction_frames: "):
        PriorSettings.parse({"temporal": 1}, 3, reconstruction_frames=0)
    with pytest.raises(ValueError, match=r"^priors\.weights\.reference_point > 0 needs a reference point"):
        PriorSettings.parse({"reference_point": 1}, 3).check_data(
            __import__("srl.priors", fromlist=["HeadContext"]).HeadContext(state_dim=3), has_reference=False)


def test_a_misspelt_pair_set_is_refused_when_the_prior_is_registered():
    with pytest.raises(ValueError, match=r"prior 'toy_typo': unknown pair set\(s\) \['same_actoin'\]"):
        register_prior("toy_typo", pairs=("same_actoin",))(lambda x, head=None: x.s.sum())
    assert "toy_typo" not in PRIORS


def test_check_weights_runs_once_per_training_run(monkeypatch, synthetic_dir, tmp_path):
    """The priors config is parsed once in an srl-train run (config check), then handed to the DataModule, the data
    check and the module."""
    import srl.priors.settings as settings
    from srl.run.training import run

    calls = []
    real = settings.check_weights
    monkeypatch.setattr(settings, "check_weights", lambda w: calls.append(1) or real(w))
    metrics = run(compose_train([f"dataset.dir={synthetic_dir}", "state_dim=2", "debug=fast", "priors=five",
                                 "callbacks.viewer=false"], tmp_path))
    assert metrics["status"] == "ok" and len(calls) == 1
