"""The robotic priors (``method=priors``): the pairs of each step built with tensor ops (:mod:`srl.pairs`), every
prior of the registry (:data:`srl.priors.PRIORS`) with a weight > 0 evaluated and summed with its weight. The
registry holds srl-zoo's model losses too (inverse, forward, reward models, reconstruction), so this module trains
any weighted combination of them on one state, or on slices of it (``priors.split``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import torch
from omegaconf import OmegaConf

from srl import pairs as P
from srl.methods.encoder import EncoderModule
from srl.methods.registry import Method, register_method
from srl.priors import PRIORS, HeadContext, StepStates, check_context, check_split, check_weights

__all__ = ["PriorsModule"]


def _head_key(name: str) -> str:
    """The key of a prior's head in ``prior_heads``: its name, unless that is an attribute of ``nn.ModuleDict``
    (the forward model's ``forward``), which a ModuleDict refuses: then ``<name>_model``."""
    return f"{name}_model" if hasattr(torch.nn.ModuleDict, name) else name


class PriorsModule(EncoderModule):
    """The robotic priors. ``weights`` maps prior name (:data:`srl.priors.PRIORS`) -> weight (0 disables it);
    ``split`` (``priors.split``, :func:`srl.priors.check_split`) the slice of the state a named loss sees; the
    dataset's actions and rewards (``action_dim``, ``n_actions``, ``reward_values``: :class:`srl.priors.HeadContext`)
    size the learnt heads."""

    def __init__(self, weights: dict, action_match: str = "exact", action_precision: float = 0.05,
                 action_tolerance: float = 0.95, cross_episode_only: bool = False,
                 reference_point=None, reference_tolerance=None, split: dict | None = None, action_dim: int = 0,
                 n_actions: int = 0, reward_values: list | None = None, reconstruction_frames: int | None = None,
                 **kw):
        super().__init__(**kw)
        self.save_hyperparameters()
        self.weights = check_weights(weights)
        ctx = HeadContext(state_dim=int(self.hparams.state_dim), action_dim=int(action_dim), n_actions=int(n_actions),
                          reward_values=tuple(float(r) for r in reward_values or ()),
                          image_size=int(self.hparams.image_size))
        check_context(self.weights, ctx)
        self.slices = check_split(split, self.weights, ctx.state_dim)
        if self.weights.get("reference_point", 0) > 0 and reference_point is None:
            raise ValueError("priors.weights.reference_point > 0 needs a reference point (dataset.reference)")
        ref = torch.as_tensor(reference_point if reference_point is not None else [], dtype=torch.float32)
        tol = torch.as_tensor(reference_tolerance if reference_tolerance is not None else [], dtype=torch.float32)
        self.register_buffer("ref_point", ref, persistent=False)
        self.register_buffer("ref_tol", tol, persistent=False)
        self.enabled = [name for name, w in self.weights.items() if w > 0]
        self.needed_pairs = {p for name in self.enabled for p in PRIORS[name].pairs}
        self.needs_frames = any("frames" in PRIORS[name].needs for name in self.enabled)
        self.reads_training_pixels = self.needs_frames  # else the cache, where there is one, replaces the frames
        check_reconstruction_frames(reconstruction_frames)
        # the learnt parts of the enabled priors (the episode prior's discriminator, the model losses' heads), each
        # sized to the state it reads, optimised with the encoder (configure_optimizers takes every parameter)
        self.prior_heads = torch.nn.ModuleDict({
            _head_key(name): PRIORS[name].head(ctx if name not in self.slices else
                                               replace(ctx, state_dim=self.slices[name][1] - self.slices[name][0]))
            for name in self.enabled if PRIORS[name].head is not None})

    def head(self, name: str) -> torch.nn.Module | None:
        """The learnt head of the prior ``name``, or None."""
        key = _head_key(name)
        return self.prior_heads[key] if key in self.prior_heads else None

    def batch_pairs(self, batch) -> dict[str, torch.Tensor]:
        """Index pairs per pair set for one batch of transitions (tensor ops only)."""
        h = self.hparams
        same = P.same_action_mask(batch["action"], batch["action_id"], mode=h.action_match,
                                  precision=h.action_precision, tolerance=h.action_tolerance,
                                  cross_episode_only=h.cross_episode_only, episode=batch["episode"])
        out = {"same_action": P.mask_to_pairs(same),
               "causality": P.mask_to_pairs(P.causality_mask(same, batch["reward_next"]))}
        frame_ep = P.frame_episodes(batch["idx_t"], batch["idx_t1"], batch["episode"], len(batch["frame_state"]))
        if "reference" in self.needed_pairs:
            # pairs among the distinct frames of the step that lie at the reference point
            out["reference"] = P.mask_to_pairs(P.reference_mask(batch["frame_state"], self.ref_point, self.ref_tol))
            # logged as pairs/reference_cross: only pairs across sequences can pull sequence offsets together
            out["reference_cross"] = P.cross_episode_pairs(out["reference"], frame_ep)
        if "episode" in self.needed_pairs:
            # one balanced partner per distinct frame (half same sequence, half another); pairs/episode_same
            out["episode"], out["episode_same"] = P.episode_pairs(frame_ep)  # [P, 2] pairs, [P] bool labels
        return out

    def prior_losses(self, s_all: torch.Tensor, batch, pairs: dict, frames: torch.Tensor | None = None,
                     frame_rows: torch.Tensor | None = None) -> tuple[dict[str, torch.Tensor], dict]:
        """{prior: loss} over every registered prior (0 for the disabled ones), and the priors' extra logs.
        ``frames``: the step's distinct frames, normalised (for the losses that need them); ``frame_rows``: which
        rows of ``s_all`` they are, when only a subset is given (None: all, in order)."""
        s, s1 = s_all[batch["idx_t"]], s_all[batch["idx_t1"]]
        states = StepStates(s_all=s_all, s=s, ds=s1 - s, pairs=pairs, action=batch.get("action"),
                            action_id=batch.get("action_id"), reward_next=batch.get("reward_next"), frames=frames,
                            frame_rows=frame_rows)
        zero, losses, logs = s_all.sum() * 0.0, {}, {}
        for name, prior in PRIORS.items():
            if not self.weights.get(name):
                losses[name] = zero
                continue
            x = states.columns(*self.slices[name]) if name in self.slices else states
            out = prior.loss(x, self.head(name))
            losses[name], extra = out if isinstance(out, tuple) else (out, {})
            logs.update(extra)
        return losses, logs

    def frame_targets(self, frames_uint8: torch.Tensor) -> tuple[torch.Tensor | None, torch.Tensor | None]:
        """The reconstruction's targets (the step's distinct frames, normalised) and which of them they are: every
        frame, or a random ``reconstruction_frames`` of them (an unbiased estimate of the same mean, at a fraction
        of the decoder's cost). (None, None) when no enabled loss needs frames."""
        if not self.needs_frames:
            return None, None
        k = self.hparams.get("reconstruction_frames")
        if k is None or int(k) >= len(frames_uint8):
            return self.prepare(frames_uint8), None
        rows = torch.randperm(len(frames_uint8), device=frames_uint8.device)[:int(k)]
        return self.prepare(frames_uint8[rows]), rows

    def training_step(self, batch, batch_idx):
        pairs = self.batch_pairs(batch)
        s_all = self.encode(batch["frames"])  # each distinct frame of the step encoded once
        frames, rows = self.frame_targets(batch["frames"])
        losses, logs = self.prior_losses(s_all, batch, pairs, frames, rows)
        loss = sum(self.weights.get(k, 0.0) * v for k, v in losses.items())
        bs = len(batch["idx_t"])
        self.log("train/loss", loss, prog_bar=True, batch_size=bs)
        # the per-prior values and pair counts are step values that reach the loggers only on their steps
        # (trainer.log_every_n_steps): kept here, logged in on_train_batch_end when the step is one of those
        logs = {k: v.detach() if isinstance(v, torch.Tensor) else v for k, v in logs.items()}
        self._step_logs = (bs, {k: losses[k].detach() for k in self.enabled}, logs, pairs)
        return loss

    def on_train_batch_end(self, outputs, batch, batch_idx):
        pending, self._step_logs = getattr(self, "_step_logs", None), None
        if pending is None or not logs_written_this_step(self.trainer):
            return
        bs, losses, logs, pairs = pending
        for k, v in losses.items():
            self.log(f"train/{k}", v, batch_size=bs)
        for k, v in logs.items():
            self.log(f"train/{k}", v, batch_size=bs)
        for k, v in pairs.items():  # pair counts; a bool label vector (episode_same) logs its number of True
            n = float(v.sum()) if v.dtype == torch.bool else float(len(v))
            self.log(f"pairs/{k}", n, batch_size=bs, reduce_fx="mean")


def logs_written_this_step(trainer) -> bool:
    """Whether the loggers write this training step's step values (Lightning's own test: every
    ``log_every_n_steps``-th step, the step a callback stopped the training at, every step of a fast_dev_run); True
    where that cannot be told. Valid from ``on_train_batch_end`` on, after the callbacks' hooks of the step."""
    if getattr(trainer, "fast_dev_run", False):
        return True
    connector = getattr(trainer, "_logger_connector", None)
    try:
        return bool(connector.should_update_logs)
    except Exception:  # noqa: BLE001 - another Lightning: log every step as before
        return True


def data_context(dm) -> dict:
    """The dataset's actions and rewards as :class:`PriorsModule` takes them (``action_dim``, ``n_actions``,
    ``reward_values``): from ``dataset.json`` (the discrete action table) and the reward array. A dataset whose
    training transitions all have the zero action (and no action ids) has no actions: ``action_dim`` 0."""
    meta, a = dm.meta, dm.arrays
    table = meta.get("action_table") if meta.get("action_kind") == "discrete" else None
    t = dm.train_starts
    moved = bool(np.any(a["action"][t] != 0)) or bool(np.any(a["action_id"][t] >= 0))
    return {"action_dim": int(meta.get("action_dim") or 0) if moved else 0,
            "n_actions": len(table) if table and moved else 0,
            "reward_values": sorted(float(r) for r in np.unique(a["reward"]))}


def _split(cfg):
    split = OmegaConf.select(cfg, "priors.split")
    return OmegaConf.to_container(split, resolve=True) if OmegaConf.is_config(split) else split


def check_reconstruction_frames(k) -> None:
    """A ValueError naming ``priors.reconstruction_frames`` unless it is null or an integer >= 1."""
    if k is not None and (isinstance(k, bool) or not isinstance(k, int) or k < 1):
        raise ValueError(f"priors.reconstruction_frames: expected null or an integer >= 1, got {k!r}")


def _build(cfg, dm, encoder: dict) -> PriorsModule:
    ref = dm.reference
    return PriorsModule(
        weights=OmegaConf.to_container(cfg.priors.weights), action_match=cfg.dataset.action_match,
        action_precision=float(cfg.dataset.action_precision), action_tolerance=float(cfg.dataset.action_tolerance),
        cross_episode_only=bool(cfg.priors.cross_episode_only),
        reference_point=None if ref is None else ref.point.tolist(),
        reference_tolerance=None if ref is None else ref.tolerance.tolist(), split=_split(cfg), **data_context(dm),
        reconstruction_frames=cfg.priors.get("reconstruction_frames"), **encoder)


def _check(cfg) -> None:
    weights = check_weights(OmegaConf.to_container(cfg.priors.weights))
    if cfg.priors.reference.mode not in ("adhoc", "random"):
        raise ValueError(f"priors.reference.mode: expected adhoc or random, got {cfg.priors.reference.mode!r}")
    try:
        split = _split(cfg)
    except Exception as e:  # noqa: BLE001 (an interpolation that does not resolve, e.g. no split for this state_dim)
        raise ValueError(f"priors.split: {type(e).__name__}: {str(e).splitlines()[0]}") from None
    check_split(split, weights, int(cfg.state_dim))
    check_reconstruction_frames(cfg.priors.get("reconstruction_frames"))


def _check_data(cfg, dm) -> None:
    check_context(check_weights(OmegaConf.to_container(cfg.priors.weights)),
                  HeadContext(state_dim=int(cfg.state_dim), **data_context(dm)))


register_method(Method("priors", data="transitions", trains=True, build=_build, module=PriorsModule, priors=True,
                       check=_check, check_data=_check_data))
