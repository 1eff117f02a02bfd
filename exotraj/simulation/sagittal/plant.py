"""The simulated plant: Pinocchio forward dynamics, motor lag, and the ground reaction.

Mechanics: theta'' = aba(theta, theta', tau - D theta') with tau = C_m + C_o + t (motor,
patient and disturbance torques [N m]), full Coriolis and gravity, integrated by classical RK4
over each sample h. Motors: T C_m' = sat(u) - C_m with the command u held over the sample
(zero-order hold), solved exactly: C_m(t) = u + (C_m(0) - u) exp(-t/T), which gives RK4 the
motor torque at its stages t, t + h/2, t + h.

Ground reaction (the feet are welded to the footplate on the floor z = 0). The moving bodies
(mass m, COG acceleration c'') receive through the first joint (the ankle, at A = (x_A, 0,
z_A) above the floor) the force f = m (c'' + g e_z) and, about the joint axis y, the moment
tau_1 = C_m1 + C_o1 + t_1 - beta_1 theta'_1 (what drives the joint). The footplate carries
that and the welded feet (mass m_f at x_f), so the ground's force is F = f + m_f g e_z and its
moment about the origin, along y, N_y = tau_1 + z_A f_x - x_A f_z - m_f g x_f. The ZMP is

    p = -N_y / F_z = -(C_m1 + C_o1 + t_1 - beta_1 theta'_1 + z_A F_x - x_A f_z - m_f g x_f) / F_z,

the patent's p = -(C_m1 + C_o1)/F_z ([0102]) plus the terms that reading leaves out: the joint
damping, the floor being z_A (the ankle height) below the axis, and the feet's own weight.

With a chair (``seat``), the seat's contact on the thighs (``seat_contact.SeatContact``)
takes the force f_s: the ankle then carries f - f_s, and the ZMP above is the FEET's centre of
pressure (the footplate tips about its edges); ``whole_zmp_m`` is the whole ground
reaction's (feet and seat), ``seated`` whether the seat's contact is made.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from exotraj.model import GRAVITY_M_S2, Robot, Seat
from exotraj.simulation.sagittal.seat_contact import SeatContact

__all__ = ["MultibodyPlant"]


class MultibodyPlant:
    """The numeric plant of ``robot`` sampled at ``dt_s`` [s] (module docstring)."""

    def __init__(self, robot: Robot, motor_time_constant_s: float, dt_s: float,
                 seat: Seat | None = None, q0: np.ndarray | None = None) -> None:
        self.robot = robot
        self.seat = None if seat is None else SeatContact(robot, seat, np.asarray(q0))
        self.whole_zmp_m = 0.0
        self.dt_s = dt_s
        self._model = robot.model
        self._data = robot.model.createData()
        self._damping = np.array(robot.damping_nms_rad)
        self._half = math.exp(-0.5 * dt_s / motor_time_constant_s)
        self._full = math.exp(-dt_s / motor_time_constant_s)
        placement = robot.model.jointPlacements[1].translation
        self.ankle_x_m, self.ankle_z_m = float(placement[0]), float(placement[2])
        self._m_moving = robot.total_mass_kg - robot.fixed_mass_kg
        self._feet_weight = robot.fixed_mass_kg * GRAVITY_M_S2
        self._feet_moment = self._feet_weight * float(robot.fixed_com_m[0])
        self._total = robot.total_mass_kg
        fixed_com = robot.fixed_mass_kg * np.asarray(robot.fixed_com_m) / self._total
        self._fixed_com_x, self._fixed_com_z = float(fixed_com[0]), float(fixed_com[2])
        self._ankle_damping = float(self._damping[0])
        # what ``ground_reaction`` reads, unpacked at once
        self._reaction_constants = (
            self._m_moving, self._m_moving / self._total, self.ankle_x_m, self.ankle_z_m,
            self._feet_weight, self._feet_moment, self._ankle_damping, self._fixed_com_x,
            self._fixed_com_z)
        zero = np.zeros(robot.nq)
        pin.centerOfMass(self._model, self._data, zero, zero, zero)
        self._com, self._acom = self._data.com[0], self._data.acom[0]

    @property
    def seated(self) -> bool:
        """True while the seat's contact is made."""
        return self.seat is not None and self.seat.active

    def tips(self, feet_zmp_m: float, lo: float, hi: float) -> bool:
        """Whether the support is lost this sample: on the feet alone, the feet's ZMP outside
        the footplate ``lo``..``hi`` [m]; seated, the whole reaction's ZMP outside the combined
        support of seat and feet (from the seat's contact to the toe edge)."""
        if self.seat is not None and self.seat.active:
            back = min(lo, float(self.seat.anchor[0]))
            return not back <= self.whole_zmp_m <= hi
        return feet_zmp_m < lo or feet_zmp_m > hi

    def acceleration(self, q: np.ndarray, v: np.ndarray, torque: np.ndarray) -> np.ndarray:
        """theta'' [rad/s^2] under the joint torque ``torque`` (before damping) [N m]; with a
        seat, decides its contact for the sample (released if it would pull)."""
        seat = self.seat
        if seat is not None and seat.active:
            acc, force = seat.constrained(q, v, torque - self._damping * v)
            if force[1] >= 0.0:
                seat.force = force
                return acc
            seat.active = False
        if seat is not None:
            seat.force = np.zeros(2)
        return pin.aba(self._model, self._data, q, v, torque - self._damping * v)

    def _stage(self, q: np.ndarray, v: np.ndarray, torque: np.ndarray) -> np.ndarray:
        """theta'' at an RK4 stage, in the sample's contact mode (torque after damping)."""
        if self.seat is not None and self.seat.active:
            return self.seat.constrained(q, v, torque)[0]
        return pin.aba(self._model, self._data, q, v, torque)

    def ground_reaction(self, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                        ankle_torque_nm: float) -> tuple[float, float, float, float, float]:
        """(ZMP x [m], F_x [N], F_z [N], whole-body COG x, z [m]) at the state (q, v, a);
        ``ankle_torque_nm`` = C_m1 + C_o1 + t_1 (before damping)."""
        pin.centerOfMass(self._model, self._data, q, v, a)
        # live views of Pinocchio's data, updated in place
        com_x, _, com_z = self._com.tolist()
        acc_x, _, acc_z = self._acom.tolist()
        m, share, ankle_x, ankle_z, feet_weight, feet_moment, ankle_damping, fixed_x, fixed_z = \
            self._reaction_constants
        fx = m * acc_x
        fz_moving = m * (acc_z + GRAVITY_M_S2)
        seat = self.seat
        if seat is not None:  # the seat's share of the moving bodies' weight and inertia
            fx -= seat.force.item(0)
            fz_moving -= seat.force.item(1)
        fz = fz_moving + feet_weight
        tau_1 = ankle_torque_nm - ankle_damping * v.item(0)
        n_y = tau_1 + ankle_z * fx - ankle_x * fz_moving - feet_moment
        self.whole_zmp_m = -n_y / fz
        if seat is not None:
            seat.record(q)
            self.whole_zmp_m = seat.whole_zmp(q, -n_y / fz, fz)
        return (-n_y / fz, fx, fz, com_x * share + fixed_x, com_z * share + fixed_z)

    def step(self, q: np.ndarray, v: np.ndarray, motor: np.ndarray, command: np.ndarray,
             other: np.ndarray, a1: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One RK4 sample from (q, v, C_m) with the command u and the other torques held;
        ``a1`` = theta'' at the start (``acceleration(q, v, motor + other)``). Returns the new
        (q, v, C_m)."""
        h, hh = self.dt_s, 0.5 * self.dt_s
        model, data, damping = self._model, self._data, self._damping
        gap = motor - command
        mid = command + gap * self._half + other
        end = command + gap * self._full + other
        q2 = q + hh * v
        v2 = v + hh * a1
        stage = self._stage if self.seat is not None else (
            lambda q_, v_, t_: pin.aba(model, data, q_, v_, t_))
        a2 = stage(q2, v2, mid - damping * v2)
        q3 = q + hh * v2
        v3 = v + hh * a2
        a3 = stage(q3, v3, mid - damping * v3)
        q4 = q + h * v3
        v4 = v + h * a3
        a4 = stage(q4, v4, end - damping * v4)
        h6 = h / 6.0
        q_new, v_new = q + h6 * (v + 2.0 * (v2 + v3) + v4), v + h6 * (a1 + 2.0 * (a2 + a3) + a4)
        if self.seat is not None and not self.seat.active:
            v_new = self.seat.touchdown(q_new, v_new)
        return q_new, v_new, command + gap * self._full
