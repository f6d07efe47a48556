"""GroupedBatchSampler: every batch has pairs for every prior; deterministic per (seed, epoch)."""

import numpy as np
import pytest
import torch

from srl.data.sampler import GroupedBatchSampler
from srl.priors.pairs import causality_mask, same_action_mask

torch.set_num_threads(1)


def _data(n=3000, n_keys=26, p_reward=0.05, p_ref=0.01, seed=0):
    rng = np.random.default_rng(seed)
    keys = rng.integers(0, n_keys, n)
    reward_next = (rng.random(n) < p_reward).astype(np.float64)
    episode = np.repeat(np.arange(n // 100 + 1), 100)[:n]
    ref = rng.random(n) < p_ref
    return keys, reward_next, episode, ref


def _counts(batch, keys, reward_next, ref):
    b = np.asarray(batch)
    same = same_action_mask(torch.zeros(len(b), 1), torch.as_tensor(keys[b]), mode="exact")
    caus = causality_mask(same, torch.as_tensor(reward_next[b]))
    r = torch.as_tensor(ref[b])
    n_ref = int(torch.triu(r[:, None] & r[None, :], diagonal=1).sum())
    return int(same.sum()), int(caus.sum()), n_ref


def test_every_batch_has_pairs_for_every_prior():
    keys, reward_next, episode, ref = _data()
    s = GroupedBatchSampler(keys, reward_next, episode, ref, batch_size=64, groups_per_batch=8, seed=0)
    batches = list(s)
    assert len(batches) == len(s) == 3000 // 64
    for batch in batches:
        assert len(batch) == 64
        assert all(isinstance(i, int) and 0 <= i < len(keys) for i in batch)
        n_same, n_caus, n_ref = _counts(batch, keys, reward_next, ref)
        assert n_same >= 1 and n_caus >= 1 and n_ref >= 1
    # rare rewards are oversampled: ~5 % in the data, far more in the batches
    frac = np.mean(reward_next[np.concatenate(batches)])
    assert frac > 0.2


def test_reference_pair_from_different_episodes_when_possible():
    keys, reward_next, episode, _ = _data(n=1000)
    ref = np.zeros(1000, dtype=bool)
    ref[[5, 6, 7, 505]] = True  # three in episode 0, one in episode 5
    s = GroupedBatchSampler(keys, reward_next, episode, ref, batch_size=20, groups_per_batch=3, seed=1)
    for batch in s:
        refs = [i for i in batch[:2]]
        assert all(ref[i] for i in refs)
        assert len({episode[i] for i in refs}) == 2


def test_no_reward_change_no_reference():
    keys, _, episode, _ = _data(n=500)
    s = GroupedBatchSampler(keys, np.zeros(500), episode, None, batch_size=16, groups_per_batch=4, seed=0)
    for batch in s:
        assert len(batch) == 16
        assert _counts(batch, keys, np.zeros(500), np.zeros(500, dtype=bool))[0] >= 1


def test_deterministic_per_seed_and_epoch():
    keys, reward_next, episode, ref = _data()

    def make(seed):
        return GroupedBatchSampler(keys, reward_next, episode, ref, 32, 4, num_batches=20, seed=seed)

    a, b = make(3), make(3)
    assert list(a) == list(b)
    assert list(a) == list(a)  # re-iterating the same epoch gives the same batches
    assert list(make(4)) != list(a)
    a.set_epoch(1)
    b.set_epoch(1)
    assert list(a) == list(b)
    first = list(make(3))
    assert list(a) != first
    assert len(a) == 20


def test_small_keys_and_errors():
    keys = np.array([0, 0, 1, 2, 3])  # only key 0 has >= 2 transitions
    s = GroupedBatchSampler(keys, np.zeros(5), np.arange(5), None, batch_size=6, groups_per_batch=1, seed=0)
    for batch in s:
        assert len(batch) == 6 and sum(keys[i] == 0 for i in batch) >= 2
    with pytest.raises(ValueError, match="no action key"):
        GroupedBatchSampler(np.arange(5), np.zeros(5), np.arange(5), None, 4, 1)
    with pytest.raises(ValueError):
        GroupedBatchSampler(keys, np.zeros(5), np.arange(5), None, batch_size=3, groups_per_batch=2)
    with pytest.raises(ValueError):
        GroupedBatchSampler(keys, np.zeros(4), np.arange(5), None, batch_size=4, groups_per_batch=1)


def test_works_as_dataloader_batch_sampler():
    keys, reward_next, episode, ref = _data(n=400)
    s = GroupedBatchSampler(keys, reward_next, episode, ref, 16, 4, num_batches=3, seed=0)
    loader = torch.utils.data.DataLoader(torch.arange(400), batch_sampler=s)
    out = list(loader)
    assert len(out) == 3 and all(t.shape == (16,) for t in out)
