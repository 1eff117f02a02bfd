"""Shared fixtures: the default patient's models, built once per session; the shipped frontal
exercises planned once per session (``*_plan``: the default plan, ``PlanSettings()``, passive
stance ankle in single stance, what ``exotraj plan|simulate|check`` use; ``*_actuated_plan``:
the plan of ``ankle="actuated"``)."""

from __future__ import annotations

import pytest

from exotraj.model import Exoskeleton, Patient, Robot, SymbolicModel, build_urdf, robot_from_xml
from exotraj.protocol import load_exercise
from exotraj.reference.plan import Plan, PlanSettings, patient_for, plan_protocol


@pytest.fixture(scope="session")
def exoskeleton() -> Exoskeleton:
    return Exoskeleton()


@pytest.fixture(scope="session")
def default_patient() -> Patient:
    return Patient()


@pytest.fixture(scope="session")
def robots(default_patient: Patient, exoskeleton: Exoskeleton) -> dict[str, Robot]:
    names = ("sagittal", "frontal_right", "frontal_left")
    return {n: robot_from_xml(build_urdf(n, default_patient, exoskeleton).xml, n) for n in names}


@pytest.fixture(scope="session")
def symbolic(robots: dict[str, Robot]) -> dict[str, SymbolicModel]:
    return {name: SymbolicModel(robot) for name, robot in robots.items()}


ACTUATED = PlanSettings(passive_stance_ankle=False)


@pytest.fixture(scope="session")
def weight_shift_plan() -> Plan:
    protocol = load_exercise("weight_shift")
    return plan_protocol(protocol, patient_for(protocol))


@pytest.fixture(scope="session")
def step_machine_plan() -> Plan:
    protocol = load_exercise("step_machine")
    return plan_protocol(protocol, patient_for(protocol))


@pytest.fixture(scope="session")
def weight_shift_passive_plan(weight_shift_plan) -> Plan:
    """weight_shift planned for the passive stance ankle (zero ankle torque in single
    stance): the default plan."""
    return weight_shift_plan


@pytest.fixture(scope="session")
def step_machine_passive_plan(step_machine_plan) -> Plan:
    return step_machine_plan


@pytest.fixture(scope="session")
def weight_shift_actuated_plan() -> Plan:
    """weight_shift planned for the actuated stance ankle (it leans on the ankle motor)."""
    protocol = load_exercise("weight_shift")
    return plan_protocol(protocol, patient_for(protocol), settings=ACTUATED)


@pytest.fixture(scope="session")
def step_machine_actuated_plan() -> Plan:
    protocol = load_exercise("step_machine")
    return plan_protocol(protocol, patient_for(protocol), settings=ACTUATED)
