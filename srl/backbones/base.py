"""What every encoder shares (plain PyTorch): the freezing semantics, the MLP head, argument checks, and
the input preprocessing.

* :class:`FreezableEncoder` - base class: ``freeze`` leading children of the network are frozen (no grad, their
  BatchNorms kept in eval mode even after ``.train()``), and ``forward(x) == trainable_rest(frozen_prefix(x))``,
  the contract :mod:`srl.backbones.feature_cache` relies on.
* :func:`preprocess` - uint8 NHWC frames to float NCHW ("simple": x/255 - 0.5, "imagenet": per-channel
  ImageNet mean/std, as the pretrained encoders expect).

No Lightning or Hydra here.
"""

from __future__ import annotations

import operator
from collections.abc import Sequence

import torch
from torch import Tensor, nn

__all__ = ["IMAGENET_MEAN", "IMAGENET_STD", "FreezableEncoder", "check_freeze", "check_state_dim", "freeze_modules",
           "load_checked", "mlp_head", "parse_pretrained", "preprocess"]

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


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


def parse_pretrained(value) -> bool | str:
    """``backbone.pretrained`` (or ``method.pretrained``) as the encoders take it: False for no weights (False, None,
    or a string "", "false", "none", "null" from the command line), True for the backbone's own ImageNet weights
    (True or "true"), else the path of a weights file, as a string."""
    if value is None or value is False:
        return False
    if value is True:
        return True
    text = str(value).strip()
    if text.lower() in ("", "false", "none", "null"):
        return False
    return True if text.lower() == "true" else text


def check_state_dim(state_dim: int) -> int:
    v = _as_int(state_dim)
    if v is None or v < 1:
        raise ValueError(f"state_dim must be an integer >= 1, got {state_dim!r}")
    return v


def check_freeze(freeze: int, n_max: int, what: str) -> int:
    v = _as_int(freeze)
    if v is None or not 0 <= v <= n_max:
        raise ValueError(
            f"backbone.freeze must be an integer in 0..{n_max} (number of leading {what} to freeze), "
            f"got {freeze!r}"
        )
    return v


def freeze_modules(modules: Sequence[nn.Module]) -> None:
    for m in modules:
        for p in m.parameters():
            p.requires_grad_(False)


def mlp_head(in_features: int, hidden: int, state_dim: int) -> nn.Sequential:
    if hidden < 1:
        raise ValueError(f"hidden must be >= 1, got {hidden!r}")
    return nn.Sequential(nn.Linear(in_features, hidden), nn.ReLU(inplace=True), nn.Linear(hidden, state_dim))


def load_checked(module: nn.Module, sd: dict[str, Tensor], source: str, what: str) -> None:
    """``module.load_state_dict(sd, strict=True)`` with one error naming ``backbone.pretrained``, the ``source``
    and the first missing / unexpected keys (``what``: the kind of state dict expected, for the message)."""
    expected, got = set(module.state_dict().keys()), set(sd.keys())
    missing, unexpected = sorted(expected - got), sorted(got - expected)
    if missing or unexpected:
        raise RuntimeError(
            f"backbone.pretrained: {source} is not {what}: "
            f"missing keys {missing[:10]}{' ...' if len(missing) > 10 else ''}, "
            f"unexpected keys {unexpected[:10]}{' ...' if len(unexpected) > 10 else ''}"
        )
    try:
        module.load_state_dict(sd, strict=True)
    except RuntimeError as e:  # shape mismatches
        raise RuntimeError(f"backbone.pretrained: cannot load {source}: {e}") from e


class FreezableEncoder(nn.Module):
    """Base: keeps the frozen part (``self._frozen_modules()``) in eval mode in ``train()``.

    ``auto_cache_min_freeze``: the freeze depth from which ``backbone.frozen_cache=auto`` caches the frozen
    prefix (None: never automatic); set by :func:`srl.backbones.registry.register_backbone`.
    """

    freeze: int
    auto_cache_min_freeze: int | None = None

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
    # its BatchNorms stay in eval mode, so its output is a fixed function of the input (srl.backbones.feature_cache).
    def frozen_prefix(self, x: Tensor) -> Tensor:
        for m in self._frozen_modules():
            x = m(x)
        return x

    def trainable_rest(self, h: Tensor) -> Tensor:  # pragma: no cover - overridden
        raise NotImplementedError


# ----------------------------------------------------------------------------------------------
# preprocessing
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
