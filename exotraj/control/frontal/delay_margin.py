"""The delay margin of a single-stance design (``lqr.SingleStanceDesign``): how many whole
control cycles the command may arrive late before the linear closed loop goes unstable.

The loop as it runs (``exotraj.simulation.frontal.simulator``): every ``STEP_S`` the law reads
the state x_k and computes u_k = -K x_k (K the design's total torque gain, in the reduced
coordinates of its linear model); the motors' first-order lag T tau' = u - tau takes the
command held over the cycle (zero-order hold). With a delay of d cycles the motors receive
u_{k-d} (the ``latency`` fault, ``exotraj.simulation.frontal.faults``). The linear plant
x' = A x + B tau with the motor lag, sampled exactly (the block exponential), and the d past
commands as states give a discrete loop whose spectral radius says whether it is stable
(< 1).

``LATENCY_MARGIN_CYCLES``: what the designs must tolerate, the ``latency`` fault's 2 cycles
and one more. The margin is set by the LQR's rate and torque scales (``lqr``): a design whose
free-leg poles lie far beyond the motors' 100 rad/s lag loses stability with one late cycle
(the numbers before and after the scales were set: CHANGELOG).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from exotraj.control.frontal.lqr import SingleStanceDesign
from exotraj.model.frontal.dynamics import STEP_S

__all__ = ["LATENCY_MARGIN_CYCLES", "delay_margin_cycles", "delayed_loop", "spectral_radius"]

#: The command may arrive this many cycles late and the single-stance loop stays stable.
LATENCY_MARGIN_CYCLES = 3


def delayed_loop(design: SingleStanceDesign, motor_time_constant_s: float, delay: int,
                 step_s: float = STEP_S) -> np.ndarray:
    """The discrete closed loop's transition matrix (module docstring) on the state
    (x_k, tau_k, u_{k-1}, ..., u_{k-delay}): x the reduced (position, rate) error, tau the
    motor torques, then the commands still on their way."""
    a, b = design.a, design.b
    n, m = a.shape[0], b.shape[1]
    gain = design.gain @ scipy.linalg.block_diag(design.basis, design.basis)
    lag = 1.0 / motor_time_constant_s
    cont = np.zeros((n + 2 * m, n + 2 * m))  # [x, tau, u]: x' = A x + B tau, tau' = (u-tau)/T
    cont[:n, :n], cont[:n, n:n + m] = a, b
    cont[n:n + m, n:n + m], cont[n:n + m, n + m:] = -lag * np.eye(m), lag * np.eye(m)
    sampled = scipy.linalg.expm(cont * step_s)
    phi, gamma = sampled[:n + m, :n + m], sampled[:n + m, n + m:]
    size = n + m + delay * m
    loop = np.zeros((size, size))
    loop[:n + m, :n + m] = phi
    if delay == 0:
        loop[:n + m, :n] -= gamma @ gain
        return loop
    loop[:n + m, size - m:] = gamma  # the motors receive u_{k-delay}
    loop[n + m:n + 2 * m, :n] = -gain  # u_k, computed now
    for i in range(1, delay):  # u_{k-i} moves down the line
        loop[n + m + i * m:n + m + (i + 1) * m, n + m + (i - 1) * m:n + m + i * m] = np.eye(m)
    return loop


def spectral_radius(design: SingleStanceDesign, motor_time_constant_s: float,
                    delay: int) -> float:
    """The largest |eigenvalue| of ``delayed_loop`` [-] (< 1: stable)."""
    return float(np.max(np.abs(np.linalg.eigvals(
        delayed_loop(design, motor_time_constant_s, delay)))))


def delay_margin_cycles(design: SingleStanceDesign, motor_time_constant_s: float,
                        up_to: int = 10) -> int:
    """The largest delay d <= ``up_to`` [cycles] such that the loop is stable for every delay
    0..d; -1 if not even without delay."""
    for delay in range(up_to + 1):
        if spectral_radius(design, motor_time_constant_s, delay) >= 1.0:
            return delay - 1
    return up_to
