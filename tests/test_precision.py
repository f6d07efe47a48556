"""precision=auto (srl.run.build.resolve_precision): bf16-mixed where bf16 is native, 32-true elsewhere; other values
pass through unchanged."""

from __future__ import annotations

import torch

from srl.machine import cpu_has_native_bf16
from srl.run.build import resolve_precision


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


XEON = "processor\t: 0\nmodel name\t: Intel(R) Xeon(R) Platinum 8480+\nflags\t\t: fpu avx512f amx_bf16 amx_tile\n"
EPYC = "processor\t: 0\nmodel name\t: AMD EPYC\nflags\t\t: fpu sse avx2\n"


def test_machine_facts_from_cpuinfo():
    from srl.machine import cpu_model, describe, machine

    assert cpu_model(XEON) == "Intel(R) Xeon(R) Platinum 8480+" and cpu_has_native_bf16(XEON)
    assert cpu_model(EPYC) == "AMD EPYC" and not cpu_has_native_bf16(EPYC)
    assert cpu_model("") and not cpu_has_native_bf16("")  # no /proc/cpuinfo: platform's name or "unknown"
    m = machine(EPYC)
    assert m["cpu"] == "AMD EPYC" and m["bf16_native"] is False and m["cores"] >= 1
    assert describe({"cpu": "AMD EPYC", "cores": 2, "bf16_native": False}) == "AMD EPYC, 2 cores, no native bf16"
    assert describe({"cpu": "X", "bf16_native": True}) == "X, native bf16"
    assert describe(None) == describe({}) == "unknown machine"
