"""The import graph of the exotraj package, read from the source with ``ast``.

Every ``import`` and ``from ... import`` counts, at module level and inside functions alike, so
that a lazy import cannot hide an upward arrow. Modules are named by their dotted path.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parents[2] / "exotraj"

#: The stages top to bottom, as the data flows; the ground modules sit below them all.
LAYERS = ("cli", "plots", "export", "checks", "simulation", "control", "design", "reference",
          "protocol", "model")
GROUND = ("errors", "arrays", "jsonio", "units", "_version")


@dataclass(frozen=True, slots=True)
class Edge:
    """One import of ``target`` by ``source`` at ``line`` of the source file."""

    source: str
    target: str
    line: int


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE_ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE_ROOT.rglob("*.py"))}


def _resolve(name: str, known: dict[str, Path]) -> str | None:
    """The exotraj module that ``name`` names (a module, or a name inside a module)."""
    while name:
        if name in known:
            return name
        name = name.rpartition(".")[0]
    return None


def edges() -> Iterator[Edge]:
    known = modules()
    for source, path in known.items():
        is_package = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = source.split(".")
                    anchor = anchor[: len(anchor) - node.level + (1 if is_package else 0)]
                    base = ".".join([*anchor, base] if base else anchor)
                names = [f"{base}.{alias.name}" for alias in node.names] or [base]
            for name in names:
                target = _resolve(name, known)
                if target is not None and target != source:
                    yield Edge(source, target, node.lineno)


def layer_of(module: str) -> int:
    """Index of the module's layer: 0 is the top (cli); ground modules and the face below."""
    parts = module.split(".")
    if len(parts) == 1:
        return len(LAYERS) + 1  # the package face: imported by users only
    if parts[1] in LAYERS:
        return LAYERS.index(parts[1])
    if parts[1] in GROUND:
        return len(LAYERS)
    raise ValueError(f"module {module} is in no layer: add its package to LAYERS or GROUND")


def upward_edges() -> list[Edge]:
    """Imports of a higher layer than the importer's own (the face counts as the top)."""
    found = []
    for edge in edges():
        source, target = layer_of(edge.source), layer_of(edge.target)
        if edge.target == "exotraj":
            target = -1
        if target < source:
            found.append(edge)
    return found


def cycles() -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    graph: dict[str, set[str]] = {m: set() for m in modules()}
    for edge in edges():
        graph[edge.source].add(edge.target)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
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
                found.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return found
