"""Package faces that import on first use (PEP 562).

A stage's ``__init__`` re-exports its public names so that ``from exotraj.design import
verify_design`` works; importing them all eagerly would make importing any one light submodule
(a constant the command line needs for ``--help``) import the whole stage, python-control and
Pinocchio included. ``lazy_exports`` returns the module ``__getattr__`` and ``__dir__`` of such a
face: a public name is imported from its home module the first time it is asked for, then kept
in the package's namespace. The faces import the same names under ``if TYPE_CHECKING:`` for the
type checker and the import-graph test.

A public name may be spelled like its home submodule (``exotraj.model.linearize``, the module,
holds ``linearize``, the function). Once a submodule is loaded, the import system sets it as an
attribute of its package; an eager face then rebinds the name to the function, and so does this
one: the face's module type replaces such a submodule by the name it exports.
"""

from __future__ import annotations

import importlib
import sys
import types
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_exports"]


class _Face(types.ModuleType):
    """A package face: a submodule set as an attribute under the name of what it exports is
    replaced by that export (module docstring)."""

    def __setattr__(self, name: str, value: Any) -> None:
        homes = vars(self).get("_lazy_homes", {})
        if isinstance(value, types.ModuleType) and homes.get(name) == value.__name__:
            value = getattr(value, name)
        super().__setattr__(name, value)


def lazy_exports(
    package: str, homes: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for the package ``package`` whose public names live in the
    modules ``homes[name]``; called by the package's ``__init__``, it makes the package a
    ``_Face``."""
    face = sys.modules[package]
    face.__class__ = _Face
    vars(face)["_lazy_homes"] = dict(homes)

    def __getattr__(name: str) -> Any:
        try:
            home = homes[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        value = getattr(importlib.import_module(home), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(homes))

    return __getattr__, __dir__
