"""Preview control of the ZMP (Kajita et al. 2003), the patent's [0103].

The COG reference is computed in advance from the ZMP reference by the integral-augmented LQ
servo of Katayama et al. (1985) as used by Kajita et al. (2003), on the discretized cart-table
(``CartTable``). With e_k = C x_k - p_ref,k the ZMP error and Delta the one-sample increment,
the augmented state [e_k, Delta x_k] evolves as

    A~ = [[1, C A], [0, A]],   B~ = [[C B], [B]],

and the controller minimises  sum_k  Q_e e_k^2 + R (Delta v_k)^2  (no weight on Delta x, as in
Kajita et al.). P is the solution of the discrete algebraic Riccati equation for (A~, B~,
diag(Q_e, 0, 0, 0), R) (``scipy.linalg.solve_discrete_are``) and, with S = R + B~' P B~,

    [G_i, G_x] = S^-1 B~' P A~,           A~_c = A~ - B~ [G_i, G_x],
    G_p(1) = -G_i,  X_1 = -A~_c' P I~,    G_p(j) = S^-1 B~' X_(j-1),  X_j = A~_c' X_(j-1),

with I~ = [1, 0, 0, 0]'. The jerk is

    v_k = -G_i sum_{i<=k} e_i - G_x x_k - sum_{j=1}^{N} G_p(j) p_ref,k+j,

with N = preview_s / dt samples of preview (default 1.6 s). The reference is held at its last
value beyond its end.

Two details make the plan start cleanly (numbers for a 0.1 m step at t = 0.3 s, z_c = 1 m,
dt = 5 ms):

- The integral is initialised so that the law is the incremental (Katayama) law started at
  rest: G_i S_-1 = -(G_x x_0 + sum_j G_p(j) p_ref,j-1). The textbook initialisation (S_-1 = 0)
  is only right when the COG rests at 0 and the reference is constant over the first preview
  window; otherwise it kicks the COG with a jerk spike (3000 m/s^3 instead of 51 m/s^3 here).
- Pre-rolling: started at rest at t = 0, the controller has less than a preview horizon to
  anticipate a reference change inside the first preview window (the first 1.6 s), and the ZMP
  makes an excursion the other way (down to -0.079 m here, outside the sagittal region). By
  default ``plan_preview`` therefore holds the initial reference for one preview horizon before
  t = 0, runs the controller from rest from there, and drops the pre-roll: the plan is then
  shift-invariant (a change at 0.3 s gets the same jerk as one at 5 s; the ZMP dips to
  -0.003 m), at the price that the COG may already be moving at t = 0 when the reference
  changes within the first preview window.

The closed loop is a 4-state linear recursion; it is run for all samples and axes at once with
``scipy.signal.lfilter`` on its complex Schur form (the closed loop has a nearly double pole at
exp(-omega dt), so an eigen-decomposition would be ill-conditioned; the unitary Schur basis is
not). The resulting jerk is re-simulated through the cart-table to give the returned states.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.signal

from exotraj.arrays import read_only
from exotraj.errors import PatientError
from exotraj.reference.cart_table import CartTable, _check_positive, simulate_cart_table
from exotraj.reference.cog_reference import CogReference, broadcast_bounds

__all__ = [
    "DEFAULT_PREVIEW_S",
    "DEFAULT_Q_E",
    "DEFAULT_R",
    "PreviewGains",
    "compute_preview_gains",
    "plan_preview",
]

#: Preview horizon [s] (Kajita et al. 2003).
DEFAULT_PREVIEW_S = 1.6
#: Weight of the squared ZMP error [1/m^2 per sample] (Kajita et al. 2003).
DEFAULT_Q_E = 1.0
#: Weight of the squared jerk increment [s^6/m^2 per sample] (Kajita et al. 2003).
DEFAULT_R = 1e-6


@dataclass(frozen=True, slots=True)
class PreviewGains:
    """Gains of the preview controller for one cart-table model; build with
    ``compute_preview_gains``.

    Attributes:
        model: the discretized cart-table.
        q_e: weight of the squared ZMP error, > 0.
        r: weight of the squared jerk increment, > 0.
        preview_s: preview horizon [s].
        n_preview: preview horizon in samples, N = round(preview_s / dt).
        A_tilde, B_tilde, Q_tilde: the augmented system and state weight (4, 4), (4, 1), (4, 4).
        P: solution of the discrete algebraic Riccati equation (4, 4).
        G_i: integral gain [m/s^3 per m].
        G_x: state gain (3,).
        G_p: preview gains (N,), G_p[j - 1] multiplies p_ref,k+j.
        A_closed: the augmented closed loop A~ - B~ [G_i, G_x] (4, 4).
    """

    model: CartTable
    q_e: float = DEFAULT_Q_E
    r: float = DEFAULT_R
    preview_s: float = DEFAULT_PREVIEW_S
    n_preview: int = field(init=False)
    A_tilde: np.ndarray = field(init=False, repr=False)
    B_tilde: np.ndarray = field(init=False, repr=False)
    Q_tilde: np.ndarray = field(init=False, repr=False)
    P: np.ndarray = field(init=False, repr=False)
    G_i: float = field(init=False)
    G_x: np.ndarray = field(init=False, repr=False)
    G_p: np.ndarray = field(init=False, repr=False)
    A_closed: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.model, CartTable):
            raise PatientError("model", type(self.model).__name__, "a CartTable")
        for name in ("q_e", "r", "preview_s"):
            _check_positive(name, getattr(self, name))
            object.__setattr__(self, name, float(getattr(self, name)))
        n_preview = int(round(self.preview_s / self.model.dt_s))
        if n_preview < 1:
            raise PatientError("preview_s", self.preview_s, f">= one sample ({self.model.dt_s} s)")
        A, B, C = self.model.A, self.model.B, self.model.C
        A_t = np.block([[np.ones((1, 1)), C @ A], [np.zeros((3, 1)), A]])
        B_t = np.vstack([C @ B, B])
        Q_t = np.diag([self.q_e, 0.0, 0.0, 0.0])
        R = np.array([[self.r]])
        P = scipy.linalg.solve_discrete_are(A_t, B_t, Q_t, R)
        S = R + B_t.T @ P @ B_t
        K = np.linalg.solve(S, B_t.T @ P @ A_t)
        A_c = A_t - B_t @ K
        G_p = np.empty(n_preview)
        G_p[0] = -K[0, 0]
        X = -A_c.T @ P[:, :1]
        SinvBt = np.linalg.solve(S, B_t.T)
        for j in range(1, n_preview):
            G_p[j] = (SinvBt @ X)[0, 0]
            X = A_c.T @ X
        object.__setattr__(self, "n_preview", n_preview)
        for name, value in (
            ("A_tilde", A_t),
            ("B_tilde", B_t),
            ("Q_tilde", Q_t),
            ("P", P),
            ("G_x", K[0, 1:]),
            ("G_p", G_p),
            ("A_closed", A_c),
        ):
            object.__setattr__(self, name, read_only(value))
        object.__setattr__(self, "G_i", float(K[0, 0]))


def compute_preview_gains(
    model: CartTable,
    *,
    q_e: float = DEFAULT_Q_E,
    r: float = DEFAULT_R,
    preview_s: float = DEFAULT_PREVIEW_S,
) -> PreviewGains:
    """Gains of the Kajita preview controller for ``model`` (see the module docstring).

    Args:
        model: the discretized cart-table.
        q_e: weight of the squared ZMP error.
        r: weight of the squared jerk increment.
        preview_s: preview horizon [s].
    """
    return PreviewGains(model=model, q_e=q_e, r=r, preview_s=preview_s)


def _as_trajectory(value: object, name: str) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.ndim != 2 or arr.shape[0] < 2 or arr.shape[1] < 1 or not np.all(np.isfinite(arr)):
        raise PatientError(name, arr.shape, "a finite array of shape (n_samples >= 2, n_axes)")
    return arr


def _combine(weights: np.ndarray, stack: np.ndarray) -> np.ndarray:
    """sum_j weights[..., j] stack[j] for a handful of modes, elementwise (no BLAS call: a
    tiny-by-long complex matrix product is slow and thread-bound in OpenBLAS)."""
    out = np.zeros(weights.shape[:-1] + stack.shape[1:], dtype=np.result_type(weights, stack))
    for j in range(stack.shape[0]):
        out += weights[..., j, None, None] * stack[j]
    return out


def _run_closed_loop(M: np.ndarray, d: np.ndarray, xi0: np.ndarray) -> np.ndarray:
    """States xi_k (k = 0..n-1) of xi_{k+1} = M xi_k + d_k; d (4, n, n_axes), xi0 (4, n_axes).

    Uses the complex Schur form M = U T U^H: the modes are solved last to first, each as a
    first-order ``lfilter`` driven by its input and the modes already solved.
    """
    T, U = scipy.linalg.schur(M.astype(complex), output="complex")
    Uh = U.conj().T
    dz = _combine(Uh, d)
    z0 = Uh @ xi0
    zeta = np.empty(d.shape, dtype=complex)
    for i in range(M.shape[0] - 1, -1, -1):
        drive = dz[i] + _combine(T[i, i + 1 :], zeta[i + 1 :])
        zeta[i], _ = scipy.signal.lfilter(
            [0.0, 1.0], [1.0, -T[i, i]], drive, axis=0, zi=z0[i][None, :]
        )
    return _combine(U, zeta).real


def plan_preview(
    zmp_ref_m: np.ndarray,
    gains: PreviewGains,
    *,
    zmp_lower_m: float | np.ndarray = -np.inf,
    zmp_upper_m: float | np.ndarray = np.inf,
    pre_roll: bool = True,
) -> CogReference:
    """Plan the COG for a whole ZMP reference with the Kajita preview controller.

    The COG starts at rest over ``zmp_ref_m[0]``; with ``pre_roll`` (the default) one preview
    horizon of that initial reference is simulated before t = 0 and dropped (see the module
    docstring). The preview controller does not know the support region: ``zmp_lower_m`` and
    ``zmp_upper_m`` [m] are only recorded in the result so that it can be checked.

    Args:
        zmp_ref_m: (n_samples, n_axes) ZMP reference [m] at t_k = k dt.
        gains: the controller, from ``compute_preview_gains``.
        zmp_lower_m: lower ZMP bound to record, a float or (n_samples, n_axes) [m].
        zmp_upper_m: upper ZMP bound to record, a float or (n_samples, n_axes) [m].
        pre_roll: hold the initial reference for one preview horizon before t = 0.
    """
    start = time.perf_counter()
    if not isinstance(gains, PreviewGains):
        raise PatientError("gains", type(gains).__name__, "PreviewGains from compute_preview_gains")
    ref = _as_trajectory(zmp_ref_m, "zmp_ref_m")
    n, n_axes = ref.shape
    lower = broadcast_bounds(zmp_lower_m, "zmp_lower_m", ref.shape)
    upper = broadcast_bounds(zmp_upper_m, "zmp_upper_m", ref.shape)
    if np.any(lower > upper):
        raise PatientError("zmp_lower_m", "above zmp_upper_m", "zmp_lower_m <= zmp_upper_m")
    n_pre = gains.n_preview if pre_roll else 0
    n_p = gains.n_preview
    total = n_pre + n
    padded = np.concatenate(
        [np.repeat(ref[:1], n_pre, axis=0), ref, np.repeat(ref[-1:], n_p, axis=0)]
    )
    # f_k = sum_{j=1}^{N} G_p(j) p_ref,k+j for every k at once.
    f = np.stack([np.correlate(padded[1:, a], gains.G_p, "valid") for a in range(n_axes)], axis=1)
    p_ref = padded[:total]
    model = gains.model
    A, B, C = model.A, model.B, model.C[0]
    G_i, G_x = gains.G_i, gains.G_x
    # xi_k = [sum_{i<k} e_i, x_k, x'_k, x''_k]; v_k = K_xi xi_k + G_i p_ref,k - f_k.
    K_xi = np.concatenate([[-G_i], -(G_i * C + G_x)])
    M = np.zeros((4, 4))
    M[0, 0] = 1.0
    M[0, 1:] = C
    M[1:, 1:] = A
    M[1:, :] += B @ K_xi[None, :]
    feedforward = G_i * p_ref - f[:total]
    d = np.empty((4, total, n_axes))
    d[0] = -p_ref
    d[1:] = B[:, :, None] * feedforward[None, :, :]
    rest = ref[0]
    xi0 = np.zeros((4, n_axes))
    # Integral at rest = the incremental (Katayama) law started at rest at the first sample:
    # G_i S_-1 = -(G_x x_0 + sum_j G_p(j) p_ref,j-1).
    xi0[0] = -(G_x[0] * rest + gains.G_p @ padded[:n_p]) / G_i
    xi0[1] = rest
    xi = _run_closed_loop(M, d, xi0)
    jerk = _combine(K_xi, xi) + feedforward
    initial_state = np.stack([rest, np.zeros(n_axes), np.zeros(n_axes)])
    sim = simulate_cart_table(model, jerk, initial_state)
    elapsed = time.perf_counter() - start
    return CogReference(
        time_s=np.arange(n) * model.dt_s,
        com_m=sim.com_m[n_pre:],
        com_vel_m_s=sim.com_vel_m_s[n_pre:],
        com_acc_m_s2=sim.com_acc_m_s2[n_pre:],
        zmp_m=sim.zmp_m[n_pre:],
        zmp_ref_m=ref,
        jerk_m_s3=jerk[n_pre:],
        zmp_lower_m=lower,
        zmp_upper_m=upper,
        method="preview",
        solver_status=("closed_form",) * n_axes,
        solve_time_s=elapsed,
    )
