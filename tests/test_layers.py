"""The package's layers: every import goes down (or stays in its layer), and none is circular.

Layers, from the bottom: ``common`` (utilities), ``model``, ``inverses``, ``solving``,
``manipulators``, ``robots``, ``planning``, ``paper``, ``plotting``, ``apps``, ``cli``; the
top-level ``endoik`` namespace sits above them all.  Every import is read from the
source, function-local ones included, so a hidden upward import fails here.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"

LAYERS = (
    ("endoik.common", 0),
    ("endoik.model", 1),
    ("endoik.inverses", 2),
    ("endoik.solving", 3),
    ("endoik.manipulators", 3.5),
    ("endoik.robots", 4),
    ("endoik.planning", 5),
    ("endoik.paper", 6),
    ("endoik.plotting", 7),
    ("endoik.apps", 8),
    ("endoik.cli", 9),
    ("endoik", 10),
)
"""Module prefix and layer; the longest matching prefix decides."""


def modules() -> dict[str, Path]:
    out = {}
    for path in (SRC / "endoik").rglob("*.py"):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def imports(mod: str, path: Path, known) -> set[str]:
    """The endoik modules ``mod`` imports anywhere in its source."""
    package = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            for alias in node.names:
                candidate = f"{name}.{alias.name}"
                found.add(candidate if candidate in known else name)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return {m for m in found if m in known and m != mod}


def layer(mod: str) -> int:
    best = max((p for p, _ in LAYERS if mod == p or mod.startswith(p + ".")), key=len)
    return dict(LAYERS)[best]


@pytest.fixture(scope="module")
def graph():
    known = modules()
    return {m: imports(m, p, known) for m, p in known.items()}


def test_every_module_has_a_layer(graph):
    for mod in graph:
        assert mod == "endoik" or layer(mod) < 10, f"{mod} sits in no layer"


def test_imports_only_go_down(graph):
    upward = [
        f"{m} (layer {layer(m)}) imports {t} (layer {layer(t)})"
        for m, targets in graph.items()
        for t in targets
        if layer(t) > layer(m)
    ]
    assert upward == []


def test_no_import_cycles(graph):
    """Tarjan's strongly connected components: each must be a single module."""
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    assert cycles == []


def test_the_checker_sees_an_upward_import(tmp_path):
    """The check itself: a model module importing the solver is an upward import."""
    path = tmp_path / "systems.py"
    path.write_text("def f():\n    from ..solving.solver import solve\n")
    known = {"endoik.model.systems": path, "endoik.solving.solver": path}
    found = imports("endoik.model.systems", path, known)
    assert found == {"endoik.solving.solver"}
    assert layer("endoik.solving.solver") > layer("endoik.model.systems")
