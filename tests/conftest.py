"""Shared fixtures: the default patient's models, built once per session; the shipped frontal
exercises planned once per session (``*_plan``: the default plan, ``PlanSettings()``, passive
stance ankle in single stance, what ``exotraj plan|simulate|check`` use; ``*_actuated_plan``:
the plan of ``ankle="actuated"``). The plans come from the on-disk cache of tests/cache.py:
computed once for both workers and every later run of the same code."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from exotraj.model import Exoskeleton, Patient, Robot, SymbolicModel, build_urdf, robot_from_xml
from exotraj.reference.plan import Plan, PlanSettings
from tests import cache


@pytest.fixture(scope="session", autouse=True)
def _shared_stages() -> Iterator[None]:
    """The OpenSim motion fit of a motion is computed once for the suite (``SESSION_STAGES``)."""
    with cache.session_stages():
        yield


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


#: The slowest test files with a cold cache [s of one worker], measured with ``--durations``:
#: ``--dist loadfile`` hands out files in collection order, so these go first and the short
#: files fill the gaps at the end (longest first), instead of one long file at the end keeping
#: one worker busy while the other idles.
SLOW_FILES_S = {
    "tests/simulation/frontal/test_noise.py": 100.0,
    "tests/control/frontal/test_balance_switching.py": 120.0,
    "tests/simulation/frontal/test_passive.py": 100.0,
    "tests/cli/test_design.py": 90.0,
    "tests/control/frontal/test_designed.py": 90.0,
    "tests/design/sagittal/test_family.py": 80.0,
    "tests/cli/test_simulate_frontal.py": 65.0,
    "tests/control/sagittal/test_scheduled.py": 60.0,
    "tests/simulation/frontal/test_passive_push.py": 50.0,
    "tests/simulation/frontal/test_loop.py": 50.0,
    "tests/design/test_real_plant.py": 40.0,
    "tests/control/sagittal/test_designed.py": 35.0,
    "tests/export/test_plan_controller.py": 30.0,
    "tests/reference/test_plan.py": 30.0,
    "tests/checks/test_frontal.py": 20.0,
}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The slow files first (a stable sort: the order inside a file is kept, and every worker
    gets the same order, as pytest-xdist requires)."""
    root = Path(__file__).resolve().parents[1]

    def weight(item: pytest.Item) -> float:
        path = Path(str(item.path)).resolve()
        try:
            return -SLOW_FILES_S.get(path.relative_to(root).as_posix(), 0.0)
        except ValueError:
            return 0.0

    items.sort(key=weight)
