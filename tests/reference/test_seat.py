"""The chair in the plan (issue 12): seated at rest the seat carries most of the weight, the
feet the rest (forces from physics), seat-off with the feet's ZMP on the footplate and the
trunk 20-60 deg forward, and a seat that only pushes."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from exotraj.model import Exoskeleton, Patient, robot_from_xml
from exotraj.model.seat import SEAT_CONTACT_FRAME
from exotraj.reference.plan import ZMP_SAMPLING_SLACK_M, Plan
from exotraj.reference.seat import seated_gravity_torque
from tests import cache

G = 9.81
#: The plan's t = 0 is at rest to the NLP's tolerance: forces from it agree to this [N].
STATIC_FORCE_TOL_N = 0.5
#: Torques at rest agree with the static rule to this [N m] (the NLP's tolerance, 1e-8 scaled).
STATIC_TORQUE_TOL_NM = 0.5
#: Round-off of Pinocchio's sums [N].
ROUND_OFF_N = 1e-9


@pytest.fixture(scope="module", params=["sit_to_stand", "stand_to_sit"])
def chair_plan(request: pytest.FixtureRequest) -> Plan:
    return cache.plan(request.param, Patient())


def _robot(plan: Plan):  # type: ignore[no-untyped-def]
    return robot_from_xml(plan.urdf_xml, plan.robot_name)


def _seated_rest_sample(plan: Plan) -> int:
    return 0 if plan.protocol.name == "sit_to_stand" else len(plan.time_s) - 1


def test_seated_at_rest_the_seat_and_the_feet_carry_the_weight(chair_plan: Plan) -> None:
    """At rest on the chair, seat force + feet force = the weight, the feet's force taken from
    Pinocchio's RNEA (the moving bodies' wrench at the ankle, less the seat's share, plus the
    welded feet); the seat carries most of it; the trunk is within 15 deg of upright."""
    plan = chair_plan
    k = _seated_rest_sample(plan)
    robot = _robot(plan)
    q = plan.angle_rad[k]
    assert np.abs(plan.velocity_rad_s[k]).max() < 1e-6
    data = robot.model.createData()
    pin.rnea(robot.model, data, q, np.zeros(3), np.zeros(3))
    pin.forwardKinematics(robot.model, data, q)  # RNEA leaves data.oMi as it was
    ankle_force = data.oMi[1].act(data.f[1]).linear  # the moving bodies on the ankle, static
    seat = plan.seat.seat_force_n[k]
    # the ankle carries what the seat does not: RNEA's wrench has the seat's share in it
    feet = ankle_force[2] - seat[2] + robot.fixed_mass_kg * G
    assert seat[2] + feet == pytest.approx(robot.total_mass_kg * G, abs=STATIC_FORCE_TOL_N)
    assert seat[2] > 0.5 * robot.total_mass_kg * G
    assert abs(math.degrees(q.sum())) <= 15.0
    assert abs(seat[0]) <= plan.seat.seat.friction * seat[2]


def test_seated_at_rest_the_legs_rest_and_the_seat_takes_the_rest(chair_plan: Plan) -> None:
    """The relaxed-legs rule from the bodies' weights alone (no Pinocchio dynamics): zero
    ankle and knee torque means the seat force balances the moments of the bodies above each
    joint: about the knee (thighs + trunk) and about the ankle (shanks + thighs + trunk)."""
    plan = chair_plan
    k = _seated_rest_sample(plan)
    robot = _robot(plan)
    q = plan.angle_rad[k]
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    contact = data.oMf[robot.frame_id(SEAT_CONTACT_FRAME)].translation
    f = plan.seat.seat_force_n[k]
    for joint in (1, 2):  # the ankle, the knee
        pivot = data.oMi[joint].translation
        weight_moment = sum(robot.model.inertias[i].mass * G
                            * ((data.oMi[i].act(robot.model.inertias[i].lever))[0] - pivot[0])
                            for i in range(joint, robot.model.njoints))
        # about y: the seat force (r x f)_y = r_z f_x - r_x f_z; gravity (r x -m g e_z)_y = m g r_x
        seat_moment = (contact[2] - pivot[2]) * f[0] - (contact[0] - pivot[0]) * f[2]
        assert seat_moment + weight_moment == pytest.approx(0.0, abs=STATIC_TORQUE_TOL_NM)
    np.testing.assert_allclose(plan.torque_nm[k, :2], 0.0, atol=STATIC_TORQUE_TOL_NM)
    tau, force = seated_gravity_torque(robot, q)
    np.testing.assert_allclose(force, f, atol=STATIC_FORCE_TOL_N)
    np.testing.assert_allclose(tau, plan.torque_nm[k], atol=STATIC_TORQUE_TOL_NM)


def test_seat_off_with_the_feet_zmp_on_the_footplate(chair_plan: Plan) -> None:
    """The event (seat-off / touchdown) with the trunk 20-60 deg forward; the feet's centre of
    pressure on the footplate throughout (seated too); feet-only phases: the whole ZMP is the
    feet's and inside the gate's -0.05..0.25 m."""
    plan = chair_plan
    seat = plan.seat
    events = seat.seat_off_s if plan.protocol.name == "sit_to_stand" else seat.touchdown_s
    assert len(events) == 1
    k = int(round(events[0] * plan.protocol.rate_hz))
    assert 20.0 <= math.degrees(plan.angle_rad[k].sum()) <= 60.0
    lo, hi = Exoskeleton().footplate.sagittal_support_m
    assert np.all(seat.feet_zmp_x_m >= lo - ZMP_SAMPLING_SLACK_M)
    assert np.all(seat.feet_zmp_x_m <= hi + ZMP_SAMPLING_SLACK_M)
    feet_only = ~seat.seated
    np.testing.assert_allclose(seat.seat_force_n[feet_only], 0.0, atol=ROUND_OFF_N)
    np.testing.assert_allclose(seat.feet_zmp_x_m[feet_only], plan.zmp_m[feet_only, 0],
                               atol=1e-9)
    assert np.all(plan.support_lower_m[feet_only, 0] == lo)
    assert seat.seat_force_n[k, 2] == pytest.approx(0.0, abs=ROUND_OFF_N)


def test_the_seat_only_pushes_inside_its_friction_cone(chair_plan: Plan) -> None:
    force = chair_plan.seat.seat_force_n
    assert force[:, 2].min() >= -ROUND_OFF_N
    assert np.all(np.abs(force[:, 0]) <= chair_plan.seat.seat.friction * force[:, 2] + 1e-6)


def test_plan_torques_are_rnea_less_the_seat_force(chair_plan: Plan) -> None:
    """Every 10th sample: the plan's torques = RNEA + damping - J_seat^T f (the seat's force
    on the thighs), from Pinocchio alone."""
    plan = chair_plan
    robot = _robot(plan)
    data = robot.model.createData()
    frame = robot.frame_id(SEAT_CONTACT_FRAME)
    for k in range(0, len(plan.time_s), 10):
        q, v, a = plan.angle_rad[k], plan.velocity_rad_s[k], plan.acceleration_rad_s2[k]
        tau = pin.rnea(robot.model, data, q, v, a) + robot.damping_nms_rad * v
        jac = pin.computeFrameJacobian(robot.model, data, q, frame,
                                       pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        np.testing.assert_allclose(plan.torque_nm[k], tau - jac.T @ plan.seat.seat_force_n[k],
                                   atol=1e-6)


def test_a_seat_the_seated_posture_cannot_reach_is_a_precheck_problem(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """validate names the seated keyframe and what to change; exit 2 like every pre-check."""
    from exotraj.protocol import shipped_problems_dir
    from exotraj.reference.validation import validate_protocol

    text = (shipped_problems_dir() / "sit_to_stand.toml").read_text()
    path = tmp_path / "high_seat.toml"
    path.write_text(text.replace('name = "sit_to_stand"', 'name = "high_seat"')
                    .replace("[seat]\n", "[seat]\nheight_m = 0.75\n"))
    report = validate_protocol(path)
    assert not report.valid
    (problem,) = report.problems
    assert problem.key == "phases[0].start_posture_deg"
    assert "cannot put the thighs on the seat (height 0.750 m)" in problem.message
    assert problem.suggestion.startswith("set [seat] height_m")


def test_the_seated_posture_is_fitted_onto_the_seat_keeping_the_trunk(chair_plan: Plan) -> None:
    """Every keyframe on the seat puts the contact on it (to 1e-9 m), with the trunk's pitch
    the protocol wrote; the fit is reported as a note."""
    from exotraj.protocol import load_exercise

    plan = chair_plan
    robot = _robot(plan)
    data = robot.model.createData()
    written = load_exercise(plan.protocol.name).keyframes_rad
    seat = plan.seat.seat
    on_seat = [0] if plan.protocol.name == "sit_to_stand" else [2, 3, 4]
    for i in on_seat:
        q = plan.protocol.keyframes_rad[i]
        pin.framesForwardKinematics(robot.model, data, q)
        point = data.oMf[robot.frame_id(SEAT_CONTACT_FRAME)].translation
        np.testing.assert_allclose(point[[0, 2]], [seat.x_m, seat.height_m], atol=1e-9)
        assert q.sum() == pytest.approx(written[i].sum(), abs=1e-12)
    assert any("fitted to the seat" in note for note in plan.notes)
