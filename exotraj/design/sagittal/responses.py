"""Closed-loop frequency responses of a design: the transfer functions of Fig. 8-11.

All in physical units, for a controller u = K y on an extended system (possibly with a scaled
inertia, see ``spread_systems``):

- ``admittance_response``: C_o -> theta [rad/(N m)] (Fig. 8), the patient's torque intention
  through the muscle, the EMG feedforward and the feedback; the desired one is
  diag(1 / (k_o + beta_o s)).
- ``disturbance_response``: t -> theta [rad/(N m)] (Fig. 9), compared with the same desired
  compliance (the patent's dotted line): a disturbance should move the joints far less than
  the patient's own torque does.
- ``loop_sensitivities``: S and T at the joint-angle output (Fig. 10-11). The loop is broken at
  theta: with P the plant u -> theta and K_theta, K_theta' the controller's feedback columns,
  L = -P (K_theta + s K_theta') (negative feedback), S = (I + L)^-1, T = I - S.
"""

from __future__ import annotations

import numpy as np

from exotraj.design.extended_system import ExtendedSystem, build_extended_system
from exotraj.design.requirements import DesignRequirements
from exotraj.design.verify import (
    INERTIA_SCALES,
    _scaled_plant,
    close_loop,
    frequency_response,
)
from exotraj.errors import DesignError

__all__ = [
    "DC_FREQUENCY_RAD_S",
    "PLOT_INERTIA_SCALES",
    "admittance_response",
    "dc_admittance",
    "disturbance_response",
    "loop_sensitivities",
    "spread_systems",
]

#: The inertia scalings shown in the plots (the ends and the middle of the verified spread).
PLOT_INERTIA_SCALES = (INERTIA_SCALES[0], 1.0, INERTIA_SCALES[-1])
#: "DC" is evaluated at this frequency [rad/s]: 1e-4 of the slowest pole the weights put in.
DC_FREQUENCY_RAD_S = 1e-4


def spread_systems(system: ExtendedSystem, scales=PLOT_INERTIA_SCALES) -> list[ExtendedSystem]:
    """The extended system rebuilt with the mass matrix scaled by each of ``scales``."""
    req = system.requirements
    if not isinstance(req, DesignRequirements):
        raise DesignError(
            f"system.form = {system.form!r}: expected a sagittal extended system "
            "(build_extended_system)"
        )
    return [
        build_extended_system(_scaled_plant(system.plant, s), req, system.form) for s in scales
    ]


def _theta_response(
    system: ExtendedSystem, controller, group: str, scale: np.ndarray | float, omega: np.ndarray
) -> np.ndarray:
    a, b, _, _ = close_loop(system, *controller)
    n = system.plant.n_joints
    out = np.zeros((n, a.shape[0]))
    out[:, system.state_group("theta")] = np.eye(n)
    cols = system.group(group)
    return frequency_response(a, b[:, cols] / scale, out, np.zeros((n, n)), omega)


def admittance_response(system: ExtendedSystem, controller, omega: np.ndarray) -> np.ndarray:
    """C_o -> theta [rad/(N m)] at each omega [rad/s], shape (n_omega, n_joints, n_joints)."""
    return _theta_response(system, controller, "C_o", system.requirements.patient_torque_nm, omega)


def dc_admittance(system: ExtendedSystem, controller) -> np.ndarray:
    """The diagonal of the closed-loop admittance at DC [rad/(N m)] (desired: 1 / k_o)."""
    g = admittance_response(system, controller, np.array([DC_FREQUENCY_RAD_S]))[0]
    return np.real(np.diagonal(g))


def disturbance_response(system: ExtendedSystem, controller, omega: np.ndarray) -> np.ndarray:
    """t -> theta [rad/(N m)] at each omega [rad/s], shape (n_omega, n_joints, n_joints)."""
    return _theta_response(
        system, controller, "t", system.requirements.torque_disturbance_nm, omega
    )


def loop_sensitivities(
    system: ExtendedSystem, controller, omega: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(S, T) at the joint-angle output, each (n_omega, n_joints, n_joints)."""
    a_k, b_k, c_k, d_k = (np.atleast_2d(np.asarray(m, dtype=float)) for m in controller)
    n = system.plant.n_joints
    idx = np.r_[
        system.state_group("theta"), system.state_group("theta_dot"), system.state_group("motor")
    ]
    a, _, b2, *_ = system.partition()
    a_p, b_p = a[np.ix_(idx, idx)], b2[idx]
    c_p = np.zeros((n, idx.size))
    c_p[:, :n] = np.eye(n)
    p = frequency_response(a_p, b_p, c_p, np.zeros((n, n)), omega)
    th, thd = system.group("theta_error"), system.group("theta_dot_meas")
    k_cols = np.r_[np.arange(th.start, th.stop), np.arange(thd.start, thd.stop)]  # within y
    k = (
        frequency_response(a_k, b_k[:, k_cols], c_k, d_k[:, k_cols], omega)
        if a_k.size
        else np.repeat(d_k[None, :, k_cols], len(omega), axis=0).astype(complex)
    )
    s_all, t_all = [], []
    for i, w in enumerate(omega):
        loop = -p[i] @ (k[i][:, :n] + 1j * w * k[i][:, n:])
        sens = np.linalg.inv(np.eye(n) + loop)
        s_all.append(sens)
        t_all.append(np.eye(n) - sens)
    return np.array(s_all), np.array(t_all)
