"""The full-order H-infinity optimum on an extended system: the yardstick of the NLP design.

Two gamma tests, each driven by exotraj's own bisection (never the routines' own search, which
starts at 1e100 and can effectively hang):

- ``riccati``: the two-Riccati test of Glover and Doyle (Zhou, Doyle and Glover 1996, ch. 16-17)
  for D11 = 0, D22 = 0 with general D12, D21 (the extended systems of ``extended_system``
  are built that way): X and Y stabilizing and positive semi-definite, rho(X Y) < gamma^2. The
  Hamiltonians are solved by an ordered real Schur form. This is the reference.
- ``slycot``: python-control's backend ``slycot.sb10ad`` in its "sub-optimal controller only"
  mode (job=4). On these plants it refuses many admissible gammas ("controller not admissible",
  its RCOND test on a transformed D11) and the refusals are not monotone in gamma, so exotraj
  only reports it as a cross-check; appending zero disturbance columns, a known workaround,
  changes which gammas it refuses.

The controller is taken at ``GAMMA_BACKOFF`` x gamma_opt: at gamma_opt itself Z = (I -
gamma^-2 Y X)^-1 is singular and the controller's poles run off to infinity.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from exotraj.design.extended_system import ExtendedSystem
from exotraj.errors import DesignError

__all__ = [
    "GAMMA_BACKOFF",
    "FullOrderResult",
    "riccati_controller",
    "state_feedback_gain",
    "synthesize_full_order",
]

#: The controller is computed at this multiple of the bisected gamma_opt (see module doc).
GAMMA_BACKOFF = 1.02
#: Relative width at which the gamma bisection stops.
BISECTION_RTOL = 1e-3
#: Hamiltonian eigenvalues with |Re| < IMAG_AXIS_RTOL x (1 + |lambda|) count as imaginary (no
#: stabilizing solution). Relative to each eigenvalue, not to ||H||: the Hamiltonians of these
#: plants have ||H|| ~ 1e10 (precise encoders make C2^T R2^-1 C2 large) while the weights put
#: genuine eigenvalues at +-lambda = +-3 rad/s, which a test relative to ||H|| rejects.
IMAG_AXIS_RTOL = 1e-8
#: A Riccati solution is accepted if its residual is below this x the size of its terms.
RESIDUAL_RTOL = 1e-6
#: Eigenvalues of X, Y above -this x their norm count as positive semi-definite.
PSD_RTOL = 1e-8


@dataclass(frozen=True, slots=True)
class FullOrderResult:
    """The full-order central controller at ``gamma`` (>= gamma_opt) and the bisection data.

    A, B, C, D: the controller, from y to u; gamma_opt: the bisected optimum (upper end of the
    final bracket); gamma: where the controller was computed; slycot_gamma: the smallest gamma
    sb10ad accepted in the same bisection (nan if it never did); solve_time_s [s].
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    gamma_opt: float
    gamma: float
    slycot_gamma: float
    solve_time_s: float

    @property
    def order(self) -> int:
        return self.A.shape[0]


def _stabilizing_solution(h: np.ndarray) -> np.ndarray | None:
    """X with H [I; X] = [I; X] Lambda, Lambda stable, or None if there is none."""
    n = h.shape[0] // 2
    ev = linalg.eigvals(h)
    if np.min(np.abs(ev.real) / (1.0 + np.abs(ev))) < IMAG_AXIS_RTOL:
        return None
    t, u, sdim = linalg.schur(h, output="real", sort="lhp")
    if sdim != n:
        return None
    u11, u21 = u[:n, :n], u[n:, :n]
    if np.linalg.cond(u11) > 1e12:
        return None
    x = np.linalg.solve(u11.T, u21.T).T
    x = 0.5 * (x + x.T)
    a, r, q = h[:n, :n], h[:n, n:], -h[n:, :n]
    residual = a.T @ x + x @ a + x @ r @ x + q
    size = 2 * np.linalg.norm(a.T @ x) + np.linalg.norm(x @ r @ x) + np.linalg.norm(q) + 1e-300
    if np.linalg.norm(residual) > RESIDUAL_RTOL * size:
        return None
    return x


def _psd(x: np.ndarray) -> bool:
    ev = np.linalg.eigvalsh(x)
    return bool(ev.min() >= -PSD_RTOL * max(1.0, np.abs(ev).max()))


def _control_riccati(system: ExtendedSystem, gamma: float) -> np.ndarray | None:
    """X of the control Riccati equation at ``gamma`` (stabilizing, PSD), or None."""
    a, b1, b2, c1, _, d11, d12, _, d22 = system.partition()
    if np.any(d11) or np.any(d22):
        raise DesignError(
            "the Riccati test needs D11 = 0 and D22 = 0; build the extended "
            "system with exotraj.design.build_extended_system"
        )
    r1i = np.linalg.inv(d12.T @ d12)
    ax = a - b2 @ r1i @ d12.T @ c1
    qx = c1.T @ (np.eye(c1.shape[0]) - d12 @ r1i @ d12.T) @ c1
    x = _stabilizing_solution(
        np.block([[ax, gamma**-2 * b1 @ b1.T - b2 @ r1i @ b2.T], [-qx, -ax.T]])
    )
    return x if x is not None and _psd(x) else None


