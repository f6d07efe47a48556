"""LightningModules: thin systems around an encoder (``srl.models``).

- :class:`PriorsModule`: builds the prior pairs of each step with tensor ops (``srl.pairs``) and weights
  the prior losses (``srl.priors``) from the config;
- :class:`SupervisedModule`: regresses the normalised ground truth (MSE);
- :class:`AutoencoderModule`: denoising autoencoder, reconstruction MSE of the clean image.

All of them return the learned states from ``validation_step``/``predict_step``; the KNN-MSE is computed
by a callback (``srl.callbacks``).
"""

from __future__ import annotations

import lightning as L
import numpy as np
import torch
import torch.nn.functional as F

from srl import pairs as P
from srl import priors
from srl.autoencoder import ConvDecoder, DenoisingAutoencoder
from srl.feature_cache import FrozenPrefixCache, decide
from srl.models import build_encoder, preprocess

PRIOR_NAMES = ("temporal", "proportionality", "repeatability", "causality", "reference_point", "episode")


class _ReverseGradient(torch.autograd.Function):
    """Identity forward; the gradient multiplied by −scale backward (Ganin & Lempitsky 2015)."""

    @staticmethod
    def forward(ctx, x, scale):
        ctx.scale = float(scale)
        return x.view_as(x)

    @staticmethod
    def backward(ctx, grad):
        return -ctx.scale * grad, None


def reverse_gradient(x: torch.Tensor, scale: float = 1.0) -> torch.Tensor:
    return _ReverseGradient.apply(x, scale)


class EpisodeDiscriminator(torch.nn.Module):
    """Logit that two states (s_i, s_j) come from the same sequence: the episode prior's adversary."""

    def __init__(self, state_dim: int, hidden: int = 64):
        super().__init__()
        self.net = torch.nn.Sequential(torch.nn.Linear(2 * state_dim, hidden), torch.nn.ReLU(),
                                       torch.nn.Linear(hidden, hidden), torch.nn.ReLU(), torch.nn.Linear(hidden, 1))

    def forward(self, s_i: torch.Tensor, s_j: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([s_i, s_j], -1))[:, 0]


class EncoderModule(L.LightningModule):
    """Shared parts: the encoder, input preprocessing, optimiser, state prediction, frozen-prefix cache.

    Frozen-prefix cache (``frozen_cache``: auto | on | off, ``frozen_cache_mb``; ``srl.feature_cache``): at the
    start of ``fit`` the frozen layers' output is computed once for every frame of the datamodule's dataset; then
    :meth:`encode` called on a batch's ``frames`` (the batch stashed by the ``on_*_batch_start`` hooks, which
    carries the frames' dataset indices in ``frame_ids``/``index``) runs only the trainable rest of the encoder.
    Any other input goes through the whole encoder. Dropped at the end of ``fit``.
    """

    #: False where the encoder input is not a fixed function of the frame (the DAE's noisy input).
    cache_allowed = True

    def __init__(self, backbone: str = "cnn", state_dim: int = 3, freeze: int = 0, pretrained=False,
                 hidden: int = 512, normalize: str = "simple", image_size: int = 64, lr: float = 1e-3,
                 lr_decay: float = 0.0, weight_decay: float = 0.0, channels_last: bool = False,
                 encoder_kwargs: dict | None = None, frozen_cache: str = "off", frozen_cache_mb: float = 1024.0):
        super().__init__()
        self.save_hyperparameters()
        self.encoder = build_encoder(backbone, state_dim=state_dim, freeze=freeze, pretrained=pretrained,
                                     hidden=hidden, **(encoder_kwargs or {}))
        if channels_last:
            self.encoder.to(memory_format=torch.channels_last)
        self.feature_cache: FrozenPrefixCache | None = None
        self._batch_frames, self._batch_ids = None, None

    def prepare(self, frames_uint8: torch.Tensor) -> torch.Tensor:
        return preprocess(frames_uint8.to(self.device), mode=self.hparams.normalize,
                          channels_last=bool(self.hparams.channels_last) and frames_uint8.ndim == 4)

    def encode(self, frames_uint8: torch.Tensor) -> torch.Tensor:
        if self.feature_cache is not None and frames_uint8 is self._batch_frames:
            h = self.feature_cache.lookup(self._batch_ids, channels_last=bool(self.hparams.channels_last))
            return self.encoder.trainable_rest(h).float()
        return self.encoder(self.prepare(frames_uint8)).float()

    # ------------------------------------------------------------------ frozen-prefix cache
    def on_fit_start(self):
        self.feature_cache = None
        dm = getattr(self.trainer, "datamodule", None)
        data = getattr(dm, "data", None)
        mode = str(self.hparams.frozen_cache)
        if mode == "off" or data is None:
            return
        if not self.cache_allowed:
            print(f"[srl-train] frozen-prefix cache: off ({type(self).__name__}: the encoder input is not a fixed "
                  "function of the frame)")
            return
        frames, budget = data.frames, float(self.hparams.frozen_cache_mb)
        use, why = decide(self.encoder, mode, len(frames), 0, budget)
        if use:  # the output size of the prefix: one frame through it
            with torch.no_grad(), self.trainer.precision_plugin.forward_context():
                h = self.encoder.frozen_prefix(self.prepare(torch.from_numpy(np.array(frames[:1]))))
            use, why = decide(self.encoder, mode, len(frames), h[0].numel() * h.element_size(), budget)
        print(f"[srl-train] frozen-prefix cache: {why}")
        if use:
            with self.trainer.precision_plugin.forward_context():
                self.feature_cache = FrozenPrefixCache.build(self.encoder, frames, self.prepare)

    def on_fit_end(self):
        self.feature_cache, self._batch_frames, self._batch_ids = None, None, None

    def _stash(self, batch):
        ids = batch.get("frame_ids", batch.get("index")) if isinstance(batch, dict) else None
        self._batch_frames, self._batch_ids = (batch["frames"], ids) if ids is not None else (None, None)

    def on_train_batch_start(self, batch, batch_idx):
        self._stash(batch)

    def on_validation_batch_start(self, batch, batch_idx, dataloader_idx=0):
        self._stash(batch)

    def forward(self, frames_uint8: torch.Tensor) -> torch.Tensor:
        return self.encode(frames_uint8)

    def validation_step(self, batch, batch_idx):
        return {"states": self.encode(batch["frames"]).detach()}

    def predict_step(self, batch, batch_idx, dataloader_idx=0):
        return self.encode(batch["frames"]).detach()

    def configure_optimizers(self):
        params = [p for p in self.parameters() if p.requires_grad]
        opt = torch.optim.Adam(params, lr=self.hparams.lr, weight_decay=self.hparams.weight_decay)
        decay = float(self.hparams.lr_decay)
        # Torch7 optim.adam's learningRateDecay (the paper's "decay of 3e-6"): lr / (1 + step * decay)
        sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda step: 1.0 / (1.0 + step * decay))
        return {"optimizer": opt, "lr_scheduler": {"scheduler": sched, "interval": "step"}}


