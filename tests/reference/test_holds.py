"""Holds are at rest and via postures are way-points: in the plans of every shipped exercise
and of a half squat written as a therapist would (``half_squat_hold.toml``), every hold keeps
the joints and the ZMP still, at rest the ZMP is the static COG's ground projection, the plan
ends on the protocol's last posture, a movement through a way-point does not stop there, and
a phase with ``stop = true`` does."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from exotraj.model import Patient
from exotraj.protocol import Protocol, list_exercises, load_exercise, load_protocol
from exotraj.reference.plan import JOINT_REST_PLANES, Plan, plan_protocol
from exotraj.reference.rests import hold_phases, rest_keyframes
from tests import cache

EXERCISES = [name for name, _ in list_exercises()]
FRONTAL = [name for name in EXERCISES if load_exercise(name).plane == "frontal"]
HALF_SQUAT = Path(__file__).parent / "half_squat_hold.toml"
#: What a hold may move (issue 12): the joints [rad] and the ZMP [m].
HOLD_ANGLE_RAD = np.radians(0.01)
HOLD_ZMP_M = 0.5e-3
#: The last posture against the protocol's [rad] (issue 12).
FINAL_POSTURE_RAD = np.radians(0.01)
#: At rest the ground reaction balances gravity alone, so the ZMP is below the COG; the plan's
#: ZMP is Pinocchio's RNEA of the sampled motion, whose velocity and acceleration through a
#: hold are the NLP's bounds (0) to Ipopt's round-off [m].
AT_REST_M = 1e-6
#: "Above a quarter of its peak speed" between 10 % and 90 % of the travel (issue 12; a single
#: minimum-jerk movement stays above 0.5).
SPEED_FRACTION = 0.25


def _plan(protocol: Protocol | str) -> Plan:
    if isinstance(protocol, str):  # the entry tests/reference/test_plan.py shares
        return cache.plan(protocol, Patient())
    return cache.run(plan_protocol, protocol, Patient())


def _samples(plan: Plan, phase: int) -> slice:
    times = plan.protocol.keyframe_times_s
    rate = plan.protocol.rate_hz
    return slice(int(round(times[phase] * rate)), int(round(times[phase + 1] * rate)) + 1)


def _held(protocol: Protocol) -> np.ndarray:
    """The holds the joint NLP keeps at rest: all of them in ``JOINT_REST_PLANES``, else
    (frontal) those in double stance."""
    phases = protocol.phases
    kept = np.array([protocol.plane in JOINT_REST_PLANES or p.support == "double"
                     for p in phases])
    return hold_phases(protocol) & kept


def _check_holds(plan: Plan, holds: np.ndarray | None = None) -> int:
    """Every hold of ``plan`` (or the phases ``holds``) at rest; the number of holds."""
    holds = np.flatnonzero(_held(plan.protocol)) if holds is None else holds
    for i in holds:
        span = _samples(plan, i)
        q, zmp = plan.angle_rad[span], plan.zmp_m[span]
        assert np.abs(q - q[0]).max() <= HOLD_ANGLE_RAD, (plan.protocol.name, i)
        assert np.abs(zmp - zmp[0]).max() <= HOLD_ZMP_M, (plan.protocol.name, i)
        np.testing.assert_allclose(zmp, plan.com_m[span, :2], atol=AT_REST_M)
    return len(holds)


def _check_final_posture(plan: Plan) -> None:
    np.testing.assert_allclose(plan.angle_rad[-1], plan.protocol.keyframes_rad[-1],
                               atol=FINAL_POSTURE_RAD)


@pytest.mark.parametrize("exercise", EXERCISES)
@pytest.mark.acceptance
def test_every_hold_of_a_shipped_exercise_is_at_rest(exercise: str) -> None:
    plan = _plan(exercise)
    assert _check_holds(plan) >= 1  # every shipped exercise has one
    _check_final_posture(plan)


@pytest.mark.xfail(strict=True, reason="issue 12, open: the frontal joint NLP does not hold a "
                   "single stance at rest (JOINT_REST_PLANES): 0.3-0.7 deg, up to 1.6 mm")
@pytest.mark.parametrize("exercise", FRONTAL)
@pytest.mark.acceptance
def test_a_frontal_single_stance_hold_is_at_rest(exercise: str) -> None:
    plan = _plan(exercise)
    _check_holds(plan, np.flatnonzero(hold_phases(plan.protocol) & ~_held(plan.protocol)))


def test_a_therapists_half_squat_is_held_still() -> None:
    protocol = load_protocol(HALF_SQUAT)
    assert list(hold_phases(protocol)) == [True, False, True, False, True]
    plan = _plan(protocol)
    assert _check_holds(plan) == 3
    _check_final_posture(plan)
    squat = _samples(plan, 2)  # held at the protocol's squat, its ZMP at its static COG
    np.testing.assert_allclose(plan.angle_rad[squat], np.broadcast_to(
        protocol.keyframes_rad[2], plan.angle_rad[squat].shape), atol=HOLD_ANGLE_RAD)


def _travel_speed_fraction(plan: Plan, joint: int, first: int, last: int) -> float:
    """The least speed of ``joint`` between 10 % and 90 % of its travel from keyframe
    ``first`` to ``last``, as a fraction of its peak speed there."""
    times, rate = plan.protocol.keyframe_times_s, plan.protocol.rate_hz
    span = slice(int(round(times[first] * rate)), int(round(times[last] * rate)) + 1)
    q, v = plan.angle_rad[span, joint], np.abs(plan.velocity_rad_s[span, joint])
    travel = (q - q[0]) / (q[-1] - q[0])
    middle = (travel >= 0.1) & (travel <= 0.9)
    return float(v[middle].min() / v.max())


def test_sit_to_stand_passes_seat_off_without_slowing_down() -> None:
    """The knee rises from the seated rest (t = 1 s) to standing (t = 4 s) through the
    seat-off way-point as one movement: above a quarter of its peak speed from 10 % to 90 %
    of its travel (the knee slowed to 2.7 deg/s at lift-off when each keyframe was a stop).
    On the chair the seated lean is the hip's: the knee starts to extend at seat-off."""
    plan = _plan("sit_to_stand")
    assert list(rest_keyframes(plan.protocol)) == [True, True, False, True, True]
    knee = plan.joint_names.index("knee_pitch")
    assert _travel_speed_fraction(plan, knee, 1, 3) > SPEED_FRACTION


def test_a_phase_with_stop_comes_to_rest() -> None:
    """``stop = true`` on "lift off": every joint at rest there (velocity 0 to the NLP's
    round-off), and the COG too (the ZMP below it)."""
    base = load_exercise("sit_to_stand")
    phases = list(base.phases)
    phases[1] = dataclasses.replace(phases[1], stop=True)
    protocol = dataclasses.replace(base, phases=tuple(phases))
    assert list(rest_keyframes(protocol)) == [True] * 5
    plan = _plan(protocol)
    k = int(round(protocol.keyframe_times_s[2] * protocol.rate_hz))
    np.testing.assert_allclose(plan.velocity_rad_s[k], 0.0, atol=1e-9)
    np.testing.assert_allclose(plan.acceleration_rad_s2[k], 0.0, atol=1e-9)
    np.testing.assert_allclose(plan.zmp_m[k], plan.com_m[k, :2], atol=AT_REST_M)
