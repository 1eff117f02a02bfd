"""The layering of exotraj, module by module, read from the source (imports inside functions too).

``cli > plots > export > checks > simulation > control > design > reference > protocol > model >
(errors, arrays, units, _version)``: a module imports only from its own package or lower layers;
no two modules import each other, even through others; argv, printing and matplotlib each live in
one package. ``lint-imports`` (pyproject.toml, run by .ci/run) holds the layers as a contract too.
Each failing test lists its offenders, one per line.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import import_graph as graph
import pytest

#: The one package allowed to import each of these external packages.
_EXTERNAL_HOMES = {"argparse": "cli", "matplotlib": "plots"}


def _listing(items: Iterable[object]) -> str:
    return "\n".join(str(item) for item in items)


def _outside(package: str, found: list[graph.Edge], root: Path) -> list[graph.Edge]:
    home = f"{root.name}.{package}"
    return [e for e in found if e.source != home and not e.source.startswith(home + ".")]


def test_every_module_is_in_a_layer() -> None:
    """A new top-level package must be placed in the order before it can be imported."""
    unplaced = []
    for module in graph.modules():
        if module == graph.PACKAGE_ROOT.name:
            continue
        try:
            graph.layer_of(module)
        except ValueError as err:
            unplaced.append(str(err))
    assert not unplaced, _listing(unplaced)


def test_no_module_imports_a_higher_layer() -> None:
    """0 upward imports: each listed as ``importer:line -> imported``."""
    upward = graph.upward_edges()
    assert not upward, "imports of a higher layer (or of the face):\n" + _listing(upward)


def test_no_import_cycles() -> None:
    """0 cycles between modules, also between two modules of one package."""
    found = graph.cycles()
    assert not found, "import cycles:\n" + _listing(" <-> ".join(c) for c in found)


@pytest.mark.parametrize(("external", "home"), sorted(_EXTERNAL_HOMES.items()))
def test_external_package_imported_only_in_its_home(external: str, home: str) -> None:
    """``argparse`` only under exotraj/cli/, ``matplotlib`` only under exotraj/plots/."""
    root = graph.PACKAGE_ROOT
    offenders = _outside(home, graph.external_imports(external, root), root)
    assert not offenders, f"{external} imported outside exotraj/{home}/:\n" + _listing(offenders)


def test_print_called_only_in_cli() -> None:
    """Only the commands print: a stage returns what it found, the cli says it."""
    root = graph.PACKAGE_ROOT
    offenders = _outside("cli", graph.print_calls(root), root)
    assert not offenders, "print( outside exotraj/cli/:\n" + _listing(offenders)


# The checker must be able to fail: a tiny package with each kind of offence, written to tmp_path.
_SYNTHETIC = {
    "__init__.py": "def __getattr__(name):\n    from pkg.cli import main\n    return main\n",
    "errors.py": "",
    "cli/__init__.py": "import argparse\n\n\ndef main():\n    print('ok')\n",
    "model/__init__.py": "",
    # upward, inside a function, through a relative import
    "model/robot.py": "def build():\n    from ..reference import talk\n    return talk\n",
    # a stage importing the face
    "model/face_user.py": "from pkg import main\n",
    "reference/__init__.py": "",
    # a cycle between two modules of one package (downward otherwise)
    "reference/plan.py": "from pkg.reference import qp\nfrom pkg.model import robot\n",
    "reference/qp.py": "import pkg.reference.plan\nimport matplotlib.pyplot as plt\n",
    "reference/talk.py": "import argparse.foo\n\n\ndef say():\n    print('hi')\n",
}


@pytest.fixture
def synthetic_root(tmp_path: Path) -> Path:
    root = tmp_path / "pkg"
    for name, text in _SYNTHETIC.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    return root


def test_checker_finds_upward_imports_and_cycles(synthetic_root: Path) -> None:
    """The same functions on a package with known offences find exactly those offences."""
    layers, ground = ("cli", "reference", "model"), ("errors",)
    upward = {(e.source, e.target) for e in graph.upward_edges(synthetic_root, layers, ground)}
    assert upward == {("pkg.model.robot", "pkg.reference.talk"), ("pkg.model.face_user", "pkg")}
    assert graph.cycles(synthetic_root) == [["pkg.reference.plan", "pkg.reference.qp"]]


def test_checker_finds_externals_and_prints_outside_their_home(synthetic_root: Path) -> None:
    argparse = _outside("cli", graph.external_imports("argparse", synthetic_root), synthetic_root)
    assert [(e.source, e.target) for e in argparse] == [("pkg.reference.talk", "argparse.foo")]
    plots = _outside("plots", graph.external_imports("matplotlib", synthetic_root), synthetic_root)
    assert [(e.source, e.line) for e in plots] == [("pkg.reference.qp", 2)]
    prints = _outside("cli", graph.print_calls(synthetic_root), synthetic_root)
    assert [(e.source, e.line) for e in prints] == [("pkg.reference.talk", 5)]
