"""The denoising-autoencoder baseline (``method=autoencoder``): the same encoder to ``state_dim``, a
5-deconvolution decoder (:mod:`srl.priors.decoder`), Gaussian input noise (or, ``method.corruption=occlusion``,
srl-zoo's occluded rectangle), reconstruction MSE of the clean image."""

from __future__ import annotations

import torch
import torch.nn.functional as F

from srl.methods.encoder import EncoderModule
from srl.methods.fixed import pixel_weights
from srl.methods.registry import Method, register_method
from srl.priors.decoder import CORRUPTIONS, ConvDecoder, DenoisingAutoencoder

__all__ = ["AutoencoderModule"]


class AutoencoderModule(EncoderModule):
    """Denoising autoencoder: the same encoder to state_dim, a 5-deconvolution decoder, Gaussian noise."""

    # Training adds noise to the encoder input and runs the whole encoder (``self.dae``); the frozen-prefix cache
    # serves only ``encode`` on clean frames: the validation states each epoch and the final states.

    def __init__(self, noise_std: float = 0.1, pixel_weighting: bool = False, corruption: str = "gaussian",
                 occlusion_percentage: float = 0.5, **kw):
        super().__init__(**kw)
        self.save_hyperparameters()
        self.dae = DenoisingAutoencoder(self.encoder, ConvDecoder(self.hparams.state_dim, self.hparams.image_size),
                                        noise_std, corruption=corruption, occlusion_percentage=occlusion_percentage)
        # pixel_weighting: per-pixel weights of the error (srl.methods.fixed.pixel_weights, set by the builder
        # from the training frames; saved in the checkpoint); None: the plain MSE
        size = int(self.hparams.image_size)
        self.register_buffer("pixel_weight", torch.ones(3, size, size) if pixel_weighting else None)

    def state_decoder(self):
        return self.dae.decoder, 0, int(self.hparams.state_dim)

    def set_pixel_weight(self, weight) -> None:
        self.pixel_weight = torch.as_tensor(weight, dtype=torch.float32, device=self.device)

    def training_step(self, batch, batch_idx):
        x = self.prepare(batch["frames"])
        _, recon = self.dae(x)
        if self.pixel_weight is None:
            loss = F.mse_loss(recon.float(), x.float())
        else:
            loss = ((recon.float() - x.float()) * self.pixel_weight).pow(2).mean()
        self.log("train/loss", loss, prog_bar=True, batch_size=len(x))
        return loss


def _build(cfg, dm, encoder: dict, settings=None) -> AutoencoderModule:
    weighting = bool(cfg.method.get("pixel_weighting", False))
    module = AutoencoderModule(noise_std=float(cfg.method.noise_std), pixel_weighting=weighting, **_options(cfg),
                               **encoder)
    if weighting:  # from the training frames only
        module.set_pixel_weight(pixel_weights(dm.data.frames, dm.train_frames))
    return module


def _options(cfg) -> dict:
    """``method.corruption`` (null: gaussian) and ``method.occlusion_percentage`` (null: 0.5)."""
    corruption = cfg.method.get("corruption")
    percentage = cfg.method.get("occlusion_percentage")
    return {"corruption": "gaussian" if corruption is None else str(corruption),
            "occlusion_percentage": 0.5 if percentage is None else float(percentage)}


def _check(cfg) -> None:
    corruption = cfg.method.get("corruption")
    if corruption is not None and corruption not in CORRUPTIONS:
        raise ValueError(f"method.corruption: expected {' or '.join(CORRUPTIONS)} (null: gaussian), got {corruption!r}")
    percentage = cfg.method.get("occlusion_percentage")
    if percentage is None:
        return
    try:
        number = float(percentage)
    except (TypeError, ValueError):
        raise ValueError(f"method.occlusion_percentage: expected a number in [0, 1], got {percentage!r}") from None
    if not 0 <= number <= 1:
        raise ValueError(f"method.occlusion_percentage: must be in [0, 1], got {percentage}")


register_method(Method("autoencoder", data="frames", trains=True, build=_build, module=AutoencoderModule,
                       check=_check))
