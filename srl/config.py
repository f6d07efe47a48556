"""Checks of a composed training config, before any work: every message names the offending key."""

from __future__ import annotations

from pathlib import Path

from srl.errors import UserError
from srl.module import PRIOR_NAMES

METHODS = ("priors", "supervised", "autoencoder", "ground_truth", "untrained", "pixels", "pca")
BACKBONE_DEPTH = {"resnet18": 8, "cnn": 5}
ACTION_MATCH = ("exact", "round", "tolerance")


class ConfigError(UserError, ValueError):
    """A bad value in the training config; the message starts with the key."""


def generate_command(cfg) -> str:
    return (f"srl-generate dataset={cfg.dataset.name} image_size={cfg.image_size}"
            + ("" if str(cfg.data_root) == "data" else f" data_root={cfg.data_root}"))


def check_config(cfg, dataset_dir: Path | None = None) -> None:
    def fail(key, msg):
        raise ConfigError(f"{key}: {msg}")

    method = cfg.method.name
    if method not in METHODS:
        fail("method.name", f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    if _num(cfg, "state_dim") < 1:
        fail("state_dim", f"must be >= 1, got {cfg.state_dim}")
    name = cfg.backbone.name
    if name not in BACKBONE_DEPTH:
        fail("backbone.name", f"unknown backbone {name!r}; expected one of {', '.join(BACKBONE_DEPTH)}")
    depth = BACKBONE_DEPTH[name]
    if not 0 <= _num(cfg, "backbone.freeze") <= depth:
        fail("backbone.freeze", f"{cfg.backbone.freeze} is outside 0..{depth} for {name} "
             f"({'conv1, bn1, relu, maxpool, layer1..layer4' if name == 'resnet18' else 'its 5 conv blocks'})")
    if cfg.backbone.get("frozen_cache", "off") not in ("auto", "on", "off"):
        fail("backbone.frozen_cache", f"expected auto, on or off, got {cfg.backbone.frozen_cache!r}")
    if _num(cfg, "image_size") < 32 or _num(cfg, "image_size") % 32:
        fail("image_size", f"must be a multiple of 32 (>= 32) for the encoders/decoder, got {cfg.image_size}")
    for key in ("batch_size", "epochs"):
        if _num(cfg, key) < 1:
            fail(key, f"must be >= 1, got {cfg[key]}")
    if _num(cfg, "lr", float) <= 0:
        fail("lr", f"must be > 0, got {cfg.lr}")
    if cfg.callbacks.get("evaluate", "last") not in ("last", "best"):
        fail("callbacks.evaluate", f"expected last or best, got {cfg.callbacks.evaluate!r}")
    if not isinstance(cfg.callbacks.get("viewer", True), bool):
        fail("callbacks.viewer", f"expected true or false, got {cfg.callbacks.viewer!r}")
    if cfg.dataset.action_match not in ACTION_MATCH:
        fail("dataset.action_match", f"expected one of {', '.join(ACTION_MATCH)}, got {cfg.dataset.action_match!r}")
    if method == "priors":
        weights = cfg.priors.weights
        for k, v in weights.items():
            if k not in PRIOR_NAMES:
                fail(f"priors.weights.{k}", f"unknown prior; known priors: {', '.join(PRIOR_NAMES)}")
            if v is None or _num(cfg, f"priors.weights.{k}", float) < 0:
                fail(f"priors.weights.{k}", f"weights must be >= 0, got {v}")
        if not any(float(v) > 0 for v in weights.values()):
            fail("priors.weights", "all weights are 0: enable at least one prior")
        if cfg.priors.reference.mode not in ("adhoc", "random"):
            fail("priors.reference.mode", f"expected adhoc or random, got {cfg.priors.reference.mode!r}")
    if dataset_dir is not None and not (dataset_dir / "dataset.json").exists() and not cfg.dataset.auto_generate:
        fail("dataset.dir", f"no dataset at {dataset_dir}; generate it with `{generate_command(cfg)}` "
             "(or pass dataset.auto_generate=true)")


def _num(cfg, key: str, kind=int):
    """``cfg.<key>`` as a number; a value that is not one is the user's error, named by its key."""
    from omegaconf import OmegaConf

    value = OmegaConf.select(cfg, key)
    try:
        return kind(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{key}: expected {'an integer' if kind is int else 'a number'}, got {value!r}") from None
