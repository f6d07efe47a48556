"""The house rules of docs/architecture.md, checked on the source: entry points sit on top (nothing imports them);
each room of ``srl/`` imports only what its rules allow (the ground floor, priors, metrics and backbones, no
Lightning or Hydra); ``sim/`` imports nothing from ``srl/``; no import circle, not even through a function-level
import; every function-level import says why it is lazy; no two modules share a name stem; ``srl/`` keeps at most
six modules beside its folders; no method, prior or backbone name is spelled outside its registry entry; no file
cites a document that is not in the repository."""

from __future__ import annotations

import ast
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ENTRY_POINTS = {"srl.run.cli", "sim.generate", "srl.rl.cli", "srl.rl.throughput"}
NO_FRAMEWORKS = ("lightning", "hydra", "omegaconf", "wandb")
#: room -> (the frameworks it must not import, the srl packages it may import besides its own)
#: what every room above the ground floor may use: the user's errors, the result-file writers and the machine's facts
#: (standard library)
SHARED = {"srl.errors", "srl.files", "srl.machine"}
ROOMS = {
    "srl/priors": (NO_FRAMEWORKS, {"srl.backbones"}),
    "srl/metrics": (NO_FRAMEWORKS, set()),
    "srl/backbones": (NO_FRAMEWORKS, set()),
    "srl/data": (("hydra", "omegaconf", "wandb"), {"srl.priors", *SHARED}),
    "srl/methods": (("wandb",), {"srl.backbones", "srl.priors", "srl.data", *SHARED}),
    "srl/report": (("hydra", "omegaconf"), {"srl.metrics", "srl.priors", "srl.methods", "srl.backbones", "srl.data",
                                            *SHARED}),
    "srl/run": ((), {"srl.metrics", "srl.priors", "srl.methods", "srl.backbones", "srl.data", "srl.report", *SHARED}),
    "srl/rl": ((), {"srl.backbones", "srl.methods", "srl.run", *SHARED}),
}
GROUND_FLOOR = [*(str(p.relative_to(ROOT)) for room in ("srl/priors", "srl/metrics", "srl/backbones")
                  for p in sorted((ROOT / room).glob("*.py"))), "sim/format.py"]
#: stems that several modules may share: they are the same kind of thing
SHARED_STEMS = {"__init__", "registry", "cli"}
#: documents a clone does not have (the steering notes beside the checkout), spelled so that this file cites none
OUTSIDE_DOCS = ("DESIGN" + ".md", "../" + "shared")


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
    bad = {n for n in _imports(ROOT / rel) if n.split(".")[0] in NO_FRAMEWORKS}
    assert not bad, f"{rel} imports {sorted(bad)}"


@pytest.mark.parametrize("room", sorted(ROOMS))
def test_each_room_imports_what_its_rules_allow(room):
    frameworks, allowed = ROOMS[room]
    own = room.replace("/", ".")
    for path in sorted((ROOT / room).rglob("*.py")):
        names = _imports(path)
        bad = {n for n in names if n.split(".")[0] in frameworks}
        assert not bad, f"{path.relative_to(ROOT)} imports {sorted(bad)} (the rules of {room}: no {frameworks})"
        outside = {n for n in names if n.startswith("srl.") and not n.startswith(own)
                   and not any(n == a or n.startswith(a + ".") for a in allowed)}
        assert not outside, f"{path.relative_to(ROOT)} imports {sorted(outside)}; {room} may import {sorted(allowed)}"


def test_srl_top_level_is_a_few_modules_beside_its_folders():
    modules = sorted(p.name for p in (ROOT / "srl").glob("*.py"))
    assert len(modules) <= 6, f"srl/ has {len(modules)} modules beside its folders: {modules}"
    for folder in (p for p in (ROOT / "srl").iterdir() if p.is_dir() and p.name != "__pycache__"):
        init = folder / "__init__.py"
        assert init.exists() and ast.get_docstring(ast.parse(init.read_text())), \
            f"{folder.relative_to(ROOT)}: its __init__.py must say what the room owns and may import"


def test_no_two_modules_of_srl_share_a_name_stem():
    seen: dict[str, list[str]] = {}
    for path in sorted((ROOT / "srl").rglob("*.py")):
        seen.setdefault(path.stem, []).append(str(path.relative_to(ROOT)))
    clashes = {stem: paths for stem, paths in seen.items() if len(paths) > 1 and stem not in SHARED_STEMS}
    assert not clashes, f"modules sharing a name stem: {clashes}"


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


