"""One verdict on a protocol: what ``exotraj validate`` accepts, plan/simulate accept, and back.

``validate`` runs the protocol's rules and then the plan's static pre-checks for the patient
``plan`` would use; ``plan`` runs the same two (``load_protocol``, then
``reference.plan.precheck_plan``) before any solver. The tests hold both to the same messages
on every shipped protocol and on every file of the bad-protocol table, and check that the
pre-checks need no solver.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from exotraj.cli import main
from exotraj.errors import InfeasiblePlan, ModelError, ProtocolError
from exotraj.model import Patient
from exotraj.model.exoskeleton import JOINT_RANGE_TOLERANCE_RAD, Exoskeleton
from exotraj.model.linearize import check_within_limits, linearize
from exotraj.protocol import (
    Compliance,
    Phase,
    Protocol,
    list_exercises,
    load_protocol,
    parse_protocol,
    shipped_problems_dir,
)
from exotraj.reference import plan as plan_module
from exotraj.reference.cog_qp_scoring import CogPlanInfeasible, check_targets
from exotraj.reference.joint_plan import JointPlanInfeasible
from exotraj.reference.layout import build_plan_robot
from exotraj.reference.plan import patient_for, plan_protocol, precheck_plan
from exotraj.reference.plan_failures import explain_cog_failure, explain_joint_failure
from exotraj.reference.validation import validate_protocol, validation_data
from exotraj.simulation import SimulationSettings, build_controllers, build_problem

HERE = Path(__file__).parent
BAD = HERE / "bad"
AT_LIMIT = HERE / "good" / "joint_at_limit.toml"
SHIPPED = [shipped_problems_dir() / f"{name}.toml" for name, _ in list_exercises()]
_COG_BEHIND = (r"the static COG is 3\.9 cm behind the ankle, outside the 2 cm planning margin "
               r"of the support region \(allowed -3\.0\.\.\+23\.0 cm along x\); lean the trunk "
               r"forward or tilt the shanks forward \(more hip_pitch or ankle_pitch\)$")

#: The files that pass the protocol's rules but not the plan's pre-checks: file stem -> the
#: messages after "<file>: " (regular expressions), in order.
STATIC = {
    "cog_outside_margin": [r"phases\[1\] 'lower' \(t = 4\.00 s\): " + _COG_BEHIND,
                           r"phases\[2\] 'hold' \(t = 6\.00 s\): " + _COG_BEHIND],
    "torque_heavy_squat": [r"phases\[1\] 'squat' \(t = 4\.00 s\): holding the posture against "
                           r"gravity needs 495 N m \(1\.98 N m/kg\) at knee_pitch, above the "
                           r"340 N m \(1\.36 N m/kg\) its motors give the plan \(85 % of 400 "
                           r"N m, the rest a reserve for feedback, EMG and noise\); bend the "
                           r"knee less \(knee_pitch closer to 0\), or another exercise for this "
                           r"patient$",
                           # the hip's 375 N m fits its 400 N m motors, not the plan's 85 %
                           r"phases\[1\] 'squat' \(t = 4\.00 s\): holding the posture against "
                           r"gravity needs 375 N m \(1\.50 N m/kg\) at hip_pitch, above the "
                           r"340 N m \(1\.36 N m/kg\) its motors give the plan \(85 % of 400 "
                           r"N m, the rest a reserve for feedback, EMG and noise\); lean the "
                           r"trunk less \(hip_pitch closer to the thigh's tilt\), or another "
                           r"exercise for this patient$"],
    "too_fast_minimum_jerk": [r"phases\[1\] 'dip' \(t = 1\.00 s\): knee_pitch moves 30 deg in "
                              r"0\.15 s, a peak of 6\.54 rad/s on the minimum-jerk path, above "
                              r"its motor's 5\.00 rad/s; make duration_s at least 0\.2 s or move "
                              r"knee_pitch less$"],
}


def _no_solver(*args: object, **kwargs: object) -> None:
    raise AssertionError("a solver ran: the pre-checks must come first")


def _plan_input_problems(path: Path, monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """What ``exotraj plan --protocol path`` rejects before any solver, one line each."""
    monkeypatch.setattr(plan_module, "plan_cog_reference", _no_solver)
    monkeypatch.setattr(plan_module, "solve_joint_nlp", _no_solver)
    try:
        protocol = load_protocol(path)
        plan_protocol(protocol, patient_for(protocol))
    except ProtocolError as err:
        return err.problems
    except InfeasiblePlan as err:
        return str(err).splitlines()
    raise AssertionError(f"{path}: plan accepted it")


@pytest.mark.parametrize("path", SHIPPED, ids=lambda path: path.stem)
def test_every_shipped_protocol_validates_and_passes_the_plan_prechecks(path: Path) -> None:
    report = validate_protocol(path)
    assert report.valid, report.messages
    assert report.patient == patient_for(report.protocol)
    layout, _, robot = build_plan_robot(report.protocol, report.patient, Exoskeleton())
    assert precheck_plan(report.protocol, robot, layout) == ()


@pytest.mark.parametrize("path", sorted(BAD.glob("*.toml")), ids=lambda path: path.stem)
def test_validate_and_the_plans_input_checks_reject_every_bad_file_alike(
        path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every bad file: the same lines from ``validate`` and from ``plan`` (before any solver)."""
    report = validate_protocol(path)
    assert not report.valid
    assert _plan_input_problems(path, monkeypatch) == report.messages
    if path.stem in STATIC:
        assert report.protocol is not None  # the protocol's rules pass: the pre-check fails
        assert len(report.messages) == len(STATIC[path.stem]), report.messages
        for line, expected in zip(report.messages, STATIC[path.stem], strict=True):
            assert re.match(re.escape(f"{path}: ") + expected, line), line
    else:
        assert report.protocol is None and report.patient is None


