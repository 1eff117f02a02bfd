"""CasADi expressions built from a Pinocchio model's own data (the PyPI ``pin`` wheel has no
``pinocchio.casadi``): joint placements, axes, inertias and parents, nothing typed by hand.

``SymbolicModel(robot)`` gives named ``casadi.Function``s of the joint angles q [rad]:

- ``com(q) -> (3,)``: whole-body COG [m] (fixed feet included, as ``Robot.com``),
- ``com_jacobian(q) -> (3, n)`` [m/rad],
- ``frame_position(name)``: ``<name>_position(q) -> (3,)`` [m] and
  ``<name>_jacobian(q) -> (3, n)`` [m/rad] of any Pinocchio frame,
- ``gravity(q) -> (n,)``: generalized gravity [N m] (= ``pin.computeGeneralizedGravity``),
- ``inverse_dynamics(q, v, a) -> (n,), (n, n)``: joint torques [N m] and the mass matrix,
- ``zmp(q, v, a) -> (2,)``: the centre of pressure of the ground reaction on the floor plane
  z = 0 [m] (x, y), from the rate of change of linear and angular momentum of every body,
- ``link_attitudes(theta) -> (n,)``: the link attitudes of [0041] for a serial planar chain.

Only revolute joints (fixed axis, any direction) are supported: the models exotraj generates
and the user models it reads. The expressions are SX and small (tens of nodes per joint); call
``casadi.Function.buffer()`` or the ``fast`` wrappers in loops (``f(numpy)`` costs ~20 us).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pinocchio as pin

from exotraj.errors import ModelError
from exotraj.model.linear_plant import GRAVITY_M_S2
from exotraj.model.robot import Robot

__all__ = ["FastFunction", "SymbolicModel"]


def _axis(joint: pin.JointModel) -> np.ndarray:
    short = joint.shortname()
    fixed = {"JointModelRX": [1.0, 0, 0], "JointModelRY": [0, 1.0, 0], "JointModelRZ": [0, 0, 1.0]}
    if short in fixed:
        return np.array(fixed[short])
    if short == "JointModelRevoluteUnaligned":
        return np.array(joint.extract().axis, dtype=float)
    raise ModelError(f"joint type {short} is not supported (revolute joints only)")


def _rotation(axis: np.ndarray, angle: ca.SX) -> ca.SX:
    """Rodrigues' formula: rotation by ``angle`` about the unit ``axis``."""
    k = ca.SX(np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                        [-axis[1], axis[0], 0.0]]))
    return ca.SX.eye(3) + ca.sin(angle) * k + (1.0 - ca.cos(angle)) * (k @ k)


@dataclass(frozen=True)
class _Kinematics:
    rotations: list[ca.SX]  # world orientation of each joint frame
    positions: list[ca.SX]  # world position of each joint frame origin [m]


def _densified(function: ca.Function) -> ca.Function:
    """``function`` with dense outputs, built from the same kind of symbols (SX or MX)."""
    name = f"{function.name()}_dense"
    if function.is_a("SXFunction"):
        sx_inputs = function.sx_in()
        return ca.Function(name, sx_inputs, [ca.densify(e) for e in function.call(sx_inputs)])
    mx_inputs = function.mx_in()
    return ca.Function(name, mx_inputs, [ca.densify(e) for e in function.call(mx_inputs)])


