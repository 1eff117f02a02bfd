"""Stability of the switching between double and single stance ([0067]): a dwell-time bound.

The argument (Geromel and Colaneri's dwell time, with one quadratic Lyapunov function per mode
and the jump maps between the modes' state spaces) on the linearization at a switch posture:

- **single stance** (S): x = (q - q_ref, v - v_ref) in R^2n, x' = (A - B K) x, the scheduled
  LQR closed loop; V_S = x^T P_S x with (A - B K)^T P_S + P_S (A - B K) = -I;
- **double stance** (D): the inverse-dynamics error on the contact manifold, tangent
  coordinates z (basis N = null(J_foot), e = N z): z'' = -w^2 z - 2 w z'; V_D = z^T P_D z
  from the same Lyapunov equation;
- **jumps**: D -> S (lift-off) x = E z, E = diag(N, N); S -> D (touchdown) z = F x, the
  position error projected on the manifold (N^+) and the velocity through the plastic impact
  v+ = (I - M^-1 J^T (J M^-1 J^T)^-1 J) v, then N^+.

With decay rates lambda_i = min eig(I, P_i) (V_i' <= -lambda_i V_i) and the jump gains
mu_SD = max eig(F^T P_D F, P_S), mu_DS = max eig(E^T P_S E, P_D), V never grows over a
D -> S -> D cycle when every stay lasts at least

    tau_d = ln(mu_SD mu_DS) / (lambda_S + lambda_D)    (0 if the product is <= 1),

a sufficient condition. The motor lag (10 ms, a decade above the loops) is left out. Within
single stance the LQR gains are themselves switched every ``SCHEDULE_SPACING_S``: the same
test with identity jumps gives the per-design condition ln mu_i <= lambda_i * spacing.
``cycle_growth`` is the exact growth of V over one cycle with stays tau: what the bound is
sufficient for, and what a test can try to break by switching faster.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg

from exotraj.control.frontal.controller import (
    DOUBLE_STANCE_BANDWIDTH_RAD_S,
    SCHEDULE_SPACING_S,
    SingleStanceDesign,
)
from exotraj.model.frontal.dynamics import FrontalDynamics

__all__ = [
    "LYAPUNOV_SHIFTS",
    "DwellTime",
    "SwitchedModes",
    "cycle_growth",
    "dwell_time",
    "switched_modes",
]


#: The Lyapunov functions tried per mode: P of the closed loop shifted by these fractions of
#: its stability margin (0: the plain A^T P + P A = -I, conservative; near 1: fast decay but
#: an ill-conditioned P, large jump gains); the shortest bound over the grid is kept.
LYAPUNOV_SHIFTS = (0.0, 0.2, 0.4, 0.6, 0.8, 0.9, 0.95)


@dataclass(frozen=True, slots=True)
class SwitchedModes:
    """The linear switched model at one switch posture (module docstring): a_single (2n, 2n),
    a_double (2m, 2m) [1/s]; lift_off E (2n, 2m), touchdown F (2m, 2n) [-]."""

    a_single: np.ndarray
    a_double: np.ndarray
    lift_off: np.ndarray
    touchdown: np.ndarray


@dataclass(frozen=True, slots=True)
class DwellTime:
    """The dwell-time bound. dwell_s [s]; decay_single / decay_double [1/s] (lambda);
    jump_touchdown / jump_lift_off [-] (mu_SD, mu_DS); schedule_ok: the in-stance gain
    schedule satisfies ln mu_i <= lambda_i * spacing; schedule_worst: max over the schedule of
    ln mu_i / (lambda_i * spacing) [-] (<= 1 is fine)."""

    dwell_s: float
    decay_single: float
    decay_double: float
    jump_touchdown: float
    jump_lift_off: float
    schedule_ok: bool
    schedule_worst: float


def switched_modes(dyn: FrontalDynamics, design: SingleStanceDesign) -> SwitchedModes:
    """The modes and jumps at ``design.posture_rad`` (free binding: the full joint space)."""
    q0 = design.posture_rad
    n = dyn.model.nv
    a_s = design.a - design.b @ (design.gain @ scipy.linalg.block_diag(design.basis, design.basis))
    jac = dyn.foot_jacobian(q0)
    basis = scipy.linalg.null_space(jac)
    m = basis.shape[1]
    w = DOUBLE_STANCE_BANDWIDTH_RAD_S
    a_d = np.block([[np.zeros((m, m)), np.eye(m)], [-(w**2) * np.eye(m), -2.0 * w * np.eye(m)]])
    mass = pin.crba(dyn.model, dyn.data, q0)
    mass = np.triu(mass) + np.triu(mass, 1).T
    minv_jt = np.linalg.solve(mass, jac.T)
    impact = np.eye(n) - minv_jt @ np.linalg.solve(jac @ minv_jt, jac)
    pinv = np.linalg.pinv(basis)
    # In the design's reduced coordinates (the identity for the free binding).
    red = design.basis
    lift = scipy.linalg.block_diag(np.linalg.pinv(red) @ basis, np.linalg.pinv(red) @ basis)
    touch = scipy.linalg.block_diag(pinv @ red, pinv @ impact @ red)
    return SwitchedModes(a_s, a_d, lift, touch)


def _lyapunov(a: np.ndarray, fraction: float = 0.0) -> tuple[np.ndarray, float]:
    """P of (A + s I)^T P + P (A + s I) = -I, s = ``fraction`` of the stability margin
    (-max Re eig A): V' <= -(2 s + 1 / max eig P) V. Returns (P, that decay rate [1/s])."""
    shift = fraction * float(-np.linalg.eigvals(a).real.max())
    shifted = a + shift * np.eye(a.shape[0])
    p = scipy.linalg.solve_continuous_lyapunov(shifted.T, -np.eye(a.shape[0]))
    p = 0.5 * (p + p.T)
    return p, float(2.0 * shift + 1.0 / scipy.linalg.eigh(p, eigvals_only=True).max())


