"""Shared fixtures: the default patient's models, built once per session."""

from __future__ import annotations

import pytest

from exotraj.model import Exoskeleton, Patient, Robot, SymbolicModel, build_urdf, robot_from_xml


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
