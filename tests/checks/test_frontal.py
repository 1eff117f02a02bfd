"""The frontal equilibrium check reads every run: one lost in double stance (no single-stance
sample) reports a failed check with a finite margin to the feet's hull, and ``exotraj
simulate|check --ankle`` chooses the stance ankle of the frontal exercises only."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from exotraj.checks.frontal import check_frontal_equilibrium
from exotraj.cli import EXIT_INVALID, EXIT_OK, main
from exotraj.model import Exoskeleton
from exotraj.simulation.frontal.scenarios import simulate_plan
from tests import cache

#: The margins are min / max of the run's own samples: exact up to float round-off [m].
MARGIN_TOLERANCE_M = 1e-12
#: A sideways offset put on the COG and capture point to make the run fall [m]: past any
#: foot's half width (5 cm) from the feet's hull.
FALL_OFFSET_M = 0.3


@pytest.fixture(scope="module")
def double_stance_run(weight_shift_plan):
    """The first 1.5 s of weight_shift (the foot lifts at 3 s): double stance only."""
    return cache.run(simulate_plan, weight_shift_plan, "nominal", duration_s=1.5)


def _hull_margin(run) -> float:
    """Independent margin: to the simulator's own recorded support region (support_y_m)."""
    lo, hi = run.support_y_m[:, 0], run.support_y_m[:, 1]
    watched = (run.com_m[:, 1], run.capture_point_y_m, run.zmp_m[:, 1])
    return float(min(min((y - lo).min(), (hi - y).min()) for y in watched))


def test_a_double_stance_run_reports_its_margin_to_the_feet_hull(double_stance_run) -> None:
    half = Exoskeleton().footplate.frontal_half_width_m
    run = double_stance_run
    assert not run.single_stance.any() and run.equilibrium_kept
    check = check_frontal_equilibrium(run, half)
    assert check.passed
    assert np.isfinite(check.value)
    assert check.value == pytest.approx(_hull_margin(run), abs=MARGIN_TOLERANCE_M)
    assert "no single-stance sample" in check.detail


def test_a_run_lost_in_double_stance_fails_with_a_finite_negative_margin(
    double_stance_run,
) -> None:
    """The COG and capture point pushed FALL_OFFSET_M past the feet (the simulator's verdict
    set to lost): the check fails, its margin is the overshoot past the hull (negative), and
    the detail says the run was lost in double stance."""
    half = Exoskeleton().footplate.frontal_half_width_m
    run = double_stance_run
    shift = np.zeros_like(run.com_m)
    shift[:, 1] = FALL_OFFSET_M
    lost = dataclasses.replace(
        run,
        com_m=run.com_m + shift,
        capture_point_y_m=run.capture_point_y_m + FALL_OFFSET_M,
        equilibrium_kept=False,
        lost_at_s=float(run.time_s[-1]),
        lost_direction="left",
    )
    check = check_frontal_equilibrium(lost, half)
    assert not check.passed
    hull_hi = abs(run.stance_ankle_y_m) + half
    expected = hull_hi - max(float(lost.com_m[:, 1].max()), float(lost.capture_point_y_m.max()))
    assert check.value == pytest.approx(expected, abs=MARGIN_TOLERANCE_M)
    assert "lost left" in check.detail and "in double stance" in check.detail


@pytest.mark.parametrize(
    "command",
    [
        ["simulate", "--exercise", "sit_to_stand", "--ankle", "passive"],
        ["check", "--exercise", "sit_to_stand", "weight_shift", "--ankle", "actuated"],
    ],
)
def test_ankle_option_on_a_sagittal_exercise_is_invalid(
    command: list[str], capsys: pytest.CaptureFixture
) -> None:
    assert main(command) == EXIT_INVALID
    err = capsys.readouterr().err
    assert "--ankle" in err and "sit_to_stand" in err and "frontal" in err


@pytest.mark.acceptance
def test_simulate_passive_ankle_is_recorded_and_commands_no_ankle_torque(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    """``--ankle passive``: in metadata.json and the JSON line; in single stance the stance
    ankle's motor only decays from its lift-off value with the motor lag (zero command):
    below 1 % of it 0.5 s (50 motor time constants of 10 ms) after the lift-off."""
    out = tmp_path / "ws"
    argv = ["simulate", "--exercise", "weight_shift", "--ankle", "passive", "--json"]
    code, stdout = cache.cli_folder(argv, out)  # main([*argv, "--out", out]) once: tests/cache.py
    summary = json.loads(stdout)
    assert code == EXIT_OK and summary["ankle"] == "passive"
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["options"]["ankle"] == "passive"
    table = np.genfromtxt(out / "simulation.csv", delimiter=",", names=True)
    single = np.flatnonzero(table["stance"] != 0.0)
    lift_off = table["time_s"][single[0]]
    later = single[table["time_s"][single] > lift_off + 0.5]
    ankle = table["right_ankle_roll_motor_nm"]
    assert np.abs(ankle[later]).max() <= 0.01 * max(abs(ankle[single[0]]), 1.0)
