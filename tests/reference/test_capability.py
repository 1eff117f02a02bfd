"""The device's capability at plan time (``exotraj.reference.capability``): the plan keeps a
torque reserve for the closed loop, and refuses, with the torque in N m and N m/kg, what the
motors cannot carry with it.

The reserve's measurement (``PLANNED_TORQUE_FRACTION``): the largest |simulated motor torque
- planned torque| of ``exotraj check``'s nominal run (postural loop, inhibitor, EMG noise
seed 0), default patient, is 2.0 % of the motor in the sagittal exercises and 14.3 % in the
frontal ones (``test_the_closed_loop_adds_less_than_the_reserve``, acceptance tier).
"""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
import pytest

from exotraj.errors import InfeasiblePlan
from exotraj.model import Exoskeleton, Patient, robot_from_xml
from exotraj.model.seat import SEAT_CONTACT_FRAME
from exotraj.protocol import find_exercise, list_exercises, load_exercise
from exotraj.reference.capability import (
    PLANNED_TORQUE_FRACTION,
    TORQUE_SAMPLING_SLACK,
    check_torque_fraction,
)
from exotraj.reference.joint_plan import JointPlanInfeasible, JointPlanSettings
from exotraj.reference.layout import plan_layout
from exotraj.reference.plan import PlanSettings, plan_protocol
from exotraj.reference.plan_failures import (
    MotorShare,
    explain_joint_failure,
    explain_torque_excess,
)
from exotraj.reference.validation import validate_protocol
from tests import cache

EXERCISES = [name for name, _ in list_exercises()]
#: Pinocchio's RNEA on the plan's own samples against the plan's torques: round-off [N m].
RNEA_TOL_NM = 1e-6
#: "N m (x.xx N m/kg)": a torque in both units, as the refusals state it.
_BOTH_UNITS = r"\d+ N m \(\d+\.\d\d N m/kg\)"


