"""The import graph of the project's packages: modules, edges, layers, cycles.

Every ``import`` and ``from ... import`` of ``snake_mj`` and ``controllers`` is read with :mod:`ast`
(imports inside functions and under ``TYPE_CHECKING`` included: a deferred import is still a
dependency, and a cycle through one is still a cycle). A module is a ``.py`` file; an import of a
name that is a submodule (``from snake_mj.analytic import fast``) is an edge to that submodule, one
of a package's name is an edge to its ``__init__``. The layers are the longest-path layering of the
graph's condensation (a cycle's modules share a layer); a cycle is a strongly connected component
of more than one module.

``--units`` collapses the graph to the units a reader meets first: each subpackage of
``snake_mj`` (``snake_mj.experiments``, ``snake_mj.robots``, ...), each top-level module, and
``controllers`` as one; ``--runtime`` leaves out the imports under ``TYPE_CHECKING`` (annotations
only, not run-time dependencies; the import-linter contracts of ``pyproject.toml`` leave them out too).

Usage::

    python scripts/import_graph.py            # the summary: modules, edges, layers, cycles
    python scripts/import_graph.py --layers   # and every layer's modules, bottom first
    python scripts/import_graph.py --units    # the same over packages and top-level modules
    python scripts/import_graph.py --dot FILE # the graph of packages as Graphviz dot
"""

from __future__ import annotations

import argparse
import ast
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("snake_mj", "controllers")


def modules(root: Path = ROOT) -> dict[str, Path]:
    """Dotted module name → file, for every module of :data:`PACKAGES`."""
    out = {}
    for pkg in PACKAGES:
        for f in sorted((root / pkg).rglob("*.py")):
            parts = list(f.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


def _target(name: str, known: dict[str, Path]) -> str | None:
    """The known module a dotted name lives in (its longest known prefix)."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        cand = ".".join(parts[:i])
        if cand in known:
            return cand
    return None


def _type_only(tree: ast.AST) -> set[int]:
    """The ids of the import nodes under ``if TYPE_CHECKING:``."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            out.update(id(n) for s in node.body for n in ast.walk(s))
    return out


def edges(known: dict[str, Path], runtime: bool = False) -> dict[str, set[str]]:
    """Module → the project modules it imports (``runtime``: without the type-only imports)."""
    graph: dict[str, set[str]] = {m: set() for m in known}
    for mod, f in known.items():
        is_pkg = f.name == "__init__.py"
        tree = ast.parse(f.read_text(), str(f))
        skip = _type_only(tree) if runtime else set()
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    pkg = mod.split(".") if is_pkg else mod.split(".")[:-1]
                    pkg = pkg[: len(pkg) - node.level + 1]
                    base = ".".join(pkg + ([base] if base else []))
                # `from pkg import sub` is an edge to pkg.sub; `from pkg import name` one to pkg
                names = [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names]
            for n in names:
                t = _target(n, known)
                if t is not None and t != mod:
                    graph[mod].add(t)
    return graph


def sccs(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]
    sys.setrecursionlimit(10000)

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def layers(graph: dict[str, set[str]]) -> dict[str, int]:
    """Module → its layer: 0 for a module that imports none of the project's, else one above the
    highest layer it imports (the modules of one cycle share a layer)."""
    comp_of = {}
    comps = sccs(graph)
    for i, c in enumerate(comps):
        for m in c:
            comp_of[m] = i
    level: dict[int, int] = {}

    def lv(i: int) -> int:
        if i not in level:
            level[i] = 0
            deps = {comp_of[w] for m in comps[i] for w in graph[m]} - {i}
            level[i] = 1 + max((lv(j) for j in deps), default=-1)
        return level[i]

    return {m: lv(comp_of[m]) for m in graph}


def units(graph: dict[str, set[str]], known: dict[str, Path]) -> dict[str, set[str]]:
    """The graph over units: a subpackage of ``snake_mj``, a top-level module, ``controllers``."""
    def unit(m: str) -> str:
        parts = m.split(".")
        if parts[0] == "controllers":
            return "controllers"
        if len(parts) >= 2 and (known[m].name == "__init__.py" or len(parts) > 2):
            return ".".join(parts[:2])
        return m

    out: dict[str, set[str]] = {}
    for m, deps in graph.items():
        u = unit(m)
        out.setdefault(u, set()).update(unit(d) for d in deps)
    for u in out:
        out[u].discard(u)
    return out


def summary(graph: dict[str, set[str]]) -> dict[str, object]:
    cyc = [c for c in sccs(graph) if len(c) > 1]
    lay = layers(graph)
    return {"modules": len(graph), "edges": sum(len(v) for v in graph.values()),
            "layers": 1 + max(lay.values()), "cycles": cyc}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--layers", action="store_true", help="print every layer's modules")
    ap.add_argument("--units", action="store_true", help="the graph over packages and top-level modules")
    ap.add_argument("--runtime", action="store_true", help="leave out the imports under TYPE_CHECKING")
    ap.add_argument("--dot", type=Path, help="write the package graph as Graphviz dot")
    args = ap.parse_args(argv)
    known = modules()
    graph = edges(known, args.runtime)
    if args.units:
        graph = units(graph, known)
    s = summary(graph)
    what = "units" if args.units else "modules"
    print(f"{s['modules']} {what}, {s['edges']} import edges, {s['layers']} layers, {len(s['cycles'])} cycles")
    for c in s["cycles"]:
        print("  cycle: " + " <-> ".join(c))
    if args.layers:
        lay = layers(graph)
        by: dict[int, list[str]] = defaultdict(list)
        for m, i in lay.items():
            by[i].append(m)
        for i in sorted(by):
            print(f"layer {i}: {', '.join(sorted(by[i]))}")
    if args.dot and not args.units:
        pk = defaultdict(set)
        for m, deps in graph.items():
            a = m.rsplit(".", 1)[0] if known[m].name != "__init__.py" else m
            for d in deps:
                b = d.rsplit(".", 1)[0] if known[d].name != "__init__.py" else d
                if a != b:
                    pk[a].add(b)
        lines = ["digraph imports {", "  rankdir=BT;"]
        lines += [f'  "{a}" -> "{b}";' for a in sorted(pk) for b in sorted(pk[a])]
        args.dot.write_text("\n".join(lines + ["}"]) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
