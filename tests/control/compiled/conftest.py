"""The recorded input log of the compiled step's tests: the Python closed loop of the shipped
sit_to_stand exercise (its plan, the default law, seed 0), recorded once per code version
through ``tests/cache.py`` (about 10 s)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from exotraj.control.compiled.log import StepLog
from exotraj.control.compiled.spec import StepSpec
from tests import cache


@dataclass(frozen=True)
class Recorded:
    """A recorded log with the spec of the laws that ran and the COG the loop reset to [m]."""

    log: StepLog
    spec: StepSpec
    com_x_m: float
    inhibitor_samples: int
    seated_samples: int


def record(exercise: str) -> tuple[StepLog, int]:
    """(the log, the samples with the inhibitor on) of ``exercise``'s Python closed loop."""
    from exotraj.simulation.sagittal.scenarios import problem_from_plan
    from exotraj.simulation.sagittal.step_log import record_step_log

    log, result = record_step_log(problem_from_plan(cache.plan(exercise)))
    return log, int(np.sum(result.inhibitor_on))


def recorded(exercise: str) -> Recorded:
    from exotraj.simulation.sagittal.scenarios import problem_from_plan
    from exotraj.simulation.sagittal.simulator import SimulationSettings
    from exotraj.simulation.sagittal.step_log import step_spec

    log, inhibited = cache.run(record, exercise)
    problem = problem_from_plan(cache.plan(exercise))
    spec = step_spec(problem, SimulationSettings())
    com_x = float(problem.robot.com(np.array(problem.reference.angle_rad[0]))[0])
    n = problem.robot.nq
    return Recorded(log, spec, com_x, inhibited, int(np.sum(log.m[:, 3 * n + 1])))


@pytest.fixture(scope="session")
def sit_to_stand() -> Recorded:
    return recorded("sit_to_stand")


@pytest.fixture(scope="session")
def record_exercise():
    """``recorded``: the log of any shipped sagittal exercise."""
    return recorded
