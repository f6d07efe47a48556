"""A representation with no training that a user would pick instead of learning one: the frozen features of an
ImageNet-pretrained encoder (the way R3M-style frozen visual representations are used), reduced by PCA to
``state_dim`` fitted on the training frames only. Plain PyTorch and numpy (no Lightning or Hydra).
"""

from __future__ import annotations

import inspect

import numpy as np
import torch

from srl.backbones import BACKBONES, build_encoder, preprocess
from srl.baselines import PCA

__all__ = ["PretrainedPCA", "check_backbone"]


def check_backbone(name) -> None:
    """A ValueError naming ``method.backbone`` unless ``name`` is a registered backbone with pretrained weights."""
    if name not in BACKBONES or not BACKBONES[name].pretrained:
        known = ", ".join(n for n, b in BACKBONES.items() if b.pretrained)
        raise ValueError(f"method.backbone: {name!r} has no pretrained weights; expected one of {known}")


class PretrainedPCA:
    """Frames -> the pooled features of ``backbone`` (ImageNet weights, every child frozen, eval mode) -> the top
    ``state_dim`` principal components of the training frames' features. The ``eval()``/``encode()`` interface of
    the trained modules, so :func:`srl.evaluation.encode_frames` evaluates it like an encoder."""

    def __init__(self, state_dim: int, backbone: str = "efficientnet_lite0", normalize: str = "imagenet",
                 pool_size: int = 1, pretrained=True, batch_size: int = 256):
        check_backbone(backbone)
        spec = BACKBONES[backbone]
        self.backbone, self.normalize, self.state_dim = backbone, normalize, int(state_dim)
        kw = {"pool_size": int(pool_size)} if "pool_size" in inspect.signature(spec.cls).parameters else {}
        self.encoder = build_encoder(backbone, state_dim=1, freeze=spec.depth, pretrained=pretrained,
                                     normalize=normalize, **kw).eval().requires_grad_(False)
        self.batch_size = int(batch_size)
        self.pca = PCA(self.state_dim)

    @torch.no_grad()
    def features(self, frames) -> np.ndarray:
        """uint8 frames ``(N, H, W, 3)`` (a tensor, an array or a memory map) -> float32 features ``(N, F)``."""
        out = []
        for lo in range(0, len(frames), self.batch_size):
            chunk = frames[lo:lo + self.batch_size]
            x = chunk if isinstance(chunk, torch.Tensor) else torch.from_numpy(np.array(chunk))
            out.append(self.encoder.features(preprocess(x.cpu(), self.normalize)).float().numpy())
        if not out:
            raise ValueError("no frames")
        return np.concatenate(out)

    def fit(self, frames, train_index) -> PretrainedPCA:
        """Fit the PCA on the features of ``frames[train_index]`` (the training frames only). The features of every
        frame are computed once here and kept: :meth:`encode_batch` on a batch of the same dataset reads them."""
        idx = np.asarray(train_index, dtype=np.int64)
        self._features = self.features(frames)
        self.pca.fit(self._features[idx])
        return self

    def eval(self) -> PretrainedPCA:
        return self

    def encode_batch(self, batch: dict) -> torch.Tensor:
        """A frames batch of the fitted dataset (``frames`` + its indices in ``index``): from the kept features."""
        kept, ids = getattr(self, "_features", None), batch.get("index")
        if kept is None or ids is None:
            return self.encode(batch["frames"])
        return torch.from_numpy(self.pca.transform(kept[np.asarray(ids, dtype=np.int64)]))

    def encode(self, frames) -> torch.Tensor:
        return torch.from_numpy(self.pca.transform(self.features(frames)))

    def describe(self) -> dict:
        return {"method": "pretrained_pca", "backbone": self.backbone, "state_dim": self.state_dim,
                "features": int(self.pca.mean.shape[0]) if self.pca.mean is not None else None,
                "explained_variance": None if self.pca.explained_variance is None
                else self.pca.explained_variance.tolist()}
