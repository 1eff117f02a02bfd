"""Frontal fixtures: the shipped frontal exercises planned once per session (a plan takes
seconds; several test modules use them). ``*_plan``: the default plan (``PlanSettings()``:
passive stance ankle in single stance, what ``exotraj plan|simulate|check`` use);
``*_actuated_plan``: the plan of ``ankle="actuated"`` (``passive_stance_ankle=False``)."""

from __future__ import annotations

import pytest

from exotraj.protocol import load_exercise
from exotraj.reference.plan import Plan, PlanSettings, patient_for, plan_protocol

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
