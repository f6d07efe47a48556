"""``method=pretrained_pca``: no training; the frozen ImageNet features of ``method.backbone`` reduced by PCA to
``state_dim`` (:class:`PretrainedPCA`), fitted on the training frames only; ``srl-evaluate`` refits it
(deterministic). With ``backbone.frozen_cache_dir`` its trunk outputs come from (or go to) the frozen-prefix cache
that the trained columns with the whole trunk frozen share (``backbone.frozen_cache``, ``backbone.frozen_cache_mb``).

It is the representation with no training that a user would pick instead of learning one: the frozen features of an
ImageNet-pretrained encoder (the way R3M-style frozen visual representations are used), reduced by PCA to
``state_dim`` fitted on the training frames only. Plain PyTorch and numpy (no Lightning or Hydra).

Its trunk is the whole frozen trunk of the trained columns whose backbone is frozen to the same depth, so with a
``cache_dir`` it reads (or writes) the same float32 frozen-prefix cache file (:mod:`srl.backbones.feature_cache`)
instead of
running the trunk over every frame again.
"""

from __future__ import annotations

import inspect

import numpy as np
import torch
from hydra.utils import to_absolute_path

from srl.backbones import BACKBONES, build_encoder, parse_pretrained, preprocess
from srl.backbones.feature_cache import FP32, FrozenPrefixCache, cache_file, decide
from srl.methods.fixed import PCA
from srl.methods.registry import Method, register_method

__all__ = ["PretrainedPCA", "check_backbone"]


def check_backbone(name) -> None:
    """A ValueError naming ``method.backbone`` unless ``name`` is a registered backbone with pretrained weights."""
    if name not in BACKBONES or not BACKBONES[name].pretrained:
        known = ", ".join(n for n, b in BACKBONES.items() if b.pretrained)
        raise ValueError(f"method.backbone: {name!r} has no pretrained weights; expected one of {known}")


class PretrainedPCA:
    """Frames -> the pooled features of ``backbone`` (ImageNet weights, every child frozen, eval mode) -> the top
    ``state_dim`` principal components of the training frames' features. The ``eval()``/``encode()`` interface of
    the trained modules, so :func:`srl.report.evaluation.encode_frames` evaluates it like an encoder."""

    def __init__(self, state_dim: int, backbone: str, normalize: str = "imagenet",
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

    def cached_features(self, frames, cache_dir, frames_checksum: str, mode: str = "auto",
                        budget_mb: float = 1024.0) -> tuple[np.ndarray | None, str]:
        """The features of every frame from the float32 frozen-trunk cache of these frames under ``cache_dir`` (built
        and written there when missing, for the next user), or None when the cache is off or over ``budget_mb``
        (the rules of :func:`srl.backbones.feature_cache.decide`); and one line saying which."""
        enc = self.encoder
        with torch.no_grad():
            one = enc.frozen_prefix(preprocess(torch.from_numpy(np.array(frames[:1])), self.normalize))
        use, why = decide(enc, mode, len(frames), one[0].numel() * one.element_size(), budget_mb)
        if not use:
            return None, why
        path = cache_file(cache_dir, enc, frames_checksum, self.normalize, FP32)
        cache, loaded = FrozenPrefixCache.load_or_build(
            path, enc, frames, lambda x: preprocess(x, self.normalize), batch_size=self.batch_size)
        with torch.no_grad():
            out = [enc.pooled(cache.features[lo:lo + self.batch_size].float()).numpy()
                   for lo in range(0, len(cache), self.batch_size)]
        return np.concatenate(out), f"{why}; {'read from' if loaded else 'written to'} {path}"

    def fit(self, frames, train_index, cache_dir=None, frames_checksum: str | None = None, cache_mode: str = "auto",
            cache_mb: float = 1024.0) -> PretrainedPCA:
        """Fit the PCA on the features of ``frames[train_index]`` (the training frames only). The features of every
        frame are computed once here (or read from the frozen-trunk cache: :meth:`cached_features`, when
        ``cache_dir`` and ``frames_checksum`` are given) and kept: :meth:`encode_batch` on a batch of the same
        dataset reads them."""
        idx = np.asarray(train_index, dtype=np.int64)
        kept = None
        if cache_dir and frames_checksum and cache_mode != "off":
            kept, why = self.cached_features(frames, cache_dir, frames_checksum, cache_mode, cache_mb)
            print(f"[srl-train] pretrained_pca: frozen-trunk cache {why}")
        self._features = self.features(frames) if kept is None else kept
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

def _build(cfg, dm, encoder: dict, settings=None) -> PretrainedPCA:
    weights = parse_pretrained(cfg.method.get("pretrained", True))
    if isinstance(weights, str):  # a weights file, relative to where the command was run
        weights = to_absolute_path(weights)
    root = cfg.backbone.get("frozen_cache_dir")
    return PretrainedPCA(int(cfg.state_dim), backbone=str(cfg.method.backbone), normalize=str(cfg.method.normalize),
                         pool_size=int(cfg.method.get("pool_size", 1)), pretrained=weights).fit(
        dm.data.frames, dm.train_frames, cache_dir=to_absolute_path(str(root)) if root else None,
        frames_checksum=((dm.data.meta or {}).get("checksums") or {}).get("frames.npy"),
        cache_mode=str(cfg.backbone.get("frozen_cache", "auto")),
        cache_mb=float(cfg.backbone.get("frozen_cache_mb", 1024)))


def _check(cfg) -> None:
    check_backbone(cfg.method.get("backbone"))
    if cfg.method.get("normalize") not in ("imagenet", "simple"):
        raise ValueError(f"method.normalize: expected imagenet or simple, got {cfg.method.get('normalize')!r}")


register_method(Method("pretrained_pca", data="frames", trains=False, build=_build, refit=True, check=_check))
