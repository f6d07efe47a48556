"""Grouped batch sampler: every batch has pairs for every prior.

A batch of ``batch_size`` transition indices is made of

1. ``ref_per_batch`` (default 2) reference-point transitions, when ``ref_mask`` has ≥ 2 True; they
   come from a shuffled cursor over the reference transitions, and when those two happen to share
   an episode while other episodes exist at the reference point, one is swapped for a transition
   from another episode (the prior is meant to pull sequences together);
2. ``groups_per_batch`` groups sharing an action key (sizes differ by at most 1), keys drawn without
   replacement per batch with probability ∝ their number of transitions (only keys with ≥ 2
   transitions); inside a group, when the key has several reward-at-t+1 values:
   - the larger half comes from one *base* reward class (chosen ∝ class size) through a shuffled
     cursor, so over an epoch the frequent classes are walked through without repeats;
   - the other half is drawn uniformly without replacement from the key's transitions of *other*
     reward classes — rare rewards are heavily oversampled and causality gets pairs.
   When the key has a single reward class the whole group comes from it.

Transitions whose action key occurs once are only used as reference/filler transitions.
Episodes are not enforced inside groups: with many episodes random draws mostly come from different
ones (use ``cross_episode_only`` in :func:`srl.priors.pairs.same_action_mask` to drop within-episode pairs).
A transition may occasionally appear twice in one batch (e.g. as reference and in a group), which
is harmless for the losses.

Deterministic per (seed, epoch): call :meth:`set_epoch` each epoch.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from torch.utils.data import Sampler

__all__ = ["GroupedBatchSampler"]


class _Cursor:
    """Walks a shuffled copy of ``pool``; reshuffles when exhausted, never repeating within a draw."""

    def __init__(self, pool: np.ndarray, rng: np.random.Generator):
        self.pool = pool
        self.rng = rng
        self.perm = rng.permutation(pool)
        self.pos = 0

    def take(self, m: int) -> np.ndarray:
        m = min(m, self.pool.shape[0])
        rest = self.perm.shape[0] - self.pos
        if m <= rest:
            out = self.perm[self.pos : self.pos + m]
            self.pos += m
            return out
        head = self.perm[self.pos :]
        new = self.rng.permutation(self.pool)
        taken = np.isin(new, head)
        new = np.concatenate([new[~taken], new[taken]])  # already-taken ones go last
        self.perm, self.pos = new, m - rest
        return np.concatenate([head, new[: self.pos]])


class _Key:
    """Transitions of one action key, sorted by reward class, with class boundaries."""

    def __init__(self, idx: np.ndarray, reward_class: np.ndarray):
        order = np.argsort(reward_class[idx], kind="stable")
        self.idx = idx[order]
        classes, starts, counts = np.unique(reward_class[self.idx], return_index=True, return_counts=True)
        self.starts = starts
        self.counts = counts
        self.n_classes = classes.shape[0]


class GroupedBatchSampler(Sampler[list[int]]):
    """Yields lists of transition indices; see the module docstring for the batch composition.

    keys: [N] int action key per transition (:func:`srl.priors.pairs.action_keys`); reward_next: [N]
    reward at t+1; episode: [N] episode id; ref_mask: [N] bool "at the reference point" or None.
    num_batches defaults to max(1, N // batch_size), so an epoch has about N transitions.
    """

    def __init__(
        self,
        keys: np.ndarray,
        reward_next: np.ndarray,
        episode: np.ndarray,
        ref_mask: np.ndarray | None,
        batch_size: int,
        groups_per_batch: int,
        num_batches: int | None = None,
        seed: int = 0,
        ref_per_batch: int = 2,
    ):
        keys = np.asarray(keys).reshape(-1)
        reward_next = np.asarray(reward_next).reshape(-1)
        episode = np.asarray(episode).reshape(-1)
        n = keys.shape[0]
        if reward_next.shape[0] != n or episode.shape[0] != n:
            raise ValueError(
                f"keys, reward_next and episode must have the same length, got {n}, "
                f"{reward_next.shape[0]}, {episode.shape[0]}"
            )
        if groups_per_batch < 1:
            raise ValueError(f"groups_per_batch must be >= 1, got {groups_per_batch}")
        self.n = n
        self.episode = episode
        self.batch_size = int(batch_size)
        self.groups_per_batch = int(groups_per_batch)
        self.seed = int(seed)
        self.epoch = 0
        self.num_batches = int(num_batches) if num_batches is not None else max(1, n // self.batch_size)

        self.ref_idx = np.zeros(0, dtype=np.int64)
        if ref_mask is not None:
            ref_mask = np.asarray(ref_mask, dtype=bool).reshape(-1)
            if ref_mask.shape[0] != n:
                raise ValueError(f"ref_mask has length {ref_mask.shape[0]}, expected {n}")
            self.ref_idx = np.flatnonzero(ref_mask).astype(np.int64)
        self.n_ref = min(ref_per_batch, self.ref_idx.shape[0]) if self.ref_idx.shape[0] >= 2 else 0

        group_total = self.batch_size - self.n_ref
        if group_total < 2 * self.groups_per_batch:
            raise ValueError(
                f"batch_size {self.batch_size} leaves {group_total} slots after {self.n_ref} reference "
                f"transitions: not enough for {self.groups_per_batch} groups of >= 2"
            )
        sizes = np.full(self.groups_per_batch, group_total // self.groups_per_batch)
        sizes[: group_total % self.groups_per_batch] += 1
        self.group_sizes = sizes

        _, reward_class = np.unique(reward_next, return_inverse=True)
        reward_class = reward_class.reshape(-1)
        order = np.argsort(keys, kind="stable")
        uniq, starts, counts = np.unique(keys[order], return_index=True, return_counts=True)
        eligible = counts >= 2
        if not eligible.any():
            raise ValueError(
                "GroupedBatchSampler: no action key has >= 2 transitions, so no same-action pairs can "
                "be formed (check the same-action mode/precision)"
            )
        self.key_values = uniq[eligible]
        spans = zip(starts[eligible], counts[eligible], strict=True)
        self.keys = [_Key(order[s : s + c], reward_class) for s, c in spans]
        w = counts[eligible].astype(np.float64)
        self.key_prob = w / w.sum()

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def __len__(self) -> int:
        return self.num_batches

    def _group(self, k: int, size: int, cursors: dict, rng: np.random.Generator) -> np.ndarray:
        key = self.keys[k]
        if key.n_classes == 1:
            base_c, n_base, n_other = 0, size, 0
        else:
            base_c = int(rng.choice(key.n_classes, p=key.counts / key.counts.sum()))
            n_other = min(size // 2, key.idx.shape[0] - key.counts[base_c])
            n_base = size - n_other
        ck = (k, base_c)
        if ck not in cursors:
            s, c = key.starts[base_c], key.counts[base_c]
            cursors[ck] = _Cursor(key.idx[s : s + c], rng)
        base = cursors[ck].take(n_base)
        n_other += n_base - base.shape[0]  # base class too small: take more from the others
        parts = [base]
        if key.n_classes > 1 and n_other > 0:
            s, c = key.starts[base_c], key.counts[base_c]
            n_rest = key.idx.shape[0] - c
            pos = rng.choice(n_rest, size=min(n_other, n_rest), replace=False)
            pos = np.where(pos < s, pos, pos + c)  # skip the base class block
            parts.append(key.idx[pos])
        out = np.concatenate(parts)
        if out.shape[0] < size:  # key smaller than the group: fill with random transitions
            out = np.concatenate([out, rng.integers(0, self.n, size - out.shape[0])])
        return out

    def _reference(self, cursor: _Cursor, rng: np.random.Generator) -> np.ndarray:
        ref = cursor.take(self.n_ref)
        ep = self.episode[ref]
        if np.all(ep == ep[0]):
            others = self.ref_idx[self.episode[self.ref_idx] != ep[0]]
            if others.shape[0] > 0:
                ref = ref.copy()
                ref[-1] = others[rng.integers(others.shape[0])]
        return ref

    def __iter__(self) -> Iterator[list[int]]:
        rng = np.random.default_rng([self.seed, self.epoch])
        cursors: dict = {}
        ref_cursor = _Cursor(self.ref_idx, rng) if self.n_ref else None
        n_keys = len(self.keys)
        replace = n_keys < self.groups_per_batch
        for _ in range(self.num_batches):
            chosen = rng.choice(n_keys, size=self.groups_per_batch, replace=replace, p=self.key_prob)
            parts = [self._reference(ref_cursor, rng)] if ref_cursor is not None else []
            for k, size in zip(chosen, self.group_sizes, strict=True):
                parts.append(self._group(int(k), int(size), cursors, rng))
            yield np.concatenate(parts).astype(np.int64).tolist()