class FastFunction:
    """A ``casadi.Function`` called through its pre-allocated buffer (no per-call allocation).

    ``f(x, ...)`` copies the inputs into the input buffers, evaluates, and returns the first
    output as a dense array of its shape (a vector for a column): a VIEW of the output buffer,
    overwritten by the next call — copy it if you keep it. ``outputs()`` gives all outputs.
    """

    def __init__(self, function: ca.Function) -> None:
        dense = _densified(function)
        self.function = function
        self._buffer, self._eval = dense.buffer()
        self._inputs = [np.zeros(dense.nnz_in(i)) for i in range(dense.n_in())]
        self._outputs = [np.zeros(dense.nnz_out(i)) for i in range(dense.n_out())]
        self._shapes = [(dense.size1_out(i), dense.size2_out(i)) for i in range(dense.n_out())]
        # casadi's stub lists the byte size as an argument; the binding takes it from the buffer.
        for i, arr in enumerate(self._inputs):
            self._buffer.set_arg(i, arr.data)  # type: ignore[call-arg]
        for i, arr in enumerate(self._outputs):
            self._buffer.set_res(i, arr.data)  # type: ignore[call-arg]
        self._result = self._view(0)

    def _view(self, i: int) -> np.ndarray:
        rows, cols = self._shapes[i]
        out = self._outputs[i]
        return out if cols == 1 else out.reshape((rows, cols), order="F")

    def __call__(self, *args: np.ndarray) -> np.ndarray:
        if len(args) != len(self._inputs):
            raise TypeError(f"{self.function.name()} takes {len(self._inputs)} inputs, "
                            f"got {len(args)}")
        for buf, arg in zip(self._inputs, args):  # noqa: B905 - lengths checked above
            buf[:] = arg if np.ndim(arg) == 1 else np.ravel(arg, order="F")
        self._eval()
        return self._result

    def evaluate(self) -> None:
        """Evaluate on the inputs already in ``inputs`` (the cheapest call)."""
        self._eval()

    @property
    def inputs(self) -> list[np.ndarray]:
        """The input buffers: write into them, then ``evaluate()``."""
        return self._inputs

    def outputs(self) -> list[np.ndarray]:
        """Views of every output of the last call."""
        return [self._view(i) for i in range(len(self._outputs))]


