"""The seat's contact with the thighs in the sagittal simulation: unilateral, with friction.

The seat (`exotraj.model.seat`) touches the frame ``seat_contact`` of the thighs. The contact
is a constraint, not a spring (a spring stiff enough for 0.1 mm of penetration under the body's
weight would need sub-steps at 1 kHz):

- made (``active``): the contact point is held where it touched, in x and z, by the
  constrained dynamics M a + b = tau + J^T f, J a + J' v = -2 zeta omega J v - omega^2 (p - p0)
  (Baumgarte's stabilisation of the drift, ``BAUMGARTE_RAD_S``); the force f = (f_x, f_z) on
  the thighs [N] comes out of the same solve. If |f_x| would exceed ``friction`` f_z, the
  thighs slide: f_x = +-friction f_z and only z is held;
- released when f_z would pull (f_z < 0): the force is zero and the thighs move freely
  (Pinocchio's ABA); re-made at touchdown, when the contact point reaches the seat's height
  moving down, with a plastic impact (the contact point's velocity set to zero by the impulse
  M^-1 J^T (J M^-1 J^T)^-1 J v).

The mode is decided once per sample, at its start (``MultibodyPlant.acceleration``), and kept
through the sample's RK4 stages. Each sample's force is logged (``log``), with the contact's
penetration below the seat [m].
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from exotraj.model import Robot, Seat
from exotraj.model.seat import SEAT_CONTACT_FRAME

__all__ = ["BAUMGARTE_RAD_S", "SEAT_HALF_DEPTH_M", "SeatContact"]

#: Baumgarte's natural frequency [rad/s] (critically damped): the drift of a held contact
#: decays in ~20 ms, far slower than the 1 ms step (RK4 stays accurate), far faster than the
#: motion.
BAUMGARTE_RAD_S = 100.0
#: The seat reaches this far before and behind its contact point x_m [m]: a chair's seat is
#: about 0.4 m deep.
SEAT_HALF_DEPTH_M = 0.2
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class SeatContact:
    """The seat's unilateral contact for ``robot`` (with the seat frames) on ``seat``
    (module docstring); ``active`` at the start if the contact point is on the seat."""

    def __init__(self, robot: Robot, seat: Seat, q0: np.ndarray) -> None:
        self.seat = seat
        self._model = robot.model
        self._data = robot.model.createData()
        self._frame = robot.frame_id(SEAT_CONTACT_FRAME)
        self.force = np.zeros(2)  # (f_x, f_z) on the thighs [N], this sample
        #: per sample: (f_x, f_z) [N], the contact point (x, z) [m], its penetration [m]
        self.log: list[tuple[float, float, float, float, float]] = []
        point = self.point(q0)
        self.active = bool(point[1] <= seat.height_m + 1e-6 and self._over_seat(point[0]))
        self.anchor = np.array([point[0], seat.height_m])

    def _over_seat(self, x_m: float) -> bool:
        return abs(x_m - self.seat.x_m) <= SEAT_HALF_DEPTH_M

    def point(self, q: np.ndarray) -> np.ndarray:
        """The contact point (x, z) [m] at ``q``."""
        pin.framesForwardKinematics(self._model, self._data, q)
        return self._data.oMf[self._frame].translation[[0, 2]].copy()

    def _kinematics(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                  np.ndarray]:
        """(J (2, n), the drift J' v, the point (x, z)) at (q, v)."""
        model, data = self._model, self._data
        pin.forwardKinematics(model, data, q, v, np.zeros_like(v))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jac = pin.getFrameJacobian(model, data, self._frame, _LWA)[[0, 2]]
        drift = pin.getFrameClassicalAcceleration(model, data, self._frame, _LWA).linear[[0, 2]]
        return jac, drift, data.oMf[self._frame].translation[[0, 2]].copy()

    def _mass(self, q: np.ndarray) -> np.ndarray:
        mass = pin.crba(self._model, self._data, q)
        return np.triu(mass) + np.triu(mass, 1).T

    def constrained(self, q: np.ndarray, v: np.ndarray, torque: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
        """(theta'' [rad/s^2], (f_x, f_z) [N]) with the contact held under the net joint
        torque ``torque`` (after damping) [N m]; slides at the friction limit. The KKT system
        is Pinocchio's (``forwardDynamics`` with the contact Jacobian and the stabilised
        drift); a slide's, with its one row, numpy's."""
        jac, drift, point = self._kinematics(q, v)
        gamma = (drift + 2.0 * BAUMGARTE_RAD_S * (jac @ v)
                 + BAUMGARTE_RAD_S**2 * (point - self.anchor))
        acc = pin.forwardDynamics(self._model, self._data, q, v, torque, jac, gamma)
        force = self._data.lambda_c.copy()
        mu = self.seat.friction
        if force[1] > 0.0 and abs(force[0]) > mu * force[1]:  # slides: z held, x at the limit
            n = len(q)
            mass, bias = self._mass(q), pin.nle(self._model, self._data, q, v)
            direction = jac[1] + np.sign(force[0]) * mu * jac[0]
            kkt = np.block([[mass, -direction[:, None]], [jac[1][None, :], np.zeros((1, 1))]])
            solution = np.linalg.solve(kkt, np.concatenate([torque - bias, [-gamma[1]]]))
            acc, normal = solution[:n], solution[n]
            force = np.array([np.sign(force[0]) * mu * normal, normal])
            self.anchor[0] = point[0]  # where it slides to
        return np.array(acc), force

    def touchdown(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """After a free sample: if the contact point is on the seat moving down, make the
        contact with a plastic impact; the velocity after it [rad/s] (``v`` if none)."""
        jac, _, point = self._kinematics(q, v)
        mass = self._mass(q)
        if point[1] > self.seat.height_m or not self._over_seat(point[0]) or (jac @ v)[1] >= 0:
            return v
        inverse_m_jt = np.linalg.solve(mass, jac.T)
        impulse = np.linalg.solve(jac @ inverse_m_jt, jac @ v)
        self.active = True
        self.anchor = np.array([point[0], self.seat.height_m])
        return v - inverse_m_jt @ impulse

    def record(self, q: np.ndarray) -> None:
        """Log this sample's force, the contact point and its penetration below the seat."""
        x, z = self.point(q).tolist()
        self.log.append((float(self.force[0]), float(self.force[1]), x, z,
                         max(0.0, self.seat.height_m - z)))

    def whole_zmp(self, q: np.ndarray, feet_zmp_m: float, feet_force_z_n: float) -> float:
        """The centre of pressure of the whole ground reaction, feet and seat [m] (what the
        cart-table estimator reads while seated)."""
        fx, fz = self.force
        if fz == 0.0 and fx == 0.0:
            return feet_zmp_m
        x, z = self.point(q)
        moment = -feet_zmp_m * feet_force_z_n + z * fx - x * fz
        return -moment / (feet_force_z_n + fz)
