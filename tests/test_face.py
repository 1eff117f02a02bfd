"""The package face ``exotraj/__init__.py``: a sorted ``__all__`` whose every name resolves,
imported lazily so that ``import exotraj`` (and the command line's ``--help``) stays cheap."""

from __future__ import annotations

import subprocess
import sys

import pytest

import exotraj


def test_all_is_sorted_and_every_name_resolves() -> None:
    assert exotraj.__all__ == sorted(exotraj.__all__)
    for name in exotraj.__all__:
        assert getattr(exotraj, name) is not None, name
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        exotraj.not_a_name  # noqa: B018


def test_import_exotraj_loads_no_numerical_library() -> None:
    """NumPy, Pinocchio and CasADi come with the first name that needs them, not before."""
    code = ("import sys, exotraj; heavy = {'numpy', 'pinocchio', 'casadi', 'scipy'}; "
            "print(sorted(heavy & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"
