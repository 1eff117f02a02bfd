"""Frontal fixtures: the shipped frontal exercises planned once per session (a plan takes
seconds; three test modules use them)."""

from __future__ import annotations

import pytest

from exotraj.protocol import load_exercise
from exotraj.reference.plan import Plan, PlanSettings, patient_for, plan_protocol


@pytest.fixture(scope="session")
def weight_shift_plan() -> Plan:
    protocol = load_exercise("weight_shift")
    return plan_protocol(protocol, patient_for(protocol))


@pytest.fixture(scope="session")
def step_machine_plan() -> Plan:
    protocol = load_exercise("step_machine")
    return plan_protocol(protocol, patient_for(protocol))


@pytest.fixture(scope="session")
def weight_shift_passive_plan() -> Plan:
    """weight_shift planned for the passive stance ankle (zero ankle torque in single stance)."""
    protocol = load_exercise("weight_shift")
    return plan_protocol(
        protocol, patient_for(protocol), settings=PlanSettings(passive_stance_ankle=True)
    )


@pytest.fixture(scope="session")
def step_machine_passive_plan() -> Plan:
    protocol = load_exercise("step_machine")
    return plan_protocol(
        protocol, patient_for(protocol), settings=PlanSettings(passive_stance_ankle=True)
    )
