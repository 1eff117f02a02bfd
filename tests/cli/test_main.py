"""The command line: outputs, exit codes, and nothing written on bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from exotraj.cli import EXIT_INVALID, EXIT_OK, main
from exotraj.model import human_description_urdf, load_robot


def test_urdf_command_writes_three_models(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["urdf", "--height-m", "1.6", "--mass-kg", "55", "--out", str(tmp_path),
                 "--json"]) == EXIT_OK
    summary = json.loads(capsys.readouterr().out)
    assert summary["patient_mass_kg"] == pytest.approx(55.0)
    for path in summary["urdf"].values():
        assert load_robot(path).total_mass_kg == pytest.approx(55.0 + 18.0)


def test_urdf_from_an_existing_urdf(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["urdf", "--from-urdf", str(human_description_urdf()), "--out",
                 str(tmp_path)]) == EXIT_OK
    out = capsys.readouterr().out
    assert "cross-check against winter" in out and "hat_mass_kg" in out


@pytest.mark.parametrize("args, message", [
    (["--height-m", "0"], "Patient.height_m = 0.0 is invalid: expected a number in 1.0..2.3 m"),
    (["--mass-kg", "500"], "Patient.mass_kg = 500.0 is invalid"),
])
def test_bad_patient_exits_2_and_writes_nothing(args: list[str], message: str, tmp_path: Path,
                                               capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "out"
    assert main(["urdf", *args, "--out", str(out)]) == EXIT_INVALID
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_missing_urdf_file_is_invalid_input(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["urdf", "--from-urdf", str(tmp_path / "nope.urdf"), "--out",
                 str(tmp_path / "o")]) == EXIT_INVALID
    assert "nope.urdf" in capsys.readouterr().err


def test_scenario_help_names_every_frontal_scenario() -> None:
    """``--help`` lists the frontal scenarios without importing the frontal simulator: the
    text must stay equal to the simulator's own list."""
    from exotraj.cli.options import FRONTAL_HELP
    from exotraj.simulation.frontal.scenarios import SCENARIOS

    assert FRONTAL_HELP.split(": ", 1)[1].split(", ") == list(SCENARIOS)
