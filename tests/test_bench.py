"""Smoke runs of the benchmark code (bench/) at tiny sizes: it runs, its tables have the expected rows, and
bench_gpu.py's device choice (CUDA, else a one-line exit unless --allow-cpu)."""

from __future__ import annotations

import pytest
import torch

from bench import bench_gpu
from bench.loop_common import build, sample_batches, time_bare, time_loop
from srl.run.build import resolve_precision

needs_no_cuda = pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA")


@needs_no_cuda
def test_bench_gpu_without_cuda_is_one_line(capsys):
    with pytest.raises(SystemExit) as e:
        bench_gpu.main(["--rounds", "1"])
    msg = str(e.value)
    assert msg.startswith("bench_gpu: no CUDA device") and "--allow-cpu" in msg and "\n" not in msg
    assert bench_gpu.pick_device(allow_cpu=True) == "cpu"


def test_loop_timing_and_bare_on_real_loop(synthetic_dir):
    cfg, dm, module = build(["priors=four", "state_dim=2", "backbone=cnn"], str(synthetic_dir))
    batches = sample_batches(dm, 2)  # one batch an epoch here (4 training episodes x 29 transitions, batch 64)
    assert len(batches) == 1 and batches[0].dtype == torch.uint8
    assert time_bare(module, batches, "fp32+cl", steps=2, warmup=1) > 0
    loop = time_loop(cfg, dm, module, steps=3, warmup=1)  # the steps cross epochs
    ms = loop["ms"]
    assert loop["fps"] > 0 and ms["step"] > 0 and ms["pairs"] > 0 and ms["log"] > 0 and ms["prepare"] > 0
    assert ms["model"] == pytest.approx(ms["step"] - ms["between"] - ms["pairs"] - ms["prepare"] - ms["log"])


@needs_no_cuda
@pytest.mark.slow  # ~30-60 s: its paper profile runs bf16, emulated on CPUs without it
def test_bench_gpu_cpu_smoke(synthetic_dir, capsys):
    d = str(synthetic_dir)
    bench_gpu.main(["--allow-cpu", "--data", d, "--paper-data", d, "--backbones", "cnn", "--rounds", "1",
                    "--steps", "2", "--warmup", "1", "--modes", "fp32,fp32+cl", "--paper-steps", "2",
                    "--loop-overrides", "priors=four", "state_dim=2",
                    "--paper-overrides", "priors=four", "state_dim=2", "image_size=64"])
    out = capsys.readouterr().out
    assert f"| cnn 64px freeze=0 | {resolve_precision('auto', 'cpu')}, channels_last=true |" in out
    assert "| paper profile (resnet18 freeze=3, 64 px, batch 10, bf16-mixed) |" in out


def test_bench_losses_smoke(synthetic_dir):
    from bench.bench_losses import ADDED, DECODER_ROW, measure, table

    rows = {k: ADDED[k] for k in ("five priors", "+ inverse", "+ reconstruction")}
    times, info = measure(synthetic_dir, rounds=1, steps=1, warmup=1, rows=rows,
                          extra=["state_dim=2", "priors.reference.tolerance=[0.5,0.5]"], decoder=True)
    assert set(times) == {*rows, DECODER_ROW} and all(t[0] > 0 for t in times.values()) and info["frames"] > 0
    lines = table(times)
    assert lines[2].startswith("| five priors |") and "| 1 | – |" in lines[2]
    assert lines[3].startswith("| + inverse")
    # the decoder row is a part of a step: what it adds is its whole paired ratio
    ratio = times[DECODER_ROW][0] / times["five priors"][0]
    assert lines[-1].startswith(f"| {DECODER_ROW} |") and lines[-1].endswith(f"| {100 * ratio:+.1f} % |")


def test_bare_trainable_part_from_the_frozen_prefix(synthetic_dir, monkeypatch):
    """For a loop that reads the frozen-prefix cache, the bare step is the trainable part on the prefix's outputs:
    the prefix runs once per batch before the timed steps, never inside them."""
    from srl.backbones.efficientnet import EfficientNetLiteEncoder

    cfg, dm, module = build(["priors=four", "state_dim=2", "backbone=efficientnet_lite0", "backbone.freeze=18",
                             "backbone.pretrained=false", "backbone.pool_size=2"], str(synthetic_dir))
    batches = sample_batches(dm, 2)
    calls = []
    orig = EfficientNetLiteEncoder.frozen_prefix
    monkeypatch.setattr(EfficientNetLiteEncoder, "frozen_prefix",
                        lambda self, x: (calls.append(len(x)), orig(self, x))[1])
    assert time_bare(module, batches, "fp32+cl", steps=3, warmup=1, from_prefix=True) > 0
    assert calls == [len(b) for b in batches]
    calls.clear()
    assert time_bare(module, batches, "fp32", steps=2, warmup=1) > 0 and calls == []  # the whole encoder's forward
