"""exotraj simulate / check on the frontal exercises: the same outputs and exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from exotraj.cli import EXIT_FAILED, EXIT_INVALID, EXIT_OK, main
from exotraj.model import Exoskeleton
from tests import cache
from tests.simulation.outcomes import STOP_SPEED_RAD_S, STOP_TIME_S

#: ``exotraj check``'s equilibrium margin with the inhibitor [m]: measured 32.5 mm for
#: the default patient; 1 cm: the capture point stays a fifth of the 5 cm half foot inside.
MIN_MARGIN_M = 0.01
#: The actuated ankle's motor in single stance [N m]: more than the passive plan's band
#: (0.5 N m) and the EMG tone, i.e. it acts (measured 17.2 N m, seed 0).
ACTUATED_ANKLE_MIN_NM = 1.0
#: The passive loop's lift error with the EMG noise [m]: measured 2.2-4.2 mm (seed 0, three
#: patients, both exercises: ``test_frontal_passive``); the actuated ankle's is below 2 mm.
PASSIVE_LIFT_ERROR_M = 5e-3




@pytest.mark.acceptance
def test_the_supervisor_stops_the_erroneous_patient_without_the_inhibitor(
        tmp_path: Path) -> None:
    """Issue 14: the patent's run without the inhibitor, with the supervisor on (the default),
    ends in a safe stop, never lost: the watch reads the patient's ankle intention asking a
    lean the stance foot cannot carry (the lean starts at 5 s; unprotected, the capture point
    leaves the foot 0.3-1.5 s later: ``test_erroneous_patient_needs_the_inhibitor``), and the
    stop keeps the patient: every joint under 0.1 rad/s within 1 s and after, the stance foot's
    centre of pressure (the whole ZMP in double stance) inside the support throughout, the
    motors within their limits."""
    out = tmp_path / "stop"
    code, stdout = cache.cli_folder(["simulate", "--exercise", "step_machine", "--scenario",
                                     "erroneous_patient", "--no-inhibitor", "--json"], out)
    result = json.loads(stdout)
    assert code == EXIT_OK
    assert result["outcome"] == "safe_stop", result.get("stop_reason")
    assert result["stop_reason"].startswith("emg_lean"), result["stop_reason"]
    stop = result["stopped_at_s"]
    assert 5.0 < stop < 5.5
    assert result["equilibrium_kept"] is True and result["lost_at_s"] is None
    checks = {c["name"]: c for c in result["checks"]}
    assert checks["torque_limits"]["passed"] and checks["torque_limits"]["value"] < 0.999
    table = np.genfromtxt(out / "simulation.csv", delimiter=",", names=True)
    speeds = np.abs(np.column_stack([table[n] for n in table.dtype.names
                                     if n.endswith("_rad_s")]))
    after = table["time_s"] >= stop + STOP_TIME_S
    assert after.any() and speeds[after].max() < STOP_SPEED_RAD_S
    # The support (the simulator's): the stance foot in single stance, both feet in double.
    ankle_y, half = result["stance_ankle_y_m"], Exoskeleton().footplate.frontal_half_width_m
    single = table["stance"] != 0.0
    lo = np.where(single, ankle_y - half, -abs(ankle_y) - half)
    hi = np.where(single, ankle_y + half, abs(ankle_y) + half)
    assert np.all((lo < table["zmp_y_m"]) & (table["zmp_y_m"] < hi))
    # The whole run's margin (COG, capture point, CoP) is positive, not only the CoP's.
    assert checks["frontal_equilibrium"]["passed"] and checks["frontal_equilibrium"]["value"] > 0


@pytest.mark.parametrize("inhibitor, expected", [(False, EXIT_FAILED), (True, EXIT_OK)])
@pytest.mark.acceptance
def test_erroneous_patient_needs_the_inhibitor(inhibitor: bool, expected: int,
                                               capsys: pytest.CaptureFixture) -> None:
    """Issue 6, default (passive) stance ankle: the erroneous patient action drives the state
    past the equilibrium limits without the inhibitor (exit 1: the capture point leaves the
    foot, a negative margin), and the same command with it passes (a positive margin)."""
    args = ["check", "--exercise", "step_machine", "--scenario", "erroneous_patient", "--json"]
    if not inhibitor:  # the patent's experiment: no inhibitor and no supervisor to stop it
        args += ["--no-inhibitor", "--no-supervisor"]
    code, stdout = cache.cli_output(args)  # once for the suite: tests/cache.py
    assert code == expected
    result = json.loads(stdout)["results"][0]
    assert result["equilibrium_kept"] is inhibitor
    assert result["ankle"] == "passive"
    margin = result["checks"][0]["value"]
    if not inhibitor:
        # The lean starts at 5 s (ERRONEOUS_ANKLE_NM ramped in over 0.5 s).
        assert result["lost_direction"] in ("left", "right") and result["lost_at_s"] > 5.0
        assert margin < 0.0
    else:
        assert margin > MIN_MARGIN_M


@pytest.mark.acceptance
def test_simulate_weight_shift_writes_the_frontal_columns(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture) -> None:
    """The default stance ankle is the passive one, recorded in the summary and metadata."""
    out = tmp_path / "ws"
    code, stdout = cache.cli_folder(["simulate", "--exercise", "weight_shift", "--json"], out)
    assert code == EXIT_OK
    summary = json.loads(stdout)
    assert summary["equilibrium_kept"] is True
    assert summary["ankle"] == "passive"
    assert json.loads((out / "metadata.json").read_text())["options"]["ankle"] == "passive"
    # COG and capture point end up over the stance (right) ankle at y = -0.10 m.
    assert summary["com_y_min_m"] == pytest.approx(-0.10, abs=0.01)
    assert summary["capture_point_min_m"] > -0.15
    table = np.genfromtxt(out / "simulation.csv", delimiter=",", names=True)
    for name in ("time_s", "com_y_m", "zmp_y_m", "zmp_ref_y_m", "foot_x_m", "foot_y_m",
                 "foot_z_m", "stance", "right_hip_roll_motor_nm", "inhibitor_on"):
        assert name in table.dtype.names
    # The 4 cm lift, within the passive loop's lift error (seed 0: 2.8 mm above it).
    assert table["foot_z_m"].max() == pytest.approx(0.04, abs=PASSIVE_LIFT_ERROR_M)
    assert set(np.unique(table["stance"])) == {0.0, 1.0}  # double, then right stance
    assert sorted(p.name for p in out.iterdir()) == [".exotraj-output.json",  # the marker
                                                    "device.toml",
                                                    "external_loads.xml", "grf.mot",
                                                    "metadata.json", "report.html",
                                                    "simulation.csv", "simulation.mot",
                                                    "simulation.npz",
                                                    "simulation.png"]


def test_a_sagittal_scenario_on_a_frontal_exercise_is_invalid(capsys: pytest.CaptureFixture
                                                              ) -> None:
    assert main(["simulate", "--exercise", "weight_shift", "--scenario", "chair_posture"]) \
        == EXIT_INVALID
    assert "not a scenario of the frontal exercise" in capsys.readouterr().err


@pytest.mark.acceptance
def test_simulate_actuated_ankle_still_runs_and_uses_the_ankle_motor(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    """``--ankle actuated``: recorded, the equilibrium kept, the 4 cm lift reached, and the
    stance ankle's motor works in single stance (the passive one only decays to zero there)."""
    out = tmp_path / "ws_actuated"
    argv = ["simulate", "--exercise", "weight_shift", "--ankle", "actuated", "--json"]
    code, stdout = cache.cli_folder(argv, out)  # once for the suite: tests/cache.py
    summary = json.loads(stdout)
    assert code == EXIT_OK and summary["ankle"] == "actuated"
    assert summary["equilibrium_kept"] is True
    table = np.genfromtxt(out / "simulation.csv", delimiter=",", names=True)
    assert table["foot_z_m"].max() == pytest.approx(0.04, abs=2e-3)
    single = table["stance"] != 0.0
    assert np.abs(table["right_ankle_roll_motor_nm"][single]).max() > ACTUATED_ANKLE_MIN_NM
