"""precision=auto (srl.run.build.resolve_precision): bf16-mixed where bf16 is native, 32-true elsewhere; other values
pass through unchanged."""

from __future__ import annotations

import torch

from srl.run.build import cpu_has_native_bf16, resolve_precision


def test_explicit_values_pass_through():
    for p in ("32-true", "bf16-mixed", "16-mixed", 32):
        assert resolve_precision(p, "cpu") == p


def test_auto_on_cpu_follows_the_cpu_flags():
    flags = open("/proc/cpuinfo").read() if __import__("os").path.exists("/proc/cpuinfo") else ""
    native = "amx_bf16" in flags or "avx512_bf16" in flags
    assert cpu_has_native_bf16() == native
    assert resolve_precision("auto", "cpu") == ("bf16-mixed" if native else "32-true")


def test_auto_on_gpu_accelerator_without_cuda_is_the_cpu_choice():
    if torch.cuda.is_available():
        assert resolve_precision("auto", "gpu") in ("bf16-mixed", "32-true")
    else:
        assert resolve_precision("auto", "gpu") == resolve_precision("auto", "cpu")
