"""The cart-table (linear inverted pendulum) model of the patent's [0101].

Per horizontal axis the COG is a triple integrator driven by its jerk v, and the ZMP is an
output of the state:

    d/dt [x, x', x''] = A_c [x, x', x''] + B_c v,    A_c = [[0, 1, 0], [0, 0, 1], [0, 0, 0]],
                                                     B_c = [0, 0, 1]^T,
    p_ZMP = C [x, x', x''],                          C = [1, 0, -z_c/g],

with z_c the (constant) COG height [m] and g = ``GRAVITY_M_S2``. The same model holds for the
sagittal (x) and the frontal (y) axis, which are decoupled.

With the jerk held constant over each sample (zero-order hold) the discretization at sample
time dt is exact, and since A_c is nilpotent (A_c^3 = 0) the matrix exponential is a finite sum:

    A = I + A_c dt + A_c^2 dt^2 / 2 = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, 1]],
    B = (I dt + A_c dt^2/2 + A_c^2 dt^3/6) B_c = [dt^3/6, dt^2/2, dt]^T.

Trajectory arrays are ``(n_samples, n_axes)``: sample k holds the state at t_k = k dt, and
jerk k acts on [t_k, t_k + dt).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from exotraj.arrays import read_only
from exotraj.errors import PatientError
from exotraj.model.linear_plant import GRAVITY_M_S2

__all__ = [
    "CartTable",
    "CartTableTrajectory",
    "discretize_cart_table",
    "lift_cart_table",
    "simulate_cart_table",
]


@dataclass(frozen=True, slots=True)
class CartTable:
    """The cart-table model discretized exactly at sample time ``dt_s`` (zero-order-hold jerk).

    ``A`` (3, 3), ``B`` (3, 1) and ``C`` (1, 3) are derived from ``z_c_m`` [m] and ``dt_s`` [s]
    (see the module docstring) and act on the state [x [m], x' [m/s], x'' [m/s^2]] of one axis,
    with the jerk [m/s^3] as input and the ZMP [m] as output.
    """

    z_c_m: float
    dt_s: float
    A: np.ndarray = field(init=False, repr=False)
    B: np.ndarray = field(init=False, repr=False)
    C: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        _check_positive("z_c_m", self.z_c_m)
        _check_positive("dt_s", self.dt_s)
        dt = float(self.dt_s)
        object.__setattr__(self, "z_c_m", float(self.z_c_m))
        object.__setattr__(self, "dt_s", dt)
        A = np.array([[1.0, dt, dt**2 / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
        B = np.array([[dt**3 / 6.0], [dt**2 / 2.0], [dt]])
        C = np.array([[1.0, 0.0, -self.z_c_m / GRAVITY_M_S2]])
        object.__setattr__(self, "A", read_only(A))
        object.__setattr__(self, "B", read_only(B))
        object.__setattr__(self, "C", read_only(C))

    @property
    def omega_rad_s(self) -> float:
        """Natural frequency of the pendulum, sqrt(g / z_c) [rad/s]."""
        return float(np.sqrt(GRAVITY_M_S2 / self.z_c_m))

    def continuous(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The continuous-time (A_c, B_c, C) of [0101], as fresh arrays."""
        A_c = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]])
        B_c = np.array([[0.0], [0.0], [1.0]])
        return A_c, B_c, np.array(self.C)


@dataclass(frozen=True, slots=True)
class CartTableTrajectory:
    """States and ZMP of the cart-table driven by a jerk sequence; all ``(n_samples, n_axes)``.

    ``com_m`` [m], ``com_vel_m_s`` [m/s], ``com_acc_m_s2`` [m/s^2] and ``zmp_m`` [m] are the
    values at t_k; ``final_state`` (3, n_axes) is the state one sample after the last one,
    reached once the last jerk has acted.
    """

    com_m: np.ndarray
    com_vel_m_s: np.ndarray
    com_acc_m_s2: np.ndarray
    zmp_m: np.ndarray
    final_state: np.ndarray

    def __post_init__(self) -> None:
        for name in ("com_m", "com_vel_m_s", "com_acc_m_s2", "zmp_m", "final_state"):
            object.__setattr__(self, name, read_only(getattr(self, name)))


