"""Representations with no training, the bars the priors must clear (the paper reports neither): the ground truth
itself (the floor row, ``ground_truth``), a random encoder (the chance row, ``untrained``), and

- ``pixels``: the raw image, downsampled by block averaging to ``resolution`` px per side, flattened to a
  vector of ``resolution² × 3`` values in [0, 1].  Default 16 px (768 values): small enough that the exact
  kd-tree neighbour search of the metrics stays tractable on every dataset (64 px would be 12 288 values:
  the kNN of table 4's 18 750 frames would take hours on 2 cores), large enough that the robot or the arm
  still changes the pixels it covers (block averaging keeps every pixel's contribution, unlike subsampling).
- ``pca``: principal component analysis of the training images (downsampled to ``resolution`` px, default
  32), fitted on the training sequences' frames only and applied to every frame: the top ``state_dim``
  principal components.  Components have a fixed sign (largest-magnitude loading positive), so a fit is
  reproducible.

The pixels and PCA are pure numpy (and torch only to accept tensors in :meth:`FixedRepresentation.encode`).
"""

from __future__ import annotations

import numpy as np
import torch

from srl.methods.encoder import EncoderModule
from srl.methods.registry import Method, register_method

#: the fixed representations of images, by method name: (default resolution, whether PCA reduces the pixels);
#: filled by :func:`register_fixed` below
FIXED: dict[str, tuple[int, bool]] = {}


