"""exotraj simulate / check on the frontal exercises: the same outputs and exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from exotraj.cli import EXIT_FAILED, EXIT_INVALID, EXIT_OK, main


@pytest.mark.parametrize("inhibitor, expected", [(False, EXIT_FAILED), (True, EXIT_OK)])
def test_erroneous_patient_needs_the_inhibitor(inhibitor: bool, expected: int,
                                               capsys: pytest.CaptureFixture) -> None:
    """Issue 6: the erroneous patient action drives the state past the equilibrium limits
    without the inhibitor (exit 1), and the same command with it passes."""
    args = ["check", "--exercise", "step_machine", "--scenario", "erroneous_patient", "--json"]
    if not inhibitor:
        args.append("--no-inhibitor")
    assert main(args) == expected
    result = json.loads(capsys.readouterr().out)["results"][0]
    assert result["equilibrium_kept"] is inhibitor
    if not inhibitor:
        assert result["lost_direction"] in ("left", "right") and result["lost_at_s"] > 4.0


def test_simulate_weight_shift_writes_the_frontal_columns(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "ws"
    assert main(["simulate", "--exercise", "weight_shift", "--out", str(out), "--json"]) == EXIT_OK
    summary = json.loads(capsys.readouterr().out)
    assert summary["equilibrium_kept"] is True
    # COG and capture point end up over the stance (right) ankle at y = -0.10 m.
    assert summary["com_y_min_m"] == pytest.approx(-0.10, abs=0.01)
    assert summary["capture_point_min_m"] > -0.15
    table = np.genfromtxt(out / "simulation.csv", delimiter=",", names=True)
    for name in ("time_s", "com_y_m", "zmp_y_m", "zmp_ref_y_m", "foot_x_m", "foot_y_m",
                 "foot_z_m", "stance", "right_hip_roll_motor_nm", "inhibitor_on"):
        assert name in table.dtype.names
    assert table["foot_z_m"].max() == pytest.approx(0.04, abs=2e-3)  # the 4 cm lift
    assert set(np.unique(table["stance"])) == {0.0, 1.0}  # double, then right stance
    assert sorted(p.name for p in out.iterdir()) == ["metadata.json", "simulation.csv",
                                                    "simulation.npz", "simulation.png"]


def test_a_sagittal_scenario_on_a_frontal_exercise_is_invalid(capsys: pytest.CaptureFixture
                                                              ) -> None:
    assert main(["simulate", "--exercise", "weight_shift", "--scenario", "chair_posture"]) \
        == EXIT_INVALID
    assert "not a scenario of the frontal exercise" in capsys.readouterr().err
