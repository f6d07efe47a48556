"""Shared pieces of the loop benchmarks (bench_loop.py, bench_cache.py, bench_growth.py, bench_gpu.py).

- :func:`build`: the real srl-train config (Hydra compose), datamodule and LightningModule;
- :func:`time_loop`: the real Lightning ``Trainer.fit`` for a number of steps, validation and checkpoints off,
  with a callback that times every step and wrappers that time the pair masks, preprocessing and logging;
- :func:`time_bare`: a bare fwd + bwd + Adam step of a fresh copy of the same encoder on the same batches.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

import lightning as L
import torch
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from lightning.pytorch.callbacks import Callback

from srl.backbones import preprocess
from srl.methods.encoder import adam_kernel
from srl.run.build import build_datamodule, build_module, resolve_precision

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_DATA = "data/static_button_distractors-64px"  # the default data_root of srl-train
#: bare modes: name -> (bf16 autocast, channels_last)
MODES = {"fp32": (False, False), "fp32+cl": (False, True), "bf16": (True, False), "bf16+cl": (True, True)}


_clock = time.perf_counter


def use_cpu_clock(on: bool = True) -> None:
    """Time in this process's CPU seconds (``time.process_time``) instead of wall seconds: on a shared machine
    with 1 torch thread it measures the work done, not the share of the CPU the process was given."""
    global _clock
    _clock = time.process_time if on else time.perf_counter


def now() -> float:
    return _clock()


def load_avg() -> str:
    return f"{os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else "n/a"


def compose_cfg(overrides: list[str]):
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        return compose("train", overrides=[f"run_dir={tempfile.gettempdir()}/srl-bench-run", *overrides])


def build(overrides: list[str], data_dir: str):
    """(cfg, datamodule, module) for ``srl-train`` with these overrides on the dataset folder ``data_dir``."""
    cfg = compose_cfg([f"dataset.dir={data_dir}", *overrides])
    L.seed_everything(int(cfg.seed), verbose=False)
    dm = build_datamodule(cfg, Path(data_dir))
    dm.setup("fit")
    return cfg, dm, build_module(cfg, dm)


class _Timer:
    def __init__(self):
        self.total = 0.0

    def wrap(self, fn):
        def timed(*a, **kw):
            t = now()
            try:
                return fn(*a, **kw)
            finally:
                self.total += now() - t
        return timed


class StepClock(Callback):
    def __init__(self):
        self.starts, self.ends, self.frames = [], [], []

    def on_train_batch_start(self, trainer, pl_module, batch, batch_idx):
        self.starts.append(now())
        self.frames.append(len(batch["frames"]))

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx):
        self.ends.append(now())


def time_loop(cfg, dm, module, steps: int, warmup: int, device: str = "cpu") -> dict:
    """The real Lightning loop for ``warmup + steps`` steps; rates over the last ``steps`` (fit start excluded).

    Returns frames/s (distinct frames encoded per second), ms per step and its breakdown: ``between`` (from the
    end of a step to the start of the next: the DataLoader fetch and Lightning's bookkeeping), ``pairs``
    (``batch_pairs``: the prior pair masks), ``prepare`` (uint8 -> float), ``log`` (``self.log`` calls) and
    ``model`` (the rest of the step: forward, losses, backward, Adam, scheduler).
    """
    clock, timers = StepClock(), {k: _Timer() for k in ("pairs", "prepare", "log")}
    if hasattr(module, "batch_pairs"):
        module.batch_pairs = timers["pairs"].wrap(module.batch_pairs)
    module.prepare = timers["prepare"].wrap(module.prepare)
    module.log = timers["log"].wrap(module.log)
    marks = {}

    class Mark(Callback):  # the helpers' totals at the end of the warmup (steps counted over epochs)
        def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx):
            if len(clock.ends) == warmup:
                marks.update({k: t.total for k, t in timers.items()})

    tcfg = {k: v for k, v in dict(cfg.trainer).items() if v is not None and k not in ("max_epochs",)}
    tcfg.update(max_steps=warmup + steps, max_epochs=-1, limit_val_batches=0, num_sanity_val_steps=0,
                enable_checkpointing=False, enable_progress_bar=False, enable_model_summary=False,
                accelerator=device, devices=1)
    with tempfile.TemporaryDirectory() as tmp:
        from lightning.pytorch.loggers import CSVLogger

        trainer = L.Trainer(default_root_dir=tmp, logger=CSVLogger(tmp, name="", version="csv"),
                            callbacks=[clock, Mark()],
                            precision=resolve_precision(cfg.precision, device), **tcfg)
        t_fit = now()
        trainer.fit(module, datamodule=dm)
        fit_s = now() - t_fit
    s, e, f = clock.starts, clock.ends, clock.frames
    n = len(e) - warmup
    span = e[-1] - e[warmup - 1]
    between = sum(s[i] - e[i - 1] for i in range(warmup, len(e)))
    parts = {k: (timers[k].total - marks.get(k, 0.0)) for k in timers}
    ms = {k: 1e3 * v / n for k, v in parts.items()}
    ms["between"] = 1e3 * between / n
    ms["step"] = 1e3 * span / n
    ms["model"] = ms["step"] - ms["between"] - ms["pairs"] - ms["prepare"] - ms["log"]
    return {"fps": sum(f[warmup:]) / span, "ms": ms, "frames_per_step": statistics.mean(f[warmup:]),
            "fit_s": fit_s, "first_step_s": s[0] - t_fit}


def sample_batches(dm, n: int) -> list[torch.Tensor]:
    """The uint8 frames of the first ``n`` training batches (the loop's batch shapes)."""
    out = []
    for b in dm.train_dataloader():
        out.append(b["frames"])
        if len(out) == n:
            break
    return out


def time_bare(module, batches, mode: str, steps: int, warmup: int, device: str = "cpu", seed: int = 0,
              from_prefix: bool = False) -> float:
    """img/s of fwd + bwd + Adam for a fresh copy of ``module``'s encoder (same init) in ``mode``. With
    ``from_prefix`` only its trainable part runs, on the frozen prefix's outputs for the batches (computed before
    the timing): the bare counterpart of a loop that reads the frozen-prefix cache."""
    bf16, cl = MODES[mode]
    torch.manual_seed(seed)
    enc = type(module.encoder)(**_encoder_args(module)).to(device).train()
    if cl:
        enc = enc.to(memory_format=torch.channels_last)
    xs = [preprocess(b.to(device), module.hparams.normalize, channels_last=cl) for b in batches]
    params = [p for p in enc.parameters() if p.requires_grad]
    opt = torch.optim.Adam(params, lr=1e-4, **adam_kernel(params))  # the loop's Adam kernel
    dev = torch.device(device)
    forward = enc
    if from_prefix:
        with torch.no_grad(), torch.autocast(dev.type, dtype=torch.bfloat16, enabled=bf16):
            xs = [enc.frozen_prefix(x) for x in xs]
        forward = enc.trainable_rest

    def step(x):
        opt.zero_grad(set_to_none=True)
        with torch.autocast(dev.type, dtype=torch.bfloat16, enabled=bf16):
            y = forward(x)
        y.float().square().mean().backward()
        opt.step()

    for i in range(warmup):
        step(xs[i % len(xs)])
    sync(dev)
    t, frames = now(), 0
    for i in range(steps):
        x = xs[i % len(xs)]
        step(x)
        frames += len(x)
    sync(dev)
    return frames / (now() - t)


def sync(dev: torch.device) -> None:
    if dev.type == "cuda":
        torch.cuda.synchronize(dev)


def _encoder_args(module) -> dict:
    h = module.hparams
    kw = dict(state_dim=h.state_dim, freeze=h.freeze, hidden=h.hidden, **(h.encoder_kwargs or {}))
    if h.backbone.startswith(("resnet", "efficientnet")):
        kw["pretrained"] = False  # same architecture; the weights' values do not change the speed
    return kw


def spread(values: list[float]) -> str:
    return f"{statistics.median(values):.2f} [{min(values):.2f}-{max(values):.2f}]"
