"""The patent's Fig. 20-29 as pass/fail properties (keyframe references, as the patent ran).

Each run can fail: without the postural loop the programming errors and the patient's push
must lose equilibrium in the stated direction, with it the ZMP must stay in the footplate.
The inhibitor is off in the "without" runs, so that only the postural loop differs.
"""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.checks.joint_limits import check_joint_limits
from exotraj.model import Patient
from exotraj.protocol import load_exercise
from exotraj.simulation import (
    ScenarioError,
    ScenarioOptions,
    SimulationSettings,
    build_problem,
    simulate,
)

#: The inhibitor must not cost heel margin in the ankle push; measured at 45 N m it costs
#: 0.2 mm (ZMP min -36.8 vs -36.6 mm); 1 mm allows for another seed's noise, not for a
#: destabilising switch (which lost equilibrium outright) [m].
INHIBITOR_MARGIN_SLACK_M = 1e-3
#: The ankle push that brings the ZMP into the inhibitor's 3 cm heel band [N m].
INHIBITOR_PUSH_NM = 45.0
#: How far the joints may stray from the commanded posture theta_ref + delta + theta_o in the
#: chair_posture runs: measured 0.82 deg at most (knee, sit_stand_cycle); 1.5 deg is well
#: below the 14 deg of a primary PD designed standing only (its crouched mode at 3.8 rad/s,
#: zeta 0.13, ``exotraj.control.sagittal.primary``), which took the ankle 4.9 deg past its range
#: [rad].
CHAIR_TRACKING_TOL_RAD = np.radians(1.5)
#: Closest distance to a joint range end in the chair_posture runs, measured: the ankle at
#: +29.6 deg (5.49 s, lift-off, sit_stand_cycle) against +30 deg, with the postural loop
#: commanding it 1.15 deg inside (``PostureGains.joint_margin_rad``); before the primary PD
#: was designed over the crouched postures: -85.2 mrad (+34.9 deg) [rad]. (stand_to_sit, the
#: other chair-less sit before issue 12, measured +29.3 deg; it now sits on a real chair.)
SIT_STAND_SLACK_RAD = 6.80e-3
#: The runs are seeded: this allows for floating-point differences between platforms, not
#: for a change of the loop [rad].
SLACK_REPRODUCTION_TOL_RAD = 1e-3

LOST = [("chair_posture", "backward"), ("wrong_references", "forward"),
        ("ankle_push", "backward")]


@pytest.mark.parametrize(("scenario", "direction"), LOST)
def test_lost_without_postural_control(scenario_run, scenario: str, direction: str) -> None:
    result = scenario_run(scenario, posture_control=False)
    assert not result.equilibrium_kept
    assert result.lost_direction == direction
    lo, hi = result.support_m
    last = float(result.zmp_x_m[-1, 0])
    assert last < lo if direction == "backward" else last > hi
    assert result.time_s[-1] == pytest.approx(result.lost_at_s)


@pytest.mark.parametrize("scenario", [name for name, _ in LOST] + ["nominal"])
def test_kept_with_postural_control(scenario_run, scenario: str) -> None:
    """Only the postural loop differs from the runs above (inhibitor off in both)."""
    result = scenario_run(scenario, posture_control=True)
    assert result.equilibrium_kept, result.summary()
    assert result.zmp_margin_m > 0.0
    assert result.time_s[-1] == pytest.approx(9.0)


@pytest.mark.parametrize("scenario", ["nominal", "chair_posture", "wrong_references",
                                      "ankle_push"])
@pytest.mark.acceptance
def test_kept_with_postural_control_and_inhibitor(scenario_run, scenario: str) -> None:
    """The default configuration of ``exotraj check``: postural loop and inhibitor on."""
    result = scenario_run(scenario, posture_control=True, inhibitor=True)
    assert result.equilibrium_kept, result.summary()
    assert result.zmp_margin_m > 0.0


def test_inhibitor_engages_in_the_ankle_push_and_lets_go() -> None:
    """[0117]: the inhibitor binds the patient near the heel edge during the push (the ZMP is
    then within its 3 cm band), smoothly enough to keep equilibrium, and releases afterwards;
    the heel margin is no worse than without it. With a 45 N m push: since the postural loop
    feeds the patient's ankle rate forward, the default 35 N m push only brings the ZMP to
    -22 mm, outside the band, and nothing else trips it (with a primary PD designed standing
    only it tripped at 4.26 s, seated, where that PD's crouched mode shook the ZMP); at 45 N m
    it trips at 1.88 s (ZMP min -31.2 mm)."""
    problem = build_problem(load_exercise("sit_stand_cycle"), Patient(), "ankle_push",
                            "keyframe", ScenarioOptions(push_nm=INHIBITOR_PUSH_NM))
    with_inhibitor = simulate(problem, SimulationSettings(posture_control=True, inhibitor=True))
    without = simulate(problem, SimulationSettings(posture_control=True, inhibitor=False))
    on = with_inhibitor.inhibitor_on
    t = with_inhibitor.time_s
    assert on.any() and not on[-1]
    assert 1.3 < t[np.argmax(on)] < 2.5  # during or right after the push (1.3-1.9 s)
    assert with_inhibitor.zmp_min_m >= without.zmp_min_m - INHIBITOR_MARGIN_SLACK_M


def test_postural_loop_reshapes_the_chair_posture(scenario_run) -> None:
    """Fig. 21: the correction is large (tens of degrees), mostly at the ankle (strategy)."""
    result = scenario_run("chair_posture", posture_control=True)
    peak = np.degrees(np.max(np.abs(result.delta_rad), axis=0))
    assert peak[0] > 15.0
    assert peak[0] > peak[1] and peak[0] > peak[2]


