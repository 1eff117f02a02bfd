"""Both feet carry the body in frontal double stance (issue 12, item 4): the load split priced
by the ankle roll torques (``exotraj.reference.foot_contact``), checked with Pinocchio alone
(``exotraj.reference.foot_loads``)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from exotraj.model import Exoskeleton, robot_from_xml
from exotraj.reference.foot_loads import plan_foot_loads
from exotraj.reference.plan import Plan
from tests import cache

G_M_S2 = 9.81
#: Each foot's share of the body weight in a symmetric stance at rest (issue 12: 45-55 %).
EVEN_SPLIT_TOLERANCE = 0.05
#: The ankle roll torque a foot may carry in double stance [N m] (issue 12: under 2 N m;
#: an even split with under 1 N m exists, the human hip load/unload strategy).
ANKLE_ROLL_LIMIT_NM = 2.0
#: How far inside its footplate each foot's centre of pressure stays [m] (issue 12).
COP_INSET_M = 0.01
#: The trunk's roll in the weight shift's double stance [rad] (issue 12: within 5 deg).
TRUNK_ROLL_LIMIT_RAD = np.radians(5.0)
#: Round-off of the Newton-Euler sums over a ~900 N body [N], [N m].
ROUND_OFF = 1e-6


@pytest.fixture(scope="module", params=["weight_shift", "step_machine"])
def frontal_plan(request: pytest.FixtureRequest) -> Plan:
    return cache.plan(request.param)


def _weight_n(plan: Plan) -> float:
    """The body's weight from Pinocchio's model mass (moving bodies + the welded stance
    foot), independent of the plan's arrays."""
    robot = robot_from_xml(plan.urdf_xml, plan.robot_name)
    return (pin.computeTotalMass(robot.model) + robot.fixed_mass_kg) * G_M_S2


@pytest.mark.acceptance
def test_the_feet_carry_the_weight_at_rest(frontal_plan: Plan) -> None:
    """At t = 0 (at rest) the two vertical forces sum to the body weight, and at every sample
    to the rate of change of momentum plus the weight (the RNEA root wrench)."""
    stance, free = plan_foot_loads(frontal_plan)
    assert np.allclose(frontal_plan.velocity_rad_s[0], 0.0)
    total = stance.force_n[:, 2] + free.force_n[:, 2]
    assert total[0] == pytest.approx(_weight_n(frontal_plan), abs=ROUND_OFF)
    robot = robot_from_xml(frontal_plan.urdf_xml, frontal_plan.robot_name)
    data = robot.model.createData()
    for k in range(0, len(frontal_plan.time_s), 97):
        pin.rnea(robot.model, data, frontal_plan.angle_rad[k], frontal_plan.velocity_rad_s[k],
                 frontal_plan.acceleration_rad_s2[k])
        pin.forwardKinematics(robot.model, data, frontal_plan.angle_rad[k])  # oMi for the root
        root = data.oMi[1].act(data.f[1]).linear[2] + robot.fixed_mass_kg * G_M_S2
        assert total[k] == pytest.approx(root, abs=ROUND_OFF)


@pytest.mark.acceptance
def test_symmetric_stance_splits_the_weight_evenly(frontal_plan: Plan) -> None:
    """Standing symmetric at t = 0, each foot carries 45-55 % of the body weight."""
    weight = _weight_n(frontal_plan)
    for load in plan_foot_loads(frontal_plan):
        assert load.force_n[0, 2] / weight == pytest.approx(0.5, abs=EVEN_SPLIT_TOLERANCE)


@pytest.mark.acceptance
def test_double_stance_ankle_roll_torques_are_small(frontal_plan: Plan) -> None:
    """In every double-stance sample both feet's ankle roll torques are under 2 N m; the stance
    foot's is its ankle roll motor torque less the joint's damping (the welded foot's weight
    acts under its ankle)."""
    double = frontal_plan.double_stance
    stance, free = plan_foot_loads(frontal_plan)
    for load in (stance, free):
        assert np.abs(load.ankle_roll_torque_nm[double]).max() < ANKLE_ROLL_LIMIT_NM
    robot = robot_from_xml(frontal_plan.urdf_xml, frontal_plan.robot_name)
    damping = robot.damping_nms_rad[0] * frontal_plan.velocity_rad_s[:, 0]
    joint = frontal_plan.torque_nm[:, 0] - damping
    assert np.allclose(stance.ankle_roll_torque_nm, joint, atol=ROUND_OFF)


@pytest.mark.acceptance
def test_each_centre_of_pressure_stays_inside_its_footplate(frontal_plan: Plan) -> None:
    """Where a foot carries load in double stance, its centre of pressure is at least 1 cm
    inside its footplate (the plate around its ankle on the floor)."""
    plate = Exoskeleton().footplate
    double = frontal_plan.double_stance
    for load in plan_foot_loads(frontal_plan):
        loaded = double & np.isfinite(load.cop_m[:, 0])
        ankle_y = np.sign(load.ankle_m[0, 1]) * 0.5 * plate.ankle_separation_m
        x, y = load.cop_m[loaded, 0], load.cop_m[loaded, 1] - ankle_y
        assert x.min() >= -plate.heel_m + COP_INSET_M and x.max() <= plate.toe_m - COP_INSET_M
        assert np.abs(y).max() <= plate.frontal_half_width_m - COP_INSET_M


@pytest.mark.acceptance
def test_the_trunk_stays_upright_in_the_weight_shift() -> None:
    """While the weight shifts in double stance the pelvis rolls less than 5 deg. (The lift
    in single stance hikes the pelvis by design: the protocol lifts the foot with the frontal
    hips, knee straight, so the roll is atan(lift / hip separation), about 13 deg for 4 cm.)"""
    plan = cache.plan("weight_shift")
    roll = plan.pelvis_attitude_rad[:, 1]
    assert np.abs(roll[plan.double_stance]).max() < TRUNK_ROLL_LIMIT_RAD
