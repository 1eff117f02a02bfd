"""Joint references by a CasADi NLP solved with Ipopt ([0103]-[0110], issue "exotraj plan").

Transcription: the joint jerk is piecewise constant on a grid of ``interval_s``; each joint is
an exact triple integrator (angle, velocity, acceleration), so the plan can be sampled at any
output rate without interpolation error. At every grid node the NLP imposes, with the
Pinocchio-derived CasADi model:

- the exact multibody ZMP inside the support region shrunk by a margin, multiplied through by
  the vertical reaction F_z (never divided, so the constraint stays smooth):
  (lo + margin) F_z <= -N_y <= (hi - margin) F_z;
- joint ranges, motor speed limits and motor torque limits (inverse dynamics + joint damping);
- the keyframes at the end of every phase, the start at rest, the end at rest.

It minimises, each term scaled to order one: the COG's deviation from the preview COG
reference (``com_tracking_m``), the deviation of each joint from the minimum-jerk keyframe
path weighted by the equilibrium strategy ([0110]: the ankle strategy lets the ankle absorb the
COG corrections and holds knee and hip to the keyframe path; the hip strategy the reverse),
and the jerk (smoothness).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from exotraj.errors import InfeasiblePlan, PatientError
from exotraj.model.robot import Robot
from exotraj.model.symbolic import SymbolicModel

__all__ = ["STRATEGIES", "JointNodes", "JointPlanSettings", "solve_joint_nlp"]

STRATEGIES = ("ankle", "hip")


@dataclass(frozen=True, slots=True)
class JointPlanSettings:
    """Settings of the joint-space NLP (SI units, radians).

    interval_s: grid step of the jerk [s]; zmp_margin_m: how far inside the support region the
    ZMP must stay at the nodes [m]; com_tracking_m: COG deviation from its reference that costs
    as much as one unit [m]; strategy_tight_rad / strategy_loose_rad: the same for the joints
    the strategy holds / frees [rad]; jerk_scale_rad_s3: the jerk that costs one unit
    [rad/s^3]; tolerance and max_iterations: Ipopt's.
    """

    interval_s: float = 0.02
    zmp_margin_m: float = 0.01
    com_tracking_m: float = 0.01
    strategy_tight_rad: float = 0.05
    strategy_loose_rad: float = 0.5
    jerk_scale_rad_s3: float = 30.0
    tolerance: float = 1e-8
    max_iterations: int = 500

    def __post_init__(self) -> None:
        for name in (
            "interval_s",
            "com_tracking_m",
            "strategy_tight_rad",
            "strategy_loose_rad",
            "jerk_scale_rad_s3",
            "tolerance",
        ):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise PatientError(f"JointPlanSettings.{name}", value, "a number > 0")
        if not 0.0 <= self.zmp_margin_m < 0.1:
            raise PatientError(
                "JointPlanSettings.zmp_margin_m", self.zmp_margin_m, "a margin in 0..0.1 m"
            )


@dataclass(frozen=True, slots=True)
class JointNodes:
    """The NLP's solution on its grid: states (n_nodes, n_joints) and jerk (n_intervals, n)."""

    interval_s: float
    angle_rad: np.ndarray
    velocity_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray
    jerk_rad_s3: np.ndarray
    status: str
    iterations: int
    build_time_s: float
    solve_time_s: float

    def sample(self, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact angle, velocity and acceleration at ``time_s`` (piecewise-constant jerk)."""
        t = np.asarray(time_s, dtype=float)
        n_int = self.jerk_rad_s3.shape[0]
        k = np.clip(np.floor(t / self.interval_s + 1e-9).astype(int), 0, n_int - 1)
        tau = (t - k * self.interval_s)[:, None]
        q, v, a, j = (
            self.angle_rad[k],
            self.velocity_rad_s[k],
            self.acceleration_rad_s2[k],
            self.jerk_rad_s3[k],
        )
        return (
            q + tau * v + tau**2 / 2 * a + tau**3 / 6 * j,
            v + tau * a + tau**2 / 2 * j,
            a + tau * j,
        )


def _integrator(n: int, h: float) -> tuple[np.ndarray, np.ndarray]:
    eye, zero = np.eye(n), np.zeros((n, n))
    a = np.block([[eye, h * eye, h**2 / 2 * eye], [zero, eye, h * eye], [zero, zero, eye]])
    b = np.vstack([h**3 / 6 * eye, h**2 / 2 * eye, h * eye])
    return a, b


def _node_function(robot: Robot, sym: SymbolicModel) -> ca.Function:
    """Per node: COG x [m], the two scaled ZMP margins [m] and scaled torques [-]."""
    n = robot.nq
    q, v, a = ca.SX.sym("q", n), ca.SX.sym("v", n), ca.SX.sym("a", n)
    lo, hi = ca.SX.sym("lo"), ca.SX.sym("hi")
    _, force, moment = sym.zmp(q, v, a)
    weight = robot.total_mass_kg * 9.81
    zmp_lo = (-moment[1] - lo * force[2]) / weight  # >= 0 <=> ZMP x >= lo
    zmp_hi = (hi * force[2] + moment[1]) / weight  # >= 0 <=> ZMP x <= hi
    tau = sym.inverse_dynamics(q, v, a)[0] + ca.DM(robot.damping_nms_rad) * v
    com_x = sym.com(q)[0]
    return ca.Function(
        "node", [q, v, a, lo, hi], [com_x, zmp_lo, zmp_hi, tau / ca.DM(robot.max_torque_nm)]
    )


def solve_joint_nlp(
    robot: Robot,
    sym: SymbolicModel,
    *,
    duration_s: float,
    keyframe_times_s: np.ndarray,
    keyframes_rad: np.ndarray,
    guess: tuple[np.ndarray, np.ndarray, np.ndarray],
    com_ref_x_m: np.ndarray,
    support_m: tuple[float, float],
    strategy: str,
    settings: JointPlanSettings = JointPlanSettings(),
) -> JointNodes:
    """Solve the joint NLP (module docstring). Sampled inputs are on the grid nodes.

    keyframe_times_s / keyframes_rad: the postures to meet exactly, the first at t = 0 (the
    start); guess: the minimum-jerk keyframe path (angle, velocity, acceleration) at the
    nodes, the initial guess and the strategy's reference; com_ref_x_m: (n_nodes,) COG
    reference [m].
    """
    if strategy not in STRATEGIES:
        raise PatientError("strategy", strategy, f"one of {', '.join(STRATEGIES)}")
    start_build = time.perf_counter()
    h = settings.interval_s
    n = robot.nq
    n_int = int(round(duration_s / h))
    n_nodes = n_int + 1
    q_guess, v_guess, a_guess = (np.asarray(g, dtype=float) for g in guess)
    if q_guess.shape != (n_nodes, n) or np.shape(com_ref_x_m) != (n_nodes,):
        raise ValueError(f"guess and com_ref_x_m must be sampled on {n_nodes} nodes")
    key_nodes = np.round(np.asarray(keyframe_times_s) / h).astype(int)
    if key_nodes[0] != 0:
        raise ValueError("the first keyframe must be the start posture (t = 0)")

    x = ca.MX.sym("x", 3 * n, n_nodes)
    u = ca.MX.sym("u", n, n_int)
    p_ref = ca.MX.sym("com_ref", 1, n_nodes)
    p_path = ca.MX.sym("path", n, n_nodes)
    p_keys = ca.MX.sym("keys", n, len(key_nodes))
    a_mat, b_mat = _integrator(n, h)
    node = _node_function(robot, sym).map(n_nodes)
    lo, hi = support_m[0] + settings.zmp_margin_m, support_m[1] - settings.zmp_margin_m
    com_x, zmp_lo, zmp_hi, tau = node(x[:n, :], x[n : 2 * n, :], x[2 * n :, :], lo, hi)

    tight, loose = 1.0 / settings.strategy_tight_rad**2, 1.0 / settings.strategy_loose_rad**2
    weights = np.full(n, tight)
    weights[0 if strategy == "ankle" else n - 1] = loose  # the joint that absorbs corrections
    dev = x[:n, :] - p_path
    cost = (
        ca.sumsqr(com_x - p_ref) / settings.com_tracking_m**2
        + ca.sum1(ca.sum2(dev**2) * ca.DM(weights))
        + ca.sumsqr(u) / settings.jerk_scale_rad_s3**2
    ) / n_nodes

    constraints = [
        ca.vec(x[:, 1:] - (ca.DM(a_mat) @ x[:, :-1] + ca.DM(b_mat) @ u)),  # dynamics
        x[n:, 0],  # start at rest
        x[n:, -1],  # end at rest
        ca.vec(x[:n, key_nodes] - p_keys),  # keyframes
        ca.vec(zmp_lo),
        ca.vec(zmp_hi),
        ca.vec(tau),
    ]
    n_eq = 3 * n * n_int + 2 * n + 2 * n + n * len(key_nodes)
    g = ca.vertcat(*constraints)
    lbg = np.concatenate([np.zeros(n_eq), np.zeros(2 * n_nodes), -np.ones(n * n_nodes)])
    ubg = np.concatenate([np.zeros(n_eq), np.full(2 * n_nodes, np.inf), np.ones(n * n_nodes)])

    lbx_x = np.tile(
        np.concatenate([robot.lower_rad, -robot.max_speed_rad_s, np.full(n, -np.inf)])[:, None],
        (1, n_nodes),
    )
    ubx_x = np.tile(
        np.concatenate([robot.upper_rad, robot.max_speed_rad_s, np.full(n, np.inf)])[:, None],
        (1, n_nodes),
    )
    w = ca.veccat(x, u)
    p = ca.veccat(p_ref, p_path, p_keys)
    solver = ca.nlpsol(
        "joint_plan",
        "ipopt",
        {"x": w, "p": p, "f": cost, "g": g},
        {
            "expand": False,
            "print_time": False,
            "ipopt": {
                "print_level": 0,
                "sb": "yes",
                "tol": settings.tolerance,
                "mu_strategy": "adaptive",
                "max_iter": settings.max_iterations,
                "constr_viol_tol": 1e-9,
            },
        },
    )
    build_time = time.perf_counter() - start_build

    x0 = np.vstack([q_guess.T, v_guess.T, a_guess.T])
    u0 = np.diff(a_guess, axis=0).T / h
    keys = np.asarray(keyframes_rad, dtype=float).T
    params = np.concatenate(
        [np.ravel(com_ref_x_m), q_guess.T.ravel(order="F"), keys.ravel(order="F")]
    )
    start = time.perf_counter()
    result = solver(
        x0=np.concatenate([x0.ravel(order="F"), u0.ravel(order="F")]),
        p=params,
        lbx=np.concatenate([lbx_x.ravel(order="F"), np.full(n * n_int, -np.inf)]),
        ubx=np.concatenate([ubx_x.ravel(order="F"), np.full(n * n_int, np.inf)]),
        lbg=lbg,
        ubg=ubg,
    )
    solve_time = time.perf_counter() - start
    stats = solver.stats()
    status = str(stats.get("return_status", "unknown"))
    if not stats.get("success", False):
        raise InfeasiblePlan(
            f"the joint-space NLP did not converge: Ipopt says {status} after "
            f"{stats.get('iter_count', '?')} iterations"
        )
    sol = np.array(result["x"]).ravel()
    xs = sol[: 3 * n * n_nodes].reshape((3 * n, n_nodes), order="F")
    us = sol[3 * n * n_nodes :].reshape((n, n_int), order="F")
    return JointNodes(
        h,
        xs[:n].T.copy(),
        xs[n : 2 * n].T.copy(),
        xs[2 * n :].T.copy(),
        us.T.copy(),
        status,
        int(stats.get("iter_count", -1)),
        build_time,
        solve_time,
    )
