"""Frozen-prefix cache: the output of an encoder's frozen layers, computed once per frame of a dataset.

An encoder's frozen prefix (``backbone.freeze`` leading ResNet children or CNN blocks; see
:meth:`srl.backbones.base.FreezableEncoder.frozen_prefix`) has no trainable parameter and its BatchNorms stay in
eval mode, so for a *clean* input frame its output never changes during training. With a deep prefix
(ResNet18 frozen through layer2 or layer3) that output is most of the forward cost, and the backward
pass never enters it: computing it once per frame and training the rest from the cache gives the same
losses and weights (up to float rounding) at a fraction of the step time.

Not correct for an encoder input that is not a fixed function of the frame (the denoising autoencoder's noisy
input): such inputs never read it (``srl.methods.encoder.EncoderModule.encode`` looks up only the batch's own
clean frames), so the DAE trains through the whole encoder and reads the cache for its clean-frame states.

``decide(...)`` says whether to build one (``mode``: "auto" | "on" | "off", a memory budget), and
:class:`FrozenPrefixCache` holds it: one tensor ``[N_frames, C, H, W]`` in the prefix's output dtype (bf16 under
bf16 autocast) indexed by the dataset's frame index. Pure PyTorch (no Lightning).

On disk (``backbone.frozen_cache_dir``): :func:`cache_key` names a cache by everything its values depend on (the
frames' checksum, the bytes of every parameter and buffer of the frozen prefix, the input preparation and the
precision), so the jobs of a sweep that share a frozen pretrained trunk build it once; any change to the weights,
the freeze depth or the data gives another key. :meth:`FrozenPrefixCache.load_or_build` reads it or builds and
writes it (atomically, under a lock beside the file: jobs that start at once build it once, the others wait
and read it).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import os
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from torch import Tensor, nn

__all__ = ["CACHE_MODES", "FP32", "FrozenPrefixCache", "cache_file", "cache_key", "decide", "prefix_output"]

CACHE_MODES = ("auto", "on", "off")
FP32 = "32-true"  # the precision setting of a cache computed in float32 (Lightning's name for it)


def prefix_output(encoder: nn.Module, example: Tensor) -> Tensor:
    """The frozen prefix's output for one prepared (float, NCHW) input batch, without autograd."""
    with torch.no_grad():
        return encoder.frozen_prefix(example)


def cache_key(encoder: nn.Module, frames_checksum: str, settings: str) -> str:
    """A hex digest of what the frozen prefix's outputs depend on: the frames (``frames_checksum``, e.g. the
    dataset's sha256 of frames.npy), every parameter and buffer of the frozen modules (name, shape, dtype, bytes),
    the encoder's class and freeze depth, and ``settings`` (input normalisation, precision)."""
    h = hashlib.sha256()
    freeze = int(getattr(encoder, "freeze", 0))
    h.update(f"{type(encoder).__name__}|freeze={freeze}|{settings}|{frames_checksum}".encode())
    for i, m in enumerate(encoder._frozen_modules()):
        for name, t in sorted(m.state_dict().items()):
            t = t.detach().cpu().contiguous().reshape(-1)
            h.update(f"{i}.{name}|{tuple(t.shape)}|{t.dtype}".encode())
            h.update(t.view(torch.uint8).numpy().tobytes() if t.numel() else b"")
    return h.hexdigest()[:32]


def cache_file(root: str | Path, encoder: nn.Module, frames_checksum: str, normalize: str, precision: str) -> Path:
    """Where the cache of ``encoder``'s frozen prefix over the frames with ``frames_checksum`` is stored under
    ``root``, for input normalisation ``normalize`` and ``precision`` (e.g. :data:`FP32`, "bf16-mixed"): every user
    of a cache (training, ``pretrained_pca``) names it here, so they find each other's files."""
    key = cache_key(encoder, frames_checksum, f"normalize={normalize}|precision={precision}")
    return Path(root) / f"{type(encoder).__name__}-f{int(getattr(encoder, 'freeze', 0))}-{key}.pt"


