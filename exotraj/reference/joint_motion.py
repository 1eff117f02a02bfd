"""The joint NLP's motion rows (``joint_plan``): the triple integrators, rest and stillness.

Each joint is an exact triple integrator of a jerk constant on each interval. The start and
the end are at rest (zero velocity and acceleration), as are the ``rest`` nodes; through a
``still`` interval (a hold) nothing moves: its jerk is zero and its nodes at rest, bounds on
the variables. The rows this makes identically true are left out, not repeated: a still
interval keeps only its angle rows (the angle after it equals the angle before), minus those
of joints the bounds already fix at both ends, and a node after a still interval takes no
keyframe or foot-position row (its posture is its predecessor's). Ipopt needs equality rows
that are independent: a hold's duplicated rows made it crawl (more equalities than free
variables, step sizes 1e-2 for hundreds of iterations, measured on weight_shift).
"""

from __future__ import annotations

from typing import Protocol

import casadi as ca
import numpy as np

__all__ = ["MotionNodes", "motion_nodes", "motion_rows", "rest_bounds"]


class _Problem(Protocol):  # the fields of ``joint_plan.JointProblem`` read here
    key_nodes: np.ndarray
    key_mask: np.ndarray
    key_rad: np.ndarray
    fixed: np.ndarray | None
    rest: np.ndarray | None
    still: np.ndarray | None


class MotionNodes:
    """Per node of one problem: ``rest`` (n_nodes,) zero velocity and acceleration (the start,
    the end, the ``rest`` nodes, both ends of every still interval); ``follows`` (n_nodes,)
    the node ends a still interval; ``still`` (n_intervals,)."""

    __slots__ = ("follows", "rest", "still")

    def __init__(self, rest: np.ndarray, follows: np.ndarray, still: np.ndarray) -> None:
        self.rest, self.follows, self.still = rest, follows, still


def motion_nodes(problem: _Problem, n_nodes: int) -> MotionNodes:
    """The rest and still nodes of ``problem`` on its ``n_nodes`` nodes."""
    still = np.zeros(n_nodes - 1, dtype=bool)
    if problem.still is not None:
        still |= np.asarray(problem.still, dtype=bool)
    rest = np.zeros(n_nodes, dtype=bool)
    if problem.rest is not None:
        rest |= np.asarray(problem.rest, dtype=bool)
    rest[[0, -1]] = True
    rest[:-1] |= still
    rest[1:] |= still
    return MotionNodes(rest, np.r_[False, still], still)


def _integrator(n: int, h: float) -> tuple[np.ndarray, np.ndarray]:
    eye, zero = np.eye(n), np.zeros((n, n))
    a = np.block([[eye, h * eye, h**2 / 2 * eye], [zero, eye, h * eye], [zero, zero, eye]])
    b = np.vstack([h**3 / 6 * eye, h**2 / 2 * eye, h * eye])
    return a, b


def motion_rows(problem: _Problem, nodes: MotionNodes, x: ca.MX, u: ca.MX, n: int,
                h: float) -> list[ca.MX]:
    """The equality rows (= 0): the triple integrators (a still interval's angle rows only,
    but those of joints fixed at both its ends), the keyframe angles not after a still
    interval. The rest itself is the variables' bounds (``rest_bounds``)."""
    a_mat, b_mat = _integrator(n, h)
    keep = np.ones((3 * n, len(nodes.still)), dtype=bool)
    keep[n:, nodes.still] = False
    if problem.fixed is not None:
        fixed = np.asarray(problem.fixed, dtype=bool)
        both = (fixed[:-1] & fixed[1:]).T  # (n, n_intervals)
        keep[:n, nodes.still] &= ~both[:, nodes.still]
    residual = ca.vec(x[:, 1:] - (ca.DM(a_mat) @ x[:, :-1] + ca.DM(b_mat) @ u))
    constraints = [residual[np.flatnonzero(keep.ravel(order="F")).tolist()]]
    rows, cols = np.nonzero(problem.key_mask.T)  # joint, keyframe
    after = nodes.follows[problem.key_nodes[cols]]
    rows, cols = rows[~after], cols[~after]
    if rows.size:
        flat_x = ca.vec(x[:n, :])
        constraints.append(flat_x[(problem.key_nodes[cols] * n + rows).tolist()]
                           - problem.key_rad.T[rows, cols])
    return constraints


def rest_bounds(nodes: MotionNodes, lb_nodes: np.ndarray, ub_nodes: np.ndarray,
                lb_jerk: np.ndarray, ub_jerk: np.ndarray, n: int) -> None:
    """Zero velocity and acceleration at the rest nodes, zero jerk through the still intervals,
    written into the bounds (n_nodes, 3n) and (n_intervals, n)."""
    for bounds in (lb_nodes, ub_nodes):
        bounds[nodes.rest, n:] = 0.0
    for bounds in (lb_jerk, ub_jerk):
        bounds[nodes.still] = 0.0
