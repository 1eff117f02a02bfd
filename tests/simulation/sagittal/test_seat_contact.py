"""The seat in the closed loop (issue 12): a unilateral contact (never pulls, never sinks in),
seat-off and touchdown where the plan puts them, and the contact's physics on its own."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

from exotraj.checks import evaluate_run
from exotraj.model import Patient, robot_from_xml
from exotraj.model.seat import SEAT_CONTACT_FRAME
from exotraj.reference.seat import seated_gravity_torque
from exotraj.simulation import SimulationSettings, simulate
from exotraj.simulation.sagittal.scenarios import problem_from_plan
from exotraj.simulation.sagittal.seat_contact import SeatContact
from tests import cache

#: The issue's bound on a unilateral contact's force [N] (a constraint force never pulls).
PULL_LIMIT_N = -1.0
#: ... and on its penetration [m].
PENETRATION_LIMIT_M = 1e-4
#: The simulated event within this of the plan's [s] (issue 12, touchdown).
EVENT_TOLERANCE_S = 0.05
G = 9.81


@functools.cache
def _run(exercise: str):  # type: ignore[no-untyped-def]
    plan = cache.plan(exercise, Patient())
    problem = problem_from_plan(plan)
    result = simulate(problem, SimulationSettings())
    robot = problem.robot
    return plan, result, evaluate_run(result, robot.lower_rad, robot.upper_rad,
                                      robot.max_torque_nm)


@pytest.mark.parametrize("exercise", ["sit_to_stand", "stand_to_sit"])
def test_the_seat_pushes_only_and_does_not_sink_in(exercise: str) -> None:
    plan, result, report = _run(exercise)
    assert result.equilibrium_kept, result.summary()
    assert report.passed, [c.detail for c in report.checks if not c.passed]
    seat = result.seat_contact
    assert seat[:, 1].min() >= PULL_LIMIT_N
    assert seat[:, 4].max() <= PENETRATION_LIMIT_M
    assert np.all(np.abs(seat[:, 0]) <= plan.seat.seat.friction * seat[:, 1] + 1e-6)


def test_sit_to_stand_leaves_the_seat_where_the_plan_does() -> None:
    """Seated at t = 0 the seat carries most of the weight (as planned); seat-off once,
    within 50 ms of the plan's, the feet alone afterwards; the whole reaction's ZMP follows
    the plan's (the reference) seated too."""
    plan, result, _ = _run("sit_to_stand")
    weight = plan.patient.mass_kg * G
    assert result.seat_contact[0, 1] > 0.5 * weight
    assert len(result.seat_off_s) == 1
    assert abs(result.seat_off_s[0] - plan.seat.seat_off_s[0]) <= EVENT_TOLERANCE_S
    after = result.time_s > result.seat_off_s[0] + EVENT_TOLERANCE_S
    assert np.all(result.seat_contact[after, 1] == 0.0)
    assert result.zmp_rms_error_vs_plan_m < 5e-3


def test_stand_to_sit_reaches_the_seat_where_the_plan_does() -> None:
    plan, result, _ = _run("stand_to_sit")
    assert len(result.touchdown_s) == 1
    assert abs(result.touchdown_s[0] - plan.seat.touchdown_s[0]) <= EVENT_TOLERANCE_S
    assert result.seat_contact[-1, 1] > 0.5 * plan.patient.mass_kg * G


@pytest.fixture(scope="module")
def seated() -> tuple:  # type: ignore[type-arg]
    plan = cache.plan("sit_to_stand", Patient())
    return robot_from_xml(plan.urdf_xml, "sagittal"), plan.seat.seat, plan.angle_rad[0]


def test_at_rest_the_contact_takes_what_the_motors_leave(seated: tuple) -> None:  # type: ignore[type-arg]
    """With the relaxed-legs torques (gravity less the seat's share by the static rule), the
    held contact's force is that share and the body does not accelerate; with the full
    gravity torques the seat carries nothing."""
    robot, seat, q = seated
    contact = SeatContact(robot, seat, q)
    assert contact.active
    tau, force = seated_gravity_torque(robot, q)
    acc, f = contact.constrained(q, np.zeros(3), tau)
    np.testing.assert_allclose(f, force[[0, 2]], atol=1e-6)
    np.testing.assert_allclose(acc, 0.0, atol=1e-9)
    gravity = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
    np.testing.assert_allclose(contact.constrained(q, np.zeros(3), gravity)[1], 0.0, atol=1e-6)


def test_a_contact_that_would_pull_is_released(seated: tuple) -> None:  # type: ignore[type-arg]
    """Knee torque lifting the thighs more than gravity: the constraint force would pull, so
    the plant releases the contact and the thighs accelerate up (free dynamics)."""
    from exotraj.simulation.sagittal.plant import MultibodyPlant

    robot, seat, q = seated
    plant = MultibodyPlant(robot, 0.01, 1e-3, seat, q)
    lift = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
    lift[1] += 50.0 * np.sign(lift[1])  # the knee pushes the thighs up
    acc = plant.acceleration(q, np.zeros(3), lift)
    assert not plant.seated and np.all(plant.seat.force == 0.0)
    data = robot.model.createData()
    jac = pin.computeFrameJacobian(robot.model, data, q, robot.frame_id(SEAT_CONTACT_FRAME),
                                   pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    assert (jac[2] @ acc) > 0.0  # the contact point accelerates up, off the seat


def test_touchdown_is_a_plastic_impact(seated: tuple) -> None:  # type: ignore[type-arg]
    """Reaching the seat moving down: after the impulse the contact point is at rest (x and
    z), and the impulse is the one of least kinetic energy loss, M dv = J^T Lambda."""
    robot, seat, q = seated
    contact = SeatContact(robot, seat, q)
    v = np.array([0.0, -0.3, 0.2])  # knee extending... the thighs come down onto the seat
    data = robot.model.createData()
    jac = pin.computeFrameJacobian(robot.model, data, q, robot.frame_id(SEAT_CONTACT_FRAME),
                                   pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[[0, 2]]
    if (jac @ v)[1] >= 0:
        v = -v
    contact.active = False
    after = contact.touchdown(q, v)
    assert contact.active
    np.testing.assert_allclose(jac @ after, 0.0, atol=1e-9)
    mass = pin.crba(robot.model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    impulse = np.linalg.lstsq(jac.T, mass @ (after - v), rcond=None)
    np.testing.assert_allclose(jac.T @ impulse[0], mass @ (after - v), atol=1e-9)


def test_keyframe_references_on_a_chair_leave_the_seat_its_share() -> None:
    """The patent's keyframe trajectory on a chair: the motors leave the seat the static
    relaxed-legs share (the reference's seat force), so the patient sits, rises and stands
    with the supports kept; at t = 0 the seat carries that share."""
    from exotraj.protocol import load_exercise
    from exotraj.simulation import build_problem

    problem = build_problem(load_exercise("sit_to_stand"), Patient(), "nominal", "keyframe")
    result = simulate(problem, SimulationSettings())
    assert result.equilibrium_kept and result.zmp_margin_m > 0.0, result.summary()
    share = seated_gravity_torque(problem.robot, problem.reference.angle_rad[0])[1]
    assert result.seat_contact[0, 1] == pytest.approx(share[2], rel=1e-3)
    assert len(result.seat_off_s) == 1
