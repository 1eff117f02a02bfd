"""Linearization of the Pinocchio model at an equilibrium posture.

At joint angles theta_0 held still (v = 0) by the torque tau_0 = g(theta_0), the forward
dynamics theta'' = aba(theta, theta', tau - D theta') linearize to

    M(theta_0) dtheta'' + D dtheta' + K dtheta = dtau,   K = d g / d theta (theta_0),

(the Coriolis terms are quadratic in v and vanish there). M comes from ``pin.crba``, K from
``pin.computeGeneralizedGravityDerivatives``, D from the URDF joint damping. For the sagittal
chain, ``JointSpacePlant.to_link_attitude()`` gives the patent's J, beta, mgb, B, M.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from exotraj.errors import ModelError
from exotraj.model.exoskeleton import within_joint_range
from exotraj.model.linear_plant import JointSpacePlant
from exotraj.model.robot import Robot

__all__ = ["check_within_limits", "forward_dynamics", "linearize"]


def check_within_limits(robot: Robot, posture_rad: np.ndarray, what: str = "posture") -> None:
    """Raise ``ModelError`` naming every joint of ``posture_rad`` outside its range (closed:
    ``within_joint_range``, so an angle at a limit is inside, as in protocol validation)."""
    q = np.asarray(posture_rad, dtype=float)
    if q.shape != (robot.nq,) or not np.all(np.isfinite(q)):
        raise ModelError(f"{what}: expected {robot.nq} finite joint angles "
                         f"({', '.join(robot.joint_names)}) [rad], got {q!r}")
    problems = [
        f"{what}: {name} = {np.degrees(value):.2f} deg is outside its range "
        f"{np.degrees(lo):.1f}..{np.degrees(hi):.1f} deg"
        for name, value, lo, hi in zip(robot.joint_names, q, robot.lower_rad, robot.upper_rad,
                                       strict=True)
        if not within_joint_range(value, lo, hi)
    ]
    if problems:
        raise ModelError("\n".join(problems))


def forward_dynamics(robot: Robot, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                     data: pin.Data | None = None) -> np.ndarray:
    """Joint accelerations [rad/s^2] with joint viscous damping: aba(q, v, tau - D v)."""
    data = data or robot.model.createData()
    return pin.aba(robot.model, data, q, v, tau - robot.damping_nms_rad * v)


def linearize(robot: Robot, posture_rad: np.ndarray | None = None,
              motor_time_constant_s: float = 0.01) -> JointSpacePlant:
    """The joint-space linear plant of ``robot`` at ``posture_rad`` (default: all zero)."""
    q0 = np.zeros(robot.nq) if posture_rad is None else np.asarray(posture_rad, dtype=float)
    check_within_limits(robot, q0)
    data = robot.model.createData()
    mass = pin.crba(robot.model, data, q0)
    mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills the upper triangle
    stiffness = pin.computeGeneralizedGravityDerivatives(robot.model, data, q0)
    return JointSpacePlant(
        joint_names=robot.joint_names,
        posture_rad=q0,
        mass_matrix=mass,
        damping=np.diag(robot.damping_nms_rad),
        gravity_stiffness=np.array(stiffness),
        motor_time_constant_s=motor_time_constant_s,
    )
