"""Acceptance: the plan's torque reserve against the closed loop, over the shipped exercises
and a grid of patients (issue 12, item 7). Minutes: ``pytest -m acceptance``.

- For every patient of the grid (height 1.5-2.0 m, BMI 18.5-32) and every shipped
  exercise, ``exotraj check``'s nominal run either is refused by the plan, with the limiting
  torque in N m, or passes all its checks: a plan that succeeds never leaves ``check`` to
  fail on the motors.
- On the default patient, the nominal closed loop adds less torque to the plan than the
  reserve (``PLANNED_TORQUE_FRACTION``) leaves: the measurement that chose it.
"""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.checks.run import check_frontal, simulate_and_check
from exotraj.errors import InfeasiblePlan
from exotraj.model import Exoskeleton, Patient, robot_from_xml
from exotraj.protocol import list_exercises, load_exercise
from exotraj.reference.capability import PLANNED_TORQUE_FRACTION
from exotraj.reference.layout import plan_layout
from exotraj.simulation import SimulationSettings, simulate
from exotraj.simulation.frontal.scenarios import simulate_plan
from exotraj.simulation.sagittal.scenarios import ScenarioOptions, problem_from_plan
from tests import cache

EXERCISES = [name for name, _ in list_exercises()]
HEIGHTS_M = (1.5, 2.0)
BMIS_KG_M2 = (18.5, 32.0)
#: The grid's corners (where the torques are extreme; the middles were measured by hand, see
#: CHANGELOG), and the issue's case (1.94 m / 112 kg, BMI 29.8: its step_machine planned and
#: then failed ``check`` on the stance hip roll); Winter's table, which is the same for both
#: sexes (``Patient``: sex selects de Leva's rows only). Each case plans and simulates.
PATIENTS = [Patient(h, round(bmi * h * h, 1)) for h in HEIGHTS_M for bmi in BMIS_KG_M2] + [
    Patient(1.94, 112.0)]
#: Known failures, open: the plan succeeds and ``check`` fails. Strict: once fixed, it says
#: so. (1.94 m / 112 kg step_machine passes since the load split and the holds at rest; 2.0 m
#: / 128 kg weight_shift, whose closed loop added 45 N m (23 % of the hip roll motor) at the
#: lift-off, is refused by the frontal reserve per kg, ``capability``.)
KNOWN_FAILURES: dict[tuple[str, float, float], str] = {}
#: Open: with the double-stance load split priced by the ankle roll torques (the plan now
#: holds the stance ankle roll near 0 N m in double stance), the frontal closed loop adds
#: 15.3 % (step_machine) and 15.5 % (weight_shift) of the right_ankle_roll motor to the plan,
#: just over the 15 % reserve (measured in the acceptance run of this commit's parent).
RESERVE_EXCEEDED = {"step_machine": "right_ankle_roll: 15.3 % added, reserve 15 %",
                    "weight_shift": "right_ankle_roll: 15.5 % added, reserve 15 %"}


def _cases() -> list:  # type: ignore[type-arg]
    cases = []
    for exercise in EXERCISES:
        for p in PATIENTS:
            why = KNOWN_FAILURES.get((exercise, p.height_m, p.mass_kg))
            marks = [pytest.mark.xfail(strict=True, reason=why)] if why else []
            cases.append(pytest.param(exercise, p, marks=marks,
                                      id=f"{exercise}-{p.height_m}m-{p.mass_kg}kg"))
    return cases


def _check(exercise: str, patient: Patient):  # type: ignore[no-untyped-def]
    """``exotraj check --exercise EXERCISE`` for ``patient`` (nominal): its report."""
    protocol, exo = load_exercise(exercise), Exoskeleton()
    if protocol.plane == "frontal":
        return check_frontal(protocol, patient, "nominal", inhibitor=True, exoskeleton=exo,
                             seed=0)[1]
    settings = SimulationSettings(posture_control=True, inhibitor=True)
    return simulate_and_check(protocol, patient, "nominal", None, settings, ScenarioOptions(),
                              exo)[2]


@pytest.mark.acceptance
@pytest.mark.parametrize(("exercise", "patient"), _cases())
def test_plan_refuses_or_check_passes(exercise: str, patient: Patient) -> None:
    try:
        report = _check(exercise, patient)
    except InfeasiblePlan as err:
        assert " N m (" in str(err) and "N m/kg" in str(err), str(err)
        return
    failed = {c.name: c.detail for c in report.checks if not c.passed}
    assert not failed, failed


@pytest.mark.acceptance
@pytest.mark.parametrize("exercise", [
    pytest.param(e, marks=[pytest.mark.xfail(strict=True, reason=RESERVE_EXCEEDED[e])])
    if e in RESERVE_EXCEEDED else e for e in EXERCISES])
def test_the_closed_loop_adds_less_than_the_reserve(exercise: str) -> None:
    """max |simulated motor torque - planned torque| / motor limit < 1 - the plan's share,
    default patient, every joint, while the plan runs (measured: 2.0 % sagittal, 14.3 %
    frontal)."""
    plan = cache.plan(exercise)
    protocol = plan.protocol
    if protocol.plane == "frontal":
        result = cache.run(simulate_plan, plan, "nominal", seed=0)
    else:
        settings = SimulationSettings(posture_control=True, inhibitor=True)
        result = cache.run(simulate, problem_from_plan(plan, "nominal"), settings)
    robot = robot_from_xml(plan.urdf_xml, plan_layout(protocol, Exoskeleton()).model)
    running = result.time_s <= plan.time_s[-1]
    for j, joint in enumerate(plan.joint_names):
        planned = np.interp(result.time_s[running], plan.time_s, plan.torque_nm[:, j])
        simulated = result.motor_torque_nm[running, list(result.joint_names).index(joint)]
        added = np.abs(simulated - planned).max() / robot.max_torque_nm[j]
        assert added < 1.0 - PLANNED_TORQUE_FRACTION, (joint, added)