def _gain(p_to: np.ndarray, jump: np.ndarray, p_from: np.ndarray) -> float:
    return float(scipy.linalg.eigh(jump.T @ p_to @ jump, p_from, eigvals_only=True).max())


def _bound(
    modes: list[SwitchedModes], f_single: float, f_double: float
) -> tuple[float, float, float, float, float]:
    rates_s, rates_d, mu_sd, mu_ds = [], [], [], []
    for m in modes:
        p_s, lam_s = _lyapunov(m.a_single, f_single)
        p_d, lam_d = _lyapunov(m.a_double, f_double)
        rates_s.append(lam_s)
        rates_d.append(lam_d)
        mu_sd.append(_gain(p_d, m.touchdown, p_s))
        mu_ds.append(_gain(p_s, m.lift_off, p_d))
    lam_s, lam_d, product = min(rates_s), min(rates_d), max(mu_sd) * max(mu_ds)
    dwell = math.log(product) / (lam_s + lam_d) if product > 1.0 else 0.0
    return dwell, lam_s, lam_d, max(mu_sd), max(mu_ds)


def dwell_time(
    dyn: FrontalDynamics,
    designs: list[tuple[float, SingleStanceDesign]],
    spacing_s: float = SCHEDULE_SPACING_S,
) -> DwellTime:
    """The bound over the schedule: the switch postures are the schedule's first and last
    designs (lift-off and touchdown), the worst of the two; the Lyapunov functions are the
    shifted ones of ``LYAPUNOV_SHIFTS`` (each mode's own) that give the shortest bound."""
    modes = [switched_modes(dyn, designs[0][1]), switched_modes(dyn, designs[-1][1])]
    best = min(
        (_bound(modes, fs, fd) + (fs,) for fs in LYAPUNOV_SHIFTS for fd in LYAPUNOV_SHIFTS),
        key=lambda r: r[0],
    )
    dwell, lam_s, lam_d, mu_sd, mu_ds, f_single = best
    worst = 0.0
    previous = None
    for _, design in designs:
        p, lam = _lyapunov(switched_modes(dyn, design).a_single, f_single)
        if previous is not None:
            mu = _gain(p, np.eye(p.shape[0]), previous)
            worst = max(worst, math.log(max(mu, 1.0)) / (lam * spacing_s))
        previous = p
    return DwellTime(dwell, lam_s, lam_d, mu_sd, mu_ds, worst <= 1.0, worst)


def cycle_growth(modes: SwitchedModes, stay_s: float, cycles: int = 1) -> float:
    """The largest growth of V_D over ``cycles`` D -> S -> D cycles with every stay
    ``stay_s`` [s] (the V_D-induced norm of the cycle map; < 1: V decreases) [-]."""
    p_d, _ = _lyapunov(modes.a_double)
    cycle = (
        modes.touchdown
        @ scipy.linalg.expm(modes.a_single * stay_s)
        @ modes.lift_off
        @ scipy.linalg.expm(modes.a_double * stay_s)
    )
    total = np.linalg.matrix_power(cycle, cycles)
    return float(math.sqrt(_gain(p_d, total, p_d)))
