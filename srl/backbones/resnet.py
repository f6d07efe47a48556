"""The paper's encoder: torchvision ResNet18 without its ``fc`` layer, then FC ``hidden`` (512), ReLU, FC
``state_dim``. ``freeze=X`` freezes the first X children of torchvision's ResNet (conv1, bn1, relu, maxpool,
layer1, layer2, layer3, layer4). The ImageNet weights are read by :mod:`srl.backbones.imagenet_weights`. Plain PyTorch.
"""

from __future__ import annotations

import os

import torch
from torch import Tensor, nn

from srl.backbones.base import (
    FreezableEncoder,
    check_freeze,
    check_state_dim,
    freeze_modules,
    load_checked,
    mlp_head,
    parse_pretrained,
)
from srl.backbones.imagenet_weights import load_resnet18_state_dict, resnet18_imagenet_state_dict
from srl.backbones.registry import register_backbone

__all__ = ["RESNET_CHILDREN", "ResNetEncoder"]

#: The children of torchvision's ResNet that ``freeze`` counts, in order.
RESNET_CHILDREN = ("conv1", "bn1", "relu", "maxpool", "layer1", "layer2", "layer3", "layer4")


# frozen through layer2, the prefix is most of the forward cost: caching it pays (docs/benchmarks.md)
@register_backbone("resnet18", depth=len(RESNET_CHILDREN), children="conv1, bn1, relu, maxpool, layer1..layer4",
                   pretrained=True, auto_cache_min_freeze=6)
class ResNetEncoder(FreezableEncoder):
    """torchvision ResNet18 (``fc`` removed) -> FC ``hidden`` -> ReLU -> FC ``state_dim``.

    Args:
        state_dim: size of the learned state.
        freeze: number of leading ResNet children frozen, 0..8, counted over
            :data:`RESNET_CHILDREN` (conv1, bn1, relu, maxpool, layer1..layer4). The paper uses 0
            or 3 (3 = conv1, bn1, relu).
        pretrained: ``False`` (random init), ``True`` (torchvision ImageNet weights; hub cache or
            download) or a path to a resnet18 state_dict file (``fc.*`` keys are ignored, every
            other key must match exactly).
        hidden: width of the FC layer after the backbone (512 in the paper).

    Input: float ``(N, 3, H, W)``; with pretrained weights use ``preprocess(..., "imagenet")``.
    Output: ``(N, state_dim)``.
    """

    def __init__(
        self,
        state_dim: int = 3,
        freeze: int = 3,
        pretrained: bool | str | os.PathLike = False,
        hidden: int = 512,
    ) -> None:
        super().__init__()
        from torchvision.models import resnet18  # lazy: torchvision (a slow import), only when a ResNet18 is built

        self.state_dim = check_state_dim(state_dim)
        self.freeze = check_freeze(
            freeze, len(RESNET_CHILDREN), "ResNet children (" + ", ".join(RESNET_CHILDREN) + ")"
        )
        backbone = resnet18(weights=None)
        backbone.fc = nn.Identity()
        self.backbone = backbone
        self.pretrained = pretrained = parse_pretrained(pretrained)
        if pretrained is True:
            self._load_backbone(resnet18_imagenet_state_dict(), "torchvision ResNet18_Weights.IMAGENET1K_V1")
        elif pretrained is not False:
            self._load_backbone(load_resnet18_state_dict(pretrained), repr(str(pretrained)))
        self.head = mlp_head(512, hidden, self.state_dim)
        freeze_modules(self._frozen_modules())
        self.train(self.training)

    def _load_backbone(self, sd: dict[str, Tensor], source: str) -> None:
        load_checked(self.backbone, sd, source, "a resnet18 state_dict")

    def _frozen_modules(self) -> list[nn.Module]:
        return [getattr(self.backbone, n) for n in RESNET_CHILDREN[: self.freeze]]

    def features(self, x: Tensor) -> Tensor:
        """The 512-d pooled ResNet features."""
        return self.backbone(x)

    def forward(self, x: Tensor) -> Tensor:
        return self.head(self.backbone(x))

    def trainable_rest(self, h: Tensor) -> Tensor:
        """The layers after the frozen prefix (torchvision's forward from child ``freeze`` on), then the head."""
        for name in RESNET_CHILDREN[self.freeze:]:
            h = getattr(self.backbone, name)(h)
        return self.head(self.pooled(h))

    def pooled(self, maps: Tensor) -> Tensor:
        """layer4's output maps -> the pooled, flattened 512-d features the head reads."""
        return torch.flatten(self.backbone.avgpool(maps), 1)
