"""The code part of the test cache's keys (tests/cache.py): a digest of the source files that a
cached computation can run, and of nothing else.

A computation named by exotraj functions (``plan_protocol``, ``simulate_plan``, a command of
the command line) depends on the modules of those functions and on every exotraj module they
import, directly or through others: the transitive closure of their imports in the import graph
that ``tests/architecture/import_graph.py`` reads from the source with ``ast`` (every import
counts, at module level, inside functions and under ``TYPE_CHECKING`` alike: a module that a
function imports lazily is in the closure too). Importing ``a.b.c`` runs ``a/__init__.py`` and
``a/b/__init__.py``: the packages of every module in the closure are in it as well, with their
own imports (a stage's lazy face re-exports its stage, so its closure holds those modules).

One exception keeps the key fine: the package face ``exotraj/__init__.py`` is run (its file is
in the digest) but its imports are not followed. It imports every stage lazily, for users; no
module of exotraj imports it (the import-linter contract "no module imports the package face"
and ``tests/architecture``), so nothing a computation runs ever asks the face for a stage.

So an edit to ``exotraj/plots/`` starts a new entry for a command that draws a figure, but not
for a plan, a design or a closed-loop run: no module of those stages imports ``plots`` (the
layers contract), hence none of its files is in their closure.

Beside the modules' files, every key holds the package's data files (anthropometry tables,
the installed exercises), the repository's shipped exercises (``problems/*.toml``), Python's
version, the platform and the versions of the numerical packages.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import platform
import sys
from collections.abc import Iterable
from pathlib import Path

from tests.architecture import import_graph

#: The packages whose numbers the cached results depend on (their versions are in the key).
NUMERICAL_PACKAGES = ("numpy", "scipy", "casadi", "pin", "eigenpy", "coal", "osqp", "control",
                      "slycot", "filterpy", "yourdfpy", "matplotlib")
#: Files of the source tree that are no source and no data.
IGNORED_SUFFIXES = (".pyc", ".pyo")


def _package_version(name: str) -> str:
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return "absent"


@functools.cache
def _graph(root: Path) -> dict[str, frozenset[str]]:
    """Module -> the package's modules it imports (the face's imports left out: docstring)."""
    graph: dict[str, set[str]] = {name: set() for name in import_graph.modules(root)}
    face = root.name
    for edge in import_graph.edges(root):
        if edge.source != face:
            graph[edge.source].add(edge.target)
    return {name: frozenset(targets) for name, targets in graph.items()}


def _packages_of(module: str) -> list[str]:
    parts = module.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def closure(roots: Iterable[str], root: Path) -> frozenset[str]:
    """The modules of the package at ``root`` that importing ``roots`` can run: ``roots``,
    every module they import (transitively) and the packages of each."""
    graph = _graph(root)
    seen: set[str] = set()
    todo = [name for name in roots]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        if name not in graph:
            raise ValueError(f"{name} is no module of {root}")
        seen.add(name)
        todo.extend(graph[name])
        todo.extend(_packages_of(name))
    return frozenset(seen)


@functools.cache
def imported_by_file(path: Path, root: Path) -> frozenset[str]:
    """The package's modules that the file at ``path`` (a test helper's) imports."""
    import ast

    known = import_graph.modules(root)
    found = set()
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        for name in import_graph._imported_names(node, "", False):
            module = import_graph._resolve(name, known)
            if module is not None:
                found.add(module)
    return frozenset(found)


def _file_digest(path: Path) -> bytes:
    stat = path.stat()
    return _digest_of(path, stat.st_mtime_ns, stat.st_size)


@functools.cache
def _digest_of(path: Path, mtime_ns: int, size: int) -> bytes:
    """SHA-256 of the file at ``path`` (cached while its time and size stay)."""
    return hashlib.sha256(path.read_bytes()).digest()


@functools.cache
def environment_digest(root: Path, repo_root: Path) -> bytes:
    """The part of every key that is no module: data files, exercises, versions."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*")):
        if (path.is_file() and path.suffix != ".py" and "__pycache__" not in path.parts
                and path.suffix not in IGNORED_SUFFIXES):
            digest.update(str(path.relative_to(root)).encode() + b"\0" + _file_digest(path))
    # The shipped exercises the tests read: from a checkout, the repository's problems/
    # (outside the package), which exotraj's catalogue prefers over its installed copy.
    for path in sorted((repo_root / "problems").glob("*.toml")):
        digest.update(path.name.encode() + b"\0" + _file_digest(path))
    digest.update(sys.version.encode())
    digest.update(platform.platform().encode())
    for name in NUMERICAL_PACKAGES:
        digest.update(f"{name}={_package_version(name)}".encode())
    return digest.digest()


def code_digest(modules: Iterable[str], root: Path, repo_root: Path) -> bytes:
    """SHA-256 of the source files of ``modules``' closure and of the environment."""
    known = import_graph.modules(root)
    digest = hashlib.sha256(environment_digest(root, repo_root))
    for name in sorted(closure(modules, root)):
        path = known[name]
        digest.update(str(path.relative_to(root)).encode() + b"\0" + _file_digest(path))
    return digest.digest()