@pytest.mark.parametrize(("exercise", "measured_slack_rad"),
                         [("sit_stand_cycle", SIT_STAND_SLACK_RAD)])
def test_chair_posture_keeps_the_joint_ranges(exercise: str,
                                              measured_slack_rad: float) -> None:
    """As ``exotraj check --scenario chair_posture`` runs it (postural loop and inhibitor on):
    the postural loop holds the ankle near its +30 deg range end (commanded 1.15 deg inside)
    and the joints follow the command, so every joint stays inside its range, strictly (not
    only within the check's 1 mrad encoder tolerance), with equilibrium kept."""
    problem = build_problem(load_exercise(exercise), Patient(), "chair_posture", "keyframe")
    result = simulate(problem, SimulationSettings(posture_control=True, inhibitor=True))
    robot = problem.robot
    assert result.equilibrium_kept, result.summary()
    limits = check_joint_limits(result, robot.lower_rad, robot.upper_rad)
    assert limits.value >= 0.0, limits.detail
    assert limits.value == pytest.approx(measured_slack_rad, abs=SLACK_REPRODUCTION_TOL_RAD)
    commanded = result.reference_angle_rad + result.delta_rad + result.offset_rad
    assert np.max(np.abs(result.angle_rad - commanded)) < CHAIR_TRACKING_TOL_RAD


def test_ankle_push_is_corrected_by_knee_and_hip(scenario_run) -> None:
    """Fig. 28-29: the knees and hips correct the erroneous ankle; the ankle is left to the
    patient (its compliant offset stays)."""
    result = scenario_run("ankle_push", posture_control=True)
    peak = np.max(np.abs(result.delta_rad), axis=0)
    assert peak[1] > 3 * peak[0] and peak[2] > peak[0]
    assert np.max(result.offset_rad[:, 0]) > np.radians(3.0)


def test_postural_loop_tracks_the_zmp_reference(scenario_run) -> None:
    """Fig. 21: with the loop the ZMP follows its reference much better than without."""
    with_loop = scenario_run("nominal", posture_control=True)
    without = scenario_run("nominal", posture_control=False)
    assert with_loop.zmp_rms_error_vs_plan_m < 0.6 * without.zmp_rms_error_vs_plan_m
    assert with_loop.zmp_rms_error_vs_plan_m < 0.015


def test_erroneous_keyframes_cannot_be_planned() -> None:
    with pytest.raises(ScenarioError, match="--references keyframe"):
        build_problem(load_exercise("sit_stand_cycle"), Patient(), "chair_posture", "planned")


@pytest.mark.parametrize("exercise", ["quiet_standing", "stand_to_sit", "sit_to_stand"])
def test_chair_scenario_needs_a_seated_keyframe(exercise: str) -> None:
    """Nor does it apply where a real chair carries the patient (issue 12)."""
    with pytest.raises(ScenarioError, match="no seated keyframe"):
        build_problem(load_exercise(exercise), Patient(), "chair_posture", "keyframe")


def test_chair_posture_applies_to_the_exercises_with_a_seated_keyframe() -> None:
    """``exotraj check --scenario chair_posture`` without ``--exercise`` runs the exercises
    with a written keyframe (a phase's posture, not the start nor a hold) of knee flexion
    beyond 80 deg and no chair: the patent's chair-less sit ([0118]), not the standing ones
    nor sit_to_stand and stand_to_sit, which sit on a real chair (issue 12)."""
    from exotraj.protocol import list_exercises
    from exotraj.simulation.sagittal.scenarios import SCENARIOS, scenario_applies

    sagittal = [load_exercise(n) for n, _ in list_exercises()]
    sagittal = [p for p in sagittal if p.plane == "sagittal"]
    applies = {p.name for p in sagittal if scenario_applies("chair_posture", p)}
    assert applies == {"sit_stand_cycle"}
    for protocol in sagittal:
        knee = np.array(protocol.keyframes_rad)[:, protocol.joint_names.index("knee_pitch")]
        written = [i + 1 for i, phase in enumerate(protocol.phases) if phase.posture_rad]
        crouched = bool(np.any(knee[written] <= -np.radians(80.0)))
        assert (protocol.name in applies) == (crouched and protocol.seat is None)
        assert all(scenario_applies(s, protocol) for s in SCENARIOS if s != "chair_posture")


def test_the_primary_pd_is_designed_over_the_exercise_postures() -> None:
    """Standing and the most crouched keyframe as written (the seated squat of the sit-stand
    cycle, even under chair_posture; on a chair the first of the seated postures with the knee
    most flexed, as written: sit_to_stand's seated start, stand_to_sit's touchdown; standing
    only for quiet_standing)."""
    crouched = {"sit_stand_cycle": [25.0, -100.0, 120.0], "stand_to_sit": [25.0, -100.0, 120.0],
                "sit_to_stand": [25.0, -100.0, 88.0]}
    for exercise, posture in crouched.items():
        problem = build_problem(load_exercise(exercise), Patient(), "chair_posture"
                                if exercise == "sit_stand_cycle" else "nominal", "keyframe")
        np.testing.assert_allclose(problem.design_postures_rad,
                                   [(0.0, 0.0, 0.0), tuple(np.radians(posture))])
    standing = build_problem(load_exercise("quiet_standing"), Patient(), "nominal", "keyframe")
    np.testing.assert_allclose(standing.design_postures_rad, np.zeros((2, 3)))
