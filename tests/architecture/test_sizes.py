"""Size limits of the source: no module over 400 lines, no function over 80 lines.

A function is every ``def`` and ``async def`` (methods and nested functions included), measured
from its ``def`` line to its last line (``end_lineno - lineno + 1``; decorators not counted). The
offenders of the day the limits were set are listed with their size: they may shrink, not grow,
and no new offender may appear. When one is split, delete its entry (a warning names the entries
that can go or be tightened).
"""

from __future__ import annotations

import ast
import warnings
from pathlib import Path

import import_graph as graph

MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 80

#: Modules over the limit on 2026-12-23, as ``path relative to exotraj/: lines``.
MODULE_ALLOWANCE: dict[str, int] = {
}

#: Functions over the limit on 2026-12-23, as ``path relative to exotraj/::qualified name: lines``.
FUNCTION_ALLOWANCE: dict[str, int] = {
}


def module_lines(root: Path = graph.PACKAGE_ROOT) -> dict[str, int]:
    """Lines of every module, by path relative to ``root``."""
    return {p.relative_to(root).as_posix(): len(p.read_text().splitlines())
            for p in sorted(root.rglob("*.py"))}


def _functions(tree: ast.AST, prefix: str = "") -> list[tuple[str, int]]:
    """(qualified name, lines) of every function below ``tree``, nested ones included."""
    found = []
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            name = f"{prefix}{node.name}"
            if not isinstance(node, ast.ClassDef):
                end = node.end_lineno or node.lineno  # always set by ast.parse
                found.append((name, end - node.lineno + 1))
            found += _functions(node, f"{name}.")
        else:
            found += _functions(node, prefix)
    return found


def function_lines(root: Path = graph.PACKAGE_ROOT) -> dict[str, int]:
    """Lines of every function, by ``path::qualified name`` (the longest of equal names)."""
    sizes: dict[str, int] = {}
    for path in sorted(root.rglob("*.py")):
        for name, lines in _functions(ast.parse(path.read_text(), str(path))):
            key = f"{path.relative_to(root).as_posix()}::{name}"
            sizes[key] = max(lines, sizes.get(key, 0))
    return sizes


def _over(sizes: dict[str, int], limit: int, allowance: dict[str, int]) -> list[str]:
    """Offenders that are new or grew past their allowance, one line each; warns on slack."""
    offenders = []
    for name, lines in sorted(sizes.items()):
        allowed = allowance.get(name, limit)
        if lines > allowed:
            was = f" (allowed {allowed}: it may only shrink)" if name in allowance else ""
            offenders.append(f"{name}: {lines} lines > {limit}{was}")
    slack = [f"{name}: now {sizes.get(name, 0)} lines, allowance {allowed}"
             for name, allowed in sorted(allowance.items()) if sizes.get(name, 0) < allowed]
    if slack:
        warnings.warn("size allowances to remove or tighten:\n" + "\n".join(slack), stacklevel=2)
    return offenders


def test_no_module_over_400_lines() -> None:
    offenders = _over(module_lines(), MAX_MODULE_LINES, MODULE_ALLOWANCE)
    assert not offenders, "modules over the limit:\n" + "\n".join(offenders)


def test_no_function_over_80_lines() -> None:
    offenders = _over(function_lines(), MAX_FUNCTION_LINES, FUNCTION_ALLOWANCE)
    assert not offenders, "functions over the limit:\n" + "\n".join(offenders)


def test_sizes_are_measured_as_documented(tmp_path: Path) -> None:
    """A method and a nested function count; the def line and the last line count."""
    root = tmp_path / "pkg"
    root.mkdir()
    (root / "a.py").write_text(
        "class C:\n"
        "    @property\n"
        "    def m(self):\n"
        "        def inner():\n"
        "            return 1\n"
        "        return inner()\n"
        "\n"
        "async def f():\n"
        "    pass\n"
    )
    assert function_lines(root) == {"a.py::C.m": 4, "a.py::C.m.inner": 2, "a.py::f": 2}
    assert module_lines(root) == {"a.py": 9}
    assert _over({"a.py::f": 90, "a.py::g": 81, "a.py::h": 85}, 80, {"a.py::f": 85,
                                                                     "a.py::h": 85}) == [
        "a.py::f: 90 lines > 80 (allowed 85: it may only shrink)", "a.py::g: 81 lines > 80"]
