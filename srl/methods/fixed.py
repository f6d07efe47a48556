"""Representations with no training: the ground truth itself (the floor row), a random encoder (the chance
row), and the raw pixels and PCA of :mod:`srl.baselines`."""

from __future__ import annotations

from srl.baselines import FixedRepresentation
from srl.methods.encoder import EncoderModule
from srl.methods.registry import Method, register_method


def _untrained(cfg, dm, encoder: dict) -> EncoderModule:
    return EncoderModule(**encoder)


def _fixed(cfg, dm, encoder: dict) -> FixedRepresentation:
    """Pixels / PCA; PCA is fitted on the training frames only."""
    return FixedRepresentation(cfg.method.name, int(cfg.state_dim), cfg.method.get("resolution")).fit(
        dm.data.frames, dm.train_frames)


register_method(Method("ground_truth", data="transitions", trains=False))
register_method(Method("untrained", data="transitions", trains=False, build=_untrained, module=EncoderModule))
for _name in ("pixels", "pca"):
    register_method(Method(_name, data="frames", trains=False, build=_fixed, refit=True))
