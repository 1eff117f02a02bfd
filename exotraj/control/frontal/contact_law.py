"""Inverse dynamics on the double-stance contact manifold ([0068]-[0069]): the torque that
gives the joints a desired acceleration, projected onto the bound foot's constraint, with a
chosen force on the foot; and the part of a torque that moves the chain (not only loads the
contact), for the bumpless hand-over at a touchdown.

With M the mass matrix, h the bias forces, J the foot's (3, nq) Jacobian, gamma = J' v its
drift and X = J M^-1 J^T: the acceleration a_des projected M-consistently onto J a = -gamma is
a_c = a_des - M^-1 J^T lambda, lambda = X^-1 (J a_des + gamma); the torque that realises a_c
with the force f on the foot is M a_c + h - J^T f = (M a_des + h) - J^T (lambda + f): one
RNEA, one M^-1 (``pin.computeMinverse``) and a 3x3 solve, where the textbook form needs
M, h, and two dense solves (``tests/control/frontal/test_contact_law.py`` holds them equal).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from exotraj.model.frontal.dynamics import FrontalDynamics

__all__ = ["contact_torque", "motion_part", "solve_spd3"]

_WORLD = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def contact_torque(dyn: FrontalDynamics, q: np.ndarray, v: np.ndarray, a_des: np.ndarray,
                   force_z_n: float) -> np.ndarray:
    """The joint torques [N m] that give ``a_des`` [rad/s^2] projected onto the contact
    manifold (module docstring) with the vertical force ``force_z_n`` [N] (none sideways) of
    the ground on the free foot, joint damping included: M a_c + h + D v - J^T f."""
    model, data = dyn.model, dyn.data
    pin.forwardKinematics(model, data, q, v, a_des)
    drift = pin.getFrameClassicalAcceleration(  # J a_des + gamma
        model, data, dyn.foot_frame, _WORLD).linear.tolist()
    jac_t = pin.computeFrameJacobian(model, data, q, dyn.foot_frame, _WORLD)[:3].T
    minv_jt = pin.computeMinverse(model, data, q) @ jac_t
    lam = solve_spd3((jac_t.T @ minv_jt).tolist(), drift)
    tau = pin.rnea(model, data, q, v, a_des) + dyn.damping * v
    return tau - jac_t @ np.array([lam[0], lam[1], lam[2] + force_z_n])


def motion_part(dyn: FrontalDynamics, q: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """``torque`` [N m] without its part J^T lambda that only loads the contact:
    b - J^T (J M^-1 J^T)^-1 J M^-1 b, so that J M^-1 b = 0 (no change of the force)."""
    mass = dyn.mass_matrix(q)
    jac = dyn.foot_jacobian(q)
    minv_b = np.linalg.solve(mass, torque)
    minv_jt = np.linalg.solve(mass, jac.T)
    return torque - jac.T @ np.linalg.solve(jac @ minv_jt, jac @ minv_b)


def solve_spd3(a: list[list[float]], b: list[float]) -> list[float]:
    """x with a x = b for a symmetric positive definite 3x3 ``a`` (rows), by Cholesky in
    floats (a 3x3 ``np.linalg.solve`` costs more than the whole law's arithmetic)."""
    l00 = math.sqrt(a[0][0])
    l10, l20 = a[1][0] / l00, a[2][0] / l00
    l11 = math.sqrt(a[1][1] - l10 * l10)
    l21 = (a[2][1] - l20 * l10) / l11
    l22 = math.sqrt(a[2][2] - l20 * l20 - l21 * l21)
    y0 = b[0] / l00
    y1 = (b[1] - l10 * y0) / l11
    y2 = (b[2] - l20 * y0 - l21 * y1) / l22
    x2 = y2 / l22
    x1 = (y1 - l21 * x2) / l11
    return [(y0 - l10 * x1 - l20 * x2) / l00, x1, x2]
