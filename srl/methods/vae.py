"""The variational autoencoder (``method=vae``; β-VAE with ``method.beta`` > 1): the encoder gives μ and log σ² of a
diagonal Gaussian over the state, a state drawn from it is decoded by the autoencoder's decoder (5 transposed
convolutions, :mod:`srl.priors.decoder`), and the loss is the reconstruction error + β·KL to N(0, I)
(:func:`srl.priors.model_losses.vae_loss`). The state (every metric, the RL observation) is μ. srl-zoo's weights
and reductions (``method.reconstruction_weight: 0.5e-6``, ``method.reduction: sum``; ``compat=srlzoo``):
docs/methods.md. DARLA (``method.perceptual_dae``: a ``method=autoencoder`` run): the reconstruction term measured
in that frozen denoising autoencoder's encoding (:func:`srl.priors.model_losses.perceptual_vae_loss`)."""

from __future__ import annotations

from pathlib import Path

import torch

from srl.errors import CheckpointError, check_checkpoint
from srl.methods.autoencoder import AutoencoderModule
from srl.methods.encoder import EncoderModule
from srl.methods.registry import Method, register_method
from srl.priors.decoder import ConvDecoder
from srl.priors.model_losses import REDUCTIONS, perceptual_vae_loss, vae_loss

#: the prefix of the frozen DAE's weights in the VAE's state dict; left out of its checkpoints (the state, every
#: metric and the RL observation need only the VAE's own encoder)
PERCEPTUAL = "perceptual."

__all__ = ["VAEModule"]


