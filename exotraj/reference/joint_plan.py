"""Joint references by a CasADi NLP solved with Ipopt ([0103]-[0110], issue "exotraj plan").

Transcription: the joint jerk is piecewise constant on a grid of ``interval_s``; each joint is
an exact triple integrator (angle, velocity, acceleration), so the plan can be sampled at any
output rate without interpolation error. At every grid node the NLP imposes, with the
Pinocchio-derived CasADi model:

- the centre of pressure of the STANCE foot's reaction inside its footplate shrunk by a margin,
  multiplied through by its vertical force (never divided, so the constraint stays smooth):
  (lo + margin) F_z <= -N_y <= (hi - margin) F_z along x, likewise along y. The ground
  reaction comes from the rate of change of momentum of every body (``SymbolicModel.zmp``);
  in double stance the bound free foot takes a contact force ``lambda`` (a decision variable,
  vertical component >= 0, inside a friction cone; ``foot_contact``), the stance foot the
  rest. With one foot (or the paired sagittal feet) on the ground, this is the ZMP itself;
- joint ranges, motor speed limits and ``torque_fraction`` of the motor torque limits (inverse
  dynamics + joint damping - J_foot^T lambda; the rest is the reserve of ``capability``);
- the keyframe angles the protocol states; rest (zero velocity and acceleration) at the start,
  the end and the ``rest`` nodes, and no motion at all through the ``still`` intervals (the
  holds; ``joint_motion``);
- the free foot's position where the protocol binds it (on its footplate in double stance,
  at its lift height above it in single stance);
- the torque of a PASSIVE joint (``JointProblem.passive``: frontal single stance, the stance
  ankle roll, [0074]) within +-``passive_torque_band_nm`` of zero: the same RNEA (+ damping)
  row as the motor limit, so the plan is dynamically feasible without that motor and contains
  the non-minimum-phase preparation of the free-foot lift itself.

It minimises, each term scaled to order one: the COG's deviation from the preview COG
reference along the plane's axis (``com_tracking_m``), each joint's deviation from the
minimum-jerk keyframe path weighted by the equilibrium strategy ([0110]: the strategy's joints
absorb the COG corrections, the others hold the keyframe path), the free foot's unbound
deviations, the load split of double stance (both feet's ankle roll torques,
``foot_contact.load_split_cost``), and the jerk (smoothness).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from exotraj.errors import InfeasiblePlan, PatientError
from exotraj.model.robot import Robot
from exotraj.model.symbolic import SymbolicModel
from exotraj.reference.capability import PLANNED_TORQUE_FRACTION, check_torque_fraction
from exotraj.reference.foot_contact import (
    FRICTION_COEFFICIENT,
    FootBinding,
    FootRows,
    foot_constraints,
    free_ankle_roll_moment,
    load_split_cost,
)
from exotraj.reference.joint_motion import MotionNodes, motion_nodes, motion_rows, rest_bounds
from exotraj.reference.joint_nodes import JointNodes
from exotraj.reference.nlp_diagnostics import noting_interrupts, worst_inequality

__all__ = ["FRICTION_COEFFICIENT", "FootBinding", "JointNodes", "JointPlanInfeasible",
           "JointPlanSettings", "JointProblem", "solve_joint_nlp"]

_G = 9.81


class JointPlanInfeasible(InfeasiblePlan):
    """Ipopt found no joint plan; where its last iterate violates an inequality the most.

    time_s: that node's time [s] (None if only equalities are violated); quantity: what it is
    (``centre of pressure x, toe side``, ``knee_pitch torque``); excess: by how much (metres of
    the centre of pressure, or a fraction of the motor's torque).
    """

    def __init__(self, message: str, *, time_s: float | None = None, quantity: str = "",
                 excess: float = 0.0) -> None:
        super().__init__(message, detail=message)
        self.time_s = time_s
        self.quantity = quantity
        self.excess = excess


@dataclass(frozen=True, slots=True)
class JointPlanSettings:
    """Settings of the joint-space NLP (SI units, radians).

    interval_s: grid step of the jerk [s]; zmp_margin_m: how far inside the footplate the
    centre of pressure must stay at the nodes [m]; com_tracking_m: COG deviation from its
    reference that costs one unit [m]; strategy_tight_rad / strategy_loose_rad: the same for
    the joints the strategy holds / frees [rad]; foot_tracking_m: the free foot's unbound
    deviation [m]; ankle_roll_torque_nm: each double-stance ankle roll torque that costs one
    unit [N m] (the load split, ``foot_contact``; 1 N m: under the clinical 2 N m and small
    next to the COG's 1 cm); jerk_scale_rad_s3: the jerk that costs one unit [rad/s^3];
    passive_torque_band_nm: the torque a passive joint may carry at the nodes [N m] (0.05:
    below the 0.5 N m EMG tone of the simulated patient and the joints' Coulomb-free
    damping at 0.1 rad/s; an exact zero makes Ipopt's multipliers stiff); torque_fraction:
    the fraction of each motor's limit the torques may use at the nodes [-], the rest a
    reserve for the closed loop (``exotraj.reference.capability``); tolerance,
    max_iterations and print_level (0 silent .. 5 every iteration): Ipopt's.
    """

    interval_s: float = 0.02
    zmp_margin_m: float = 0.01
    com_tracking_m: float = 0.01
    strategy_tight_rad: float = 0.05
    strategy_loose_rad: float = 0.5
    foot_tracking_m: float = 0.02
    ankle_roll_torque_nm: float = 1.0
    jerk_scale_rad_s3: float = 30.0
    passive_torque_band_nm: float = 0.05
    torque_fraction: float = PLANNED_TORQUE_FRACTION
    tolerance: float = 1e-8
    max_iterations: int = 500
    print_level: int = 0

    def __post_init__(self) -> None:
        for name in ("interval_s", "com_tracking_m", "strategy_tight_rad",
                     "strategy_loose_rad", "foot_tracking_m", "ankle_roll_torque_nm",
                     "jerk_scale_rad_s3",
                     "passive_torque_band_nm", "tolerance"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise PatientError(f"JointPlanSettings.{name}", value, "a number > 0")
        check_torque_fraction(self.torque_fraction, "JointPlanSettings.torque_fraction")
        if not 0.0 <= self.zmp_margin_m < 0.1:
            raise PatientError("JointPlanSettings.zmp_margin_m", self.zmp_margin_m,
                               "a margin in 0..0.1 m")


@dataclass(frozen=True, slots=True)
class JointProblem:
    """One joint-space planning problem on the NLP grid (n_nodes = duration / interval + 1).

    key_nodes: (n_keys,) node index of each keyframe, the first 0; key_mask: (n_keys, n) True
    for the angles to meet; key_rad: (n_keys, n); path: (angle, velocity, acceleration) of the
    minimum-jerk keyframe path at the nodes, (n_nodes, n) each (initial guess and strategy
    reference); com_axis: 0 (x, sagittal) or 1 (y, frontal); com_ref_m: (n_nodes,) COG
    reference along it [m]; support_x_m / support_y_m: the stance footplate [m]
    (``None`` = not constrained along y); loose: (n,) True for the strategy's joints;
    foot: the free foot binding, if any; fixed: (n_nodes, n) True where a joint is held at its
    path angle (as a variable bound: e.g. the bound free leg's sagittal joints in double
    stance, where a position constraint would be singular at the straight knee); passive:
    (n_nodes, n) True where a joint has no motor torque (its RNEA torque is bound to
    +-``JointPlanSettings.passive_torque_band_nm``); relaxed: (n_nodes, n) True where a
    joint's torque is priced (the seated legs: `exotraj.reference.seat`) instead of the
    contact force; rest: (n_nodes,) True where every joint is at rest (zero velocity and
    acceleration); still: (n_nodes - 1,) True for the intervals where nothing moves (a hold).
    """

    duration_s: float
    key_nodes: np.ndarray
    key_mask: np.ndarray
    key_rad: np.ndarray
    path: tuple[np.ndarray, np.ndarray, np.ndarray]
    com_axis: int
    com_ref_m: np.ndarray
    support_x_m: tuple[float, float]
    support_y_m: tuple[float, float] | None
    loose: np.ndarray
    foot: FootBinding | None = field(default=None)
    fixed: np.ndarray | None = None
    passive: np.ndarray | None = None
    relaxed: np.ndarray | None = None
    rest: np.ndarray | None = None
    still: np.ndarray | None = None


def _node_function(robot: Robot, sym: SymbolicModel, problem: JointProblem,
                   margin: float) -> ca.Function:
    """Per node: COG [m], foot position [m], stance-CoP margins (>= 0) [m], torques [-], the
    stance and the free ankle's roll torques [N m] (``foot_contact``)."""
    n = robot.nq
    q, v, a = ca.SX.sym("q", n), ca.SX.sym("v", n), ca.SX.sym("a", n)
    lam = ca.SX.sym("lambda", 3)
    _, force, moment, tau = sym.zmp(q, v, a)  # one Newton-Euler pass for both
    tau = tau + ca.DM(robot.damping_nms_rad) * v
    foot_pos = ca.SX.zeros(3)
    free_ankle = ca.SX.zeros(1)
    if problem.foot is not None:
        position, jacobian = sym.frame_position(problem.foot.frame)
        foot_pos = position(q)
        tau = tau - jacobian(q).T @ lam
        force = force - lam
        moment = moment - ca.cross(foot_pos, lam)
        ankle = sym.frame_point(problem.foot.frame, problem.foot.ankle_m)(q)
        free_ankle = free_ankle_roll_moment(foot_pos, ankle, lam)
    scale = robot.total_mass_kg * _G
    (xlo, xhi) = problem.support_x_m
    margins = [(-moment[1] - (xlo + margin) * force[2]) / scale,   # CoP x >= lo
               ((xhi - margin) * force[2] + moment[1]) / scale]    # CoP x <= hi
    if problem.support_y_m is not None:
        ylo, yhi = problem.support_y_m
        margins += [(moment[0] - (ylo + margin) * force[2]) / scale,  # CoP y >= lo
                    ((yhi - margin) * force[2] - moment[0]) / scale]  # CoP y <= hi
    return ca.Function("node", [q, v, a, lam],
                       [sym.com(q), foot_pos, ca.vertcat(*margins),
                        tau / ca.DM(robot.max_torque_nm), ca.vertcat(tau[0], free_ankle)])


def _check_nodes(problem: JointProblem, n: int, n_nodes: int) -> None:
    if np.shape(problem.path[0]) != (n_nodes, n) or np.shape(problem.com_ref_m) != (n_nodes,):
        raise ValueError(f"path and com_ref_m must be sampled on {n_nodes} nodes")  # caller's
    if problem.key_nodes[0] != 0 or not np.all(problem.key_mask[0]):
        raise ValueError("the first keyframe must be the whole start posture (t = 0)")


#: Weight of a relaxed joint's squared torque (a fraction of its motor): 20 N m of a seated
#: knee (a tenth of its motor) costs as much as a 1 cm COG tracking error.
RELAXED_TORQUE_WEIGHT = 100.0


def _tracking_cost(robot: Robot, problem: JointProblem, settings: JointPlanSettings,
                   x: ca.MX, u: ca.MX, lam: ca.MX, com: ca.MX, q_path: np.ndarray,
                   tau: ca.MX) -> ca.MX:
    """COG tracking + strategy-weighted joint path + jerk, and where some joints are relaxed
    (seated) their torques and the contact force elsewhere (module docstring; the frontal
    free foot's force is priced by the load split, ``foot_contact``)."""
    n = robot.nq
    weights = np.where(problem.loose, 1.0 / settings.strategy_loose_rad**2,
                       1.0 / settings.strategy_tight_rad**2)
    cost = (ca.sumsqr(com[problem.com_axis, :] - problem.com_ref_m[None, :])
            / settings.com_tracking_m**2
            + ca.sum1(ca.sum2((x[:n, :] - q_path.T) ** 2) * ca.DM(weights))
            + ca.sumsqr(u) / settings.jerk_scale_rad_s3**2)
    if problem.relaxed is None:
        return cost
    relaxed = np.asarray(problem.relaxed, dtype=bool)
    priced = ca.DM(np.tile((~relaxed.any(axis=1)).astype(float), (3, 1)))
    return (cost + ca.sumsqr(lam * priced) / (robot.total_mass_kg * _G) ** 2
            + RELAXED_TORQUE_WEIGHT * ca.sumsqr(tau * ca.DM(relaxed.T.astype(float))))




def _constraint_bounds(robot: Robot, problem: JointProblem, settings: JointPlanSettings,
                       n_eq: int, n_friction: int, n_margin: int,
                       n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """(lbg, ubg): equalities, friction and CoP margins >= 0, torques within ``torque_fraction``
    of the motor limits (a passive joint's within +-``passive_torque_band_nm``)."""
    n = robot.nq
    tau_ub = np.full((n_nodes, n), settings.torque_fraction)
    tau_lb = -tau_ub
    if problem.passive is not None:
        held = np.asarray(problem.passive, dtype=bool)
        if held.shape != (n_nodes, n):
            raise ValueError(f"passive must be (n_nodes, n_joints) = ({n_nodes}, {n})")
        band = np.broadcast_to(settings.passive_torque_band_nm / robot.max_torque_nm,
                               (n_nodes, n))
        tau_lb[held], tau_ub[held] = -band[held], band[held]
    lbg = np.concatenate([np.zeros(n_eq), np.zeros(n_friction), np.zeros(n_margin),
                          tau_lb.ravel()])
    ubg = np.concatenate([np.zeros(n_eq), np.full(n_friction, np.inf), np.full(n_margin, np.inf),
                          tau_ub.ravel()])
    return lbg, ubg


def _variable_bounds(robot: Robot, problem: JointProblem, q_path: np.ndarray, nodes: MotionNodes,
                     foot: FootRows) -> tuple[np.ndarray, np.ndarray]:
    """(lbx, ubx): joint ranges and motor speeds at the nodes (the ``fixed`` joints at their
    path), free jerks, the rest (``joint_motion.rest_bounds``), the contact force's bounds."""
    n = robot.nq
    state_lb = np.concatenate([robot.lower_rad, -robot.max_speed_rad_s, np.full(n, -np.inf)])
    state_ub = np.concatenate([robot.upper_rad, robot.max_speed_rad_s, np.full(n, np.inf)])
    lb_nodes = np.tile(state_lb, (len(nodes.rest), 1))
    ub_nodes = np.tile(state_ub, (len(nodes.rest), 1))
    if problem.fixed is not None:
        held = np.asarray(problem.fixed, dtype=bool)
        lb_nodes[:, :n][held] = q_path[held]
        ub_nodes[:, :n][held] = q_path[held]
    lb_jerk = np.full((len(nodes.still), n), -np.inf)
    ub_jerk = np.full((len(nodes.still), n), np.inf)
    rest_bounds(nodes, lb_nodes, ub_nodes, lb_jerk, ub_jerk, n)
    lbx = np.concatenate([lb_nodes.ravel(), lb_jerk.ravel(), foot.lam_lb.ravel(order="F")])
    ubx = np.concatenate([ub_nodes.ravel(), ub_jerk.ravel(), foot.lam_ub.ravel(order="F")])
    return lbx, ubx


def _make_solver(variables: ca.MX, cost: ca.MX, g: ca.MX, settings: JointPlanSettings
                 ) -> ca.Function:
    return ca.nlpsol("joint_plan", "ipopt", {"x": variables, "f": cost, "g": g}, {
        "print_time": False,
        "ipopt": {"print_level": settings.print_level, "sb": "yes", "tol": settings.tolerance,
                  "mu_strategy": "adaptive", "max_iter": settings.max_iterations,
                  "constr_viol_tol": 1e-9,
                  # METIS ordering: 3x faster factorizations than MUMPS's automatic choice
                  # on the frontal problems (12 s instead of 35 s for weight_shift).
                  "mumps_pivot_order": 5,
                  "print_timing_statistics": "yes" if settings.print_level >= 3 else "no"},
    })


def _initial_guess(robot: Robot, problem: JointProblem, h: float, n_nodes: int) -> np.ndarray:
    """The minimum-jerk path and its jerk; half the weight on the free foot where it touches."""
    q_path, v_path, a_path = (np.asarray(p, dtype=float) for p in problem.path)
    x0 = np.vstack([q_path.T, v_path.T, a_path.T])
    u0 = np.diff(a_path, axis=0).T / h
    lam0 = np.zeros((3, n_nodes))
    if problem.foot is not None:
        lam0[2, np.asarray(problem.foot.contact, dtype=bool)] = 0.5 * robot.total_mass_kg * _G
    return np.concatenate([x0.ravel(order="F"), u0.ravel(order="F"), lam0.ravel(order="F")])


def _unpack(sol: np.ndarray, n: int, n_int: int, n_nodes: int
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(angle, velocity, acceleration, jerk, contact force), each (samples, components)."""
    n_x = 3 * n * n_nodes
    xs = sol[:n_x].reshape((3 * n, n_nodes), order="F")
    us = sol[n_x:n_x + n * n_int].reshape((n, n_int), order="F")
    lams = sol[n_x + n * n_int:].reshape((3, n_nodes), order="F")
    return (xs[:n].T.copy(), xs[n:2 * n].T.copy(), xs[2 * n:].T.copy(), us.T.copy(),
            lams.T.copy())


def solve_joint_nlp(robot: Robot, sym: SymbolicModel, problem: JointProblem,
                    settings: JointPlanSettings) -> JointNodes:
    """Solve the joint NLP of ``problem`` (module docstring)."""
    start_build = time.perf_counter()
    h = settings.interval_s
    n = robot.nq
    n_int = int(round(problem.duration_s / h))
    n_nodes = n_int + 1
    _check_nodes(problem, n, n_nodes)
    q_path = np.asarray(problem.path[0], dtype=float)

    x = ca.MX.sym("x", 3 * n, n_nodes)
    u = ca.MX.sym("u", n, n_int)
    lam = ca.MX.sym("lambda", 3, n_nodes)
    node = _node_function(robot, sym, problem, settings.zmp_margin_m).map(n_nodes)
    com, foot_pos, margins, tau, ankles = node(x[:n, :], x[n:2 * n, :], x[2 * n:, :], lam)
    cost = _tracking_cost(robot, problem, settings, x, u, lam, com, q_path, tau)
    motion = motion_nodes(problem.rest, problem.still, n_nodes)
    constraints = motion_rows(motion, (problem.key_nodes, problem.key_mask, problem.key_rad),
                              problem.fixed, x, u, h)
    foot = foot_constraints(problem.foot, settings.foot_tracking_m, foot_pos, lam, n_nodes,
                            motion.follows)
    constraints += foot.constraints
    if problem.foot is not None and foot.cost is not None:
        cost = cost + foot.cost
        if problem.foot.lateral:  # a foot of the frontal models (not a seat): the load split
            cost = cost + load_split_cost(ankles, lam, problem.foot.contact,
                                          settings.ankle_roll_torque_nm,
                                          robot.total_mass_kg * _G)
    n_eq = sum(c.numel() for c in constraints) - foot.n_friction
    cost = cost / n_nodes
    constraints += [ca.vec(margins), ca.vec(tau)]
    lbg, ubg = _constraint_bounds(robot, problem, settings, n_eq, foot.n_friction,
                                  margins.numel(), n_nodes)
    lbx, ubx = _variable_bounds(robot, problem, q_path, motion, foot)
    solver = _make_solver(ca.veccat(x, u, lam), cost, ca.vertcat(*constraints), settings)
    build_time = time.perf_counter() - start_build

    w0 = _initial_guess(robot, problem, h, n_nodes)
    start = time.perf_counter()
    with noting_interrupts() as interrupted:
        result = solver(x0=np.clip(w0, lbx, ubx), lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    if interrupted:  # Ctrl-C or SIGTERM inside Ipopt: the user's, not an infeasible plan
        raise interrupted[0]
    solve_time = time.perf_counter() - start
    stats = solver.stats()
    status = str(stats.get("return_status", "unknown"))
    if not stats.get("success", False):
        when, quantity, excess = worst_inequality(
            np.array(result["g"]).ravel(), lbg, ubg, n_eq + foot.n_friction, margins.numel(),
            n_nodes, h, robot.joint_names)
        where = (f"; its last iterate violates the {quantity} bound the most, by {excess:.3g} "
                 f"at t = {when:.2f} s" if when is not None else "")
        raise JointPlanInfeasible(f"the joint-space NLP did not converge: Ipopt says {status} "
                                  f"after {stats.get('iter_count', '?')} iterations{where}",
                                  time_s=when, quantity=quantity, excess=excess)
    return JointNodes(h, *_unpack(np.array(result["x"]).ravel(), n, n_int, n_nodes), status,
                      int(stats.get("iter_count", -1)), build_time, solve_time)