def _lazy_imports(path: Path):
    """(first line, last line, text) of every import inside a function of ``path``; the text is the statement's lines
    and the line above it."""
    lines = path.read_text().splitlines()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for sub in ast.walk(node):
                if isinstance(sub, (ast.Import, ast.ImportFrom)):
                    yield sub.lineno, sub.end_lineno, "\n".join(lines[max(0, sub.lineno - 2):sub.end_lineno])


@pytest.mark.parametrize("pkg", ["srl", "sweeps"])
def test_every_lazy_import_says_why(pkg):
    """A function-level import is for a cycle or a heavy optional dependency, and says so: ``# lazy: <reason>`` on
    its line or the line above; the first of a block of such imports (one after the other, blank lines between
    allowed) covers the block."""
    bad = []
    for path in sorted((ROOT / pkg).rglob("*.py")):
        covered_until = -1
        for first, last, text in sorted(set(_lazy_imports(path))):
            if "lazy:" in text:
                covered_until = last
            elif first > covered_until + 2:
                bad.append(f"{path.relative_to(ROOT)}:{first}")
                continue
            covered_until = last
    assert not bad, "function-level imports without a '# lazy: <reason>' comment:\n" + "\n".join(bad)


def _registered_names() -> set[str]:
    from srl.backbones import BACKBONES
    from srl.methods import METHODS
    from srl.priors import PRIORS

    return set(METHODS) | set(PRIORS) | set(BACKBONES)


REGISTRATIONS = {"register_method", "Method", "register_prior", "register_backbone", "register_pair_set",
                 "register_fixed"}


def _name_literals(tree: ast.AST, names: set[str]):
    """String constants equal to a registered name used as a switch: compared (``==``, ``in``), a default argument,
    or in a module-level container (a hidden second registry), outside the registration calls."""
    def consts(node):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            return [node]
        if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            return [e for e in node.elts if isinstance(e, ast.Constant) and isinstance(e.value, str)]
        return []

    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            for side in (node.left, *node.comparators):
                yield from (c for c in consts(side) if c.value in names)
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for d in (*node.args.defaults, *node.args.kw_defaults):
                if d is not None:
                    yield from (c for c in consts(d) if c.value in names)
    for node in getattr(tree, "body", []):
        if isinstance(node, (ast.Assign, ast.AnnAssign)):
            target = node.targets[0] if isinstance(node, ast.Assign) else node.target
            if isinstance(target, ast.Name) and target.id == "__all__":
                continue
            value = node.value
            if isinstance(value, ast.Dict):
                yield from (k for k in (*value.keys, *value.values) if isinstance(k, ast.Constant) and k.value in names)
            elif value is not None:
                yield from (c for c in consts(value) if c.value in names)


def test_no_method_prior_or_backbone_name_outside_its_registry_entry():
    names = _registered_names()
    bad = []
    for path in sorted([*(ROOT / "srl").rglob("*.py"), *(ROOT / "sweeps").rglob("*.py")]):
        bad += [f"{path.relative_to(ROOT)}:{c.lineno}: {c.value!r}" for c in _name_literals(ast.parse(path.read_text()),
                                                                                            names)]
    assert not bad, "registered names spelled outside their registry entry (read the registry instead):\n" + \
        "\n".join(bad)


def test_the_name_check_finds_a_switch():
    """The check above can fail: a comparison, a default and a module-level set of names are found."""
    tree = ast.parse('NO_CURVE = {"untrained"}\ndef f(backbone="cnn"):\n    return backbone == "cnn"\n')
    assert sorted(c.value for c in _name_literals(tree, {"cnn", "untrained"})) == ["cnn", "cnn", "untrained"]


def test_no_file_cites_a_document_outside_the_repository():
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    bad = []
    for rel in files:
        path = ROOT / rel
        if path.suffix in (".py", ".md", ".yaml", ".toml") and path.exists():
            bad += [f"{rel}:{i}" for i, line in enumerate(path.read_text().splitlines(), 1)
                    if any(doc in line for doc in OUTSIDE_DOCS)]
    assert not bad, "files citing a document that is not in this repository (cite docs/ instead): " + ", ".join(bad)