def _check_positive(name: str, value: float) -> None:
    """Raise ``PatientError`` naming ``name`` unless ``value`` is a finite real number > 0."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = float("nan")
    if isinstance(value, bool) or not (np.isfinite(number) and number > 0.0):
        raise PatientError(name, value, "a finite number > 0")


def discretize_cart_table(z_c_m: float, dt_s: float) -> CartTable:
    """Exact zero-order-hold discretization of the cart-table model.

    Args:
        z_c_m: COG height [m], > 0.
        dt_s: sample time [s], > 0.
    """
    return CartTable(z_c_m=z_c_m, dt_s=dt_s)


def simulate_cart_table(
    model: CartTable, jerk_m_s3: np.ndarray, initial_state: np.ndarray
) -> CartTableTrajectory:
    """Drive the discretized cart-table with a jerk sequence, one axis per column.

    The recursion s_{k+1} = A s_k + B v_k has a closed form (the model is a triple integrator),
    so it is evaluated with cumulative sums, not a Python loop: with dv = v dt,

        x''_k = x''_0 + sum_{i<k} v_i dt,
        x'_k = x'_0 + sum_{i<k} (x''_i dt + v_i dt^2 / 2),
        x_k  = x_0 + sum_{i<k} (x'_i dt + x''_i dt^2 / 2 + v_i dt^3 / 6).

    Args:
        model: the discretized cart-table.
        jerk_m_s3: (n_samples, n_axes) jerk [m/s^3]; row k acts on [t_k, t_k + dt).
        initial_state: (3, n_axes) state at t_0: rows x [m], x' [m/s], x'' [m/s^2].
    """
    v = np.asarray(jerk_m_s3, dtype=float)
    s0 = np.asarray(initial_state, dtype=float)
    if v.ndim != 2 or v.shape[0] < 1 or not np.all(np.isfinite(v)):
        raise PatientError("jerk_m_s3", v.shape, "a finite array of shape (n_samples, n_axes)")
    if s0.shape != (3, v.shape[1]) or not np.all(np.isfinite(s0)):
        raise PatientError("initial_state", s0.shape, f"a finite array of shape (3, {v.shape[1]})")
    dt = model.dt_s
    n = v.shape[0]
    zero = np.zeros((1, v.shape[1]))
    acc_all = s0[2] + np.concatenate([zero, np.cumsum(v * dt, axis=0)])
    vel_steps = acc_all[:-1] * dt + v * (dt**2 / 2.0)
    vel_all = s0[1] + np.concatenate([zero, np.cumsum(vel_steps, axis=0)])
    pos_steps = vel_all[:-1] * dt + acc_all[:-1] * (dt**2 / 2.0) + v * (dt**3 / 6.0)
    pos_all = s0[0] + np.concatenate([zero, np.cumsum(pos_steps, axis=0)])
    c = model.C[0]
    zmp = c[0] * pos_all[:n] + c[1] * vel_all[:n] + c[2] * acc_all[:n]
    final = np.stack([pos_all[n], vel_all[n], acc_all[n]])
    return CartTableTrajectory(
        com_m=pos_all[:n],
        com_vel_m_s=vel_all[:n],
        com_acc_m_s2=acc_all[:n],
        zmp_m=zmp,
        final_state=final,
    )


def lift_cart_table(model: CartTable, n_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Lifted (condensed) prediction matrices over ``n_steps`` samples.

    With s_i the state i samples after s_0 and v_0..v_{n_steps-1} the jerks,
    s_i = Phi[i] s_0 + Gamma[i] v, i = 0..n_steps, where Phi[i] = A^i and
    Gamma[i, :, l] = A^(i-1-l) B for l < i (0 otherwise).

    Returns:
        Phi (n_steps + 1, 3, 3) and Gamma (n_steps + 1, 3, n_steps).
    """
    if isinstance(n_steps, bool) or not isinstance(n_steps, int | np.integer) or n_steps < 1:
        raise PatientError("n_steps", n_steps, "an integer >= 1")
    Phi = np.empty((n_steps + 1, 3, 3))
    Gamma = np.zeros((n_steps + 1, 3, n_steps))
    Phi[0] = np.eye(3)
    for i in range(n_steps):
        Phi[i + 1] = model.A @ Phi[i]
        Gamma[i + 1] = model.A @ Gamma[i]
        Gamma[i + 1, :, i] = model.B[:, 0]
    return Phi, Gamma