def decide(encoder: nn.Module, mode: str, n_frames: int, bytes_per_frame: int, budget_mb: float) -> tuple[bool, str]:
    """Whether to cache the frozen prefix, and why (one line for the log)."""
    if mode not in CACHE_MODES:
        raise ValueError(f"backbone.frozen_cache: expected one of {', '.join(CACHE_MODES)}, got {mode!r}")
    freeze = int(getattr(encoder, "freeze", 0))
    kind = type(encoder).__name__
    if mode == "off":
        return False, "off (backbone.frozen_cache=off)"
    if freeze == 0 or not hasattr(encoder, "trainable_rest"):
        return False, "off (nothing frozen)"
    # the depth where caching pays is the backbone's (srl.backbones.registry: auto_cache_min_freeze)
    auto_from = getattr(encoder, "auto_cache_min_freeze", None)
    if mode == "auto" and freeze < (10**9 if auto_from is None else auto_from):
        return False, (f"off (auto: {kind} freeze={freeze} is below the depth where caching pays, "
                       f"{'never automatic' if auto_from is None else auto_from}; backbone.frozen_cache=on forces it)")
    need_mb = n_frames * bytes_per_frame / 2**20
    if need_mb > budget_mb:
        return False, (f"off: the frozen-prefix outputs of {n_frames} frames need {need_mb:.0f} MB, over "
                       f"backbone.frozen_cache_mb={budget_mb:g}; training through the frozen layers every step "
                       f"(raise backbone.frozen_cache_mb to cache them)")
    return True, f"on ({n_frames} frames x {bytes_per_frame / 1024:.1f} KB = {need_mb:.0f} MB, freeze={freeze})"


class FrozenPrefixCache:
    """``features[i]`` = the frozen prefix's output for frame ``i`` of the dataset."""

    def __init__(self, features: Tensor):
        self.features = features

    @property
    def nbytes(self) -> int:
        return self.features.numel() * self.features.element_size()

    def __len__(self) -> int:
        return self.features.shape[0]

    @classmethod
    def build(cls, encoder: nn.Module, frames, prepare: Callable[[Tensor], Tensor],
              batch_size: int = 256) -> FrozenPrefixCache:
        """Run the prefix over ``frames`` (uint8 ``[N, H, W, C]``, e.g. the dataset's memory map) in batches.

        ``prepare`` turns uint8 frames into the encoder input (normalisation, device, memory format); call it
        inside the same autocast context as training so that the cached values equal the uncached ones.
        """
        n = len(frames)
        out = None
        for lo in range(0, n, batch_size):
            chunk = torch.from_numpy(np.array(frames[lo:lo + batch_size]))  # a copy: memory maps are read-only
            h = prefix_output(encoder, prepare(chunk))
            if out is None:
                out = torch.empty((n, *h.shape[1:]), dtype=h.dtype, device=h.device)
            out[lo:lo + len(h)] = h
        if out is None:
            raise ValueError("FrozenPrefixCache.build: no frames")
        return cls(out)

    @classmethod
    def load_or_build(cls, path: str | Path, encoder: nn.Module, frames, prepare: Callable[[Tensor], Tensor],
                      batch_size: int = 256) -> tuple[FrozenPrefixCache, bool]:
        """The cache stored at ``path`` if it holds one for ``len(frames)`` frames, else built and written there;
        and whether it was loaded. A file that cannot be read is rebuilt (and overwritten). Jobs that start at
        once take turns to build (an exclusive lock beside the file, released when its holder ends, even by a
        crash): the first builds the file, the others wait and read it instead of building it too."""
        path = Path(path)
        if (features := _read(path, len(frames))) is not None:
            return cls(features), True
        path.parent.mkdir(parents=True, exist_ok=True)
        with _exclusive(path.with_name(f".{path.name}.lock"), path):
            if (features := _read(path, len(frames))) is not None:  # built while this job waited
                return cls(features), True
            cache = cls.build(encoder, frames, prepare, batch_size=batch_size)
            tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
            torch.save(cache.features.cpu(), tmp)
            os.replace(tmp, path)
            return cache, False

    def lookup(self, ids: Tensor, channels_last: bool = False) -> Tensor:
        h = self.features[ids.to(self.features.device)]
        if channels_last and h.ndim == 4:
            return h.contiguous(memory_format=torch.channels_last)
        return h


def _read(path: Path, n_frames: int) -> Tensor | None:
    """The stored outputs at ``path`` if the file holds ``n_frames`` rows, else None (missing, truncated, foreign)."""
    if not path.is_file():
        return None
    try:
        features = torch.load(path, map_location="cpu", weights_only=True)
    except Exception:  # a truncated or foreign file: rebuild it
        return None
    return features if isinstance(features, Tensor) and features.shape[0] == n_frames else None


@contextlib.contextmanager
def _exclusive(lock_path: Path, what: Path):
    """Hold an exclusive ``flock`` on ``lock_path`` (created if missing); says once on stderr when it waits."""
    with open(lock_path, "a") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            print(f"[srl-train] frozen-prefix cache: another job is building {what}; waiting to read it",
                  file=sys.stderr, flush=True)
            fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)
