"""Scenario runs shared by the simulation tests: each problem is built and simulated once (for
the suite and both workers: the on-disk cache of tests/cache.py)."""

from __future__ import annotations

import functools

import pytest

from exotraj.model import Patient
from exotraj.protocol import load_exercise
from exotraj.simulation import SimulationSettings, build_problem, simulate
from tests import cache


@functools.cache
def problem(scenario: str, references: str = "keyframe"):  # type: ignore[no-untyped-def]
    protocol = load_exercise("sit_stand_cycle")
    return cache.run(build_problem, protocol, Patient(), scenario, references)


@functools.cache
def run(scenario: str, posture_control: bool, inhibitor: bool = False,
        references: str = "keyframe"):  # type: ignore[no-untyped-def]
    settings = SimulationSettings(posture_control=posture_control, inhibitor=inhibitor)
    return cache.run(simulate, problem(scenario, references), settings)


@pytest.fixture(scope="session")
def scenario_run():  # type: ignore[no-untyped-def]
    return run
