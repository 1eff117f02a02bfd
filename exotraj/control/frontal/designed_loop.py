"""The linear closed loop that ``frontal_designed.DesignedFrontalController`` closes.

``linear_closed_loop`` linearizes the 5-joint frontal model at a balanced single-stance
posture and closes it with the design's schedule blended at that posture (``blend_weights``:
the plateau weights of the posture's free hip roll on the designs' nodes, as the run-time
loop blends them by the measured one), the held joints with the LQR cascade's diagonal loop,
the motor and muscle lags: the independent model the nonlinear runs are compared with.
"""

from __future__ import annotations

import numpy as np

from exotraj.control.sagittal.scheduled import hat_weights
from exotraj.design.folder import SCHEDULE_JOINT, FrontalDesign

__all__ = [
    "HIPS",
    "NODE_PLATEAU_RAD",
    "ROLL_JOINTS",
    "blend_weights",
    "linear_closed_loop",
    "plateau_weights",
    "schedule_of",
]

#: Indices of the design's joints in the frontal model (stance ankle roll, stance hip roll,
#: free hip roll); the hips among them.
ROLL_JOINTS = (0, 1, 2)
HIPS = (1, 2)
#: Each design runs alone within this of its node [rad] (``plateau_weights``): 3 deg, beyond
#: the 0.8 deg a 2 N m patient torque moves the free hip at the hold, well inside the 0.4 rad
#: swing of a 10 N m bell (which still blends the designs).
NODE_PLATEAU_RAD = 0.05


def schedule_of(design: FrontalDesign) -> tuple[tuple[FrontalDesign, ...], list[float]]:
    """(designs, nodes): ``design`` and its scheduled ones, sorted by their nodes (the free hip
    roll of their postures [rad], strictly increasing)."""
    designs = sorted((design, *design.scheduled), key=lambda d: d.schedule_angle_rad)
    return tuple(designs), [d.schedule_angle_rad for d in designs]


def plateau_weights(nodes: list[float], angle: float) -> list[float]:
    """Interpolation weights of ``angle`` on the increasing ``nodes`` (sum 1, at most two
    non-zero, clipped to the end nodes) that are 1 within ``NODE_PLATEAU_RAD`` (at most a
    quarter of the gap) of each node and linear between the plateaus: a small motion about a
    design's posture runs that design alone (the loop is then its tangent model)."""
    weights = [0.0] * len(nodes)
    for i in range(len(nodes) - 1):
        pad = min(NODE_PLATEAU_RAD, 0.25 * (nodes[i + 1] - nodes[i]))
        lo, hi = nodes[i] + pad, nodes[i + 1] - pad
        if angle <= hi or i == len(nodes) - 2:
            pair = hat_weights([lo, hi], angle)
            weights[i], weights[i + 1] = pair
            return weights
    return weights


def blend_weights(design: FrontalDesign, angle_rad: float) -> tuple[tuple, list[float]]:
    """(designs, weights): ``design``'s schedule (``schedule_of``) and the plateau weights of
    the free hip roll ``angle_rad`` [rad] on its nodes (one design: weight 1)."""
    designs, nodes = schedule_of(design)
    if len(designs) == 1:
        return designs, [1.0]
    return designs, plateau_weights(nodes, float(angle_rad))


def linear_closed_loop(
    design: FrontalDesign, dyn, posture_rad: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of the loop ``DesignedFrontalController`` closes, linearized at the balanced
    single-stance ``posture_rad`` of ``dyn``'s model (``frontal_design.linear_single_stance``):
    states (dq, dv, the four motors, the muscles c_p, the continuous controllers of the
    schedule, each blended by its weight at the posture's free hip roll), input the patient's
    hip intention C_o [N m] (EMG and, through the muscle lag, on the hips), output the free
    foot's (y, z) [m]; the held joints with the LQR's diagonal loop."""
    from exotraj.control.frontal.lqr import design_single_stance, linear_single_stance

    q0 = np.asarray(posture_rad, dtype=float)
    n = dyn.model.nv
    act = np.arange(1, n)
    a_p, b_p, _ = linear_single_stance(dyn, q0, act)
    lqr = design_single_stance(dyn, q0, act)
    blend = blend_weights(design, q0[SCHEDULE_JOINT])
    # A design of weight 0 does not act: its states would only add its own poles.
    designs, weights = zip(*[(d, w) for d, w in zip(*blend, strict=True) if w > 0.0], strict=True)
    na, nh = len(act), len(HIPS)
    sizes_c = [d.A.shape[0] for d in designs]
    nc = sum(sizes_c)
    roll = list(ROLL_JOINTS)
    meas = np.zeros((6, 2 * n))  # the design's theta_error and theta_dot_meas
    meas[:3, roll] = np.eye(3)
    meas[3:, [n + j for j in roll]] = np.eye(3)
    speed = np.zeros((na, 2 * n))
    speed[np.arange(na), n + act] = 1.0
    # Torque commands about the reference: hips sum_i w_i K_v,i (u_i - v), held joints
    # k_v (-K_o x - v).
    tq_x, tq_c, tq_u = np.zeros((na, 2 * n)), np.zeros((na, nc)), np.zeros((na, 2))
    k_bar = np.sum(
        [w * d.velocity_gain_nms_rad for w, d in zip(weights, designs, strict=True)], axis=0
    )
    tq_x[:nh] = -k_bar[:, None] * speed[:nh]
    start = 0
    for w, d, size in zip(weights, designs, sizes_c, strict=True):
        gain = w * d.velocity_gain_nms_rad[:, None]
        tq_x[:nh] += gain * (d.D[:, 2:] @ meas)
        tq_c[:nh, start : start + size] = gain * d.C
        tq_u[:nh] += gain * d.D[:, :2]
        start += size
    for row, j in enumerate(act):
        if j not in ROLL_JOINTS:
            k_v = lqr.velocity_gain[row]
            tq_x[row, j] = -k_v * lqr.outer_gain[row, j]
            tq_x[row, n + j] = -k_v * lqr.outer_gain[row, n + j]
            tq_x[row] -= k_v * speed[row]
    t_m, t_c = dyn.motor_time_constant_s, design.muscle_time_constant_s
    sizes = (2 * n, na, 2, nc)
    edges = np.cumsum((0,) + sizes)
    x, m, c, k = (slice(edges[i], edges[i + 1]) for i in range(4))
    a = np.zeros((edges[-1], edges[-1]))
    b = np.zeros((edges[-1], 2))
    a[x, x], a[x, m], a[x, c] = a_p, b_p, b_p[:, :2]
    a[m, x], a[m, k], b[m] = tq_x / t_m, tq_c / t_m, tq_u / t_m
    a[m, m] = -np.eye(na) / t_m
    a[c, c], b[c] = -np.eye(2) / t_c, np.eye(2) / t_c
    start = edges[3]
    for d, size in zip(designs, sizes_c, strict=True):
        rows = slice(start, start + size)
        a[rows, x], a[rows, rows], b[rows] = d.B[:, 2:] @ meas, d.A, d.B[:, :2]
        start += size
    out = np.zeros((2, edges[-1]))
    out[:, x] = np.hstack([dyn.foot_jacobian(q0)[1:3], np.zeros((2, n))])
    return a, b, out
