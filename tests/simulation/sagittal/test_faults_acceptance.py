"""Acceptance (minutes): the supervisor never fires in a nominal run over 20 noise seeds of
every shipped sagittal exercise, and every fault on every shipped sagittal exercise for the
default patient ends kept, in a safe stop or refused, never lost."""

from __future__ import annotations

import pytest

from exotraj.simulation.faults import FAULTS, Fault
from tests.simulation.outcomes import exercises_of, run_outcome

pytestmark = pytest.mark.acceptance

SAGITTAL = exercises_of("sagittal")


@pytest.mark.parametrize("exercise", SAGITTAL)
@pytest.mark.parametrize("seed", range(20))
def test_the_supervisor_never_fires_in_a_nominal_run(exercise: str, seed: int) -> None:
    outcome, reason = run_outcome(exercise, seed, None)
    assert outcome == "kept", reason


#: (The planned sit-stand cycle keeps only 3.6-4.6 mm of heel margin after its seat-off; 3x
#: the sensor noise made its true ZMP cross the heel edge with the filtered ZMP as planned:
#: the supervisor now reads the encoders' noise itself, ``sensor_noise``.)
CASES = [(e, f) for e in SAGITTAL for f in FAULTS]


@pytest.mark.parametrize(("exercise", "fault"), CASES)
def test_every_fault_ends_kept_stopped_or_refused(exercise: str, fault: str) -> None:
    outcome, reason = run_outcome(exercise, 0, Fault(fault))
    assert outcome in ("kept", "safe_stop", "refused"), reason
