"""The package's layers: every import (at module level or inside a function) points down or
within its layer, no set of modules imports itself round a cycle, and every module is short
enough to read in one sitting.

The layers, bottom to top (docs/model-reference.md draws them):

files         errors, units, files, spec, document, results, roots, style, design (documents, protocols)
physics       aerodynamics, wing, dynamics, actuator, vehicle (the parts and their equations)
kernel        hybrid (the compiled integrator, its tableau, the systems it runs)
solvers       solvers (simulation, shooting, continuation, the drive train's steady state)
applications  optimize, explore, build, calibrate, report, cli, viz, and the package's own namespace
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "flapmech"

LAYERS = {
    "files": ("errors", "units", "files", "spec", "document", "results", "roots", "style", "design",
              "_kernel_cache", "_portable"),
    "physics": ("aerodynamics", "wing", "dynamics", "actuator", "vehicle"),
    "kernel": ("hybrid",),
    "solvers": ("solvers",),
    "applications": ("optimize", "explore", "build", "calibrate", "report", "cli", "viz", ""),
}
ORDER = list(LAYERS)


def module_names() -> dict[str, tuple[Path, bool]]:
    out = {}
    for path in SRC.rglob("*.py"):
        parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
        package = parts[-1] == "__init__"
        out[".".join(parts[:-1] if package else parts)] = (path, package)
    return out


MODULES = module_names()


def layer_of(module: str) -> str:
    first = module.split(".")[1] if "." in module else ""
    for layer, names in LAYERS.items():
        if first in names:
            return layer
    raise AssertionError(f"{module} is in no layer: add it to LAYERS (and to docs/model-reference.md)")


def imports_of(module: str) -> set[str]:
    """Every flapmech module ``module`` imports, at any depth of its code."""
    path, package = MODULES[module]
    base = module.split(".") if package else module.split(".")[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            pkg = base[:len(base) - node.level + 1] if node.level else []
            mod = ".".join(pkg + ([node.module] if node.module else []))
            targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in MODULES else mod for a in node.names]
        else:
            continue
        for t in targets:
            while t not in MODULES and "." in t:
                t = t.rsplit(".", 1)[0]
            if t in MODULES and t != module:
                found.add(t)
    return found


GRAPH = {m: imports_of(m) for m in MODULES}


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_point_down(module):
    here = ORDER.index(layer_of(module))
    up = sorted(t for t in GRAPH[module] if ORDER.index(layer_of(t)) > here)
    assert not up, f"{module} ({layer_of(module)}) imports from above: {up}"


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components (iterative)."""
    index, low, on, stack, out = {}, {}, set(), [], []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                out.append(sorted(comp))
    return out


def test_no_import_cycle():
    cycles = [c for c in strongly_connected(GRAPH) if len(c) > 1]
    assert not cycles, f"import cycles: {cycles}"


def test_cycle_finder_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert sorted(map(len, strongly_connected(graph))) == [1, 3]


def test_no_lazy_module_attributes():
    """A package that loads its names on first use (module ``__getattr__``) hides a cycle."""
    lazy = [m for m, (p, _) in MODULES.items()
            if any(isinstance(n, ast.FunctionDef) and n.name == "__getattr__"
                   for n in ast.parse(p.read_text(encoding="utf-8")).body)]
    assert not lazy


MAX_LINES = 600


@pytest.mark.parametrize("module", sorted(MODULES))
def test_a_module_reads_in_one_sitting(module):
    path, _ = MODULES[module]
    n = len(path.read_text(encoding="utf-8").splitlines())
    assert n <= MAX_LINES, f"{path.relative_to(SRC.parent)} has {n} lines (at most {MAX_LINES}): split it by responsibility"
