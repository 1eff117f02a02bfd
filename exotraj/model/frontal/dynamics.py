"""Frontal-plane multibody dynamics: double stance, single stance, the switch between them.

The model is the single-stance chain of ``build_urdf("frontal_<stance>")`` (the stance foot
welded to the ground; stance ankle roll, both hip rolls, the free hip pitch and knee pitch).

- **Double stance** ([0068]): the free foot's sole point bound to the ground by a 3-D point
  contact, simulated with Pinocchio's constrained dynamics (``pin.RigidConstraintModel``
  ``CONTACT_3D`` on the free-foot frame, ``initConstraintDynamics`` / ``constraintDynamics``).
  pin 4.1 traps: the proximal regularisation ``mu`` must be > 0 (``mu = 0`` gives NaN) and the
  Baumgarte drift correction is off unless its gains are set: both are set here.
- **Single stance** ([0070]): ``pin.aba``. With the ``"vertical"`` binding of the step machine
  ([0088], 3 DOF) the free foot runs in a vertical guide: its x and y are held by a 2-row
  constraint solved exactly by the KKT system (Pinocchio has no 2-D contact type).
- **Switches**: double -> single when the vertical reaction on the unloading foot reaches zero
  (a unilateral contact cannot pull); single -> double when the free foot is set down: the
  velocity jump of a perfectly plastic impact, ``pin.impulseDynamics`` with the contact
  Jacobian, and the contact anchored under the foot.
- **Actuators**: a first-order motor lag T tau' = sat(u) - tau per joint, u saturated at the
  URDF effort limit (or the ``torque_limit_nm`` the dynamics are built with, e.g. weak
  motors: `FrontalDynamics.with_torque_limit`); joint viscous damping from the URDF.

The state is (q [rad], v [rad/s], tau_motor [N m]); ``step`` is one RK4 step with the contact
mode and the command held.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from exotraj.errors import ModelError
from exotraj.model import Exoskeleton, Patient, Robot, build_urdf, robot_from_xml

__all__ = [
    "BAUMGARTE_KD",
    "BAUMGARTE_KP",
    "BINDINGS",
    "CONTACT_MU",
    "STEP_S",
    "FrontalDynamics",
    "GroundReaction",
    "build_frontal_dynamics",
]

#: Integration step [s]: RK4 at 1 ms (the fastest pole, the motor lag, is at 100 rad/s).
STEP_S = 1e-3
#: Proximal regularisation of the contact solver: > 0 (0 gives NaN in pin 4.1), small enough
#: that the contact force agrees with the exact KKT solution to ~1e-9 N.
CONTACT_MU = 1e-10
#: Baumgarte drift correction of the contact [1/s^2], [1/s]: critically damped at 10 rad/s,
#: an order below the 1 kHz step; it removes the O(dt^4) drift of RK4 and a touchdown offset.
BAUMGARTE_KP = 100.0
BAUMGARTE_KD = 20.0
#: How the free foot is bound to the ground in single stance ([0088]): "free" (x, y, z, the
#: 5-DOF model) or "vertical" (a vertical guide: only z, the 3-DOF model).
BINDINGS = ("free", "vertical")
GRAVITY_M_S2 = 9.81


@dataclass(frozen=True, slots=True)
class GroundReaction:
    """The ground's reaction at one instant.

    zmp_m: centre of pressure of the whole ground reaction on the floor (x, y) [m];
    stance_zmp_m: that of the stance foot's reaction alone [m]; stance_fz_n and free_fz_n:
    vertical reaction on the stance and the free foot [N]; contact_force_n: the force the
    ground (contact or guide) applies to the free foot, world axes [N]; foot_m: the free
    foot's sole point, world frame [m].
    """

    zmp_m: np.ndarray
    stance_zmp_m: np.ndarray
    stance_fz_n: float
    free_fz_n: float
    contact_force_n: np.ndarray
    foot_m: np.ndarray


class FrontalDynamics:
    """Switched frontal-plane dynamics of one ``Robot`` (module docstring).

    torque_limit_nm: where each motor's command saturates [N m], one per joint (None: the
    robot's URDF effort limits); read as ``tau_max``.
    """

    def __init__(self, robot: Robot, motor_time_constant_s: float, binding: str = "free",
                 torque_limit_nm: np.ndarray | None = None):
        if binding not in BINDINGS:
            raise ModelError(f"binding = {binding!r}: expected one of {', '.join(BINDINGS)}")
        limit = np.array(robot.max_torque_nm if torque_limit_nm is None else torque_limit_nm,
                         dtype=float)
        if limit.shape != (robot.model.nv,) or not np.all(np.isfinite(limit) & (limit > 0.0)):
            raise ModelError(f"torque_limit_nm = {limit.tolist()}: expected {robot.model.nv} "
                             "finite limits > 0 [N m], one per joint")
        self.robot = robot
        self.model = robot.model
        self.data = self.model.createData()
        self.binding = binding
        self.motor_time_constant_s = float(motor_time_constant_s)
        stance = robot.joint_names[0].split("_")[0]
        self.free = "left" if stance == "right" else "right"
        self.stance = stance
        self.foot_frame = robot.frame_id(f"{self.free}_foot")
        frame = self.model.frames[self.foot_frame]
        self._foot_joint = frame.parentJoint
        self._foot_placement = frame.placement
        self.anchor_m = self.foot_position(np.zeros(robot.nq)) * np.array([1.0, 1.0, 0.0])
        self._contact = None
        self.set_anchor(self.anchor_m)
        self.tau_max = limit
        self.damping = np.array(robot.damping_nms_rad)
        self.stance_ankle_y_m = float(self.model.jointPlacements[1].translation[1])
        self._lower = np.tril_indices(self.model.nv, -1)
        # The welded stance foot's weight [N] and its moment about the origin [N m].
        self._fixed_weight_n = np.array([0.0, 0.0, robot.fixed_mass_kg * GRAVITY_M_S2])
        self._fixed_moment_nm = _cross(robot.fixed_com_m, self._fixed_weight_n)

    def with_torque_limit(self, torque_limit_nm: np.ndarray) -> FrontalDynamics:
        """New dynamics of the same robot, motor lag, binding and anchor whose motors saturate
        at ``torque_limit_nm`` [N m]; these dynamics are unchanged."""
        other = FrontalDynamics(self.robot, self.motor_time_constant_s, self.binding,
                                torque_limit_nm)
        other.set_anchor(self.anchor_m)
        return other

    # -- contact -----------------------------------------------------------------------------
    def set_anchor(self, anchor_m: np.ndarray) -> None:
        """Bind the free foot's sole point to the ground point ``anchor_m`` [m]."""
        self.anchor_m = np.array(anchor_m, dtype=float)
        cm = pin.RigidConstraintModel(
            pin.ContactType.CONTACT_3D,
            self.model,
            self._foot_joint,
            self._foot_placement,
            0,
            pin.SE3(np.eye(3), self.anchor_m),
            pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
        )
        gains = cm.m_baumgarte_parameters
        gains.Kp = BAUMGARTE_KP
        gains.Kd = BAUMGARTE_KD
        cm.m_baumgarte_parameters = gains
        self._contact = cm
        self._cmodels = [cm]
        self._cdatas = [cm.createData()]
        self._prox = pin.ProximalSettings(1e-14, CONTACT_MU, 3)
        pin.initConstraintDynamics(self.model, self.data, self._cmodels, self._cdatas)

    # -- kinematics --------------------------------------------------------------------------
    def foot_position(self, q: np.ndarray) -> np.ndarray:
        """The free foot's sole point, world frame [m]."""
        pin.forwardKinematics(self.model, self.data, q)
        return np.array(
            pin.updateFramePlacement(self.model, self.data, self.foot_frame).translation
        )

    def foot_jacobian(self, q: np.ndarray) -> np.ndarray:
        """d foot / d q, world axes [m/rad], shape (3, nq)."""
        return pin.computeFrameJacobian(
            self.model, self.data, q, self.foot_frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )[:3].copy()

    def foot_velocity(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return self.foot_jacobian(q) @ v

    def com(self, q: np.ndarray) -> np.ndarray:
        """Whole-body COG (fixed stance foot included) [m]."""
        return self.robot.com(q, self.data)

    def com_velocity(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return self.robot.com_jacobian(q, self.data) @ v

    # -- dynamics ----------------------------------------------------------------------------
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """The joint-space mass matrix M(q) [kg m^2], both triangles (``pin.crba`` fills the
        upper one)."""
        mass = np.array(pin.crba(self.model, self.data, q))
        mass[self._lower] = mass.T[self._lower]
        return mass

    def _guide_rows(self) -> np.ndarray:
        return np.array([0, 1])

    def acceleration(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, double: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        """Joint accelerations [rad/s^2] and the ground's force on the free foot [N] under the
        joint torques ``tau`` [N m] (motor + external; the joint damping is added here)."""
        tau_net = tau - self.damping * v
        if double:
            a = pin.constraintDynamics(
                self.model, self.data, q, v, tau_net, self._cmodels, self._cdatas, self._prox
            )
            return np.array(a), np.array(self.data.lambda_c[:3])
        if self.binding == "free":
            return np.array(pin.aba(self.model, self.data, q, v, tau_net)), np.zeros(3)
        return self.kkt_acceleration(q, v, tau_net, self._guide_rows())

    def kkt_acceleration(
        self, q: np.ndarray, v: np.ndarray, tau_net: np.ndarray, rows: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Exact constrained dynamics with the free foot held along ``rows`` of (x, y, z):
        [[M, J^T], [J, 0]] [a; -f] = [tau - h; -gamma - Baumgarte] (the reference the contact
        solver is tested against). Returns a [rad/s^2] and the force on the foot [N]."""
        model, data = self.model, self.data
        mass = self.mass_matrix(q)
        h = pin.nonLinearEffects(model, data, q, v)
        jac = self.foot_jacobian(q)[rows]
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        gamma = pin.getFrameClassicalAcceleration(
            model, data, self.foot_frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        ).linear[rows]
        pos = np.array(pin.updateFramePlacement(model, data, self.foot_frame).translation)
        err = (pos - self.anchor_m)[rows]
        derr = jac @ v
        n, m = model.nv, len(rows)
        kkt = np.zeros((n + m, n + m))
        kkt[:n, :n], kkt[:n, n:], kkt[n:, :n] = mass, -jac.T, jac
        rhs = np.concatenate([tau_net - h, -gamma - BAUMGARTE_KP * err - BAUMGARTE_KD * derr])
        sol = np.linalg.solve(kkt, rhs)
        force = np.zeros(3)
        force[rows] = sol[n:]
        return sol[:n], force

    def derivative(
        self,
        q: np.ndarray,
        v: np.ndarray,
        tau_motor: np.ndarray,
        command: np.ndarray,
        external: np.ndarray,
        double: bool,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, _ = self.acceleration(q, v, tau_motor + external, double)
        dtau = (
            np.clip(command, -self.tau_max, self.tau_max) - tau_motor
        ) / self.motor_time_constant_s
        return v, a, dtau

    def step(
        self,
        q: np.ndarray,
        v: np.ndarray,
        tau_motor: np.ndarray,
        command: np.ndarray,
        external: np.ndarray,
        double: bool,
        dt: float = STEP_S,
        a_start: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One RK4 step of (q, v, tau_motor) with the motor ``command`` [N m], the
        ``external`` joint torques [N m] (patient, disturbances) and the contact mode held;
        ``a_start``: the accelerations at the start [rad/s^2] if already known (the loop's
        sample computes them), so that the step makes three dynamics calls instead of four.
        The same arithmetic as four ``derivative`` calls."""
        u = np.clip(command, -self.tau_max, self.tau_max)
        lag = self.motor_time_constant_s
        half = 0.5 * dt
        a1 = a_start
        if a1 is None:
            a1 = self.acceleration(q, v, tau_motor + external, double)[0]
        d1 = (u - tau_motor) / lag
        q2, v2, m2 = q + half * v, v + half * a1, tau_motor + half * d1
        a2 = self.acceleration(q2, v2, m2 + external, double)[0]
        d2 = (u - m2) / lag
        q3, v3, m3 = q + half * v2, v + half * a2, tau_motor + half * d2
        a3 = self.acceleration(q3, v3, m3 + external, double)[0]
        d3 = (u - m3) / lag
        q4, v4, m4 = q + dt * v3, v + dt * a3, tau_motor + dt * d3
        a4 = self.acceleration(q4, v4, m4 + external, double)[0]
        d4 = (u - m4) / lag
        sixth = dt / 6.0
        return (
            q + sixth * (v + 2.0 * v2 + 2.0 * v3 + v4),
            v + sixth * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
            tau_motor + sixth * (d1 + 2.0 * d2 + 2.0 * d3 + d4),
        )

    def touchdown(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Bind the foot where it is (on the floor) and return the post-impact velocity of a
        perfectly plastic impact [rad/s] (``pin.impulseDynamics``, restitution 0)."""
        self.set_anchor(self.foot_position(q) * np.array([1.0, 1.0, 0.0]))
        jac = self.foot_jacobian(q)
        return np.array(pin.impulseDynamics(self.model, self.data, q, v, jac, 0.0, 0.0))

    def floor_impact(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The velocity after the floor stops the free foot's fall without holding it [rad/s]:
        a plastic impulse along the floor's normal alone, v+ = v - M^-1 n^T (n M^-1 n^T)^-1
        n v with n the vertical row of the foot's Jacobian (the foot's vertical velocity
        becomes 0 with the least impulse in the kinetic-energy metric; on the vertical guide,
        whose rows already hold x and y, n is the whole Jacobian). The simulator answers a
        touchdown with this where the ground would not then push on the foot."""
        jac = self.foot_jacobian(q)
        normal = jac[2:3] if self.binding == "free" else jac
        minv_nt = np.linalg.solve(self.mass_matrix(q), normal.T)
        return v - minv_nt @ np.linalg.solve(normal @ minv_nt, normal @ v)

    def ground_reaction(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray, contact_n: np.ndarray
    ) -> GroundReaction:
        """The ground reaction given the motion (q, v, a) and the force on the free foot [N].

        The whole reaction is the rate of change of momentum minus gravity (the RNEA root
        wrench plus the welded foot's weight); the free foot's share is ``contact_n`` at the
        foot's sole point; the stance foot carries the rest.
        """
        model, data = self.model, self.data
        pin.rnea(model, data, q, v, a)
        wrench = data.oMi[1].act(data.f[1])
        force = wrench.linear + self._fixed_weight_n
        moment = wrench.angular + self._fixed_moment_nm
        zmp = np.array([-moment[1] / force[2], moment[0] / force[2]])
        pin.updateFramePlacement(model, data, self.foot_frame)
        point = np.array(data.oMf[self.foot_frame].translation)
        stance_force = force - contact_n
        stance_moment = moment - _cross(point, contact_n)
        fz = stance_force[2] if abs(stance_force[2]) > 1e-9 else 1e-9
        stance_zmp = np.array([-stance_moment[1] / fz, stance_moment[0] / fz])
        return GroundReaction(
            zmp, stance_zmp, float(stance_force[2]), float(contact_n[2]), np.array(contact_n),
            point,
        )


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors (``np.cross`` costs ~20 % of a closed-loop run)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def build_frontal_dynamics(
    patient: Patient, exo: Exoskeleton | None = None, stance: str = "right", binding: str = "free"
) -> FrontalDynamics:
    """The switched dynamics of ``patient`` in ``exo`` standing on ``stance``."""
    exo = exo or Exoskeleton()
    name = f"frontal_{stance}"
    robot = robot_from_xml(build_urdf(name, patient, exo).xml, name)
    return FrontalDynamics(robot, exo.motor_time_constant_s, binding)
