"""The contact rows of the joint NLP (`exotraj.reference.joint_plan`): a frame bound where the
protocol puts it, and its contact force inside a friction cone where it touches.

Used for the free foot of the frontal models (double stance: on its footplate) and for the
seat's contact on the thighs of the sagittal model with a chair (`exotraj.reference.seat`).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["FRICTION_COEFFICIENT", "FootBinding", "FootRows", "foot_constraints"]

#: Friction between the free footplate and the ground (rubber on a platform).
FRICTION_COEFFICIENT = 0.8


@dataclass(frozen=True, slots=True)
class FootBinding:
    """Where the free foot's frame must be, per node (frontal models).

    frame: the Pinocchio frame; target_m: (n_nodes, 3) [m]; bound: (n_nodes, 3) True where a
    component is a hard constraint (else a soft cost, where ``tracked``: default everywhere);
    contact: (n_nodes,) True where the foot is on the ground and may take a contact force;
    friction: its Coulomb coefficient; lateral: False for a contact of a planar (sagittal)
    model, whose force has no y component; force_step_n: if given, the change of the
    contact force from one node to the next that costs one unit [N] (a seat that loads and
    unloads smoothly); force_limit_n: if given, (n_nodes,) the most the contact may push
    [N] (a seat unloading by seat-off). The seat's contact (`exotraj.reference.seat`) too.
    """

    frame: str
    target_m: np.ndarray
    bound: np.ndarray
    contact: np.ndarray
    tracked: np.ndarray | None = None
    friction: float = FRICTION_COEFFICIENT
    lateral: bool = True
    force_step_n: float | None = None
    force_limit_n: np.ndarray | None = None


@dataclass(frozen=True)
class FootRows:
    """The free foot's equalities then friction cone (``n_friction`` rows >= 0), the cost of
    its unbound deviations, the bounds of its contact force."""

    constraints: list
    n_friction: int
    cost: ca.MX | None
    lam_lb: np.ndarray
    lam_ub: np.ndarray


def foot_constraints(foot: FootBinding | None, foot_tracking_m: float, foot_pos: ca.MX,
                     lam: ca.MX, n_nodes: int) -> FootRows:
    """The free foot where the protocol binds it, its contact force inside the friction cone
    (vertical component >= 0) where it is on the ground, zero elsewhere."""
    lam_lb = np.zeros((3, n_nodes))
    lam_ub = np.zeros((3, n_nodes))
    if foot is None:
        return FootRows([], 0, None, lam_lb, lam_ub)
    constraints = []
    hard = np.asarray(foot.bound).T  # (3, n_nodes)
    error = foot_pos - foot.target_m.T
    idx = np.flatnonzero(hard.ravel(order="F"))
    if idx.size:
        constraints.append(ca.vec(error)[idx.tolist()])
    soft = ~hard if foot.tracked is None else np.asarray(foot.tracked, dtype=bool).T & ~hard
    cost = ca.sumsqr(error * ca.DM(soft.astype(float))) / foot_tracking_m**2
    if foot.force_step_n is not None:
        cost = cost + ca.sumsqr(lam[:, 1:] - lam[:, :-1]) / foot.force_step_n**2
    contact = np.asarray(foot.contact, dtype=bool)
    lam_lb[:2, contact] = -np.inf
    lam_ub[:, contact] = np.inf
    if not foot.lateral:
        lam_lb[1], lam_ub[1] = 0.0, 0.0
    if foot.force_limit_n is not None:
        lam_ub[2] = np.minimum(lam_ub[2], foot.force_limit_n)
    mu = foot.friction
    friction = ca.vertcat(mu * lam[2, :] - lam[0, :], mu * lam[2, :] + lam[0, :],
                          mu * lam[2, :] - lam[1, :], mu * lam[2, :] + lam[1, :])
    constraints.append(ca.vec(friction))
    return FootRows(constraints, 4 * n_nodes, cost, lam_lb, lam_ub)
