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

import casadi as ca
import numpy as np

__all__ = ["MotionNodes", "motion_nodes", "motion_rows", "rest_bounds"]


class MotionNodes:
    """Per node of one problem: ``rest`` (n_nodes,) zero velocity and acceleration (the start,
    the end, the ``rest`` nodes, both ends of every still interval); ``follows`` (n_nodes,)
    the node ends a still interval; ``still`` (n_intervals,)."""

    __slots__ = ("follows", "rest", "still")

    def __init__(self, rest: np.ndarray, follows: np.ndarray, still: np.ndarray) -> None:
        self.rest, self.follows, self.still = rest, follows, still


def motion_nodes(rest_nodes: np.ndarray | None, still_intervals: np.ndarray | None,
                 n_nodes: int) -> MotionNodes:
    """The rest and still nodes on ``n_nodes`` nodes, from a problem's ``rest`` (n_nodes,) and
    ``still`` (n_nodes - 1,) (None: none)."""
    still = np.zeros(n_nodes - 1, dtype=bool)
    if still_intervals is not None:
        still |= np.asarray(still_intervals, dtype=bool)
    rest = np.zeros(n_nodes, dtype=bool)
    if rest_nodes is not None:
        rest |= np.asarray(rest_nodes, dtype=bool)
    rest[[0, -1]] = True
    rest[:-1] |= still
    rest[1:] |= still
    return MotionNodes(rest, np.r_[False, still], still)


def _integrator(n: int, h: float) -> tuple[np.ndarray, np.ndarray]:
    eye, zero = np.eye(n), np.zeros((n, n))
    a = np.block([[eye, h * eye, h**2 / 2 * eye], [zero, eye, h * eye], [zero, zero, eye]])
    b = np.vstack([h**3 / 6 * eye, h**2 / 2 * eye, h * eye])
    return a, b


def motion_rows(nodes: MotionNodes, keyframes: tuple[np.ndarray, np.ndarray, np.ndarray],
                fixed: np.ndarray | None, x: ca.MX, u: ca.MX, h: float) -> list[ca.MX]:
    """The equality rows (= 0) on states ``x`` (3n, n_nodes) and jerks ``u`` (n, n_intervals):
    the triple integrators (a still interval's angle rows only, but those of joints ``fixed``
    (n_nodes, n) at both its ends), the keyframe angles (``keyframes``: node, mask and angle,
    as ``JointProblem.key_nodes``, ``key_mask``, ``key_rad``) not after a still interval. The
    rest itself is the variables' bounds (``rest_bounds``)."""
    key_nodes, key_mask, key_rad = keyframes
    n = int(x.shape[0]) // 3
    a_mat, b_mat = _integrator(n, h)
    keep = np.ones((3 * n, len(nodes.still)), dtype=bool)
    keep[n:, nodes.still] = False
    if fixed is not None:
        held = np.asarray(fixed, dtype=bool)
        both = (held[:-1] & held[1:]).T  # (n, n_intervals)
        keep[:n, nodes.still] &= ~both[:, nodes.still]
    residual = ca.vec(x[:, 1:] - (ca.DM(a_mat) @ x[:, :-1] + ca.DM(b_mat) @ u))
    constraints = [residual[np.flatnonzero(keep.ravel(order="F")).tolist()]]
    rows, cols = np.nonzero(np.asarray(key_mask).T)  # joint, keyframe
    after = nodes.follows[key_nodes[cols]]
    rows, cols = rows[~after], cols[~after]
    if rows.size:
        flat_x = ca.vec(x[:n, :])
        constraints.append(flat_x[(key_nodes[cols] * n + rows).tolist()]
                           - np.asarray(key_rad).T[rows, cols])
    return constraints


def rest_bounds(nodes: MotionNodes, lb_nodes: np.ndarray, ub_nodes: np.ndarray,
                lb_jerk: np.ndarray, ub_jerk: np.ndarray, n: int) -> None:
    """Zero velocity and acceleration at the rest nodes, zero jerk through the still intervals,
    written into the bounds (n_nodes, 3n) and (n_intervals, n)."""
    for bounds in (lb_nodes, ub_nodes):
        bounds[nodes.rest, n:] = 0.0
    for bounds in (lb_jerk, ub_jerk):
        bounds[nodes.still] = 0.0