def test_a_precheck_problem_is_data_naming_phase_time_quantity_and_bound() -> None:
    report = validate_protocol(BAD / "cog_outside_margin.toml")
    first = report.problems[0]
    assert (first.phase_index, first.phase_label, first.time_s) == (1, "lower", 4.0)
    assert first.quantity == "static COG x" and first.unit == "m"
    assert first.value == pytest.approx(-0.039, abs=5e-4) and first.bound == pytest.approx(-0.03)
    assert first.key == "phases[1].posture_deg" and "lean the trunk forward" in first.suggestion


def test_joint_limits_are_included_everywhere() -> None:
    """A keyframe AT every limit validates, pre-checks, linearizes and gets the simulation's
    default controller (designed there); 1 mdeg beyond a limit is rejected by validate and by
    the model alike."""
    report = validate_protocol(AT_LIMIT)
    assert report.valid, report.messages
    protocol = report.protocol
    _, _, robot = build_plan_robot(protocol, report.patient, Exoskeleton())
    squat = protocol.keyframes_rad[2]
    np.testing.assert_allclose(np.degrees(squat), [30.0, -120.0, 135.0])
    check_within_limits(robot, squat)
    linearize(robot, squat)
    # simulate: the default primary law is designed at the most crouched keyframe
    problem = build_problem(protocol, report.patient)
    assert np.allclose(problem.design_postures_rad[-1], squat)
    build_controllers(problem, SimulationSettings())
    beyond = squat + np.array([0.0, -np.radians(1e-3), 0.0])
    with pytest.raises(ModelError, match=r"knee_pitch = -120\.00 deg is outside its range"):
        check_within_limits(robot, beyond)
    check_within_limits(robot, squat + np.array([0.0, -0.5 * JOINT_RANGE_TOLERANCE_RAD, 0.0]))
    text = AT_LIMIT.read_text().replace("knee_pitch = -120.0", "knee_pitch = -120.001")
    with pytest.raises(ProtocolError, match=r"knee_pitch = -120\.001 is outside the joint's range "
                                            r"-120\.\.5 deg \(limits included\)"):
        parse_protocol(tomllib.loads(text), "<test>")


