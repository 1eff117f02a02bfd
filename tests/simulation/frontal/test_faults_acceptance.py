"""Acceptance (minutes): every fault on every shipped frontal exercise for the default patient
ends kept, in a safe stop or refused, never lost, and the supervisor never fires in a nominal
run over 20 noise seeds (the frontal outcome reads as the sagittal one's:
``exotraj.checks.run.check``); the patent's erroneous patient without the inhibitor is lost
without the supervisor and ends in a safe stop with it."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.checks.run import check_frontal
from exotraj.model import Exoskeleton
from exotraj.protocol import find_exercise, load_protocol
from exotraj.reference.plan import patient_for
from exotraj.simulation.faults import FAULTS, Fault
from exotraj.simulation.frontal.faults import FRONTAL_FAULTS
from tests.simulation.outcomes import STOP_SPEED_RAD_S, STOP_TIME_S, exercises_of, run_outcome

pytestmark = pytest.mark.acceptance

FRONTAL = exercises_of("frontal")


def test_the_shipped_frontal_exercises_are_found() -> None:
    assert set(FRONTAL) >= {"weight_shift", "step_machine"}


@pytest.mark.parametrize("exercise", FRONTAL)
@pytest.mark.parametrize("seed", range(20))
def test_the_supervisor_never_fires_in_a_nominal_run(exercise: str, seed: int) -> None:
    outcome, reason = run_outcome(exercise, seed, None)
    assert outcome == "kept", reason


#: force_bias is not modelled in the frontal loop (``FRONTAL_FAULTS``): the loop refuses it at
#: the input (SimulationInputError), no run. ``latency`` is kept: the single-stance designs
#: hold 3 cycles of delay (``exotraj.control.frontal.delay_margin``).
CASES = [(e, f) for e in FRONTAL for f in FAULTS if f in FRONTAL_FAULTS]


@pytest.mark.parametrize(("exercise", "fault"), CASES)
def test_every_fault_ends_kept_stopped_or_refused(exercise: str, fault: str) -> None:
    outcome, reason = run_outcome(exercise, 0, Fault(fault))
    assert outcome in ("kept", "safe_stop", "refused"), reason


@pytest.mark.parametrize("supervisor", [False, True])
@pytest.mark.parametrize("exercise", FRONTAL)
def test_the_erroneous_patient_without_the_inhibitor_ends_stopped_not_lost(
        exercise: str, supervisor: bool) -> None:
    """Issue 14: the patent's frontal run without its protection (the erroneous patient, no
    inhibitor) is lost without the supervisor and ends in a safe stop with it: every joint
    under 0.1 rad/s from 1 s after the stop to the end, the centre of pressure (the stance
    foot's in single stance, the whole in double) inside the support throughout, the COG and
    capture point too (the equilibrium check's margin > 0), the motors within their limits."""
    protocol = load_protocol(find_exercise(exercise), Exoskeleton())
    result, report = check_frontal(protocol, patient_for(protocol), "erroneous_patient",
                                   inhibitor=False, exoskeleton=Exoskeleton(), seed=0,
                                   supervisor=supervisor)
    if not supervisor:
        assert result.lost_at_s is not None and result.lost_at_s > 5.0
        return
    assert report.summary["outcome"] == "safe_stop", report.summary["stop_reason"]
    assert result.stop_reason.startswith("emg_lean")
    stop = result.stopped_at_s
    assert stop is not None and 5.0 < stop
    after = result.time_s >= stop + STOP_TIME_S
    assert after.any() and np.abs(result.velocity_rad_s[after]).max() < STOP_SPEED_RAD_S
    cop = np.where(result.single_stance, result.stance_zmp_m[:, 1], result.zmp_m[:, 1])
    lo, hi = result.support_y_m[:, 0], result.support_y_m[:, 1]
    assert np.all((lo < cop) & (cop < hi))
    checks = {c.name: c for c in report.checks}
    assert checks["frontal_equilibrium"].passed and checks["frontal_equilibrium"].value > 0.0
    assert checks["torque_limits"].passed
