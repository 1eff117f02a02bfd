"""The single-stance designs tolerate a late command (issue 14, the ``latency`` fault): every
design of the default patient's shipped frontal plans (the hips and free leg, and all joints,
the inhibited designs the safe stop runs) keeps its sampled loop with the motor lag stable
with the command up to ``LATENCY_MARGIN_CYCLES`` cycles late, from the eigenvalues; checked
against a time simulation of the same linear loop (RK4 on the continuous plant, the command
held over each cycle, a queue of the commands on their way), which also shows that the LQR
scales before the change did not hold 2 cycles (the test can fail)."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest

from exotraj.control.frontal import lqr
from exotraj.control.frontal.delay_margin import (
    LATENCY_MARGIN_CYCLES,
    delay_margin_cycles,
    spectral_radius,
)
from exotraj.control.frontal.reference import FrontalReference
from exotraj.model import Exoskeleton
from exotraj.model.frontal.dynamics import STEP_S, build_frontal_dynamics

#: The ``latency`` fault's delay [cycles] (its default size, 2 ms, at the 1 ms cycle).
FAULT_CYCLES = 2
#: Simulated span [s] and RK4 substeps per cycle (the fastest pole, -204 rad/s, times the
#: 0.1 ms substep: 0.02, RK4's error ~1e-9 relative per substep).
SPAN_S, SUBSTEPS = 1.0, 10
#: Cycles per window of the envelope (the oscillating modes at 130-260 rad/s: 24-48 cycles).
WINDOW = 50
#: The simulated growth rate per cycle (from the state's envelope over the last half of the span)
#: against log(spectral radius) [1/cycle]: the slowest mode dominates after 0.5 s only to
#: within the ratio of the next one (e.g. 0.997 vs 0.985 a cycle: e^-6 after 500 cycles), and
#: a window's peak misses the envelope by up to the phase of the oscillation within a cycle
#: (256 rad/s: 0.26 rad a cycle, a few % of the amplitude over a 500-cycle fit: 1e-4 a
#: cycle): 2e-4 a cycle or 2 % of the rate, the larger.
GROWTH_AGREEMENT, GROWTH_REL = 2e-4, 0.02


def _schedules(plan, actuated):
    dyn = build_frontal_dynamics(plan.patient, Exoskeleton(), plan.protocol.stance or "right")
    return dyn, lqr.schedule_single_stance(dyn, FrontalReference(plan, unload_at_liftoff=True),
                                           actuated)


@pytest.mark.parametrize("plan_name", ["weight_shift_plan", "step_machine_plan"])
@pytest.mark.parametrize("all_joints", [False, True])
def test_every_design_holds_the_latency_margin(plan_name: str, all_joints: bool,
                                               request) -> None:
    plan = request.getfixturevalue(plan_name)
    nv = 5  # the frontal chain: stance ankle roll, hip rolls, free hip pitch, knee
    dyn, schedule = _schedules(plan, np.arange(nv) if all_joints else np.arange(1, nv))
    assert dyn.model.nv == nv
    margins = [delay_margin_cycles(d, dyn.motor_time_constant_s, LATENCY_MARGIN_CYCLES)
               for _, d in schedule]
    assert min(margins) >= LATENCY_MARGIN_CYCLES > FAULT_CYCLES


def _simulated_growth(design, motor_time_constant_s: float, delay: int) -> float:
    """log of the state's growth per cycle of the linear loop with ``delay`` cycles, simulated
    from a seeded random state (module docstring)."""
    a, b = design.a, design.b
    n, m = a.shape[0], b.shape[1]
    basis2 = np.kron(np.eye(2), design.basis)
    gain = design.gain @ basis2
    lag = motor_time_constant_s

    def rate(state: np.ndarray, u: np.ndarray) -> np.ndarray:
        x, tau = state[:n], state[n:]
        return np.concatenate([a @ x + b @ tau, (u - tau) / lag])

    state = np.concatenate([np.random.default_rng(3).normal(0.0, 1e-3, n), np.zeros(m)])
    sent: deque[np.ndarray] = deque([np.zeros(m)] * delay, maxlen=delay + 1)
    cycles = int(round(SPAN_S / STEP_S))
    norms = np.empty(cycles)
    h = STEP_S / SUBSTEPS
    for k in range(cycles):
        sent.append(-gain @ state[:n])
        u = sent[0]
        for _ in range(SUBSTEPS):
            k1 = rate(state, u)
            k2 = rate(state + 0.5 * h * k1, u)
            k3 = rate(state + 0.5 * h * k2, u)
            k4 = rate(state + h * k3, u)
            state = state + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0
        norms[k] = np.linalg.norm(state[:n])
    # The envelope: the largest norm of each window of WINDOW cycles (over a period of the
    # oscillating modes), its log fitted by a line over the span's second half.
    peaks = np.log(norms.reshape(-1, WINDOW).max(axis=1))
    half = peaks.size // 2
    return float(np.polyfit(np.arange(half, peaks.size) * WINDOW, peaks[half:], 1)[0])


def test_the_eigenvalues_agree_with_a_simulation_of_the_loop(weight_shift_plan,
                                                             monkeypatch) -> None:
    """The designed loop decays with the fault's 2 cycles as its spectral radius says; the
    design with the former scales (rate 0.3 rad/s, torque 40 N m) grows as its own says."""
    dyn, schedule = _schedules(weight_shift_plan, None)
    design = schedule[len(schedule) // 2][1]
    lag = dyn.motor_time_constant_s
    rho = spectral_radius(design, lag, FAULT_CYCLES)
    assert rho < 1.0
    growth = _simulated_growth(design, lag, FAULT_CYCLES)
    assert growth == pytest.approx(np.log(rho), rel=GROWTH_REL, abs=GROWTH_AGREEMENT)
    assert growth < 0.0
    monkeypatch.setattr(lqr, "LQR_RATE_SCALE_RAD_S", 0.3)
    monkeypatch.setattr(lqr, "LQR_TORQUE_SCALE_NM", 40.0)
    former = lqr.design_single_stance(dyn, design.posture_rad)
    rho_former = spectral_radius(former, lag, FAULT_CYCLES)
    assert rho_former > 1.0
    growth = _simulated_growth(former, lag, FAULT_CYCLES)
    assert growth == pytest.approx(np.log(rho_former), rel=GROWTH_REL,
                                   abs=GROWTH_AGREEMENT) and growth > 0.0