class PriorsModule(EncoderModule):
    """The robotic priors. ``weights`` maps prior name -> weight (0 disables a prior)."""

    def __init__(self, weights: dict, action_match: str = "exact", action_precision: float = 0.05,
                 action_tolerance: float = 0.95, cross_episode_only: bool = False,
                 reference_point=None, reference_tolerance=None, **kw):
        super().__init__(**kw)
        self.save_hyperparameters()
        unknown = set(weights) - set(PRIOR_NAMES)
        if unknown:
            raise ValueError(f"priors.weights: unknown prior(s) {sorted(unknown)}; known: {', '.join(PRIOR_NAMES)}")
        self.weights = {k: float(weights.get(k, 0.0)) for k in PRIOR_NAMES}
        if self.weights["reference_point"] > 0 and reference_point is None:
            raise ValueError("priors.weights.reference_point > 0 needs a reference point (dataset.reference)")
        ref = torch.as_tensor(reference_point if reference_point is not None else [], dtype=torch.float32)
        tol = torch.as_tensor(reference_tolerance if reference_tolerance is not None else [], dtype=torch.float32)
        self.register_buffer("ref_point", ref, persistent=False)
        self.register_buffer("ref_tol", tol, persistent=False)
        # the episode prior (weights.episode > 0): a discriminator of same/different sequence on state pairs,
        # trained on the loss while the encoder receives its reversed gradient; its parameters are optimised
        # with the encoder's (EncoderModule.configure_optimizers takes every trainable parameter)
        self.episode_discriminator = (EpisodeDiscriminator(int(self.hparams.state_dim))
                                      if self.weights["episode"] > 0 else None)

    def batch_pairs(self, batch) -> dict[str, torch.Tensor]:
        """Index pairs per prior for one batch of transitions (tensor ops only)."""
        h = self.hparams
        same = P.same_action_mask(batch["action"], batch["action_id"], mode=h.action_match,
                                  precision=h.action_precision, tolerance=h.action_tolerance,
                                  cross_episode_only=h.cross_episode_only, episode=batch["episode"])
        out = {"same_action": P.mask_to_pairs(same),
               "causality": P.mask_to_pairs(P.causality_mask(same, batch["reward_next"]))}
        frame_ep = P.frame_episodes(batch["idx_t"], batch["idx_t1"], batch["episode"], len(batch["frame_state"]))
        if self.weights["reference_point"] > 0:
            # pairs among the distinct frames of the step that lie at the reference point
            out["reference"] = P.mask_to_pairs(P.reference_mask(batch["frame_state"], self.ref_point, self.ref_tol))
            # logged as pairs/reference_cross: only pairs across sequences can pull sequence offsets together
            out["reference_cross"] = P.cross_episode_pairs(out["reference"], frame_ep)
        if self.weights["episode"] > 0:
            # one balanced partner per distinct frame (half same sequence, half another); pairs/episode_same
            out["episode"], out["episode_same"] = P.episode_pairs(frame_ep)  # [P, 2] pairs, [P] bool labels
        return out

    def prior_losses(self, s_all: torch.Tensor, batch, pairs: dict) -> dict[str, torch.Tensor]:
        s, s1 = s_all[batch["idx_t"]], s_all[batch["idx_t1"]]
        ds = s1 - s
        w, zero = self.weights, s_all.sum() * 0.0
        losses = {
            "temporal": priors.temporal(ds) if w["temporal"] else zero,
            "proportionality": priors.proportionality(ds, pairs["same_action"]) if w["proportionality"] else zero,
            "repeatability": priors.repeatability(s, ds, pairs["same_action"]) if w["repeatability"] else zero,
            "causality": priors.causality(s, pairs["causality"]) if w["causality"] else zero,
            "reference_point": (priors.reference_point(s_all, pairs["reference"]) if w["reference_point"]
                                else zero),
            "episode": zero,
        }
        if w["episode"]:
            pr = pairs["episode"]
            r = reverse_gradient(s_all)  # the discriminator descends the loss, the encoder ascends it
            logits = self.episode_discriminator(r[pr[:, 0]], r[pr[:, 1]])
            same = pairs["episode_same"]
            losses["episode"] = priors.episode_discrimination(logits, same)
            self._episode_acc = ((logits > 0) == same).float().mean() if len(pr) else None
        return losses

    def training_step(self, batch, batch_idx):
        pairs = self.batch_pairs(batch)
        s_all = self.encode(batch["frames"])  # each distinct frame of the step encoded once
        losses = self.prior_losses(s_all, batch, pairs)
        loss = sum(self.weights[k] * v for k, v in losses.items())
        bs = len(batch["idx_t"])
        self.log("train/loss", loss, prog_bar=True, batch_size=bs)
        for k, v in losses.items():
            if self.weights[k]:
                self.log(f"train/{k}", v, batch_size=bs)
        if self.weights["episode"] and getattr(self, "_episode_acc", None) is not None:
            # 0.5: the states no longer tell the discriminator which sequence they come from
            self.log("train/episode_discriminator_acc", self._episode_acc, batch_size=bs)
        for k, v in pairs.items():  # pair counts; a bool label vector (episode_same) logs its number of True
            n = float(v.sum()) if v.dtype == torch.bool else float(len(v))
            self.log(f"pairs/{k}", n, batch_size=bs, reduce_fx="mean")
        return loss


