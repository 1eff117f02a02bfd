"""The patient's erroneous ankle push ([0126]-[0128], Fig. 26-29) in the two standing
exercises, quiet_standing and limits_of_equilibrium (planned references, the default of
``exotraj check``): kept with the postural loop (Fig. 28-29), lost without it (Fig. 26-27).

The push (``exotraj.simulation.sagittal.scenarios``): a 35 N m bell on the patient's ankle over 0.6
s
with the soft ankle (150 N m/rad), 1.0 s into quiet standing and 0.3 s into the forward lean
(2.3 s), where the ZMP reference is still at the ankle, 5 cm from the heel edge. The ankle
turns 11.4 deg forward; the hip-strategy postural loop brings the COG back with the knee
(~16 deg) and the hip (~6 deg), and the ZMP swings forward while the push rises and backward
while it fades. That backward swing was the loss: the loop corrected the patient's own motion
only through its k_p term, and the inhibitor, tripped on the way back, pulled the returning
ankle faster (``exotraj.control.sagittal.posture`` 2., ``exotraj.simulation.sagittal.simulator``
``INHIBITED_VISCOSITY_FACTOR``). Measured for these runs (seed 0, cut 2 s after the push
starts; ``exotraj check`` runs them whole): see the constants.
"""

from __future__ import annotations

import dataclasses
import functools

import pytest

from exotraj.model import Patient
from exotraj.protocol import load_exercise
from exotraj.simulation import SimulationSettings, build_problem, simulate

#: The runs end this long after the push starts [s]: the ZMP has settled by then.
AFTER_PUSH_S = 2.0
#: Heel margin the postural loop keeps in each standing exercise [m]: measured 6.9 mm
#: (quiet_standing, ZMP min -43.1 mm) and 19.4 mm (limits_of_equilibrium, -30.6 mm) for these
#: runs, 5.7-7.5 and 18.4-19.0 mm over seeds 1 and 3; the bound is about half the smallest,
#: the rest for another seed's noise (before the fix both were lost behind the heel: ZMP
#: min -85 and -67 mm when the run is not stopped at the edge).
KEPT_MARGIN_M = {"quiet_standing": 3e-3, "limits_of_equilibrium": 9e-3}
STANDING = tuple(KEPT_MARGIN_M)
#: Without the postural loop the footplate tips behind the heel [s after the push starts]:
#: measured 66 ms (quiet_standing) and 68 ms (limits_of_equilibrium), as the push rises and
#: before its 0.3 s peak.
LOST_DIRECTION = "backward"
LOST_WITHIN_S = 0.3


@functools.cache
def _run(exercise: str, posture_control: bool):  # type: ignore[no-untyped-def]
    problem = build_problem(load_exercise(exercise), Patient(), "ankle_push")
    (push,) = problem.patient_pushes
    problem = dataclasses.replace(
        problem, reference=problem.reference.truncated(push.start_s + AFTER_PUSH_S)
    )
    return problem, simulate(problem, SimulationSettings(posture_control=posture_control))


@pytest.mark.parametrize("exercise", STANDING)
def test_standing_ankle_push_is_kept_with_the_postural_loop(exercise: str) -> None:
    """Fig. 28-29: the ZMP stays inside -0.05..0.25 m with the heel margin stated above, and
    the knee and hip make the correction (the ankle is left to the patient)."""
    problem, result = _run(exercise, True)
    assert result.equilibrium_kept, result.summary()
    assert result.zmp_margin_m > KEPT_MARGIN_M[exercise]
    assert result.zmp_min_m > problem.support_m[0] + KEPT_MARGIN_M[exercise]


@pytest.mark.parametrize("exercise", STANDING)
def test_standing_ankle_push_is_lost_without_the_postural_loop(exercise: str) -> None:
    """Fig. 26-27: the same push, the postural loop off (inhibitor on, as ``exotraj simulate
    --no-posture-control``), tips the footplate during or right after the push."""
    problem, result = _run(exercise, False)
    (push,) = problem.patient_pushes
    assert not result.equilibrium_kept
    assert result.lost_direction == LOST_DIRECTION
    assert push.start_s < result.lost_at_s < push.start_s + LOST_WITHIN_S
