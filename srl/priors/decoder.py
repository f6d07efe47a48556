"""The denoising-autoencoder baseline's decoder and wrapper (plain PyTorch ``nn.Module``s).

* :class:`ConvDecoder` - state -> image, 5 transposed convolutions (the paper's "5 deconvolution layers").
* :class:`DenoisingAutoencoder` - any encoder of :mod:`srl.backbones` + a decoder; the input corrupted in training
  mode: Gaussian noise (ours) or one occluded rectangle per image (:func:`occlusion_boxes`, srl-zoo's "dae").

No Lightning or Hydra here; :class:`srl.methods.autoencoder.AutoencoderModule` builds them for ``method=autoencoder``.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn

from srl.backbones.base import check_state_dim

__all__ = ["CORRUPTIONS", "ConvDecoder", "DenoisingAutoencoder", "occlude", "occlusion_boxes"]

CORRUPTIONS = ("gaussian", "occlusion")


class ConvDecoder(nn.Module):
    """state -> image: FC to a ``(channels[0], image_size/32, image_size/32)`` map, then 5
    transposed convolutions (kernel 4, stride 2, padding 1; each doubles the size) to
    ``(3, image_size, image_size)``.  ``image_size`` must be a multiple of 32 (64 -> 2x2 start
    map, 224 -> 7x7).

    The output has no activation by default (``output_activation=None``): it is meant to be
    compared (MSE) with the *normalised* input (``preprocess``), whose range depends on the
    mode ([-0.5, 0.5] for "simple", about [-2.1, 2.6] for "imagenet").  ``"tanh"`` bounds the
    output to [-1, 1], which covers the "simple" range only.
    """

    def __init__(
        self,
        state_dim: int = 3,
        image_size: int = 64,
        channels: Sequence[int] = (128, 128, 64, 64, 32),
        out_channels: int = 3,
        output_activation: str | None = None,
    ) -> None:
        super().__init__()
        self.state_dim = check_state_dim(state_dim)
        channels = tuple(int(c) for c in channels)
        if len(channels) != 5 or min(channels) < 1:
            raise ValueError(f"ConvDecoder needs 5 positive channel counts (5 deconvs), got {channels!r}")
        if image_size < 32 or image_size % 32:
            raise ValueError(
                f"image_size must be a positive multiple of 32 (5 x2 upsamplings), got {image_size}"
            )
        if output_activation not in (None, "none", "tanh"):
            raise ValueError(f"output_activation must be None or 'tanh', got {output_activation!r}")
        self.image_size = image_size
        self.start = image_size // 32
        self.channels = channels
        self.fc = nn.Sequential(
            nn.Linear(self.state_dim, channels[0] * self.start * self.start), nn.ReLU(inplace=True)
        )
        layers: list[nn.Module] = []
        outs = channels[1:] + (out_channels,)
        for i, (c_in, c_out) in enumerate(zip(channels, outs, strict=True)):
            last = i == len(channels) - 1
            layers.append(nn.ConvTranspose2d(c_in, c_out, 4, stride=2, padding=1, bias=last))
            if not last:
                layers += [nn.BatchNorm2d(c_out), nn.ReLU(inplace=True)]
        if output_activation == "tanh":
            layers.append(nn.Tanh())
        self.deconv = nn.Sequential(*layers)

    def forward(self, z: Tensor) -> Tensor:
        h = self.fc(z).view(z.shape[0], self.channels[0], self.start, self.start)
        return self.deconv(h)


def occlusion_boxes(n: int, height: int, width: int, percentage: float,
                    generator: torch.Generator | None = None) -> Tensor:
    """One rectangle per image, as srl-zoo's denoising autoencoder draws it (araffin/srl-zoo
    ``preprocessing/data_loader.py``, ``preprocessImage`` + ``sample_coordinates``): on each axis of size L a first
    coordinate c1 uniform in {0..L-1}, a second c2 uniform in [max(0, c1 - L p), min(c1 + L p, L)) (bounds truncated
    to integers, as numpy's ``randint`` does; c2 = c1 when the range is empty), the side [min, max).  Returns an
    (n, 4) long tensor of (row0, row1, col0, col1); the box may be empty (row0 == row1)."""
    if not 0 <= percentage <= 1:
        raise ValueError(f"occlusion_percentage must be in [0, 1], got {percentage!r}")
    out = torch.empty(n, 4, dtype=torch.long)
    for axis, size in enumerate((height, width)):
        c1 = torch.randint(0, size, (n,), generator=generator)
        low = (c1.double() - size * percentage).clamp(min=0).long()
        high = (c1.double() + size * percentage).clamp(max=size).long()
        span = (high - low).clamp(min=1)
        c2 = torch.where(high > low, low + (torch.rand(n, generator=generator, dtype=torch.float64) * span).long()
                         .clamp(max=size - 1), c1)
        out[:, 2 * axis] = torch.minimum(c1, c2)
        out[:, 2 * axis + 1] = torch.maximum(c1, c2)
    return out


def occlude(x: Tensor, boxes: Tensor) -> Tensor:
    """``x`` (n, C, H, W) with each image's box (:func:`occlusion_boxes`) set to 0 in every channel: the normalised
    input's zero, as srl-zoo sets the box to 0 after its normalisation.  A copy; ``x`` is not changed."""
    h, w = x.shape[-2:]
    rows = torch.arange(h, device=x.device)
    cols = torch.arange(w, device=x.device)
    b = boxes.to(x.device)
    inside_r = (rows[None] >= b[:, 0:1]) & (rows[None] < b[:, 1:2])
    inside_c = (cols[None] >= b[:, 2:3]) & (cols[None] < b[:, 3:4])
    mask = inside_r[:, :, None] & inside_c[:, None, :]
    return x.masked_fill(mask[:, None], 0.0)


class DenoisingAutoencoder(nn.Module):
    """``forward(x) -> (z, recon)``; in training mode the encoder's input is corrupted: ``corruption="gaussian"``
    adds Gaussian noise (std ``noise_std``, in normalised-input units; 0: a plain autoencoder),
    ``corruption="occlusion"`` occludes one rectangle per image (``occlusion_percentage``: :func:`occlusion_boxes`;
    srl-zoo's "dae", where ``noise_std`` is not used).  The reconstruction target is the clean ``x`` (the caller
    computes the loss)."""

    def __init__(self, encoder: nn.Module, decoder: nn.Module, noise_std: float = 0.1,
                 corruption: str = "gaussian", occlusion_percentage: float = 0.5) -> None:
        super().__init__()
        if noise_std < 0:
            raise ValueError(f"noise_std must be >= 0, got {noise_std!r}")
        if corruption not in CORRUPTIONS:
            raise ValueError(f"corruption must be one of {', '.join(CORRUPTIONS)}, got {corruption!r}")
        if not 0 <= occlusion_percentage <= 1:
            raise ValueError(f"occlusion_percentage must be in [0, 1], got {occlusion_percentage!r}")
        self.encoder = encoder
        self.decoder = decoder
        self.noise_std = float(noise_std)
        self.corruption = corruption
        self.occlusion_percentage = float(occlusion_percentage)

    def encode(self, x: Tensor) -> Tensor:
        return self.encoder(x)

    def corrupt(self, x: Tensor) -> Tensor:
        """The encoder's input in training mode (``x`` itself in eval mode)."""
        if not self.training:
            return x
        if self.corruption == "occlusion":
            return occlude(x, occlusion_boxes(len(x), x.shape[-2], x.shape[-1], self.occlusion_percentage))
        return x + self.noise_std * torch.randn_like(x) if self.noise_std > 0 else x

    def forward(self, x: Tensor) -> tuple[Tensor, Tensor]:
        z = self.encoder(self.corrupt(x))
        recon = self.decoder(z)
        if recon.shape[-2:] != x.shape[-2:]:
            raise ValueError(
                f"decoder output {tuple(recon.shape)} does not match the input {tuple(x.shape)}: "
                "set the decoder's image_size to the input size"
            )
        return z, recon
