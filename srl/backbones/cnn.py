"""A small, fast 5-block CNN for CPU work, with the ResNet's freezing semantics (counting conv blocks).
Plain PyTorch."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn

from srl.backbones.base import FreezableEncoder, check_freeze, check_state_dim, freeze_modules, mlp_head
from srl.backbones.registry import register_backbone

__all__ = ["CNNEncoder"]


# its blocks are cheap and its prefix maps large: the frozen-prefix cache is never automatic
@register_backbone("cnn", depth=5, children="its 5 conv blocks", default=True)
class CNNEncoder(FreezableEncoder):
    """Small CNN for CPU work: 5 blocks (conv3x3, BN, ReLU), pool, FC ``hidden``, ReLU, FC.

    Blocks use ``strides``; the default (2, 2, 2, 2, 1) downsamples by 16 like "stride 2 x4"
    (64 px -> 4x4 maps) but does it in the *first* four blocks: measured here ~5x faster on CPU
    than (1, 2, 2, 2, 2), whose full-resolution first block dominates the cost (~240 vs ~1100+
    img/s fwd+bwd, fp32, 2 threads, batch 64 at 64 px).

    The last maps are average-pooled to ``pool_size x pool_size`` and flattened: ``pool_size=1``
    is global average pooling (as ResNet); the default 2 keeps a coarse spatial layout, which
    should help regressing positions (not measured), at negligible cost. Works for any input size.

    ``freeze`` counts the conv blocks (0..5), with the ResNet semantics (no grad, BN in eval).
    """

    def __init__(
        self,
        state_dim: int = 3,
        channels: Sequence[int] = (32, 64, 64, 128, 128),
        hidden: int = 512,
        freeze: int = 0,
        strides: Sequence[int] | None = None,
        pool_size: int = 2,
        in_channels: int = 3,
    ) -> None:
        super().__init__()
        self.state_dim = check_state_dim(state_dim)
        channels = tuple(int(c) for c in channels)
        if len(channels) < 1 or min(channels) < 1:
            raise ValueError(f"channels must be a non-empty sequence of positive ints, got {channels!r}")
        if strides is None:
            strides = (2,) * min(4, len(channels)) + (1,) * max(0, len(channels) - 4)
        strides = tuple(int(s) for s in strides)
        if len(strides) != len(channels):
            raise ValueError(f"strides {strides} must have one entry per block (channels {channels})")
        if pool_size < 1:
            raise ValueError(f"pool_size must be >= 1, got {pool_size!r}")
        self.freeze = check_freeze(freeze, len(channels), "conv blocks")
        blocks = []
        c_in = in_channels
        for c, s in zip(channels, strides, strict=True):
            blocks.append(
                nn.Sequential(
                    nn.Conv2d(c_in, c, 3, stride=s, padding=1, bias=False),
                    nn.BatchNorm2d(c),
                    nn.ReLU(inplace=True),
                )
            )
            c_in = c
        self.blocks = nn.Sequential(*blocks)
        self.pool = nn.AdaptiveAvgPool2d(pool_size)
        self.head = mlp_head(c_in * pool_size * pool_size, hidden, self.state_dim)
        freeze_modules(self._frozen_modules())
        self.train(self.training)

    def _frozen_modules(self) -> list[nn.Module]:
        return list(self.blocks[: self.freeze])

    def features(self, x: Tensor) -> Tensor:
        return torch.flatten(self.pool(self.blocks(x)), 1)

    def forward(self, x: Tensor) -> Tensor:
        return self.head(self.features(x))

    def trainable_rest(self, h: Tensor) -> Tensor:
        return self.head(torch.flatten(self.pool(self.blocks[self.freeze:](h)), 1))