class VAEModule(EncoderModule):
    """The encoder's head has 2 × state_dim outputs: μ, then log σ²; :meth:`encode` returns μ."""

    outputs_per_dim = 2

    def __init__(self, beta: float = 1.0, reconstruction_weight: float = 1.0, reduction: str = "mean",
                 perceptual_weight: float = 1.0, **kw):
        super().__init__(**kw)
        self.save_hyperparameters()
        self.decoder = ConvDecoder(self.hparams.state_dim, self.hparams.image_size)
        self.perceptual = None  # DARLA: a frozen DAE's encoder (set_perceptual); None: the pixel reconstruction

    def set_perceptual(self, dae_encoder: torch.nn.Module) -> None:
        """Measure the reconstruction in ``dae_encoder``'s encoding (frozen, kept in eval mode)."""
        for p in dae_encoder.parameters():
            p.requires_grad_(False)
        self.perceptual = dae_encoder.eval()

    def train(self, mode: bool = True):
        super().train(mode)
        if self.perceptual is not None:
            self.perceptual.eval()  # the DAE's batch norms keep their statistics
        return self

    def on_save_checkpoint(self, checkpoint: dict) -> None:
        sd = checkpoint.get("state_dict", {})
        for key in [k for k in sd if k.startswith(PERCEPTUAL)]:
            del sd[key]

    def on_load_checkpoint(self, checkpoint: dict) -> None:
        # a resumed DARLA run: its checkpoint has no DAE weights; the DAE the builder loaded stands in for them
        if self.perceptual is not None:
            sd = checkpoint.setdefault("state_dict", {})
            for key, value in self.perceptual.state_dict().items():
                sd.setdefault(PERCEPTUAL + key, value)

    def state_decoder(self):
        return self.decoder, 0, int(self.hparams.state_dim)

    def gaussian(self, frames_uint8: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(μ, log σ²) of the frames' states."""
        h = super().encode(frames_uint8)
        d = int(self.hparams.state_dim)
        return h[:, :d], h[:, d:]

    def encode(self, frames_uint8: torch.Tensor) -> torch.Tensor:
        return self.gaussian(frames_uint8)[0]

    def training_step(self, batch, batch_idx):
        mu, logvar = self.gaussian(batch["frames"])
        x = self.prepare(batch["frames"])
        z = mu + torch.exp(0.5 * logvar) * torch.randn_like(mu)  # the reparameterisation trick
        h = self.hparams
        recon = self.decoder(z)
        n = len(x)
        if self.perceptual is not None:
            with torch.no_grad():
                z_real = self.perceptual(x)
            loss, per, kl = perceptual_vae_loss(z_real, self.perceptual(recon), mu, logvar, beta=float(h.beta),
                                                perceptual_weight=float(h.get("perceptual_weight", 1.0)),
                                                reduction=str(h.get("reduction", "mean")))
            self.log("train/perceptual", per, batch_size=n)
        else:
            loss, rec, kl = vae_loss(recon, x, mu, logvar, beta=float(h.beta),
                                     reconstruction_weight=float(h.get("reconstruction_weight", 1.0)),
                                     reduction=str(h.get("reduction", "mean")))
            self.log("train/reconstruction", rec, batch_size=n)
        self.log("train/loss", loss, prog_bar=True, batch_size=n)
        self.log("train/kl", kl, batch_size=n)
        return loss


def _build(cfg, dm, encoder: dict, settings=None) -> VAEModule:
    module = VAEModule(beta=float(cfg.method.get("beta", 1.0)), **_options(cfg), **encoder)
    if cfg.method.get("perceptual_dae"):
        module.set_perceptual(perceptual_encoder(cfg.method.perceptual_dae, int(module.hparams.image_size)))
    return module


def _options(cfg) -> dict:
    """``method.reconstruction_weight`` (null: 1), ``method.reduction`` (null: mean) and ``method.perceptual_weight``
    (null: 1; used with ``method.perceptual_dae``)."""
    w = cfg.method.get("reconstruction_weight")
    r = cfg.method.get("reduction")
    out = {"reconstruction_weight": 1.0 if w is None else float(w), "reduction": "mean" if r is None else str(r)}
    pw = cfg.method.get("perceptual_weight")
    if pw is not None:
        out["perceptual_weight"] = float(pw)
    return out


def dae_checkpoint(target: str | Path) -> Path:
    """The checkpoint of ``method.perceptual_dae``: the file itself, or a run folder's ``checkpoints/last.ckpt``."""
    target = Path(str(target))
    path = target / "checkpoints" / "last.ckpt" if target.is_dir() else target
    if not path.is_file():
        raise CheckpointError(f"method.perceptual_dae: {path}: no such checkpoint (a method=autoencoder run folder "
                              "or its .ckpt)")
    return path


def perceptual_encoder(target: str | Path, image_size: int) -> torch.nn.Module:
    """The encoder of the ``method=autoencoder`` checkpoint ``target`` (:func:`dae_checkpoint`), on the CPU; a
    checkpoint of another method or of another image size is a one-line :class:`CheckpointError`."""
    path = dae_checkpoint(target)
    check_checkpoint(path)
    try:
        dae = AutoencoderModule.load_from_checkpoint(path, map_location="cpu")
    except Exception as e:  # noqa: BLE001 (another method's checkpoint: its keys do not fit the autoencoder)
        raise CheckpointError(f"method.perceptual_dae: {path}: not a method=autoencoder checkpoint "
                              f"({type(e).__name__})") from e
    if int(dae.hparams.image_size) != image_size:
        raise CheckpointError(f"method.perceptual_dae: {path}: trained on {dae.hparams.image_size} px images, this "
                              f"run reads {image_size} px")
    return dae.dae.encoder


def _check(cfg) -> None:
    for key in ("beta", "reconstruction_weight", "perceptual_weight"):
        value = cfg.method.get(key)
        if value is None:
            continue
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"method.{key}: expected a number, got {value!r}") from None
        if not number >= 0:
            raise ValueError(f"method.{key}: must be >= 0, got {value}")
    if cfg.method.get("perceptual_dae"):
        dae_checkpoint(cfg.method.perceptual_dae)  # before any work: the file exists
    reduction = cfg.method.get("reduction")
    if reduction is not None and reduction not in REDUCTIONS:
        raise ValueError(f"method.reduction: expected {' or '.join(REDUCTIONS)} (null: mean), got {reduction!r}")


register_method(Method("vae", data="frames", trains=True, build=_build, module=VAEModule, check=_check))
