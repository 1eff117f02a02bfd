"""The passive stance ankle (the default, issue 6) against the pushes: the bell balanced by a
lean (Fig. 14-16), the leaning LQR weights where the hips carry a large static load
(``frontal_design.lean_fraction``), and the 1.95 m / 110 kg step_machine foot_move_push that
the posture-holding weights took to the stance hip's 200 N m limit."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from exotraj.control.frontal.lqr import PASSIVE_LEAN_LOAD_RANGE, lean_fraction
from exotraj.model import Exoskeleton, Patient
from exotraj.model.frontal.dynamics import build_frontal_dynamics
from exotraj.simulation.frontal.scenarios import (
    BELL_FOOT_MOVE_S,
    BELL_PEAK_NM,
    FOOT_MOVE_Y_M,
    simulate_plan,
)
from exotraj.simulation.frontal.simulator import TOUCHDOWN_PRESS_M
from tests import cache

#: The foot reaches its moved position within this before the bell [m] (the passive loop's
#: lift error, ``test_frontal_passive``: measured 2-4 mm).
PASSIVE_LIFT_ERROR_M = 5e-3
#: After the bell the COG is back within this of its pre-bell value [m] in under
#: ``BELL_RECOVERY_S`` [s] (default patient, no noise: measured a 10.0 mm peak deviation,
#: back within 3 mm 0.58 s after the bell's peak; the foot released from 7.6 s).
BELL_RECOVERY_BAND_M = 3e-3
BELL_RECOVERY_S = 1.0
#: The 1.95 m / 110 kg stance hip's peak must stay below this fraction of its motor limit
#: [-] (measured 188.5 N m of 200 N m with EMG noise seed 0: 0.94).
HIP_RESERVE = 0.97


def _posture(plan) -> np.ndarray:
    """The hold posture (6 s: both exercises hold the foot up)."""
    return plan.angle_rad[int(6.0 * plan.protocol.rate_hz)]


@pytest.mark.acceptance
def test_passive_foot_move_push_leans_against_the_bell(weight_shift_plan) -> None:
    """Fig. 14-16 on the passive ankle (the default), no noise: the foot reaches the 4 cm
    outward move before the bell; the 10 N m bell at 7 s is balanced by a lean, the COG
    moving about the lean that balances it by gravity, BELL_PEAK_NM / (m g) (on a passive
    ankle there is no other static balance), back within 3 mm of its pre-bell value in under
    1 s; the foot stays off the floor; the hips within their motor limits."""
    r = cache.run(simulate_plan, weight_shift_plan, "foot_move_push")
    assert r.equilibrium_kept
    assert r.switch_kinds == ("double->single", "single->double")
    t = r.time_s
    i = int(np.searchsorted(t, BELL_FOOT_MOVE_S - 0.5))
    planned = weight_shift_plan.foot_m[int(np.searchsorted(weight_shift_plan.time_s, t[i]))]
    assert r.foot_m[i, 1] == pytest.approx(planned[1] + FOOT_MOVE_Y_M, abs=PASSIVE_LIFT_ERROR_M)
    assert r.foot_m[i, 2] == pytest.approx(planned[2], abs=PASSIVE_LIFT_ERROR_M)
    dyn = build_frontal_dynamics(weight_shift_plan.patient)
    lean = BELL_PEAK_NM / (float(pin.computeTotalMass(dyn.model)) * 9.81)
    dev = np.abs(r.com_m[:, 1] - r.com_m[i, 1])
    bell = (t > BELL_FOOT_MOVE_S - 0.5) & (t < BELL_FOOT_MOVE_S + 0.55)
    assert 0.5 * lean < dev[bell].max() < 1.5 * lean, (dev[bell].max(), lean)
    after = (t >= BELL_FOOT_MOVE_S) & (t < BELL_FOOT_MOVE_S + 1.0)
    late = np.flatnonzero(after & (dev > BELL_RECOVERY_BAND_M))
    assert late.size == 0 or t[late[-1]] - BELL_FOOT_MOVE_S < BELL_RECOVERY_S
    # Off the floor: at most a graze within the sole's compliance, which a slow foot
    # presses TOUCHDOWN_PRESS_M into before it is a touchdown (0.08 mm; 0.5 mm before the
    # unilateral floor).
    assert r.foot_m[r.single_stance, 2].min() > -TOUCHDOWN_PRESS_M
    assert np.all(np.abs(r.motor_torque_nm[:, 1:3]) < dyn.tau_max[1:3])


@pytest.fixture(scope="module")
def large_step_machine_plan():
    """step_machine for 1.95 m / 110 kg (default plan: passive ankle)."""
    return cache.plan("step_machine", Patient(1.95, 110.0))


@pytest.mark.acceptance
def test_the_loop_leans_where_the_hips_carry_a_large_static_load(
    weight_shift_plan, large_step_machine_plan
) -> None:
    """``lean_fraction``: 0 with the ankle actuated and where the hips' static load
    |g_i| / tau_max,i is below PASSIVE_LEAN_LOAD_RANGE (the default patient's weight_shift
    hold: ~0.5); near 1 for the 1.95 m / 110 kg step_machine hold (156 N m of 200: 0.78);
    1 on the vertical guide whatever the load."""
    lo, hi = PASSIVE_LEAN_LOAD_RANGE
    hips = np.array([1, 2, 3, 4])
    for plan, lean in ((weight_shift_plan, 0.0), (large_step_machine_plan, None)):
        q0 = _posture(plan)
        dyn = build_frontal_dynamics(plan.patient)
        load = np.max(np.abs(pin.computeGeneralizedGravity(dyn.model, dyn.data, q0)[1:3]))
        load /= dyn.tau_max[1]
        x = min(max((load - lo) / (hi - lo), 0.0), 1.0)
        assert lean_fraction(dyn, q0, hips) == pytest.approx(x * x * (3 - 2 * x))
        assert lean_fraction(dyn, q0, np.arange(5)) == 0.0
        if lean is not None:
            assert load < lo and lean_fraction(dyn, q0, hips) == lean
        else:
            assert load > lo and lean_fraction(dyn, q0, hips) > 0.5
        guided = build_frontal_dynamics(plan.patient, binding="vertical")
        assert lean_fraction(guided, q0, hips) == 1.0


@pytest.mark.acceptance
def test_large_patient_foot_move_push_stays_within_the_hip_limit(large_step_machine_plan) -> None:
    """1.95 m / 110 kg, step_machine foot_move_push with EMG noise seed 0 (as ``exotraj
    check``): the foot moved 4 cm outward at the 0.1 m lift raises the stance hip's static
    torque to 172 N m; with the leaning LQR weights (``PASSIVE_LQR_*``) the stance hip peaks
    at LARGE_HIP_PEAK_NM, below its 200 N m limit (the posture-holding weights reached it),
    the equilibrium kept."""
    plan = large_step_machine_plan
    r = cache.run(simulate_plan, plan, "foot_move_push", seed=0)
    dyn = build_frontal_dynamics(plan.patient)
    assert r.equilibrium_kept
    peak = np.abs(r.motor_torque_nm[:, 1]).max()
    assert peak < HIP_RESERVE * dyn.tau_max[1], peak
    s = r.single_stance
    for y in (r.com_m[s, 1], r.capture_point_y_m[s], r.stance_zmp_m[s, 1]):
        assert np.abs(y - r.stance_ankle_y_m).max() < Exoskeleton().footplate.frontal_half_width_m


@pytest.mark.acceptance
def test_large_patient_foot_move_push_without_noise(large_step_machine_plan) -> None:
    """1.95 m / 110 kg step_machine foot_move_push WITHOUT noise keeps its equilibrium. (It
    was lost while the plan's double stance leaned on the stance ankle, -48 N m at the
    touchdown: the state the plan reached there was no single-stance equilibrium. With the
    load split priced by both feet's ankle roll torques, ``reference.foot_contact``, the
    feet share the weight under their ankles and the touchdown lands on an equilibrium.)"""
    r = cache.run(simulate_plan, large_step_machine_plan, "foot_move_push", seed=None)
    assert r.equilibrium_kept, r.lost_at_s


@pytest.mark.xfail(strict=True, reason="issue 12, open: on the unilateral floor the foot of "
                   "1.95 m / 110 kg foot_move_push comes back down 0.36 s after its lift-off "
                   "(the passive loop's foot 3.3 mm under its reference) and presses the floor "
                   "0.08 mm: a touchdown at 2.338 s and a second lift-off (before: a graze "
                   "within the 0.5 mm compliance)")
@pytest.mark.acceptance
def test_large_patient_foot_move_push_lifts_off_once(large_step_machine_plan) -> None:
    """The same run: one lift-off and one touchdown."""
    r = cache.run(simulate_plan, large_step_machine_plan, "foot_move_push", seed=0)
    assert r.switch_kinds == ("double->single", "single->double")
