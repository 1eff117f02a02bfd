"""Every shipped sagittal exercise in closed loop with postural control (and the inhibitor, the
default of ``exotraj check``) keeps the ZMP in the footplate and the joint and torque limits,
for the default patient and, on the sit-stand cycle, for a small and a large one; and what the
balance-aware ``--references planned`` adds over the patent's keyframe trajectories."""

from __future__ import annotations

import dataclasses
import functools

import pytest

from exotraj.checks import evaluate_run
from exotraj.cli.options import sagittal_exercises
from exotraj.model import Patient
from exotraj.protocol import load_exercise
from exotraj.simulation import SimulationSettings, build_problem, simulate

#: Long holds add nothing once the loop has settled: exercises are cut to this [s] (quiet
#: standing's 20 s; the others end sooner and run whole).
MAX_DURATION_S = 14.0
#: The sit-stand cycle's ZMP follows its reference (the plan's ZMP) to this RMS [m]: measured
#: 1.6-2.0 mm for the three patients with the postural loop; 5 mm is a third of the
#: 1.5 cm a keyframe cycle without the loop shows.
CYCLE_RMS_TRACKING_M = 5e-3


def _cut(problem, duration_s: float):  # type: ignore[no-untyped-def]
    return dataclasses.replace(problem, reference=problem.reference.truncated(duration_s))


@functools.cache
def _run(
    exercise: str,
    height_m: float,
    mass_kg: float,
    references: str = "planned",
    posture_control: bool = True,
    scenario: str = "nominal",
):  # type: ignore[no-untyped-def]
    problem = build_problem(
        load_exercise(exercise), Patient(height_m, mass_kg), scenario, references
    )
    problem = _cut(problem, MAX_DURATION_S)
    result = simulate(problem, SimulationSettings(posture_control=posture_control))
    robot = problem.robot
    return result, evaluate_run(result, robot.lower_rad, robot.upper_rad, robot.max_torque_nm)


def test_the_sagittal_catalogue_is_what_is_checked(exoskeleton) -> None:  # type: ignore[no-untyped-def]
    assert sagittal_exercises(exoskeleton) == [
        "limits_of_equilibrium",
        "quiet_standing",
        "sit_stand_cycle",
        "sit_to_stand",
        "stand_to_sit",
    ]


@pytest.mark.parametrize(
    "exercise",
    ["limits_of_equilibrium", "quiet_standing", "sit_stand_cycle", "sit_to_stand", "stand_to_sit"],
)
@pytest.mark.acceptance
def test_every_sagittal_exercise_passes_for_the_default_patient(exercise: str) -> None:
    result, report = _run(exercise, 1.75, 75.0)
    assert result.equilibrium_kept, result.summary()
    assert report.passed, [c.detail for c in report.checks if not c.passed]
    assert result.zmp_margin_m > 0.0


@pytest.mark.parametrize(("height_m", "mass_kg"), [(1.55, 50.0), (1.95, 110.0)])
@pytest.mark.acceptance
def test_sit_stand_cycle_passes_for_small_and_large_patients(
    height_m: float, mass_kg: float
) -> None:
    result, report = _run("sit_stand_cycle", height_m, mass_kg)
    assert report.passed, [c.detail for c in report.checks if not c.passed]
    assert result.zmp_rms_error_vs_plan_m < CYCLE_RMS_TRACKING_M


def test_cycle_tracks_its_zmp_reference() -> None:
    result, _ = _run("sit_stand_cycle", 1.75, 75.0)
    assert result.zmp_rms_error_vs_plan_m < CYCLE_RMS_TRACKING_M


def test_planned_references_keep_the_nominal_cycle_without_the_postural_loop() -> None:
    """What ``--references planned`` adds: the balance-aware plan alone keeps the ZMP on its
    reference (measured 2.5 mm RMS without the loop, against 21 mm for the keyframe
    trajectory, which the patent needs the postural loop to correct, Fig. 20-21)."""
    planned, _ = _run("sit_stand_cycle", 1.75, 75.0, "planned", posture_control=False)
    keyframe, _ = _run("sit_stand_cycle", 1.75, 75.0, "keyframe", posture_control=False)
    assert planned.equilibrium_kept
    assert planned.zmp_rms_error_vs_plan_m < 0.3 * keyframe.zmp_rms_error_vs_plan_m


@pytest.mark.acceptance
def test_planned_references_still_need_the_postural_loop_for_the_ankle_push() -> None:
    """The plan cannot foresee the patient's erroneous push ([0126]): without the postural
    loop it is lost backward, with it kept (by the knee and hip)."""
    without, _ = _run("sit_stand_cycle", 1.75, 75.0, "planned", False, "ankle_push")
    with_loop, report = _run("sit_stand_cycle", 1.75, 75.0, "planned", True, "ankle_push")
    assert not without.equilibrium_kept and without.lost_direction == "backward"
    assert with_loop.equilibrium_kept and report.passed