def test_validate_pre_checks_for_the_patient_given(capsys: pytest.CaptureFixture) -> None:
    """The deepest squat is fine for 75 kg and too heavy for the knee motors at 250 kg."""
    assert main(["validate", str(AT_LIMIT)]) == 0
    assert "valid (pre-checked for 1.75 m / 75 kg)" in capsys.readouterr().out
    assert main(["validate", str(AT_LIMIT), "--mass-kg", "250"]) == 2
    err = capsys.readouterr().err
    assert re.search(r"phases\[1\] 'squat' \(t = 4\.00 s\): holding the posture against gravity "
                     r"needs \d+ N m \(\d\.\d\d N m/kg\) at knee_pitch, above the 340 N m "
                     r"\(1\.36 N m/kg\) its motors give the plan \(85 % of 400 N m", err), err
    report = validate_protocol(AT_LIMIT, Patient(mass_kg=250.0))
    # the squat and its hold, each at the knee and at the hip (375 N m: over the plan's 85 %)
    assert [(p.phase_index, p.quantity) for p in report.problems] == [
        (i, f"{joint} gravity torque") for i in (1, 2) for joint in ("knee_pitch", "hip_pitch")]


def test_the_cli_prints_the_same_lines(capsys: pytest.CaptureFixture) -> None:
    path = BAD / "cog_outside_margin.toml"
    assert main(["validate", str(path)]) == 2
    assert capsys.readouterr().err.splitlines() == validate_protocol(path).messages


def test_validation_results_are_json_data() -> None:
    paths = [AT_LIMIT, BAD / "too_long.toml", BAD / "nan_duration.toml",
             BAD / "cog_outside_margin.toml", BAD / "syntax_error.toml"]
    data = validation_data(paths)
    json.dumps(data, allow_nan=False)  # strict JSON: no NaN
    assert [entry["valid"] for entry in data] == [True, False, False, False, False]
    assert data[0] == {"file": str(AT_LIMIT), "valid": True, "problems": []}
    (too_long,) = data[1]["problems"]
    assert too_long["key"] == "phases" and too_long["value"] == 3601.0
    assert too_long["allowed"] == "a total duration_s <= 3600 s"
    assert too_long["message"].startswith(f"{BAD / 'too_long.toml'}: phases last 3601 s")
    (nan,) = data[2]["problems"]
    assert (nan["key"], nan["value"], nan["allowed"]) == (
        "phases[0].duration_s", "nan", "a finite number [s]")
    cog = data[3]["problems"][0]
    assert cog["key"] == "phases[1].posture_deg" and cog["allowed"] == "x in -3.0..+23.0 cm"
    assert cog["phase_index"] == 1 and cog["quantity"] == "static COG x"
    assert data[4]["problems"][0]["key"] == ""


def test_a_protocol_built_in_code_follows_the_same_rules() -> None:
    """No file, no stem to match; but the compliance ranges and the duration limit hold."""
    joints = ("ankle_pitch", "knee_pitch", "hip_pitch")
    for stiffness, viscosity in ((1e12, 30.0), (1e-12, 30.0), (300.0, 1e12), (300.0, 1e-12)):
        with pytest.raises(ProtocolError, match=r"Compliance\.\w+ = .* is outside"):
            Compliance("knee_pitch", stiffness, viscosity)
    compliance = tuple(Compliance(joint, 300.0, 30.0) for joint in joints)
    Protocol("any_name", "Fine", "sagittal", "ankle", (Phase(3600.0),), compliance)
    with pytest.raises(ProtocolError, match=r"Protocol\.phases last 3600\.5 s in all .* above "
                                            r"the maximum 3600 s"):
        Protocol("any_name", "Long", "sagittal", "ankle", (Phase(3600.5),), compliance)


def test_a_protocol_built_in_code_outside_the_joint_ranges_fails_the_precheck() -> None:
    """The plan re-checks the ranges with the same rule, for protocols that never were files."""
    joints = ("ankle_pitch", "knee_pitch", "hip_pitch")
    compliance = tuple(Compliance(joint, 300.0, 30.0) for joint in joints)
    protocol = Protocol("deep", "Too deep", "sagittal", "ankle",
                        (Phase(1.0), Phase(3.0, label="squat",
                                           posture_rad=(("knee_pitch", math.radians(-130)),))),
                        compliance)
    with pytest.raises(InfeasiblePlan, match=r"deep: phases\[1\] 'squat' \(t = 4\.00 s\): "
                                             r"knee_pitch = -130\.00 deg is outside its range "
                                             r"-120\.\.5 deg \(limits included\)"):
        plan_protocol(protocol, Patient())


