"""Pair masks in srl.priors.pairs against brute-force Python double loops."""

import math

import numpy as np
import pytest
import torch

from srl.priors import pairs as P

torch.set_num_threads(1)


def _brute(b, same_fn):
    m = torch.zeros(b, b, dtype=torch.bool)
    for i in range(b):
        for j in range(i + 1, b):
            m[i, j] = bool(same_fn(i, j))
    return m


def _batch(seed, b=40, a_dim=3):
    g = torch.Generator().manual_seed(seed)
    # few distinct discrete actions (so there are matches), plus small continuous noise
    base = torch.tensor([[0.05, 0.0, 0.0], [0.0, -0.05, 0.0], [0.0, 0.0, 0.05], [0.0, 0.0, 0.0]])
    action_id = torch.randint(0, base.shape[0], (b,), generator=g)
    action = base[action_id].double() + 0.004 * torch.randn(b, a_dim, generator=g, dtype=torch.float64)
    action[::7] = 0.0  # some exactly-zero actions
    episode = torch.randint(0, 4, (b,), generator=g)
    reward = torch.randint(-1, 2, (b,), generator=g).double()
    return action, action_id, episode, reward


@pytest.mark.parametrize("seed", [0, 1])
def test_exact_mode_ids_and_vectors(seed):
    action, action_id, _, _ = _batch(seed)
    m = P.same_action_mask(action, action_id, mode="exact")
    assert torch.equal(m, _brute(len(action_id), lambda i, j: action_id[i] == action_id[j]))
    # negative ids: fall back to exact vector equality for pairs involving them
    ids = action_id.clone()
    ids[::3] = -1
    action_q = torch.round(action / 0.05) * 0.05  # make exact vector matches possible
    m = P.same_action_mask(action_q, ids, mode="exact")

    def same(i, j):
        if ids[i] >= 0 and ids[j] >= 0:
            return ids[i] == ids[j]
        return all(action_q[i, k] == action_q[j, k] for k in range(action_q.shape[1]))

    assert torch.equal(m, _brute(len(ids), same))
    m_none = P.same_action_mask(action_q, None, mode="exact")
    assert torch.equal(m_none, _brute(len(ids), lambda i, j: bool((action_q[i] == action_q[j]).all())))


@pytest.mark.parametrize("seed", [0, 1])
def test_round_mode(seed):
    action, action_id, _, _ = _batch(seed)
    m = P.same_action_mask(action, action_id, mode="round", precision=0.05)
    q = [[round(float(x) / 0.05) for x in row] for row in action]
    assert torch.equal(m, _brute(len(q), lambda i, j: q[i] == q[j]))
    assert m.sum() > 0


@pytest.mark.parametrize("seed", [0, 1])
def test_tolerance_mode(seed):
    action, action_id, _, _ = _batch(seed)
    rows = action.tolist()

    def same(i, j):
        a, b = rows[i], rows[j]
        na, nb = math.sqrt(sum(x * x for x in a)), math.sqrt(sum(x * x for x in b))
        if na == 0 and nb == 0:
            return True
        if na == 0 or nb == 0:
            return False
        cos = sum(x * y for x, y in zip(a, b, strict=True)) / (na * nb)
        return cos >= 0.95 and min(na, nb) >= 0.8 * max(na, nb)

    m = P.same_action_mask(action, action_id, mode="tolerance", tolerance=0.95)
    assert torch.equal(m, _brute(len(rows), same))
    assert m.sum() > 0


def test_cross_episode_option():
    action, action_id, episode, _ = _batch(3)
    m = P.same_action_mask(action, action_id, mode="exact", episode=episode, cross_episode_only=True)
    ref = _brute(len(episode), lambda i, j: action_id[i] == action_id[j] and episode[i] != episode[j])
    assert torch.equal(m, ref)
    with pytest.raises(ValueError):
        P.same_action_mask(action, action_id, cross_episode_only=True)
    with pytest.raises(ValueError):
        P.same_action_mask(action, action_id, mode="bogus")


def test_causality_mask():
    action, action_id, _, reward = _batch(4)
    same = P.same_action_mask(action, action_id)
    m = P.causality_mask(same, reward)
    ref = _brute(len(reward), lambda i, j: action_id[i] == action_id[j] and reward[i] != reward[j])
    assert torch.equal(m, ref)
    assert m.sum() > 0


