"""What machine a run ran on: the CPU's model, its core count and whether it computes bf16 in hardware.

Trained numbers and job times differ between machines (docs/results/2026-12-15-reproducibility.md): on a CPU
without native bf16, ``precision: auto`` trains in fp32 (``srl.run.build.resolve_precision``), slower and not value
for value the same. Every training run writes these facts into its ``metrics.json`` (``config.machine``) and every
run of the benchmark command into its piece record, so a result says where it came from. Standard library only.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path

CPUINFO = Path("/proc/cpuinfo")


def _cpuinfo() -> str:
    try:
        return CPUINFO.read_text()
    except OSError:
        return ""


def cpu_model(cpuinfo: str | None = None) -> str:
    """The CPU's model name (the first ``model name`` line of /proc/cpuinfo), else ``platform.processor()``, else
    "unknown"."""
    for line in (_cpuinfo() if cpuinfo is None else cpuinfo).splitlines():
        key, _, value = line.partition(":")
        if key.strip() == "model name" and value.strip():
            return value.strip()
    return platform.processor() or "unknown"


def cpu_has_native_bf16(cpuinfo: str | None = None) -> bool:
    """Whether this CPU computes bf16 in hardware (AMX or AVX512-BF16 among the /proc/cpuinfo flags; False where
    there is no /proc/cpuinfo)."""
    flags = _cpuinfo() if cpuinfo is None else cpuinfo
    return "amx_bf16" in flags or "avx512_bf16" in flags


def machine(cpuinfo: str | None = None) -> dict:
    """{"cpu": model, "cores": logical cores, "bf16_native": bool}: this machine, as a record writes it."""
    return {"cpu": cpu_model(cpuinfo), "cores": os.cpu_count(), "bf16_native": cpu_has_native_bf16(cpuinfo)}


def describe(record: dict | None) -> str:
    """A record's machine in words: "AMD EPYC, 2 cores, no native bf16"; "unknown machine" for None or {}."""
    if not record:
        return "unknown machine"
    bf16 = record.get("bf16_native")
    return ", ".join(x for x in (record.get("cpu") or "unknown CPU",
                                 f"{record['cores']} cores" if record.get("cores") else None,
                                 None if bf16 is None else ("native bf16" if bf16 else "no native bf16")) if x)
