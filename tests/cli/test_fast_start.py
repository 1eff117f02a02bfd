"""``exotraj --help``, ``<command> --help`` and ``exotraj list`` import no heavy stage (issue
11.9; benchmarks/bench_cli.py measures the time), and the lazy package faces still give every
public name."""

from __future__ import annotations

import ast
import importlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPOSITORY = Path(__file__).resolve().parents[2]
#: The libraries that make an import take seconds; none is needed to build the parser.
HEAVY = ("casadi", "pinocchio", "control", "scipy.signal", "matplotlib")
#: The package faces that import their public names on first use (``exotraj._lazy``).
FACES = ("exotraj.control", "exotraj.design", "exotraj.model", "exotraj.reference",
         "exotraj.simulation")


def _last_line(code: str, tmp_path: Path) -> str:
    """The last line ``code`` prints in a fresh interpreter (in an empty folder, this checkout's
    package first on the path)."""
    path = os.pathsep.join([str(REPOSITORY), os.environ.get("PYTHONPATH", "")])
    run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                         text=True, check=True, env=dict(os.environ) | {"PYTHONPATH": path})
    return run.stdout.strip().splitlines()[-1]


def _heavy_modules_after(code: str, tmp_path: Path) -> list[str]:
    """The heavy modules in ``sys.modules`` after ``code`` ran in a fresh interpreter."""
    probe = (f"import sys\n{code}\n"
             f"heavy = {HEAVY!r}\n"
             "print(sorted(m for m in sys.modules\n"
             "             if any(m == h or m.startswith(h + '.') for h in heavy)))\n")
    return eval(_last_line(probe, tmp_path))  # a list of str literals


def test_building_the_parser_imports_no_heavy_stage(tmp_path: Path) -> None:
    code = "from exotraj.cli.main import _parser\n_parser()"
    assert _heavy_modules_after(code, tmp_path) == []


@pytest.mark.parametrize("argv", [["--help"], ["list"], ["plan", "--help"],
                                  ["simulate", "--help"], ["check", "--help"],
                                  ["design", "--help"], ["urdf", "--help"]])
@pytest.mark.acceptance
def test_help_and_list_import_no_heavy_stage(argv: list[str], tmp_path: Path) -> None:
    code = ("import contextlib, io\nfrom exotraj.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    try:\n        main({argv!r})\n    except SystemExit:\n        pass")
    assert _heavy_modules_after(code, tmp_path) == []


@pytest.mark.parametrize("face", FACES)
def test_lazy_faces_give_every_public_name(face: str) -> None:
    package = importlib.import_module(face)
    homes = package._HOMES
    assert sorted(homes) == sorted(package.__all__)
    for name, home in homes.items():
        assert getattr(package, name) is getattr(importlib.import_module(home), name), name
    assert set(package.__all__) <= set(dir(package))
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        package.not_a_name  # noqa: B018
    # The layer checks read the face's TYPE_CHECKING imports (the table is only strings): they
    # must name every lazy export with the module it is loaded from.
    assert _type_checking_imports(package.__file__) == dict(homes)


def _type_checking_imports(path: str) -> dict[str, str]:
    """{name: module} of the ``from M import name`` under ``if TYPE_CHECKING:`` in ``path``."""
    found: dict[str, str] = {}
    for node in ast.parse(Path(path).read_text()).body:
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            for item in node.body:
                if isinstance(item, ast.ImportFrom) and item.module:
                    found |= {alias.asname or alias.name: item.module for alias in item.names}
    return found


def test_a_name_spelled_like_its_submodule_stays_the_export(tmp_path: Path) -> None:
    """``exotraj.model.linearize`` is the function, as with an eager face, also once the
    submodule of that name is loaded (the import system sets it on the package then)."""
    code = ("import types\nimport exotraj.model.linearize\nimport exotraj.model as face\n"
            "from exotraj.model.linearize import linearize\n"
            "print(face.linearize is linearize, isinstance(face.linearize, types.ModuleType))")
    assert _last_line(code, tmp_path) == "True False"
