"""Closed-loop frequency responses of a frontal design: Fig. 8-11 for the free foot.

For a controller u = K y on a frontal extended system (``frontal_system``), in physical units:

- ``foot_admittance_response``: C_o (the two hip torques) -> yz (free foot y, z) [m/(N m)];
  the desired one is ``desired_foot_admittance`` = J_bal diag(1 / (k_o + beta_o s)).
- ``hip_admittance_response``: C_o -> hip angles [rad/(N m)]; desired diag(1 / (k_o + beta_o s)):
  with the foot on its desired path and the ankle balanced, the hips deflect as theta_o.
- ``foot_disturbance_response``: t (ankle, hips) -> yz [m/(N m)] (Fig. 9).
- ``input_sensitivities``: S and T broken at the hips' velocity commands u (2 x 2, Fig. 10-11):
  the plant has two inputs and three measured angles, so the square loop is at the input,
  L = -K_fb P with P: u -> (theta, theta'), S = (I + L)^-1, T = I - S.
- ``linear_dc_foot_admittance``: the independent DC check of a design as read back
  (``design.folder.FrontalDesign``): the linear closed loop of the design's plant (M, D, K,
  velocity loop, motor lag, muscle lag) and its continuous controller, C_o -> free-foot y, z
  at s = 0 (plant statics, not the design's extended system).
"""

from __future__ import annotations

import numpy as np

from exotraj.design.extended_system import ExtendedSystem
from exotraj.design.frontal.system import FrontalPlant, FrontalRequirements, balance_foot_map
from exotraj.design.verify import INERTIA_SCALES, _scaled_system, close_loop, frequency_response
from exotraj.errors import DesignError

__all__ = [
    "DC_FREQUENCY_RAD_S",
    "PLOT_INERTIA_SCALES",
    "dc_foot_admittance",
    "dc_hip_admittance",
    "desired_foot_admittance",
    "foot_admittance_response",
    "foot_disturbance_response",
    "frontal_parts",
    "hip_admittance_response",
    "input_sensitivities",
    "linear_dc_foot_admittance",
    "spread_frontal_systems",
]

#: The inertia scalings shown in the plots (the ends and the middle of the verified spread).
PLOT_INERTIA_SCALES = (INERTIA_SCALES[0], 1.0, INERTIA_SCALES[-1])
#: "DC" is evaluated at this frequency [rad/s], far below every pole of the loop.
DC_FREQUENCY_RAD_S = 1e-4


def frontal_parts(system: ExtendedSystem) -> tuple[FrontalPlant, FrontalRequirements]:
    """(plant, requirements) of a frontal system; ``DesignError`` for any other form."""
    plant, req = system.plant, system.requirements
    if not isinstance(plant, FrontalPlant) or not isinstance(req, FrontalRequirements):
        raise DesignError(
            f"system.form = {system.form!r}: expected a frontal extended system "
            "(build_frontal_system)"
        )
    return plant, req


def spread_frontal_systems(
    system: ExtendedSystem, scales=PLOT_INERTIA_SCALES
) -> list[ExtendedSystem]:
    """The frontal system rebuilt with the mass matrix scaled by each of ``scales``."""
    return [_scaled_system(system, s) for s in scales]


def _response(
    system: ExtendedSystem,
    controller,
    group: str,
    out: np.ndarray,
    scale: np.ndarray | float,
    omega: np.ndarray,
) -> np.ndarray:
    a, b, _, _ = close_loop(system, *controller)
    rows = np.zeros((out.shape[0], a.shape[0]))
    rows[:, system.state_group("theta")] = out
    cols = system.group(group)
    return frequency_response(
        a, b[:, cols] / scale, rows, np.zeros((out.shape[0], cols.stop - cols.start)), omega
    )


def foot_admittance_response(system: ExtendedSystem, controller, omega: np.ndarray) -> np.ndarray:
    """C_o -> yz [m/(N m)] at each omega [rad/s], shape (n_omega, 2, 2)."""
    plant, req = frontal_parts(system)
    return _response(
        system, controller, "C_o", plant.foot_jacobian_m_rad, req.patient_torque_nm, omega
    )


def hip_admittance_response(system: ExtendedSystem, controller, omega: np.ndarray) -> np.ndarray:
    """C_o -> hip angles [rad/(N m)] at each omega [rad/s], shape (n_omega, 2, 2)."""
    plant, req = frontal_parts(system)
    return _response(system, controller, "C_o", plant.selection.T, req.patient_torque_nm, omega)


