"""Test helpers shared by the fault tests of both planes: the shipped exercises of a plane,
a run's outcome under a fault, and issue 14's safe-stop targets."""

from __future__ import annotations

from exotraj.checks.run import check
from exotraj.control.supervisor import SelfTestRefused
from exotraj.model import Exoskeleton
from exotraj.protocol import find_exercise, list_exercises, load_protocol
from exotraj.simulation.faults import Fault
from exotraj.simulation.run import simulate
from tests import cache

#: The safe stop's targets (issue 14): every joint under this speed [rad/s] from this long
#: after the stop [s] to the end.
STOP_SPEED_RAD_S, STOP_TIME_S = 0.1, 1.0


def exercises_of(plane: str) -> list[str]:
    """The shipped exercises of ``plane`` ("sagittal" or "frontal")."""
    return [name for name, _ in list_exercises()
            if load_protocol(find_exercise(name), Exoskeleton()).plane == plane]


def run_outcome(exercise: str, seed: int, fault: Fault | None) -> tuple[str, str]:
    """The outcome (kept, safe_stop, lost or refused) of the shipped ``exercise``'s nominal
    run for the default patient with the supervisor on, and why (the stop's reason, the loss's
    time), for an assertion's message."""
    plan = cache.plan(exercise)
    try:
        simulation = simulate(plan, seed=seed, fault=fault, supervisor=True)
    except SelfTestRefused as err:
        return "refused", str(err)
    summary = check(simulation).exercise_report.summary
    reason = f"{summary.get('stop_reason')}; lost at {summary.get('lost_at_s')}"
    return str(summary["outcome"]), reason