def rnea_torques(plan) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The motor torques of ``plan`` from its joint samples alone [N m]: Pinocchio's RNEA +
    joint damping, minus the contact force through its frame's Jacobian (frontal: the free
    foot's; sagittal with a chair: the seat's, on the thighs)."""
    protocol = plan.protocol
    layout = plan_layout(protocol, Exoskeleton())
    robot = robot_from_xml(plan.urdf_xml, layout.model)
    data = robot.model.createData()
    frame = layout.free_foot or (SEAT_CONTACT_FRAME if plan.seat is not None else None)
    foot = robot.frame_id(frame) if frame else None
    out = np.empty_like(plan.angle_rad)
    for k, (q, v, a) in enumerate(zip(plan.angle_rad, plan.velocity_rad_s,
                                      plan.acceleration_rad_s2, strict=True)):
        tau = pin.rnea(robot.model, data, q, v, a) + robot.damping_nms_rad * v
        if foot is not None:
            pin.computeJointJacobians(robot.model, data, q)
            pin.updateFramePlacements(robot.model, data)
            jac = pin.getFrameJacobian(robot.model, data, foot,
                                       pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
            tau = tau - jac.T @ plan.contact_force_n[k]
        out[k] = tau
    return out


@pytest.mark.parametrize("exercise", EXERCISES)
@pytest.mark.acceptance
def test_the_default_patients_plans_keep_the_reserve(exercise: str) -> None:
    """Every shipped exercise planned for the default patient: the torques that realise the
    planned motion (RNEA, not the plan's stored column) use at most the plan's share of each
    motor, and equal the plan's column."""
    plan = cache.plan(exercise)
    robot = robot_from_xml(plan.urdf_xml, plan_layout(plan.protocol, Exoskeleton()).model)
    torque = rnea_torques(plan)
    np.testing.assert_allclose(torque, plan.torque_nm, atol=RNEA_TOL_NM)
    use = np.abs(torque).max(axis=0) / robot.max_torque_nm
    assert use.max() <= PLANNED_TORQUE_FRACTION + TORQUE_SAMPLING_SLACK, dict(
        zip(plan.joint_names, use.round(3), strict=True))


def test_a_tighter_share_binds_the_joint_nlp() -> None:
    """sit_to_stand's knee uses 44 % of its motors when planned freely (175 N m of 400); its
    keyframes hold at most 40.6 % against gravity. With a 42 % share the NLP must find another
    motion whose RNEA knee torque stays within it (plus the sampling slack)."""
    share = 0.42
    settings = PlanSettings(joint=JointPlanSettings(torque_fraction=share))
    free = cache.plan("sit_to_stand")
    bound = cache.plan("sit_to_stand", None, settings)
    knee = free.joint_names.index("knee_pitch")
    limit = 2 * Exoskeleton().joint("knee_pitch").max_torque_nm  # the paired sagittal legs
    assert np.abs(rnea_torques(free)[:, knee]).max() / limit > share
    assert np.abs(rnea_torques(bound)[:, knee]).max() / limit <= share + TORQUE_SAMPLING_SLACK


def test_validate_refuses_a_single_stance_the_hip_roll_cannot_hold() -> None:
    """step_machine for 1.94 m / 160 kg: standing on the right foot holds the body on the right
    hip roll motor; Pinocchio's gravity torque there (178 N m at the end of the weight shift)
    exceeds the 170 N m that 85 % of its 200 N m leaves the plan, and validate says so, with
    both units and what to change."""
    report = validate_protocol(find_exercise("step_machine"), Patient(1.94, 160.0),
                               settings=PlanSettings(frontal_reserve_nm_per_kg=0.0))
    first = report.problems[0]
    assert (first.phase_index, first.quantity, first.unit) == (
        1, "right_hip_roll gravity torque", "N m")
    assert first.bound == pytest.approx(PLANNED_TORQUE_FRACTION * 200.0)
    assert first.value > first.bound
    assert re.search(rf"needs {_BOTH_UNITS} at right_hip_roll, above the 170 N m "
                     r"\(1\.06 N m/kg\) its motors give the plan \(85 % of 200 N m, the rest a "
                     r"reserve for feedback, EMG and noise\); a smaller lift", first.message)


def test_a_torque_excess_names_phase_time_joint_and_both_units() -> None:
    """A sampled plan over the share: the sample using its motor the most, 190 N m of a 200 N m
    motor (0.95 of it) for a 100 kg patient: required 190 N m (1.90 N m/kg), available 170 N m
    (1.70 N m/kg)."""
    protocol = load_exercise("step_machine")
    time_s = np.array([0.0, 3.5, 4.0])
    torque = np.array([[0.0, 100.0, 0, 0, 0], [0.0, 150.0, 0, 0, 0], [0.0, -190.0, 0, 0, 0]])
    motors = MotorShare(protocol.joint_names, np.array([150.0, 200, 200, 200, 200]), 100.0)
    err = explain_torque_excess(protocol, time_s, torque, motors)
    assert isinstance(err, InfeasiblePlan)
    assert re.search(r"phases\[2\] 'raise the left foot by knee and hip' \(t = 4\.00 s\): the "
                     r"plan needs 190 N m \(1\.90 N m/kg\) at right_hip_roll, above the 170 N m "
                     r"\(1\.70 N m/kg\) its motors give the plan \(85 % of 200 N m.*; make the "
                     r"phase slower \(a longer duration_s\), a smaller lift", str(err)), str(err)
    (problem,) = err.problems
    assert (problem.value, problem.bound, problem.unit) == (190.0, 170.0, "N m")
    within = torque * (0.85 + TORQUE_SAMPLING_SLACK) * 200.0 / 190.0
    assert explain_torque_excess(protocol, time_s, within, motors) is None


def test_the_nlps_torque_failure_is_given_in_newton_metres() -> None:
    """Ipopt's last iterate exceeds the knee's share by 0.1 of its 400 N m: the closest motion
    needs (0.85 + 0.1) x 400 = 380 N m, 5.07 N m/kg for 75 kg, of 340 N m available."""
    protocol = load_exercise("sit_to_stand")
    motors = MotorShare(protocol.joint_names, np.array([300.0, 400.0, 400.0]), 75.0)
    joint = JointPlanInfeasible("Ipopt says Infeasible_Problem_Detected", time_s=1.5,
                                quantity="knee_pitch torque", excess=0.1)
    err = explain_joint_failure(joint, protocol, 0.01, motors)
    assert re.search(r"\(t = 1\.50 s\): no joint motion keeps the torques within the motors' "
                     r"share: the closest needs 380 N m \(5\.07 N m/kg\) at knee_pitch, above "
                     r"the 340 N m \(4\.53 N m/kg\)", str(err)), str(err)
    assert err.problems[0].value == pytest.approx(380.0)


@pytest.mark.parametrize("fraction", [0.0, -0.1, 1.01, float("nan")])
def test_a_share_outside_zero_to_one_is_refused(fraction: float) -> None:
    with pytest.raises(ValueError, match="a fraction of the motor limit"):
        check_torque_fraction(fraction)
    with pytest.raises(ValueError, match="torque_fraction"):
        JointPlanSettings(torque_fraction=fraction)


def test_plan_exits_1_naming_the_limiting_torque(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    """``exotraj plan`` for a patient the hip roll cannot carry in single stance: exit 1 (the
    job ran, the result is infeasible), the phase, time, joint and both torques in N m and
    N m/kg on stderr, no folder written; ``validate`` says the same (exit 2, invalid input).
    The share is the frontal one for 160 kg: 1 - 0.4 N m/kg x 160 kg / 200 N m = 68 %, 136 N m
    (0.85 N m/kg)."""
    from exotraj.cli import main

    argv = ["--exercise", "step_machine", "--height-m", "1.94", "--mass-kg", "160"]
    assert main(["plan", *argv, "--out", str(tmp_path / "plan")]) == 1
    err = capsys.readouterr().err
    assert re.search(r"exotraj plan: infeasible: .*step_machine\.toml: phases\[1\] 'single "
                     rf"stance on the right foot' \(t = 3\.00 s\): holding the posture against "
                     rf"gravity needs {_BOTH_UNITS} at right_hip_roll, above the 136 N m", err), err
    assert not (tmp_path / "plan").exists()
    path = str(find_exercise("step_machine"))
    assert main(["validate", path, "--height-m", "1.94", "--mass-kg", "160"]) == 2
    assert "at right_hip_roll, above the 136 N m (0.85 N m/kg)" in capsys.readouterr().err


def test_an_nlp_stopped_at_the_torque_share_names_it() -> None:
    """Ipopt's last iterate violates only equalities (the keyframes) while a motor torque row
    sits at its share: that torque is where the motors stop the motion, and it is named."""
    from exotraj.reference.nlp_diagnostics import worst_inequality

    joints = ("right_ankle_roll", "right_hip_roll")
    # rows: 1 equality, 2 margins (one node each), then 2 nodes x 2 torques
    g = np.array([0.3, 0.01, 0.02, 0.0, 0.5, 0.0, 0.8496])
    lbg = np.array([0.0, 0, 0, -2.5e-4, -0.85, -2.5e-4, -0.85])
    ubg = np.array([0.0, np.inf, np.inf, 2.5e-4, 0.85, 2.5e-4, 0.85])
    assert worst_inequality(g, lbg, ubg, 1, 2, 2, 0.04, joints) == (
        0.04, "right_hip_roll torque", 0.0)
    g[-1] = 0.5  # no torque at its bound: nothing to name
    assert worst_inequality(g, lbg, ubg, 1, 2, 2, 0.04, joints) == (None, "", 0.0)
    protocol = load_exercise("step_machine")
    motors = MotorShare(protocol.joint_names, np.array([150.0, 200, 200, 200, 200]), 128.0)
    joint = JointPlanInfeasible("Ipopt says Infeasible_Problem_Detected", time_s=4.5,
                                quantity="right_hip_roll torque", excess=0.0)
    err = explain_joint_failure(joint, protocol, 0.01, motors)
    assert re.search(r"the closest holds right_hip_roll at 170 N m \(1\.33 N m/kg\), all that "
                     r"its motors give the plan \(85 % of 200 N m", str(err)), str(err)


def test_the_frontal_reserve_per_kg_lowers_the_share_with_the_patients_mass() -> None:
    """1 - 0.4 N m/kg x m / 200 N m: 0.85 up to 75 kg (the 15 % rules), 0.776 for 112 kg,
    0.744 for 128 kg; never in the sagittal plane, nor when off; validate uses it by default,
    and plan refuses that patient with the same numbers."""
    from exotraj.reference.capability import FRONTAL_RESERVE_NM_PER_KG, planned_torque_fraction

    limits = np.array([150.0, 200, 200, 200, 200])
    k = FRONTAL_RESERVE_NM_PER_KG
    assert planned_torque_fraction("frontal", 60.0, limits, 0.85, k) == 0.85
    assert planned_torque_fraction("frontal", 112.0, limits, 0.85, k) == pytest.approx(0.776)
    assert planned_torque_fraction("frontal", 128.0, limits, 0.85, k) == pytest.approx(0.744)
    assert planned_torque_fraction("frontal", 128.0, limits) == 0.85
    assert planned_torque_fraction("sagittal", 128.0, limits, 0.85, k) == 0.85
    assert PlanSettings().frontal_reserve_nm_per_kg == k
    report = validate_protocol(find_exercise("weight_shift"), Patient(2.0, 128.0))
    assert report.problems and all(p.bound == pytest.approx(0.744 * 200.0)
                                   for p in report.problems)
    assert all(p.value > p.bound for p in report.problems)
    assert "(74 % of 200 N m" in report.problems[0].message
    with pytest.raises(InfeasiblePlan, match=r"N m \(\d\.\d\d N m/kg\) at right_hip_roll"):
        plan_protocol(load_exercise("weight_shift"), Patient(2.0, 128.0))


def test_a_passive_joints_torque_is_named_as_such() -> None:
    """A violated passive band (frontal single stance, the stance ankle roll) is not a motor's
    share: it is named passive, with the torque the closest motion leaves on it."""
    from exotraj.reference.nlp_diagnostics import worst_inequality

    joints = ("right_ankle_roll", "right_hip_roll")
    g = np.array([0.0, 0.01, 0.02, 0.1, 0.5])
    lbg = np.array([0.0, 0, 0, -2.5e-4, -0.85])
    ubg = np.array([0.0, np.inf, np.inf, 2.5e-4, 0.85])
    when, quantity, excess = worst_inequality(g, lbg, ubg, 1, 2, 1, 0.04, joints)
    assert (when, quantity) == (0.0, "right_ankle_roll passive torque")
    assert excess == pytest.approx(0.1 - 2.5e-4)
    protocol = load_exercise("step_machine")
    motors = MotorShare(protocol.joint_names, np.array([150.0, 200, 200, 200, 200]), 110.0)
    joint = JointPlanInfeasible("Ipopt says Infeasible_Problem_Detected", time_s=5.65,
                                quantity=quantity, excess=excess)
    err = explain_joint_failure(joint, protocol, 0.01, motors)
    assert re.search(r"phases\[3\] 'hold the foot up' \(t = 5\.65 s\): no joint motion balances "
                     r"the body over the passive right_ankle_roll \(the closest leaves 15 N m "
                     r"\(0\.14 N m/kg\) on it", str(err)), str(err)
