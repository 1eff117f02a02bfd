"""Shared fixtures: the default patient's models, built once per session; the shipped frontal
exercises planned once per session (``*_plan``: the default plan, ``PlanSettings()``, passive
stance ankle in single stance, what ``exotraj plan|simulate|check`` use; ``*_actuated_plan``:
the plan of ``ankle="actuated"``). The plans come from the on-disk cache of tests/cache.py:
computed once for both workers and every later run of the same code."""

from __future__ import annotations

import pytest

from exotraj.model import Exoskeleton, Patient, Robot, SymbolicModel, build_urdf, robot_from_xml
from exotraj.reference.plan import Plan, PlanSettings
from tests import cache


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
    return cache.plan("weight_shift")


@pytest.fixture(scope="session")
def step_machine_plan() -> Plan:
    return cache.plan("step_machine")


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
    return cache.plan("weight_shift", settings=ACTUATED)


@pytest.fixture(scope="session")
def step_machine_actuated_plan() -> Plan:
    return cache.plan("step_machine", settings=ACTUATED)
