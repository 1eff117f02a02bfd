"""Verification of a controller on an extended system, always run after a synthesis.

- the true H-infinity norm of the closed loop w -> z: python-control's ``linfnorm`` (slycot
  ab13dd), cross-checked with a dense log-spaced frequency sweep;
- the closed-loop poles, and stability over the inertia spread (mass matrix x 0.7..1.3);
- the controller discretised at 1 kHz (Tustin) in the loop of the plant discretised by a
  zero-order hold, its stability and its norm (to compare with the continuous one).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import TypeAlias, TypeVar

import control
import numpy as np
from scipy import signal

from exotraj.arrays import read_only
from exotraj.design.extended_system import ExtendedSystem, build_extended_system
from exotraj.design.requirements import DesignRequirements
from exotraj.errors import DesignError
from exotraj.model.linear_plant import JointSpacePlant

__all__ = [
    "DISCRETE_RTOL",
    "DesignResult",
    "INERTIA_SCALES",
    "POLE_LIMIT_RAD_S",
    "SAMPLE_TIME_S",
    "StateSpace",
    "check_design",
    "close_loop",
    "frequency_response",
    "result_summary",
    "sweep_norm",
    "verify_design",
]

#: Every controller pole must be slower than this [rad/s]: a tenth of the 1 kHz sampling rate.
POLE_LIMIT_RAD_S = 2 * np.pi * 100
#: The 1 kHz discrete closed-loop norm must be within this of the continuous one (issue 4).
DISCRETE_RTOL = 0.05

#: The control unit's period [s] (1 kHz).
SAMPLE_TIME_S = 1e-3
#: Mass-matrix scalings of the inertia spread ([0055]: +-30 %).
INERTIA_SCALES = (0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3)
#: Relative accuracy asked of slycot's ab13dd norm routine.
NORM_RTOL = 1e-6
#: Dense sweep: points per decade, from 1e-3 rad/s to 10 x the fastest closed-loop pole.
SWEEP_POINTS_PER_DECADE = 200

#: (A, B, C, D) of a state-space system.
StateSpace: TypeAlias = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
_Plant = TypeVar("_Plant", bound=JointSpacePlant)


def close_loop(system: ExtendedSystem, a_k: np.ndarray, b_k: np.ndarray, c_k: np.ndarray,
               d_k: np.ndarray, p: tuple[np.ndarray, ...] | None = None
               ) -> StateSpace:
    """(A, B, C, D) of w -> z with u = K y (D22 = 0); ``p`` overrides the partition."""
    a, b1, b2, c1, c2, d11, d12, d21, _ = p if p is not None else system.partition()
    acl = np.block([[a + b2 @ d_k @ c2, b2 @ c_k], [b_k @ c2, a_k]])
    bcl = np.vstack([b1 + b2 @ d_k @ d21, b_k @ d21])
    ccl = np.hstack([c1 + d12 @ d_k @ c2, d12 @ c_k])
    return acl, bcl, ccl, d11 + d12 @ d_k @ d21


def frequency_response(a, b, c, d, omega_rad_s: np.ndarray, dt: float | None = None
                       ) -> np.ndarray:
    """G at each omega, shape (n_omega, n_out, n_in); discrete (z = e^{j omega dt}) if dt."""
    s = 1j * np.asarray(omega_rad_s)
    z = np.exp(s * dt) if dt else s
    eye = np.eye(a.shape[0])
    return np.array([c @ np.linalg.solve(zk * eye - a, b) + d for zk in z])


def sweep_norm(a, b, c, d, dt: float | None = None, omega_max: float | None = None
               ) -> tuple[float, float]:
    """(peak sigma_max, its frequency [rad/s]) over a dense log-spaced sweep."""
    fastest = np.abs(np.linalg.eigvals(a)).max() if a.size else 1.0
    top = omega_max or (np.pi / dt if dt else 10 * max(fastest, 10.0))
    omega = np.logspace(-3, np.log10(top), int(SWEEP_POINTS_PER_DECADE * (np.log10(top) + 3)))
    if dt:
        omega = omega[omega <= np.pi / dt]
    sig = np.linalg.norm(frequency_response(a, b, c, d, omega, dt), ord=2, axis=(1, 2))
    k = int(np.argmax(sig))
    return float(sig[k]), float(omega[k])


def _hinf_norm(a, b, c, d, dt: float | None = None) -> float:
    sys = control.ss(a, b, c, d, dt if dt else 0)
    value, _ = control.linfnorm(sys, tol=NORM_RTOL)
    return float(value)


def _scaled_plant(plant: _Plant, scale: float) -> _Plant:
    # dataclasses.replace keeps the plant's type (e.g. the frontal plant's foot Jacobian).
    return dataclasses.replace(plant, mass_matrix=scale * plant.mass_matrix)


def _scaled_system(system: ExtendedSystem, scale: float) -> ExtendedSystem:
    """``system`` rebuilt with the mass matrix scaled by ``scale`` (any form)."""
    plant, req = _scaled_plant(system.plant, scale), system.requirements
    if system.form == "frontal":
        from exotraj.design.frontal.system import (
            FrontalPlant,
            FrontalRequirements,
            build_frontal_system,
        )

        if isinstance(plant, FrontalPlant) and isinstance(req, FrontalRequirements):
            return build_frontal_system(plant, req)
    elif isinstance(req, DesignRequirements):
        return build_extended_system(plant, req, system.form)
    raise DesignError(f"system.form = {system.form!r} does not match its plant "
                      f"({type(system.plant).__name__}) and requirements ({type(req).__name__})")


@dataclass(frozen=True, slots=True)
class DesignResult:
    """A verified controller u = K(s) y, y = [y_o [N m], theta - theta_ref [rad], theta' [rad/s]].

    A, B, C, D: continuous controller; A_d, B_d, C_d, D_d: its Tustin discretisation at
    sample_time_s [s]. gamma: the synthesis objective; hinf_norm / hinf_norm_sweep: the
    verified norm of the continuous closed loop (norm routine / dense sweep);
    hinf_norm_discrete: the same for the 1 kHz loop; reference_gamma: the full-order optimum
    on the same extended system; max_controller_pole_rad_s: the fastest controller pole
    [rad/s]; closed_loop_poles [rad/s]; spectral abscissas per inertia scale [rad/s].
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    A_d: np.ndarray
    B_d: np.ndarray
    C_d: np.ndarray
    D_d: np.ndarray
    sample_time_s: float
    gamma: float
    hinf_norm: float
    hinf_norm_sweep: float
    hinf_norm_discrete: float
    peak_frequency_rad_s: float
    reference_gamma: float
    closed_loop_poles: np.ndarray
    discrete_spectral_radius: float
    inertia_scales: tuple[float, ...]
    spectral_abscissa_over_spread: np.ndarray
    max_controller_pole_rad_s: float
    solve_time_s: float
    iterations: int
    notes: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        for name in ("A", "B", "C", "D", "A_d", "B_d", "C_d", "D_d",
                     "spectral_abscissa_over_spread"):
            object.__setattr__(self, name, read_only(getattr(self, name)))
        poles = np.array(self.closed_loop_poles, dtype=complex)
        poles.setflags(write=False)
        object.__setattr__(self, "closed_loop_poles", poles)

    @property
    def controller_order(self) -> int:
        return self.A.shape[0]

    @property
    def closed_loop_stable(self) -> bool:
        return bool(np.max(self.closed_loop_poles.real) < 0)

    @property
    def stable_over_inertia_spread(self) -> bool:
        return bool(np.all(self.spectral_abscissa_over_spread < 0))

    @property
    def discrete_stable(self) -> bool:
        return self.discrete_spectral_radius < 1.0


def verify_design(system: ExtendedSystem, controller: tuple[np.ndarray, ...], gamma: float,
                  reference_gamma: float = float("nan"), solve_time_s: float = 0.0,
                  iterations: int = 0, notes: tuple[str, ...] = ()) -> DesignResult:
    """Verify ``controller`` = (A_k, B_k, C_k, D_k) on ``system``; see the module docstring."""
    a_k, b_k, c_k, d_k = (np.atleast_2d(np.asarray(m, dtype=float)) for m in controller)
    if a_k.size == 0:
        a_k, b_k, c_k = np.zeros((0, 0)), np.zeros((0, system.n_y)), np.zeros((system.n_u, 0))
    if d_k.shape != (system.n_u, system.n_y):
        raise DesignError(f"controller D has shape {d_k.shape}, expected "
                          f"{(system.n_u, system.n_y)} (u from y)")
    cl = close_loop(system, a_k, b_k, c_k, d_k)
    poles = np.linalg.eigvals(cl[0])
    stable = bool(poles.real.max() < 0)
    norm = _hinf_norm(*cl) if stable else float("inf")
    sweep, peak_w = sweep_norm(*cl) if stable else (float("inf"), float("nan"))

    abscissa = []
    for scale in INERTIA_SCALES:
        spread = _scaled_system(system, scale)
        abscissa.append(np.linalg.eigvals(close_loop(spread, a_k, b_k, c_k, d_k)[0]).real.max())

    dt = SAMPLE_TIME_S
    n_k = a_k.shape[0]
    if n_k:
        a_kd, b_kd, c_kd, d_kd, _ = signal.cont2discrete((a_k, b_k, c_k, d_k), dt, "bilinear")
    else:
        a_kd, b_kd, c_kd, d_kd = a_k, b_k, c_k, d_k
    a_d, b_d, c_d, d_d, _ = signal.cont2discrete((system.A, system.B, system.C, system.D), dt,
                                                 "zoh")
    nw, nz = system.n_w, system.n_z
    p_d = (a_d, b_d[:, :nw], b_d[:, nw:], c_d[:nz], c_d[nz:], d_d[:nz, :nw], d_d[:nz, nw:],
           d_d[nz:, :nw], d_d[nz:, nw:])
    if np.any(np.abs(p_d[8]) > 0):
        raise DesignError("the discretised plant has a D22 term; the loop formula needs D22 = 0")
    cl_d = close_loop(system, a_kd, b_kd, c_kd, d_kd, p_d)
    radius = float(np.abs(np.linalg.eigvals(cl_d[0])).max())
    norm_d = _hinf_norm(*cl_d, dt=dt) if radius < 1 else float("inf")
    return DesignResult(
        A=a_k, B=b_k, C=c_k, D=d_k, A_d=a_kd, B_d=b_kd, C_d=c_kd, D_d=d_kd, sample_time_s=dt,
        gamma=float(gamma), hinf_norm=norm, hinf_norm_sweep=sweep, hinf_norm_discrete=norm_d,
        peak_frequency_rad_s=peak_w, reference_gamma=float(reference_gamma),
        closed_loop_poles=poles, discrete_spectral_radius=radius, inertia_scales=INERTIA_SCALES,
        spectral_abscissa_over_spread=np.array(abscissa),
        max_controller_pole_rad_s=float(np.abs(np.linalg.eigvals(a_k)).max()) if n_k else 0.0,
        solve_time_s=float(solve_time_s), iterations=int(iterations), notes=tuple(notes))


def check_design(result: DesignResult, pole_limit_rad_s: float = POLE_LIMIT_RAD_S) -> list[str]:
    """One line per verification the design fails (empty: it passes)."""
    problems = []
    if not result.closed_loop_stable:
        problems.append("the nominal closed loop is unstable")
    if not result.stable_over_inertia_spread:
        problems.append(
            f"the closed loop is unstable for part of the inertia spread {result.inertia_scales}"
        )
    if not result.discrete_stable:
        problems.append(
            f"the 1 kHz loop is unstable (spectral radius {result.discrete_spectral_radius:.4f})"
        )
    elif abs(result.hinf_norm_discrete / result.hinf_norm - 1) > DISCRETE_RTOL:
        problems.append(
            f"the 1 kHz norm {result.hinf_norm_discrete:.4g} differs from the "
            f"continuous {result.hinf_norm:.4g} by more than {DISCRETE_RTOL:.0%}"
        )
    if result.max_controller_pole_rad_s > pole_limit_rad_s:
        problems.append(
            f"a controller pole at {result.max_controller_pole_rad_s:.1f} rad/s "
            f"exceeds the limit {pole_limit_rad_s:.1f} rad/s"
        )
    return problems


def result_summary(result: DesignResult) -> dict:
    """The ``--json`` / controller.json keys of a verified ``DesignResult`` (both planes)."""
    return {
        "gamma": result.gamma,
        "hinf_norm": result.hinf_norm,
        "hinf_norm_sweep": result.hinf_norm_sweep,
        "hinf_norm_discrete": result.hinf_norm_discrete,
        "reference_gamma": result.reference_gamma,
        "controller_order": result.controller_order,
        "max_controller_pole_rad_s": result.max_controller_pole_rad_s,
        "closed_loop_stable": result.closed_loop_stable,
        "stable_over_inertia_spread": result.stable_over_inertia_spread,
        "discrete_stable": result.discrete_stable,
    }
