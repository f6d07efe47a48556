"""The dependency direction of DESIGN.md, checked on the source: entry points sit on top (nothing imports
them), the ground floor (priors, pairs, metrics, models, dataset format) imports no Lightning or Hydra, and
``sim/`` imports nothing from ``srl/``."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ENTRY_POINTS = {"srl.train", "srl.evaluate", "sim.generate", "srl.rl.cli", "srl.rl.throughput"}
GROUND_FLOOR = ["srl/priors.py", "srl/model_losses.py", "srl/pairs.py", "srl/metrics.py", "srl/nieqa.py",
                "srl/neighbours.py", "srl/reference_offset.py", "srl/feature_cache.py", "srl/autoencoder.py",
                "srl/baselines.py",
                *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "srl" / "backbones").glob("*.py")), "sim/format.py"]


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


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _import_graph() -> dict[str, set[str]]:
    """module -> the project modules it imports, at module level or inside a function alike. ``from a.b import c``
    names the module ``a.b.c`` when that is one, else ``a.b``; relative imports are resolved."""
    paths = {_module_name(p): p for p in _sources()}
    graph = {}
    for name, path in paths.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        edges = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in paths else base for a in node.names]
            else:
                continue
            edges.update(t for t in targets if t in paths and t != name)
        graph[name] = edges
    return graph


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state, stack = {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        stack.pop()
        state[node] = "done"
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_no_import_cycle():
    cycle = _find_cycle(_import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_cycle_finder_finds_one():
    """The check above can fail: a circle through a function-level import is found."""
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert _find_cycle({"a": {"b"}, "b": set()}) is None


def test_every_import_of_a_project_module_resolves():
    """``from <project module> import name`` names something that module has, lazy imports included (a moved
    function leaves no import behind that only fails when its branch runs)."""
    import importlib

    paths = {_module_name(p) for p in _sources()}
    bad = []
    for path in _sources():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module in paths and not node.level:
                module = importlib.import_module(node.module)
                bad += [f"{path.relative_to(ROOT)}:{node.lineno}: {node.module}.{a.name}" for a in node.names
                        if not hasattr(module, a.name) and f"{node.module}.{a.name}" not in paths]
    assert not bad, "imports of names that do not exist:\n" + "\n".join(bad)
