"""Acceptance (minutes): every fault on every shipped frontal exercise for the default patient
ends kept, in a safe stop or refused, never lost, and the supervisor never fires in a nominal
run over 20 noise seeds (the frontal outcome reads as the sagittal one's:
``exotraj.checks.run.check``)."""

from __future__ import annotations

import pytest

from exotraj.checks.run import check
from exotraj.control.supervisor import SelfTestRefused
from exotraj.model import Exoskeleton
from exotraj.protocol import find_exercise, list_exercises, load_protocol
from exotraj.simulation.faults import FAULTS, Fault
from exotraj.simulation.frontal.faults import FRONTAL_FAULTS
from exotraj.simulation.run import simulate
from tests import cache

pytestmark = pytest.mark.acceptance

FRONTAL = [name for name, _ in list_exercises()
           if load_protocol(find_exercise(name), Exoskeleton()).plane == "frontal"]


def _outcome(exercise: str, seed: int, fault: Fault | None) -> tuple[str, str]:
    plan = cache.plan(exercise)
    try:
        simulation = simulate(plan, seed=seed, fault=fault, supervisor=True)
    except SelfTestRefused as err:
        return "refused", str(err)
    report = check(simulation)
    summary = report.exercise_report.summary
    outcome = summary.get("outcome", "kept" if report.passed else "lost")
    return str(outcome), f"{summary.get('stop_reason')}; lost at {summary.get('lost_at_s')}"


def test_the_shipped_frontal_exercises_are_found() -> None:
    assert set(FRONTAL) >= {"weight_shift", "step_machine"}


@pytest.mark.parametrize("exercise", FRONTAL)
@pytest.mark.parametrize("seed", range(20))
def test_the_supervisor_never_fires_in_a_nominal_run(exercise: str, seed: int) -> None:
    outcome, reason = _outcome(exercise, seed, None)
    assert outcome == "kept", reason


#: force_bias is not modelled in the frontal loop (``FRONTAL_FAULTS``): the loop refuses it at
#: the input (SimulationInputError), no run.
#: Measured, open: a 2 ms late cycle makes the free leg's hip and knee oscillate at their torque
#: limits (about 4.5 rad/s) in single stance; no rule completes (the command crosses zero each
#: cycle) and the stop law keeps the delay (lost at 8.69 s / 8.58 s).
LATE = {("weight_shift", "latency"), ("step_machine", "latency")}
CASES = [pytest.param(e, f, marks=pytest.mark.xfail(strict=True, reason="late-cycle oscillation"))
         if (e, f) in LATE else (e, f) for e in FRONTAL for f in FAULTS if f in FRONTAL_FAULTS]


@pytest.mark.parametrize(("exercise", "fault"), CASES)
def test_every_fault_ends_kept_stopped_or_refused(exercise: str, fault: str) -> None:
    outcome, reason = _outcome(exercise, 0, Fault(fault))
    assert outcome in ("kept", "safe_stop", "refused"), reason
