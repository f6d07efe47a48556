"""Encoders and input preprocessing (plain PyTorch ``nn.Module``s).

Nothing here imports Lightning or Hydra, so the modules can be used from scripts, tests and
notebooks alike.

* :class:`ResNetEncoder` - the paper's network: torchvision ResNet18 without its ``fc`` layer,
  then FC ``hidden`` (512), ReLU, FC ``state_dim``.  ``freeze=X`` freezes the first X children of
  torchvision's ResNet (conv1, bn1, relu, maxpool, layer1, layer2, layer3, layer4): their
  parameters get ``requires_grad=False`` and every BatchNorm inside them stays in eval mode (fixed
  running statistics) even after ``.train()``.
* :class:`CNNEncoder` - a small, fast 5-block CNN for CPU work, with the same freezing semantics
  (counting conv blocks).
* The DAE baseline's decoder and wrapper live in :mod:`srl.autoencoder`.
* :func:`preprocess` - uint8 NHWC frames to float NCHW ("simple": x/255 - 0.5, "imagenet":
  per-channel ImageNet mean/std, as the paper's pretrained ResNet expects).
* :func:`build_encoder` - factory used by the configs (``backbone.name`` etc.).

The ImageNet weights are read by :mod:`srl.pretrained`.
"""

from __future__ import annotations

import operator
import os
from collections.abc import Sequence

import torch
from torch import Tensor, nn

from srl.pretrained import load_resnet18_state_dict, resnet18_imagenet_state_dict

__all__ = [
    "IMAGENET_MEAN",
    "IMAGENET_STD",
    "RESNET_CHILDREN",
    "CNNEncoder",
    "ResNetEncoder",
    "build_encoder",
    "preprocess",
]

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)

#: The children of torchvision's ResNet that ``freeze`` counts, in order.
RESNET_CHILDREN = ("conv1", "bn1", "relu", "maxpool", "layer1", "layer2", "layer3", "layer4")

ENCODER_NAMES = ("resnet18", "cnn")


# ----------------------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------------------
def _as_int(value) -> int | None:
    if isinstance(value, bool):
        return None
    try:
        return operator.index(value)  # int, numpy integers; not floats or strings
    except TypeError:
        return None


def _check_state_dim(state_dim: int) -> int:
    v = _as_int(state_dim)
    if v is None or v < 1:
        raise ValueError(f"state_dim must be an integer >= 1, got {state_dim!r}")
    return v


def _check_freeze(freeze: int, n_max: int, what: str) -> int:
    v = _as_int(freeze)
    if v is None or not 0 <= v <= n_max:
        raise ValueError(
            f"backbone.freeze must be an integer in 0..{n_max} (number of leading {what} to freeze), "
            f"got {freeze!r}"
        )
    return v


def _freeze_modules(modules: Sequence[nn.Module]) -> None:
    for m in modules:
        for p in m.parameters():
            p.requires_grad_(False)


def _mlp_head(in_features: int, hidden: int, state_dim: int) -> nn.Sequential:
    if hidden < 1:
        raise ValueError(f"hidden must be >= 1, got {hidden!r}")
    return nn.Sequential(nn.Linear(in_features, hidden), nn.ReLU(inplace=True), nn.Linear(hidden, state_dim))


class _FreezableEncoder(nn.Module):
    """Base: keeps the frozen part (``self._frozen_modules()``) in eval mode in ``train()``."""

    freeze: int

    def _frozen_modules(self) -> list[nn.Module]:  # pragma: no cover - overridden
        raise NotImplementedError

    def train(self, mode: bool = True):
        super().train(mode)
        # Frozen layers behave as fixed feature extractors: BatchNorm uses (and keeps) its running
        # statistics, dropout-like layers (none here) would be off.
        for m in self._frozen_modules():
            m.eval()
        return self

    def trainable_parameter_names(self) -> list[str]:
        return [n for n, p in self.named_parameters() if p.requires_grad]

    # ``forward(x) == trainable_rest(frozen_prefix(x))``: the frozen prefix has no trainable parameter and
    # its BatchNorms stay in eval mode, so its output is a fixed function of the input (srl.feature_cache).
    def frozen_prefix(self, x: Tensor) -> Tensor:
        for m in self._frozen_modules():
            x = m(x)
        return x

    def trainable_rest(self, h: Tensor) -> Tensor:  # pragma: no cover - overridden
        raise NotImplementedError