def test_reference_mask_and_at_reference():
    g = torch.Generator().manual_seed(5)
    state = torch.rand(50, 3, generator=g, dtype=torch.float64)
    point = torch.tensor([0.5, 0.5, 0.5], dtype=torch.float64)
    tol = torch.tensor([0.3, 0.25, 0.35], dtype=torch.float64)
    at = P.at_reference(state, point, tol)
    at_ref = [all(abs(float(state[i, k] - point[k])) <= float(tol[k]) for k in range(3)) for i in range(50)]
    assert at.tolist() == at_ref
    assert 2 <= sum(at_ref) < 50
    m = P.reference_mask(state, point, tol)
    assert torch.equal(m, _brute(50, lambda i, j: at_ref[i] and at_ref[j]))
    episode = torch.arange(50) % 3
    m = P.reference_mask(state, point, tol, episode=episode, cross_episode_only=True)
    assert torch.equal(m, _brute(50, lambda i, j: at_ref[i] and at_ref[j] and episode[i] != episode[j]))


def test_mask_to_pairs_and_cap():
    mask = torch.triu(torch.ones(6, 6, dtype=torch.bool), diagonal=1)
    pairs = P.mask_to_pairs(mask)
    assert pairs.dtype == torch.long and pairs.shape == (15, 2)
    assert (pairs[:, 0] < pairs[:, 1]).all()
    assert P.mask_to_pairs(torch.zeros(4, 4, dtype=torch.bool)).shape == (0, 2)
    a = P.mask_to_pairs(mask, max_pairs=5, generator=torch.Generator().manual_seed(1))
    b = P.mask_to_pairs(mask, max_pairs=5, generator=torch.Generator().manual_seed(1))
    assert a.shape == (5, 2) and torch.equal(a, b)
    assert all(mask[i, j] for i, j in a.tolist())
    assert len({tuple(p) for p in a.tolist()}) == 5


def test_action_keys():
    action, action_id, _, _ = _batch(6)
    assert np.array_equal(P.action_keys(action, action_id, "exact"), action_id.numpy())
    for mode in ("round", "tolerance"):
        keys = P.action_keys(action, action_id, mode, precision=0.05)
        assert keys.dtype == np.int64 and keys.shape == (len(action),)
        same = P.same_action_mask(action, action_id, mode="round", precision=0.05)
        assert torch.equal(same, torch.triu(torch.as_tensor(keys[:, None] == keys[None, :]), diagonal=1))
    ids = action_id.clone()
    ids[:5] = -1
    keys = P.action_keys(action, ids, "exact")
    assert np.array_equal(keys[5:], ids[5:].numpy())
    assert (keys[:5] > ids.max().item()).all()
    keys_vec = P.action_keys(np.zeros((4, 2)), None, "exact")
    assert np.array_equal(keys_vec, np.zeros(4, dtype=np.int64))


def test_frame_episodes_and_cross_episode_pairs():
    # transitions 0->1 and 1->2 of sequence 5, 3->4 of sequence 7; frame 5 unused
    ep = P.frame_episodes(torch.tensor([0, 1, 3]), torch.tensor([1, 2, 4]), torch.tensor([5, 5, 7]), 6)
    assert ep.tolist() == [5, 5, 5, 7, 7, -1]
    pairs = torch.tensor([[0, 1], [0, 3], [2, 4], [3, 4]])
    assert P.cross_episode_pairs(pairs, ep).tolist() == [[0, 3], [2, 4]]
    assert P.cross_episode_pairs(torch.zeros(0, 2, dtype=torch.long), ep).shape == (0, 2)
    # against a brute-force count on a random batch
    g = torch.Generator().manual_seed(0)
    e = torch.randint(0, 3, (12,), generator=g)
    mask = P.reference_mask(torch.rand(12, 2, generator=g), torch.tensor([0.5, 0.5]), torch.tensor([0.3, 0.3]))
    pr = P.mask_to_pairs(mask)
    brute = sum(1 for i, j in pr.tolist() if e[i] != e[j])
    assert len(P.cross_episode_pairs(pr, e)) == brute
