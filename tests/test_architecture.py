"""The dependency direction of DESIGN.md, checked on the source: entry points sit on top (nothing imports
them), the ground floor (priors, pairs, metrics, models, dataset format) imports no Lightning or Hydra, and
``sim/`` imports nothing from ``srl/``."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ENTRY_POINTS = {"srl.train", "srl.evaluate", "sim.generate", "srl.rl.cli", "srl.rl.throughput"}
GROUND_FLOOR = ["srl/priors.py", "srl/pairs.py", "srl/metrics.py", "srl/nieqa.py", "srl/models.py", "sim/format.py"]


def _imports(path: Path) -> set[str]:
    """Every module named by an import statement anywhere in the file (lazy imports included)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{a.name}" for a in node.names)
    return names


def _sources():
    for pkg in ("srl", "sim", "sweeps", "bench"):
        yield from sorted((ROOT / pkg).rglob("*.py"))


@pytest.mark.parametrize("path", list(_sources()), ids=lambda p: str(p.relative_to(ROOT)))
def test_nothing_imports_an_entry_point(path):
    bad = _imports(path) & ENTRY_POINTS
    assert not bad, f"{path.relative_to(ROOT)} imports entry point(s) {sorted(bad)}"


@pytest.mark.parametrize("rel", GROUND_FLOOR)
def test_ground_floor_imports_no_lightning_or_hydra(rel):
    bad = {n for n in _imports(ROOT / rel) if n.split(".")[0] in ("lightning", "hydra", "omegaconf", "wandb")}
    assert not bad, f"{rel} imports {sorted(bad)}"


def test_sim_imports_nothing_from_srl():
    for path in sorted((ROOT / "sim").rglob("*.py")):
        bad = {n for n in _imports(path) if n == "srl" or n.startswith("srl.")}
        assert not bad, f"{path.relative_to(ROOT)} imports {sorted(bad)}"
