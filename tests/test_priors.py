"""Analytic checks of the prior losses in srl.priors."""

import math

import pytest
import torch

from srl import priors

torch.set_num_threads(1)
EMPTY = torch.zeros(0, 2, dtype=torch.long)


def test_temporal_constant_states_is_zero():
    s = torch.randn(1, 3).repeat(5, 1)
    ds = s[1:] - s[:-1]
    assert priors.temporal(ds).item() == 0.0


def test_temporal_known_value():
    ds = torch.tensor([[3.0, 4.0], [1.0, 0.0]])  # squared norms 25 and 1
    assert priors.temporal(ds).item() == pytest.approx(13.0)


def test_proportionality_equal_norms_is_zero():
    ds = torch.tensor([[3.0, 4.0], [0.0, 5.0], [-5.0, 0.0]])
    pairs = torch.tensor([[0, 1], [0, 2], [1, 2]])
    assert priors.proportionality(ds, pairs).item() == pytest.approx(0.0, abs=1e-12)


def test_proportionality_hand_computed():
    ds = torch.tensor([[3.0, 4.0], [1.0, 0.0], [0.0, 0.0]])  # norms 5, 1, 0
    pairs = torch.tensor([[0, 1], [0, 2], [1, 2]])  # (1-5)^2=16, (0-5)^2=25, (0-1)^2=1
    assert priors.proportionality(ds, pairs).item() == pytest.approx(14.0)


def test_repeatability_hand_computed():
    s = torch.tensor([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0]])
    ds = torch.tensor([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    pairs = torch.tensor([[0, 1], [0, 2]])
    # (0,1): sim = e^-1, ‖Δ‖² = 2; (0,2): sim = e^-4, ‖Δ‖² = 0
    expected = (math.exp(-1) * 2 + 0.0) / 2
    assert priors.repeatability(s, ds, pairs).item() == pytest.approx(expected)


def test_causality_identical_is_one_and_far_is_zero():
    s = torch.tensor([[0.5, -1.0], [0.5, -1.0], [100.0, 100.0]])
    assert priors.causality(s, torch.tensor([[0, 1]])).item() == 1.0
    assert priors.causality(s, torch.tensor([[0, 2]])).item() == pytest.approx(0.0, abs=1e-30)
    s2 = torch.tensor([[0.0, 0.0], [1.0, 1.0]])  # ‖·‖² = 2
    assert priors.causality(s2, torch.tensor([[0, 1]])).item() == pytest.approx(math.exp(-2))


def test_reference_point_hand_computed():
    s = torch.tensor([[0.0, 0.0, 0.0], [1.0, 2.0, 2.0], [0.0, 0.0, 1.0]])
    pairs = torch.tensor([[0, 1], [0, 2], [1, 2]])  # 9, 1, 1+4+1=6
    assert priors.reference_point(s, pairs).item() == pytest.approx(16.0 / 3.0)


def test_safe_norm_value_and_gradient():
    x = torch.tensor([[3.0, 4.0], [0.0, 0.0]], requires_grad=True)
    n = priors.safe_norm(x)
    assert n.tolist() == [5.0, 0.0]
    n.sum().backward()
    assert torch.allclose(x.grad, torch.tensor([[0.6, 0.8], [0.0, 0.0]]))


def _all_losses(s, s_next, pairs):
    ds = s_next - s
    return [
        priors.temporal(ds),
        priors.proportionality(ds, pairs),
        priors.repeatability(s, ds, pairs),
        priors.causality(s, pairs),
        priors.reference_point(s, pairs),
    ]


@pytest.mark.parametrize("k", range(5))
def test_finite_gradient_when_ds_is_zero(k):
    s = torch.randn(4, 3, dtype=torch.float64, requires_grad=True)
    s_next = s.detach().clone().requires_grad_(True)  # Δs = 0 everywhere (and identical states)
    pairs = torch.tensor([[0, 1], [0, 2], [1, 3], [2, 3]])
    loss = _all_losses(s, s_next, pairs)[k]
    loss.backward()
    assert torch.isfinite(loss)
    assert torch.isfinite(s.grad).all()
    if k < 3:  # causality and reference point do not depend on s_{t+1}
        assert torch.isfinite(s_next.grad).all()
    # also with identical states in a pair (‖s_i − s_j‖ = 0)
    s3 = torch.zeros(4, 3, requires_grad=True)
    loss3 = _all_losses(s3, s3 * 1.0, pairs)[k]
    loss3.backward()
    assert torch.isfinite(loss3) and torch.isfinite(s3.grad).all()


@pytest.mark.parametrize("k", range(1, 5))
def test_empty_pairs_zero_with_graph(k):
    s = torch.randn(4, 3, requires_grad=True)
    s_next = torch.randn(4, 3, requires_grad=True)
    loss = _all_losses(s, s_next, EMPTY)[k]
    assert loss.item() == 0.0 and not torch.isnan(loss)
    assert loss.requires_grad
    loss.backward()
    assert torch.equal(s.grad, torch.zeros_like(s))


def test_temporal_empty_batch():
    ds = torch.zeros(0, 3, requires_grad=True)
    loss = priors.temporal(ds)
    loss.backward()
    assert loss.item() == 0.0


def test_registry_losses_match_the_functions():
    g = torch.Generator().manual_seed(0)
    s, s_next = torch.randn(6, 3, generator=g), torch.randn(6, 3, generator=g)
    same = torch.tensor([[0, 1], [2, 3], [4, 5]])
    caus = torch.tensor([[0, 1]])
    ref = torch.tensor([[2, 5]])
    ds = s_next - s
    x = priors.StepStates(s_all=s, s=s, ds=ds, pairs={"same_action": same, "causality": caus, "reference": ref})
    assert list(priors.PRIORS)[:5] == ["temporal", "proportionality", "repeatability", "causality", "reference_point"]
    out = {name: priors.PRIORS[name].loss(x, None) for name in list(priors.PRIORS)[:5]}
    assert out["temporal"] == priors.temporal(ds)
    assert out["proportionality"] == priors.proportionality(ds, same)
    assert out["repeatability"] == priors.repeatability(s, ds, same)
    assert out["causality"] == priors.causality(s, caus)
    assert out["reference_point"] == priors.reference_point(s, ref)
    assert priors.PRIORS["reference_point"].pairs == ("reference",)
    head = priors.PRIORS["episode"].head(priors.HeadContext(state_dim=3))  # heads are built from a context
    assert isinstance(head, priors.EpisodeDiscriminator) and head.net[0].in_features == 6


def test_check_weights_names_the_key():
    assert priors.check_weights({"temporal": 1, "causality": "3"}) == {
        **{k: 0.0 for k in priors.PRIORS}, "temporal": 1.0, "causality": 3.0}
    for weights, match in (({"nope": 1.0}, r"priors\.weights\.nope: unknown prior"),
                           ({"temporal": -1.0}, r"priors\.weights\.temporal: weights must be >= 0"),
                           ({"temporal": "x"}, r"priors\.weights\.temporal: expected a number, got 'x'"),
                           ({"temporal": float("nan")}, r"priors\.weights\.temporal"),
                           ({"temporal": 0.0}, r"priors\.weights: all weights are 0")):
        with pytest.raises(ValueError, match=match):
            priors.check_weights(weights)