@dataclass
class SymbolicModel:
    """Named CasADi functions of a ``Robot`` (see the module docstring)."""

    robot: Robot
    q: ca.SX = field(init=False)
    _kin: _Kinematics = field(init=False)
    _cache: dict[str, ca.Function] = field(init=False, default_factory=dict)

    def __post_init__(self) -> None:
        self.q = ca.SX.sym("q", self.robot.nq)
        self._kin = self._forward_kinematics(self.q)

    # -- kinematics -------------------------------------------------------------------------
    def _forward_kinematics(self, q: ca.SX) -> _Kinematics:
        model = self.robot.model
        rotations: list[ca.SX] = [ca.SX.eye(3)]
        positions: list[ca.SX] = [ca.SX.zeros(3)]
        for i in range(1, model.njoints):
            joint = model.joints[i]
            parent = model.parents[i]
            placement = model.jointPlacements[i]
            rot_parent = rotations[parent] @ ca.SX(placement.rotation)
            pos = positions[parent] + rotations[parent] @ ca.SX(placement.translation)
            rotations.append(rot_parent @ _rotation(_axis(joint), q[joint.idx_q]))
            positions.append(pos)
        return _Kinematics(rotations, positions)

    def _body_coms(self) -> list[tuple[float, ca.SX]]:
        """(mass [kg], world COM [m]) of each moving body."""
        model = self.robot.model
        out = []
        for i in range(1, model.njoints):
            inertia = model.inertias[i]
            if inertia.mass <= 0.0:
                continue
            com = self._kin.positions[i] + self._kin.rotations[i] @ ca.SX(inertia.lever)
            out.append((float(inertia.mass), com))
        return out

    def _function(self, name: str, build) -> ca.Function:  # type: ignore[no-untyped-def]
        if name not in self._cache:
            self._cache[name] = build()
        return self._cache[name]

    def com_expr(self) -> ca.SX:
        total = self.robot.total_mass_kg
        acc = ca.SX(self.robot.fixed_mass_kg * self.robot.fixed_com_m)
        for mass, com in self._body_coms():
            acc = acc + mass * com
        return acc / total

    @property
    def com(self) -> ca.Function:
        return self._function("com", lambda: ca.Function(
            "com", [self.q], [self.com_expr()], ["q_rad"], ["com_m"]))

    @property
    def com_jacobian(self) -> ca.Function:
        return self._function("com_jacobian", lambda: ca.Function(
            "com_jacobian", [self.q], [ca.jacobian(self.com_expr(), self.q)], ["q_rad"],
            ["com_jacobian_m_rad"]))

    def frame_position(self, frame: str) -> tuple[ca.Function, ca.Function]:
        """``<frame>_position(q)`` [m] and ``<frame>_jacobian(q)`` [m/rad] of a model frame."""
        fid = self.robot.frame_id(frame)
        f = self.robot.model.frames[fid]
        # pin 3 calls it ``parent``, pin 4 ``parentJoint``.
        parent = getattr(f, "parentJoint", None)
        if parent is None:
            parent = f.parent
        pos = self._kin.positions[parent] + self._kin.rotations[parent] @ ca.SX(
            f.placement.translation)

        def build_pos() -> ca.Function:
            return ca.Function(f"{frame}_position", [self.q], [pos], ["q_rad"],
                               [f"{frame}_position_m"])

        def build_jac() -> ca.Function:
            return ca.Function(f"{frame}_jacobian", [self.q], [ca.jacobian(pos, self.q)],
                               ["q_rad"], [f"{frame}_jacobian_m_rad"])

        return (self._function(f"{frame}_position", build_pos),
                self._function(f"{frame}_jacobian", build_jac))

    def frame_point(self, frame: str, offset_m: np.ndarray) -> ca.Function:
        """``<frame>_point(q)``: the world position [m] of the point ``offset_m`` (3,) [m]
        given in the frame ``frame`` (e.g. the free ankle above the sole point)."""
        fid = self.robot.frame_id(frame)
        f = self.robot.model.frames[fid]
        parent = getattr(f, "parentJoint", None)
        if parent is None:
            parent = f.parent
        local = (np.asarray(f.placement.translation)
                 + np.asarray(f.placement.rotation) @ np.asarray(offset_m, dtype=float))
        pos = self._kin.positions[parent] + self._kin.rotations[parent] @ ca.SX(local)
        key = f"{frame}_point_" + "_".join(f"{x:.17g}" for x in np.ravel(offset_m))
        return self._function(key, lambda: ca.Function(
            f"{frame}_point", [self.q], [pos], ["q_rad"], [f"{frame}_point_m"]))

    # -- dynamics ---------------------------------------------------------------------------
    def potential_energy_expr(self) -> ca.SX:
        """Gravitational potential energy of the moving bodies [J] (z up, g = 9.81)."""
        energy = ca.SX(0.0)
        for mass, com in self._body_coms():
            energy = energy + mass * self._gravity() * com[2]
        return energy

    def _gravity(self) -> float:
        return float(-self.robot.model.gravity.linear[2])

    @property
    def gravity(self) -> ca.Function:
        """Generalized gravity g(q) = dV/dq [N m], as ``pin.computeGeneralizedGravity``."""
        return self._function("gravity", lambda: ca.Function(
            "gravity", [self.q], [ca.gradient(self.potential_energy_expr(), self.q)],
            ["q_rad"], ["gravity_nm"]))

    @property
    def zmp(self) -> ca.Function:
        """Centre of pressure of the ground reaction on the floor z = 0 [m]: (x, y), from the
        recursive Newton-Euler root wrench plus the welded feet's weight (the same numbers as
        ``zmp_momentum``, in about a third of the operations)."""
        def build() -> ca.Function:
            n = self.robot.nq
            v, a = ca.SX.sym("v", n), ca.SX.sym("a", n)
            tau, force, moment = self.rnea_expr(v, a)
            weight = ca.SX([0.0, 0.0, self.robot.fixed_mass_kg * self._gravity()])
            force = force + weight
            moment = moment + ca.cross(ca.SX(self.robot.fixed_com_m), weight)
            p = ca.vertcat(-moment[1] / force[2], moment[0] / force[2])
            return ca.Function("zmp", [self.q, v, a], [p, force, moment, tau],
                               ["q_rad", "v_rad_s", "a_rad_s2"],
                               ["zmp_m", "ground_force_n", "ground_moment_nm", "tau_nm"])

        return self._function("zmp", build)

    @property
    def zmp_momentum(self) -> ca.Function:
        """Centre of pressure of the ground reaction on the floor z = 0 [m]: (x, y).

        With every body's COM c_i, acceleration a_i, inertia I_i and angular velocity w_i, the
        ground must supply F = sum m_i (a_i - g) and, about the world origin,
        N = sum c_i x m_i (a_i - g) + d/dt(R_i I_i R_i^T w_i). The point on the floor where
        the horizontal moment vanishes is p_x = -N_y / F_z, p_y = N_x / F_z ([0098]-[0102]).
        The fixed feet only add their weight.
        """
        def build() -> ca.Function:
            model = self.robot.model
            n = self.robot.nq
            v = ca.SX.sym("v", n)
            a = ca.SX.sym("a", n)
            g_vec = ca.SX([0.0, 0.0, -self._gravity()])
            force = ca.SX.zeros(3)
            moment = ca.SX.zeros(3)
            fixed_weight = -self.robot.fixed_mass_kg * g_vec
            force += fixed_weight
            moment += ca.cross(ca.SX(self.robot.fixed_com_m), fixed_weight)
            for i in range(1, model.njoints):
                inertia = model.inertias[i]
                if inertia.mass <= 0.0:
                    continue
                rot = self._kin.rotations[i]
                com = self._kin.positions[i] + rot @ ca.SX(inertia.lever)
                vel = ca.jtimes(com, self.q, v)
                acc = ca.jtimes(com, self.q, a) + ca.jtimes(vel, self.q, v)
                omega = self._angular_velocity(i, v)
                inertia_world = rot @ ca.SX(inertia.inertia) @ rot.T
                ang_mom = inertia_world @ omega
                d_ang_mom = ca.jtimes(ang_mom, self.q, v) + ca.jtimes(ang_mom, v, a)
                lin = inertia.mass * (acc - g_vec)
                force += lin
                moment += ca.cross(com, lin) + d_ang_mom
            p = ca.vertcat(-moment[1] / force[2], moment[0] / force[2])
            return ca.Function("zmp_momentum", [self.q, v, a], [p, force, moment],
                               ["q_rad", "v_rad_s", "a_rad_s2"],
                               ["zmp_m", "ground_force_n", "ground_moment_nm"])

        return self._function("zmp_momentum", build)

    def _angular_velocity(self, i: int, v: ca.SX) -> ca.SX:
        """World angular velocity of body i: the sum of its ancestors' joint axes x rates."""
        model = self.robot.model
        omega = ca.SX.zeros(3)
        j = i
        while j > 0:
            omega += self._kin.rotations[j] @ ca.SX(_axis(model.joints[j])) * \
                v[model.joints[j].idx_v]
            j = model.parents[j]
        return omega

    def rnea_expr(self, v: ca.SX, a: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        """Recursive Newton-Euler with gravity, in each joint's frame (Featherstone's spatial
        algebra with Pinocchio's placements). Returns the joint torques [N m] and the wrench
        the ground must supply to the moving chain, in the world frame about its origin:
        force [N] and moment [N m]."""
        model = self.robot.model
        nj = model.njoints
        g_world = ca.SX(np.array(model.gravity.linear))
        lin: list[ca.SX] = [ca.SX.zeros(3)] * nj   # spatial velocity, linear part
        ang: list[ca.SX] = [ca.SX.zeros(3)] * nj
        acc_lin: list[ca.SX] = [-g_world] + [ca.SX.zeros(3)] * (nj - 1)  # a_0 = -g
        acc_ang: list[ca.SX] = [ca.SX.zeros(3)] * nj
        rot_local: list[ca.SX] = [ca.SX.eye(3)] * nj
        pos_local: list[ca.SX] = [ca.SX.zeros(3)] * nj
        force: list[ca.SX] = [ca.SX.zeros(3)] * nj
        torque: list[ca.SX] = [ca.SX.zeros(3)] * nj
        for i in range(1, nj):
            joint = model.joints[i]
            parent = model.parents[i]
            placement = model.jointPlacements[i]
            axis = ca.SX(_axis(joint))
            qi, vi, ai = self.q[joint.idx_q], v[joint.idx_v], a[joint.idx_v]
            rot = ca.SX(placement.rotation) @ _rotation(_axis(joint), qi)  # child in parent
            pos = ca.SX(placement.translation)
            rot_local[i], pos_local[i] = rot, pos
            # Motion from the parent frame into this joint's frame, plus the joint's own.
            w = rot.T @ ang[parent]
            u = rot.T @ (lin[parent] - ca.cross(pos, ang[parent]))
            dw = rot.T @ acc_ang[parent]
            du = rot.T @ (acc_lin[parent] - ca.cross(pos, acc_ang[parent]))
            ang[i] = w + axis * vi
            lin[i] = u
            acc_ang[i] = dw + axis * ai + ca.cross(ang[i], axis * vi)
            acc_lin[i] = du + ca.cross(lin[i], axis * vi)
            inertia = model.inertias[i]
            m, c = float(inertia.mass), ca.SX(inertia.lever)
            i_c = ca.SX(inertia.inertia)
            # Spatial inertia times motion, at the joint origin (h = I v, f = I a + v x* h).
            h_lin = m * (lin[i] + ca.cross(ang[i], c))
            h_ang = i_c @ ang[i] + ca.cross(c, h_lin)
            f_lin = m * (acc_lin[i] + ca.cross(acc_ang[i], c))
            f_ang = i_c @ acc_ang[i] + ca.cross(c, f_lin)
            force[i] = f_lin + ca.cross(ang[i], h_lin)
            torque[i] = f_ang + ca.cross(ang[i], h_ang) + ca.cross(lin[i], h_lin)
        tau = [ca.SX(0.0)] * self.robot.nq
        for i in range(nj - 1, 0, -1):
            joint = model.joints[i]
            tau[joint.idx_v] = ca.dot(ca.SX(_axis(joint)), torque[i])
            parent = model.parents[i]
            f_parent = rot_local[i] @ force[i]
            n_parent = rot_local[i] @ torque[i] + ca.cross(pos_local[i], f_parent)
            force[parent] = force[parent] + f_parent
            torque[parent] = torque[parent] + n_parent
        # force[0] / torque[0]: the wrench the universe applies, in the world frame at 0.
        return ca.vertcat(*tau), force[0], torque[0]

    @property
    def inverse_dynamics(self) -> ca.Function:
        """tau = M(q) a + C(q, v) v + g(q) [N m] (rigid bodies; as ``pin.rnea``) by recursive
        Newton-Euler, and M = d tau / d a [kg m^2]."""
        def build() -> ca.Function:
            n = self.robot.nq
            v = ca.SX.sym("v", n)
            a = ca.SX.sym("a", n)
            tau = self.rnea_expr(v, a)[0]
            mass = ca.jacobian(tau, a)
            return ca.Function("inverse_dynamics", [self.q, v, a], [tau, mass],
                               ["q_rad", "v_rad_s", "a_rad_s2"], ["tau_nm", "mass_kg_m2"])

        return self._function("inverse_dynamics", build)

    @property
    def link_attitudes(self) -> ca.Function:
        """q_i = theta_1 + ... + theta_i for a serial planar chain ([0024], [0041])."""
        theta = ca.SX.sym("theta", self.robot.nq)
        return self._function("link_attitudes", lambda: ca.Function(
            "link_attitudes", [theta], [ca.cumsum(theta)], ["theta_rad"], ["q_link_rad"]))

    def fast(self, function: ca.Function) -> FastFunction:
        """A buffered wrapper of one of these functions, for loops."""
        return FastFunction(function)


def standard_gravity() -> float:
    """The g the generated models use [m/s^2] (Pinocchio's default, 9.81)."""
    return GRAVITY_M_S2