class SupervisedModule(EncoderModule):
    """MSE between the encoder output and the ground truth normalised with the training mean/std."""

    def __init__(self, gt_mean, gt_std, **kw):
        super().__init__(**kw)
        self.save_hyperparameters()
        self.register_buffer("gt_mean", torch.as_tensor(gt_mean, dtype=torch.float32), persistent=False)
        self.register_buffer("gt_std", torch.as_tensor(gt_std, dtype=torch.float32), persistent=False)

    def training_step(self, batch, batch_idx):
        target = (batch["state"].to(self.device) - self.gt_mean) / self.gt_std
        loss = F.mse_loss(self.encode(batch["frames"]), target)
        self.log("train/loss", loss, prog_bar=True, batch_size=len(target))
        return loss


class AutoencoderModule(EncoderModule):
    """Denoising autoencoder: the same encoder to state_dim, a 5-deconvolution decoder, Gaussian noise."""

    cache_allowed = False  # noise is added to the encoder input: the frozen prefix's output is not constant

    def __init__(self, noise_std: float = 0.1, pixel_weighting: bool = False, **kw):
        super().__init__(**kw)
        self.save_hyperparameters()
        self.dae = DenoisingAutoencoder(self.encoder, ConvDecoder(self.hparams.state_dim, self.hparams.image_size),
                                        noise_std)
        # pixel_weighting: per-pixel weights of the error (srl.baselines.pixel_weights, set by the builder
        # from the training frames; saved in the checkpoint); None: the plain MSE
        size = int(self.hparams.image_size)
        self.register_buffer("pixel_weight", torch.ones(3, size, size) if pixel_weighting else None)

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


MODULES = {"priors": PriorsModule, "supervised": SupervisedModule, "autoencoder": AutoencoderModule,
           "untrained": EncoderModule}
