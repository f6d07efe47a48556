"""``method=pretrained_pca``: no training; the frozen ImageNet features of ``method.backbone`` reduced by PCA to
``state_dim`` (:mod:`srl.pretrained_features`), fitted on the training frames only; ``srl-evaluate`` refits it
(deterministic). With ``backbone.frozen_cache_dir`` its trunk outputs come from (or go to) the frozen-prefix cache
that the trained columns with the whole trunk frozen share (``backbone.frozen_cache``, ``backbone.frozen_cache_mb``)."""

from __future__ import annotations

from hydra.utils import to_absolute_path

from srl.methods.registry import Method, register_method
from srl.pretrained_features import PretrainedPCA, check_backbone


def _build(cfg, dm, encoder: dict) -> PretrainedPCA:
    weights = cfg.method.get("pretrained", True)
    if isinstance(weights, str) and weights.lower() not in ("true", "false"):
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