def downsample(frames, resolution: int) -> np.ndarray:
    """uint8 frames ``(N, H, W, C)`` -> float32 ``(N, resolution² · C)`` in [0, 1], by block averaging.

    ``H`` and ``W`` must be multiples of ``resolution``; ``resolution == H`` keeps the image as it is.
    """
    x = np.asarray(frames)
    if x.ndim != 4:
        raise ValueError(f"expected frames (N, H, W, C), got shape {x.shape}")
    n, h, w, c = x.shape
    r = int(resolution)
    if r < 1 or h % r or w % r:
        raise ValueError(f"method.resolution: {r} does not divide the image size {h}x{w}")
    blocks = x.reshape(n, r, h // r, r, w // r, c).astype(np.float32)
    return (blocks.mean(axis=(2, 4)) / 255.0).reshape(n, r * r * c)


def downsample_chunked(frames, resolution: int, index=None, chunk: int = 2048) -> np.ndarray:
    """:func:`downsample` of ``frames[index]`` (all frames without ``index``), read ``chunk`` frames at a time
    (the dataset's frames are a memory map: this never loads them all)."""
    idx = np.arange(len(frames)) if index is None else np.asarray(index, dtype=np.int64)
    parts = [downsample(frames[idx[i:i + chunk]], resolution) for i in range(0, len(idx), chunk)]
    if not parts:
        raise ValueError("no frames to downsample")
    return np.concatenate(parts)


def pixel_weights(frames, index, floor: float = 0.02, chunk: int = 2048) -> np.ndarray:
    """Per-pixel reconstruction weights from the training frames ``frames[index]``: w = σ + floor, σ the pixel's
    standard deviation over the frames (in [0, 1] units), normalised to mean(w²) = 1; shape (C, H, W).

    The autoencoder's option ``method.pixel_weighting`` (#8 §5): a plain MSE on the whole image barely feels a
    small moving object (the mobile robot covers ~0.6 % of the pixels of a constant room), and the
    reconstruction converges to the empty room.  Weighting each pixel's error by how much that pixel varies
    over the training images makes the pixels that change count more; ``floor`` (5 grey levels) keeps a
    weight on the pixels that never change.  Images only: no ground truth.
    """
    idx = np.asarray(index, dtype=np.int64)
    total = total_sq = None
    for i in range(0, len(idx), chunk):
        x = np.asarray(frames[idx[i:i + chunk]], dtype=np.float64) / 255.0
        s, sq = x.sum(0), (x * x).sum(0)
        total, total_sq = (s, sq) if total is None else (total + s, total_sq + sq)
    if total is None:
        raise ValueError("pixel_weights: no training frames")
    mean = total / len(idx)
    std = np.sqrt(np.maximum(total_sq / len(idx) - mean * mean, 0.0))
    w = std + float(floor)
    w /= np.sqrt((w * w).mean())
    return np.moveaxis(w, -1, 0).astype(np.float32)  # (H, W, C) -> (C, H, W)


class PCA:
    """Principal components of the rows of ``x`` (centred on their mean); ``fit`` then ``transform``."""

    def __init__(self, n_components: int):
        if int(n_components) < 1:
            raise ValueError(f"n_components must be >= 1, got {n_components}")
        self.k = int(n_components)
        self.mean = self.components = self.explained_variance = None

    def fit(self, x: np.ndarray) -> PCA:
        x = np.asarray(x, dtype=np.float64)
        n, d = x.shape
        if self.k > min(n, d):
            raise ValueError(f"state_dim {self.k} > min(frames, features) = {min(n, d)} for PCA")
        self.mean = x.mean(0)
        xc = x - self.mean
        if d <= n:  # d × d covariance
            evals, evecs = np.linalg.eigh(xc.T @ xc / max(n - 1, 1))
            order = np.argsort(evals)[::-1][:self.k]
            comps = evecs[:, order].T
            var = evals[order]
        else:  # n × n Gram matrix: the same components, cheaper when features outnumber frames
            evals, evecs = np.linalg.eigh(xc @ xc.T / max(n - 1, 1))
            order = np.argsort(evals)[::-1][:self.k]
            comps = (xc.T @ evecs[:, order]).T
            comps /= np.linalg.norm(comps, axis=1, keepdims=True) + 1e-300
            var = evals[order]
        rows = np.arange(self.k)
        sign = np.sign(comps[rows, np.abs(comps).argmax(1)])
        self.components = comps * np.where(sign == 0, 1.0, sign)[:, None]
        self.explained_variance = np.maximum(var, 0.0)
        return self

    def transform(self, x: np.ndarray) -> np.ndarray:
        if self.components is None:
            raise RuntimeError("PCA.transform before fit")
        return ((np.asarray(x, dtype=np.float64) - self.mean) @ self.components.T).astype(np.float32)


class FixedRepresentation:
    """A frame -> state map with no training, with the ``eval()``/``encode()`` interface of the trained
    modules, so :func:`srl.report.evaluation.encode_frames` evaluates it like an encoder."""

    def __init__(self, method: str, state_dim: int, resolution: int | None = None):
        if method not in FIXED:
            raise ValueError(f"method.name: {method!r} is not a fixed representation ({', '.join(FIXED)})")
        default_resolution, reduced = FIXED[method]
        self.method, self.state_dim = method, int(state_dim)
        self.resolution = int(resolution or default_resolution)
        self.pca = PCA(self.state_dim) if reduced else None

    def fit(self, frames, train_index) -> FixedRepresentation:
        """PCA: fit on ``frames[train_index]`` (the training frames only); pixels: nothing to fit."""
        if self.pca is not None:
            self.pca.fit(downsample_chunked(frames, self.resolution, train_index))
        return self

    def eval(self) -> FixedRepresentation:
        return self

    def encode(self, frames) -> torch.Tensor:
        x = frames.cpu().numpy() if isinstance(frames, torch.Tensor) else np.asarray(frames)
        z = downsample(x, self.resolution)
        return torch.from_numpy(self.pca.transform(z) if self.pca is not None else z)

    def describe(self) -> dict:
        out = {"method": self.method, "resolution": self.resolution,
               "state_dim": self.state_dim if self.pca is not None else None}
        if self.pca is not None:
            out["explained_variance"] = self.pca.explained_variance.tolist()
        return out

def _untrained(cfg, dm, encoder: dict, settings=None) -> EncoderModule:
    return EncoderModule(**encoder)


def _fixed(cfg, dm, encoder: dict, settings=None) -> FixedRepresentation:
    """Pixels / PCA; PCA is fitted on the training frames only."""
    return FixedRepresentation(cfg.method.name, int(cfg.state_dim), cfg.method.get("resolution")).fit(
        dm.data.frames, dm.train_frames)


register_method(Method("ground_truth", data="transitions", trains=False, uses_labels=True))
register_method(Method("untrained", data="transitions", trains=False, build=_untrained, module=EncoderModule))
def register_fixed(name: str, resolution: int, pca: bool) -> None:
    """A fixed representation of the images as the method ``name``: downsampled to ``resolution`` px (the default
    of ``method.resolution``), then reduced by PCA fitted on the training frames when ``pca``."""
    FIXED[name] = (int(resolution), bool(pca))
    register_method(Method(name, data="frames", trains=False, build=_fixed, refit=True))


register_fixed("pixels", resolution=16, pca=False)
register_fixed("pca", resolution=32, pca=True)
