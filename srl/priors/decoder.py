"""The denoising-autoencoder baseline's decoder and wrapper (plain PyTorch ``nn.Module``s).

* :class:`ConvDecoder` - state -> image, 5 transposed convolutions (the paper's "5 deconvolution layers").
* :class:`DenoisingAutoencoder` - any encoder of :mod:`srl.backbones` + a decoder; Gaussian input noise in
  training mode.

No Lightning or Hydra here; :class:`srl.methods.autoencoder.AutoencoderModule` builds them for ``method=autoencoder``.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn

from srl.backbones.base import check_state_dim

__all__ = ["ConvDecoder", "DenoisingAutoencoder"]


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


class DenoisingAutoencoder(nn.Module):
    """``forward(x) -> (z, recon)``; Gaussian noise (std ``noise_std``, in normalised-input units)
    is added to the encoder's input only in training mode.  The reconstruction target is the clean
    ``x`` (the caller computes the loss)."""

    def __init__(self, encoder: nn.Module, decoder: nn.Module, noise_std: float = 0.1) -> None:
        super().__init__()
        if noise_std < 0:
            raise ValueError(f"noise_std must be >= 0, got {noise_std!r}")
        self.encoder = encoder
        self.decoder = decoder
        self.noise_std = float(noise_std)

    def encode(self, x: Tensor) -> Tensor:
        return self.encoder(x)

    def forward(self, x: Tensor) -> tuple[Tensor, Tensor]:
        x_in = x + self.noise_std * torch.randn_like(x) if self.training and self.noise_std > 0 else x
        z = self.encoder(x_in)
        recon = self.decoder(z)
        if recon.shape[-2:] != x.shape[-2:]:
            raise ValueError(
                f"decoder output {tuple(recon.shape)} does not match the input {tuple(x.shape)}: "
                "set the decoder's image_size to the input size"
            )
        return z, recon