def test_solver_failures_name_the_phase_and_keep_the_solver_words_as_detail() -> None:
    protocol = load_protocol(shipped_problems_dir() / "sit_to_stand.toml")
    n, dt = 1201, 1.0 / 200
    lower, upper = np.full((n, 1), -0.05), np.full((n, 1), 0.25)
    solver = CogPlanInfeasible("axis 0: no COG trajectory keeps the ZMP inside the shrunk "
                               "support region (OSQP: primal infeasible)", axis=0, time_s=1.6,
                               bound_m=0.23, value_m=0.27)
    err = explain_cog_failure(solver, protocol, 0.02, np.zeros((n, 1)), lower, upper, dt)
    assert re.match(re.escape(protocol.source) + r": phases\[1\] 'lean forward to seat-off' "
                    r"\(t = 1\.60 s\): no COG motion keeps the ZMP inside the 2 cm planning "
                    r"margin of the support region \(allowed -3\.0\.\.\+23\.0 cm along x\): it "
                    r"would reach \+27\.0 cm; make the phase slower", str(err)), str(err)
    assert "OSQP" not in str(err) and "OSQP" in err.detail
    assert err.problems[0].bound == 0.23
    joint = JointPlanInfeasible("Ipopt says Infeasible_Problem_Detected", time_s=3.5,
                                quantity="centre of pressure x, toe side", excess=0.004)
    err = explain_joint_failure(joint, protocol, 0.01)
    assert re.search(r"phases\[2\] 'extend to standing' \(t = 3\.50 s\): no joint motion keeps "
                     r"the x, toe side centre of pressure 1 cm inside the stance footplate "
                     r"\(exceeded by 4\.0 mm\); make the phase slower", str(err)), str(err)
    assert "Ipopt" not in str(err) and "Ipopt" in err.detail


def test_the_cog_qp_says_when_a_target_is_outside_the_margin() -> None:
    ref = np.full((10, 1), 0.24)
    with pytest.raises(CogPlanInfeasible) as raised:
        check_targets(ref, np.full((10, 1), -0.03), np.full((10, 1), 0.23), 0.02, 0.1)
    assert (raised.value.time_s, raised.value.bound_m, raised.value.value_m) == (0.0, 0.23, 0.24)


def _static_moments(path: Path, phase_index: int) -> tuple[float, float]:
    """(COG x [m] of the whole model, knee gravity torque [N m]) at the keyframe ending
    ``phases[phase_index]``, summed body by body from Pinocchio's link placements and inertias
    (mass x lever arm), not through its COM or generalized-gravity routines."""
    protocol = validate_protocol(path, precheck=False).protocol
    assert protocol is not None
    _, _, robot = build_plan_robot(protocol, patient_for(protocol), Exoskeleton())
    model, data = robot.model, robot.model.createData()
    pin.forwardKinematics(model, data, protocol.keyframes_rad[phase_index + 1])
    com = [(model.inertias[j].mass, data.oMi[j].act(model.inertias[j].lever)[0])
           for j in range(model.njoints)]  # joint 0: the feet, welded to the footplates
    knee = model.getJointId("knee_pitch")
    x_knee, g = data.oMi[knee].translation[0], float(np.linalg.norm(model.gravity.linear))
    torque = sum(m * g * (x - x_knee) for j, (m, x) in enumerate(com) if j >= knee)
    return sum(m * x for m, x in com) / sum(m for m, _ in com), abs(torque)


def test_precheck_numbers_are_the_static_physics() -> None:
    """The pre-check's COG and gravity torque equal the mass-weighted lever arms of the bodies
    (the serial sagittal chain: everything after the knee joint is above it), to round-off."""
    cog = validate_protocol(BAD / "cog_outside_margin.toml").problems[0]
    expected_cog, _ = _static_moments(BAD / "cog_outside_margin.toml", cog.phase_index)
    assert cog.value == pytest.approx(expected_cog, abs=1e-12)
    knee = validate_protocol(BAD / "torque_heavy_squat.toml").problems[0]
    _, expected_torque = _static_moments(BAD / "torque_heavy_squat.toml", knee.phase_index)
    assert knee.quantity == "knee_pitch gravity torque"
    assert knee.value == pytest.approx(expected_torque, rel=1e-12)
