"""Package faces that import on first use (PEP 562).

A stage's ``__init__`` re-exports its public names so that ``from exotraj.design import
verify_design`` works; importing them all eagerly would make importing any one light submodule
(a constant the command line needs for ``--help``) import the whole stage, python-control and
Pinocchio included. ``lazy_exports`` returns the module ``__getattr__`` and ``__dir__`` of such a
face: a public name is imported from its home module the first time it is asked for, then kept
in the package's namespace. The faces import the same names under ``if TYPE_CHECKING:`` for the
type checker and the import-graph test.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, homes: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for the package ``package`` whose public names live in the
    modules ``homes[name]``."""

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
