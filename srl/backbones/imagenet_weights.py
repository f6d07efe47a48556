"""The ImageNet ResNet18 weights of the paper profile (``backbone.pretrained``).

* :func:`resnet18_imagenet_state_dict` - torchvision's ``IMAGENET1K_V1`` weights from the torch hub cache, else a
  download; offline, one clear error saying where to put the file.
* :func:`load_resnet18_state_dict` - a resnet18 state_dict from a file.

Both drop the ``fc`` layer (the encoder has its own head).  No Lightning or Hydra here.
"""

from __future__ import annotations

import os
from pathlib import Path

import torch
from torch import Tensor

__all__ = ["load_resnet18_state_dict", "resnet18_imagenet_state_dict"]


def _strip_fc_and_unwrap(sd: dict, source: str) -> dict[str, Tensor]:
    if isinstance(sd, dict) and "state_dict" in sd and isinstance(sd["state_dict"], dict):
        sd = sd["state_dict"]
    if not isinstance(sd, dict):
        raise RuntimeError(f"{source}: expected a resnet18 state_dict (a dict of tensors), got {type(sd)}")
    return {k: v for k, v in sd.items() if not (k.startswith("fc.") or k == "fc")}


def load_resnet18_state_dict(path: str | os.PathLike) -> dict[str, Tensor]:
    """Read a torchvision resnet18 state_dict from ``path``; ``fc.*`` keys are dropped."""
    p = Path(path).expanduser()
    if not p.is_file():
        raise FileNotFoundError(
            f"backbone.pretrained: weights file {str(p)!r} does not exist (expected a torchvision "
            "resnet18 state_dict, e.g. resnet18-f37072fd.pth)"
        )
    try:
        sd = torch.load(p, map_location="cpu", weights_only=True)
    except Exception as e:  # corrupt / not a torch file
        raise RuntimeError(f"backbone.pretrained: could not read weights file {str(p)!r}: {e}") from e
    return _strip_fc_and_unwrap(sd, repr(str(p)))


def resnet18_imagenet_state_dict() -> dict[str, Tensor]:
    """torchvision's ImageNet resnet18 weights (``ResNet18_Weights.IMAGENET1K_V1``), ``fc`` dropped.

    Looks in the torch hub cache first (``torch.hub.get_dir()/checkpoints/<file>``), then tries
    to download.  Offline, raises one RuntimeError saying how to provide the file.
    """
    from torchvision.models import (
        ResNet18_Weights,  # lazy: torchvision (a slow import), only to fetch the ResNet18 weights
    )

    url = ResNet18_Weights.IMAGENET1K_V1.url
    filename = os.path.basename(url)
    cached = Path(torch.hub.get_dir()) / "checkpoints" / filename
    if cached.is_file():
        return load_resnet18_state_dict(cached)
    try:
        sd = torch.hub.load_state_dict_from_url(url, map_location="cpu", progress=False, check_hash=True)
    except Exception as e:
        raise RuntimeError(
            f"backbone.pretrained=true: could not download the ImageNet resnet18 weights from {url} "
            f"({type(e).__name__}: {e}). This machine is probably offline. Either copy the file to "
            f"the torch hub cache, {str(cached)!r} (torch.hub.get_dir()/checkpoints/{filename}; set "
            f"TORCH_HOME to move it), or pass the file directly: "
            f"backbone.pretrained=/path/to/{filename}"
        ) from e
    return _strip_fc_and_unwrap(sd, url)