def state_feedback_gain(system: ExtendedSystem, gamma: float) -> np.ndarray | None:
    """The H-infinity state-feedback gain F (u = F x, every state measured) at ``gamma``:
    F = -(D12^T D12)^-1 (B2^T X + D12^T C1), the control half of the central controller
    (Zhou, Doyle and Glover 1996, sec. 16.8); None if the control Riccati test fails."""
    x = _control_riccati(system, gamma)
    if x is None:
        return None
    _, _, b2, c1, _, _, d12, _, _ = system.partition()
    return -np.linalg.solve(d12.T @ d12, b2.T @ x + d12.T @ c1)


def riccati_controller(system: ExtendedSystem, gamma: float) -> tuple[np.ndarray, ...] | None:
    """The central controller (A_k, B_k, C_k, D_k) at ``gamma``, or None if gamma < gamma_opt."""
    a, b1, b2, c1, c2, d11, d12, d21, d22 = system.partition()
    x = _control_riccati(system, gamma)
    if x is None:
        return None
    g2 = gamma**-2
    r1, r2 = d12.T @ d12, d21 @ d21.T
    r1i, r2i = np.linalg.inv(r1), np.linalg.inv(r2)
    ay = a - b1 @ d21.T @ r2i @ c2
    qy = b1 @ (np.eye(b1.shape[1]) - d21.T @ r2i @ d21) @ b1.T
    y = _stabilizing_solution(np.block([[ay.T, g2 * c1.T @ c1 - c2.T @ r2i @ c2], [-qy, -ay]]))
    if y is None or not _psd(y):
        return None
    if np.max(np.abs(np.linalg.eigvals(x @ y))) >= gamma**2:
        return None
    f = -r1i @ (b2.T @ x + d12.T @ c1)
    gain = -(y @ c2.T + b1 @ d21.T) @ r2i
    z = np.linalg.inv(np.eye(a.shape[0]) - g2 * y @ x)
    a_k = a + g2 * b1 @ b1.T @ x + b2 @ f + z @ gain @ (c2 + g2 * d21 @ b1.T @ x)
    return a_k, -z @ gain, f, np.zeros((f.shape[0], c2.shape[0]))


def _slycot_accepts(system: ExtendedSystem, gamma: float, extra_columns: int) -> bool:
    from slycot import sb10ad

    nx, nw = system.A.shape[0], system.n_w
    pad_b = np.zeros((nx, extra_columns))
    pad_d = np.zeros((system.D.shape[0], extra_columns))
    b = np.hstack([system.B[:, :nw], pad_b, system.B[:, nw:]])
    d = np.hstack([system.D[:, :nw], pad_d, system.D[:, nw:]])
    try:
        sb10ad(
            nx,
            b.shape[1],
            d.shape[0],
            system.n_u,
            system.n_y,
            gamma,
            system.A,
            b,
            system.C,
            d,
            job=4,
        )
    except Exception:  # slycot raises its own error classes for every refusal
        return False
    return True


def _bisect(accepts, lo: float, hi: float) -> float:
    """The smallest accepted gamma within BISECTION_RTOL, assuming ``accepts(hi)``."""
    while hi / lo > 1 + BISECTION_RTOL:
        mid = np.sqrt(lo * hi)
        lo, hi = (lo, mid) if accepts(mid) else (mid, hi)
    return hi


def synthesize_full_order(
    system: ExtendedSystem,
    gamma_max: float = 1e4,
    cross_check_slycot: bool = True,
    slycot_extra_columns: int = 3,
) -> FullOrderResult:
    """Bisect gamma_opt with the Riccati test, return the central controller just above it."""
    start = time.perf_counter()

    def accepts(gamma: float) -> bool:
        return riccati_controller(system, gamma) is not None

    if not accepts(gamma_max):
        raise DesignError(
            f"no stabilizing H-infinity controller with gamma <= {gamma_max:g}: "
            "check the plant's stabilizability and the weights"
        )
    # The open-loop D11 = 0, so any lower bound > 0 works; bracket from 1e-3.
    gamma_opt = _bisect(accepts, 1e-3, gamma_max)
    gamma = GAMMA_BACKOFF * gamma_opt
    controller = riccati_controller(system, gamma)
    if controller is None:
        raise DesignError(
            f"gamma bisection ended at {gamma_opt:.4g} but the Riccati test "
            f"rejects {gamma:.4g}: a numerically ill-posed extended system"
        )
    elapsed = time.perf_counter() - start
    slycot_gamma = float("nan")
    if cross_check_slycot and _slycot_accepts(system, gamma_max, slycot_extra_columns):
        slycot_gamma = _bisect(
            lambda g: _slycot_accepts(system, g, slycot_extra_columns), 1e-3, gamma_max
        )
    a_k, b_k, c_k, d_k = controller
    return FullOrderResult(
        A=a_k,
        B=b_k,
        C=c_k,
        D=d_k,
        gamma_opt=gamma_opt,
        gamma=gamma,
        slycot_gamma=slycot_gamma,
        solve_time_s=elapsed,
    )
