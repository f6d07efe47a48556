"""The frozen encoders an RL observation can come from.

- :func:`load_learned`: the encoder of an ``srl-train`` run folder (any method with an encoder: priors,
  autoencoder, supervised, untrained), loaded with :func:`srl.evaluation.load_run`.  ``untrained`` runs keep
  no checkpoint: their encoder is rebuilt from the run's config under the run's seed, exactly as
  ``srl.training.run`` built it, and checked against the run's ``states.npz`` when the dataset is at hand.
- :func:`random_encoder`: a freshly initialised encoder (the floor), seeded.

Both return an :class:`srl.methods.encoder.EncoderModule` in eval mode with no gradients and every BatchNorm that
follows a convolution folded into it (:func:`fuse_conv_bn`: the same function, ~15 % cheaper per frame);
``encode`` takes uint8 ``(N, H, W, 3)`` frames.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch


class RunError(ValueError):
    """A ``run=`` folder that cannot provide an encoder; the message names the folder."""


def fuse_conv_bn(module: torch.nn.Module) -> int:
    """Folds every eval-mode ``BatchNorm2d`` that directly follows a ``Conv2d`` into the convolution (the same
    function, one layer less): inside an ``nn.Sequential`` (the small CNN's blocks), and the pairs a module names
    in its ``conv_bn_pairs`` attribute (EfficientNet-Lite's stem, blocks and head); returns how many."""
    from torch.nn.utils.fusion import fuse_conv_bn_eval

    n = 0
    for m in list(module.modules()):
        if isinstance(m, torch.nn.Sequential):
            for i in range(len(m) - 1):
                if isinstance(m[i], torch.nn.Conv2d) and isinstance(m[i + 1], torch.nn.BatchNorm2d):
                    m[i] = fuse_conv_bn_eval(m[i], m[i + 1])
                    m[i + 1] = torch.nn.Identity()
                    n += 1
        for conv, bn in getattr(m, "conv_bn_pairs", ()):
            c, b = getattr(m, conv, None), getattr(m, bn, None)
            if isinstance(c, torch.nn.Conv2d) and isinstance(b, torch.nn.BatchNorm2d):
                setattr(m, conv, fuse_conv_bn_eval(c, b))
                setattr(m, bn, torch.nn.Identity())
                n += 1
    return n


def _freeze(module):
    module.eval()
    for p in module.parameters():
        p.requires_grad_(False)
    fuse_conv_bn(module)
    return module


def run_info(run_dir: Path) -> dict:
    """What the RL job needs to know about a run folder before loading it: method, scene, image size, state
    dim. Raises :class:`RunError` for a folder ``srl-train`` did not write (or a ground-truth run)."""
    from omegaconf import OmegaConf

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunError(f"run={run_dir}: no such run folder")
    cfg_file = run_dir / ".hydra" / "config.yaml"
    if not cfg_file.exists():
        raise RunError(f"run={run_dir}: not an srl-train run folder (no .hydra/config.yaml)")
    cfg = OmegaConf.load(cfg_file)
    method = str(cfg.method.name)
    if method == "ground_truth":
        raise RunError(f"run={run_dir}: a method=ground_truth run has no encoder; use obs=ground_truth")
    if method != "untrained" and not list((run_dir / "checkpoints").glob("*.ckpt")):
        raise RunError(f"run={run_dir}: no checkpoint in {run_dir / 'checkpoints'} (unfinished run?)")
    priors = str(cfg.priors.name) if method == "priors" and "priors" in cfg else None
    return {"method": method, "priors": priors, "scene": str(cfg.dataset.scene), "dataset": str(cfg.dataset.name),
            "image_size": int(cfg.image_size), "state_dim": int(cfg.state_dim), "seed": int(cfg.seed)}


def _rebuild_untrained(cfg, run_dir: Path):
    import lightning as L

    from srl.build import build_module

    L.seed_everything(int(cfg.seed), workers=True, verbose=False)
    module = _freeze(build_module(cfg, dm=None))
    states = run_dir / "states.npz"
    import json

    meta = run_dir / "metrics.json"
    data = Path((json.loads(meta.read_text()).get("config") or {}).get("dataset_dir") or str(cfg.dataset.dir)
                if meta.exists() else str(cfg.dataset.dir))
    if states.exists() and (data / "frames.npy").exists():  # the run's first states must be reproduced
        want = np.load(states)["states"][:4]
        frames = np.load(data / "frames.npy", mmap_mode="r")[:4]
        with torch.no_grad():
            got = module.encode(torch.from_numpy(np.ascontiguousarray(frames))).numpy()
        if not np.allclose(got, want, atol=1e-4):
            raise RunError(f"run={run_dir}: the rebuilt untrained encoder does not reproduce the run's states.npz")
    return module


def load_learned(run_dir: Path):
    """The frozen encoder of the run folder ``run_dir``."""
    from srl.evaluation import load_run

    run_dir = Path(run_dir)
    run_info(run_dir)
    cfg, run_dir, module = load_run(run_dir)
    if module is None:  # untrained: no checkpoint is kept
        module = _rebuild_untrained(cfg, run_dir)
    return _freeze(module.cpu())


def random_encoder(backbone: str = "cnn", state_dim: int = 3, image_size: int = 64, seed: int = 0,
                   normalize: str = "simple"):
    """A random frozen encoder (the floor row): the given backbone, freshly initialised under ``seed``."""
    from srl.methods.encoder import EncoderModule

    with torch.random.fork_rng():
        torch.manual_seed(int(seed))
        module = EncoderModule(backbone=backbone, state_dim=int(state_dim), image_size=int(image_size),
                               normalize=normalize)
    return _freeze(module)