# ----------------------------------------------------------------------------------------------
# encoders
# ----------------------------------------------------------------------------------------------
class ResNetEncoder(_FreezableEncoder):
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
        from torchvision.models import resnet18

        self.state_dim = _check_state_dim(state_dim)
        self.freeze = _check_freeze(
            freeze, len(RESNET_CHILDREN), "ResNet children (" + ", ".join(RESNET_CHILDREN) + ")"
        )
        backbone = resnet18(weights=None)
        backbone.fc = nn.Identity()
        self.backbone = backbone
        self.pretrained = pretrained if isinstance(pretrained, bool) else str(pretrained)
        if pretrained is True:
            self._load_backbone(resnet18_imagenet_state_dict(), "torchvision ResNet18_Weights.IMAGENET1K_V1")
        elif pretrained is not False and pretrained is not None:
            if isinstance(pretrained, str) and pretrained.strip().lower() in ("", "false", "none", "null"):
                self.pretrained = False
            else:
                self._load_backbone(load_resnet18_state_dict(pretrained), repr(str(pretrained)))
        self.head = _mlp_head(512, hidden, self.state_dim)
        _freeze_modules(self._frozen_modules())
        self.train(self.training)

    def _load_backbone(self, sd: dict[str, Tensor], source: str) -> None:
        expected = set(self.backbone.state_dict().keys())
        got = set(sd.keys())
        missing, unexpected = sorted(expected - got), sorted(got - expected)
        if missing or unexpected:
            raise RuntimeError(
                f"backbone.pretrained: {source} is not a resnet18 state_dict: "
                f"missing keys {missing[:10]}{' ...' if len(missing) > 10 else ''}, "
                f"unexpected keys {unexpected[:10]}{' ...' if len(unexpected) > 10 else ''}"
            )
        try:
            self.backbone.load_state_dict(sd, strict=True)
        except RuntimeError as e:  # shape mismatches
            raise RuntimeError(f"backbone.pretrained: cannot load {source}: {e}") from e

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
        return self.head(torch.flatten(self.backbone.avgpool(h), 1))


class CNNEncoder(_FreezableEncoder):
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
        self.state_dim = _check_state_dim(state_dim)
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
        self.freeze = _check_freeze(freeze, len(channels), "conv blocks")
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
        self.head = _mlp_head(c_in * pool_size * pool_size, hidden, self.state_dim)
        _freeze_modules(self._frozen_modules())
        self.train(self.training)

    def _frozen_modules(self) -> list[nn.Module]:
        return list(self.blocks[: self.freeze])

    def features(self, x: Tensor) -> Tensor:
        return torch.flatten(self.pool(self.blocks(x)), 1)

    def forward(self, x: Tensor) -> Tensor:
        return self.head(self.features(x))

    def trainable_rest(self, h: Tensor) -> Tensor:
        return self.head(torch.flatten(self.pool(self.blocks[self.freeze:](h)), 1))


# ----------------------------------------------------------------------------------------------
# preprocessing / factory
# ----------------------------------------------------------------------------------------------
def preprocess(frames: Tensor, mode: str = "simple", channels_last: bool = False) -> Tensor:
    """uint8 ``(..., H, W, C)`` frames -> float32 ``(..., C, H, W)``.

    ``mode="simple"``: ``x / 255 - 0.5``; ``mode="imagenet"``: ``(x / 255 - mean) / std`` with the
    ImageNet per-channel statistics (what torchvision's pretrained ResNet expects; the paper).
    ``channels_last=True`` returns a 4-d tensor in ``torch.channels_last`` memory format (free:
    NHWC input already has that layout); otherwise the result is contiguous NCHW.
    Runs on the frames' device.
    """
    if not isinstance(frames, Tensor):
        raise TypeError(f"preprocess expects a torch.Tensor, got {type(frames)}")
    if frames.dtype != torch.uint8:
        raise TypeError(f"preprocess expects uint8 frames (..., H, W, C), got {frames.dtype}")
    if frames.ndim < 3:
        raise ValueError(f"preprocess expects (..., H, W, C) frames, got shape {tuple(frames.shape)}")
    x = frames.movedim(-1, -3).float()  # keeps the NHWC strides (channels-last layout)
    if mode == "simple":
        x = x.mul_(1.0 / 255.0).sub_(0.5)
    elif mode == "imagenet":
        if x.shape[-3] != 3:
            raise ValueError(f"imagenet normalisation needs 3 channels, got {x.shape[-3]}")
        mean = torch.tensor(IMAGENET_MEAN, device=x.device).view(3, 1, 1)
        inv_std = 1.0 / (255.0 * torch.tensor(IMAGENET_STD, device=x.device).view(3, 1, 1))
        x = x.mul_(inv_std).sub_(mean * 255.0 * inv_std)
    else:
        raise ValueError(f"preprocess mode must be 'simple' or 'imagenet', got {mode!r}")
    if channels_last:
        if x.ndim != 4:
            raise ValueError("channels_last needs 4-d (N, H, W, C) frames")
        return x.contiguous(memory_format=torch.channels_last)
    return x.contiguous()


def build_encoder(
    name: str = "resnet18",
    state_dim: int = 3,
    freeze: int = 0,
    pretrained: bool | str | os.PathLike = False,
    **kw,
) -> nn.Module:
    """Encoder factory: ``name`` in ("resnet18", "cnn"); extra keyword args go to the class
    (ResNet: ``hidden``; CNN: ``channels``, ``hidden``, ``strides``, ``pool_size``)."""
    _check_state_dim(state_dim)
    key = str(name).lower()
    if key in ("resnet18", "resnet"):
        return ResNetEncoder(state_dim=state_dim, freeze=freeze, pretrained=pretrained, **kw)
    if key in ("cnn", "small_cnn"):
        if pretrained not in (False, None, "", "false", "none", "null"):
            raise ValueError(
                f"backbone.pretrained={pretrained!r}: the 'cnn' encoder has no pretrained weights"
            )
        return CNNEncoder(state_dim=state_dim, freeze=freeze, **kw)
    raise ValueError(f"unknown encoder backbone.name={name!r}; expected one of {ENCODER_NAMES}")