def desired_foot_admittance(system: ExtendedSystem, omega: np.ndarray) -> np.ndarray:
    """J_bal diag(1 / (k_o + beta_o s)) [m/(N m)], shape (n_omega, 2, 2)."""
    plant, req = frontal_parts(system)
    adm = req.desired_admittance(1j * np.asarray(omega))
    return balance_foot_map(plant)[None] * adm[:, None, :]


def foot_disturbance_response(system: ExtendedSystem, controller, omega: np.ndarray) -> np.ndarray:
    """t -> yz [m/(N m)] at each omega [rad/s], shape (n_omega, 2, 3)."""
    plant, req = frontal_parts(system)
    return _response(
        system, controller, "t", plant.foot_jacobian_m_rad, req.torque_disturbance_nm, omega
    )


def dc_foot_admittance(system: ExtendedSystem, controller) -> np.ndarray:
    """C_o -> yz at DC [m/(N m)], (2, 2) (desired: J_bal diag(1 / k_o))."""
    g = foot_admittance_response(system, controller, np.array([DC_FREQUENCY_RAD_S]))[0]
    return np.real(g)


def dc_hip_admittance(system: ExtendedSystem, controller) -> np.ndarray:
    """The diagonal of C_o -> hip angles at DC [rad/(N m)] (desired: 1 / k_o)."""
    g = hip_admittance_response(system, controller, np.array([DC_FREQUENCY_RAD_S]))[0]
    return np.real(np.diagonal(g))


def input_sensitivities(
    system: ExtendedSystem, controller, omega: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(S, T) at the hips' velocity commands, each (n_omega, 2, 2)."""
    a_k, b_k, c_k, d_k = (np.atleast_2d(np.asarray(m, dtype=float)) for m in controller)
    idx = np.r_[
        system.state_group("theta"), system.state_group("theta_dot"), system.state_group("motor")
    ]
    n = system.plant.n_joints
    a, _, b2, *_ = system.partition()
    a_p, b_p = a[np.ix_(idx, idx)], b2[idx]
    c_p = np.zeros((2 * n, idx.size))
    c_p[:, : 2 * n] = np.eye(2 * n)
    p = frequency_response(a_p, b_p, c_p, np.zeros((2 * n, system.n_u)), omega)
    th, thd = system.group("theta_error"), system.group("theta_dot_meas")
    cols = np.r_[np.arange(th.start, th.stop), np.arange(thd.start, thd.stop)]
    if a_k.size:
        k = frequency_response(a_k, b_k[:, cols], c_k, d_k[:, cols], omega)
    else:
        k = np.repeat(d_k[None, :, cols], len(omega), axis=0).astype(complex)
    eye = np.eye(system.n_u)
    sens = np.array([np.linalg.inv(eye - k[i] @ p[i]) for i in range(len(omega))])
    return sens, eye[None] - sens


def linear_dc_foot_admittance(design) -> np.ndarray:
    """C_o -> free-foot (y, z) at DC [m/(N m)] of the linear closed loop of the read-back
    ``design`` (a ``FrontalDesign``; module docstring).

    Plant states (theta, theta', tau_m, c_p), controller states x_k; at DC the muscle's c_p =
    C_o, the EMG y_o = C_o, the velocities are zero and tau_m = K_v u, so the static balance
    K theta = S (K_v u + C_o), u = C_c (-A_c)^-1 B_c y + D_c y with y = [C_o, theta, 0]: a
    linear system in theta for each unit C_o."""
    p = design.plant
    sel = p.selection
    k_v = np.diag(design.velocity_gain_nms_rad)
    a_c, b_c, c_c, d_c = design.A, design.B, design.C, design.D
    dc_ctrl = d_c - c_c @ np.linalg.solve(a_c, b_c)  # (2, 8)
    g_emg, g_theta = dc_ctrl[:, :2], dc_ctrl[:, 2:5]
    # K theta = S K_v (g_theta theta + g_emg C_o) + S C_o
    lhs = p.gravity_stiffness - sel @ k_v @ g_theta
    theta = np.linalg.solve(lhs, sel @ (k_v @ g_emg + np.eye(2)))
    return p.foot_jacobian_m_rad @ theta
