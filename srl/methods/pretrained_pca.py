"""``method=pretrained_pca``: no training; the frozen ImageNet features of ``method.backbone`` reduced by PCA to
``state_dim`` (:mod:`srl.pretrained_features`), fitted on the training frames only; ``srl-evaluate`` refits it
(deterministic)."""

from __future__ import annotations

from hydra.utils import to_absolute_path

from srl.methods.registry import Method, register_method
from srl.pretrained_features import PretrainedPCA, check_backbone


def _build(cfg, dm, encoder: dict) -> PretrainedPCA:
    weights = cfg.method.get("pretrained", True)
    if isinstance(weights, str) and weights.lower() not in ("true", "false"):
        weights = to_absolute_path(weights)
    return PretrainedPCA(int(cfg.state_dim), backbone=str(cfg.method.backbone), normalize=str(cfg.method.normalize),
                         pool_size=int(cfg.method.get("pool_size", 1)), pretrained=weights).fit(
        dm.data.frames, dm.train_frames)


def _check(cfg) -> None:
    check_backbone(cfg.method.get("backbone"))
    if cfg.method.get("normalize") not in ("imagenet", "simple"):
        raise ValueError(f"method.normalize: expected imagenet or simple, got {cfg.method.get('normalize')!r}")


register_method(Method("pretrained_pca", data="frames", trains=False, build=_build, refit=True, check=_check))
