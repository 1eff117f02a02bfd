"""The contacts of the joint NLP: where a frame is bound, its contact force, and the load split.

Used for the free foot of the frontal models (double stance: on its footplate) and for the
seat's contact on the thighs of the sagittal model with a chair (`exotraj.reference.seat`).

In frontal double stance the chain is closed through the free foot's sole point, a point
contact of force ``lambda`` (world axes [N]); the stance foot carries the rest of the ground
reaction. The closed chain is statically indeterminate: the five motors over-actuate its one
DOF, so the split of the body's weight between the feet (``lambda``'s vertical and lateral
components) is a free variable that the motion alone does not fix.

**The load split** is priced by the ankle roll torques of both feet ("minimal ankle torque"):
the squared moment of each foot's ground reaction about its own ankle's roll axis, the
stance foot's (its ankle roll motor torque) and the free foot's (``lambda`` about the free
ankle, ``FootBinding.ankle_m``), costs one unit per ``ankle_roll_torque_nm``. This is the
load/unload mechanism of human side-by-side stance (Winter 1995, "Human balance and posture
control during standing and walking", Gait & Posture 3: the medio-lateral centre of pressure
is moved by the hip abductors and adductors loading one foot and unloading the other, the
ankle invertors and evertors hardly act): each foot's centre of pressure stays under its
ankle, and the vertical forces follow the lever rule of the COG between the ankles, an even
split for a symmetric stance. Quasi-statically both torques can be zero at once (two
conditions for the two frontal unknowns of ``lambda``), so the price decides the split
without pulling the motion off its COG reference. The alternatives were weighed: a penalty on
``lambda`` itself (what an earlier version did) unloads the free foot until the stance foot's
centre of pressure sits on its margin; an "equal ankle torque" rule leaves the common value
free; a compliant contact needs the sole's stiffness, which the model does not have.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

__all__ = ["FRICTION_COEFFICIENT", "FootBinding", "FootRows", "foot_constraints",
           "free_ankle_roll_moment", "load_split_cost"]

#: Friction between the free footplate and the ground (rubber on a platform).
FRICTION_COEFFICIENT = 0.8


@dataclass(frozen=True, slots=True)
class FootBinding:
    """Where a contact frame must be, per node: the free foot of the frontal models, or the
    seat's contact on the thighs of the sagittal model with a chair (`exotraj.reference.seat`).

    frame: the Pinocchio frame (the sole point under the free ankle); target_m: (n_nodes, 3)
    [m]; bound: (n_nodes, 3) True where a component is a hard constraint (else a soft cost,
    where ``tracked``: default everywhere); contact: (n_nodes,) True where the frame touches
    and may take a contact force; ankle_m: the free ankle's roll axis point in the foot frame
    (3,) [m] (the moment of the contact force about it is the free ankle's roll torque,
    module docstring); friction: the Coulomb coefficient; lateral: False for a contact of a
    planar (sagittal) model, whose force has no y component (and no load split);
    force_step_n: if given, the change of the contact force from one node to the next that
    costs one unit [N] (a seat that loads and unloads smoothly); force_limit_n: if given,
    (n_nodes,) the most the contact may push [N] (a seat unloading by seat-off).
    """

    frame: str
    target_m: np.ndarray
    bound: np.ndarray
    contact: np.ndarray
    ankle_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    tracked: np.ndarray | None = None
    friction: float = FRICTION_COEFFICIENT
    lateral: bool = True
    force_step_n: float | None = None
    force_limit_n: np.ndarray | None = None


def free_ankle_roll_moment(sole_m: ca.SX, ankle_m: ca.SX, force_n: ca.SX) -> ca.SX:
    """The x moment about the ankle ``ankle_m`` of the force ``force_n`` applied at the sole
    point ``sole_m`` (world axes) [N m]."""
    arm = sole_m - ankle_m
    return arm[1] * force_n[2] - arm[2] * force_n[1]


def load_split_cost(ankle_torques_nm: ca.MX, lam: ca.MX, contact: np.ndarray,
                    ankle_roll_torque_nm: float, weight_n: float) -> ca.MX:
    """The price of the double-stance load split (module docstring): the squared ankle roll
    torques ``ankle_torques_nm`` (2, n_nodes) [N m] at the ``contact`` nodes per
    ``ankle_roll_torque_nm`` [N m], and the fore-aft contact force ``lam[0]`` [N] per body
    weight ``weight_n`` [N] (the bound free leg's sagittal joints carry it; nothing else
    fixes it)."""
    on = ca.DM(np.tile(np.asarray(contact, dtype=float), (2, 1)))
    return (ca.sumsqr(ankle_torques_nm * on) / ankle_roll_torque_nm**2
            + ca.sumsqr(lam[0, :]) / weight_n**2)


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
                     lam: ca.MX, n_nodes: int, follows: np.ndarray | None = None) -> FootRows:
    """The free foot where the protocol binds it (its unbound deviations cost one unit per
    ``foot_tracking_m`` [m]; not bound again at the nodes that ``follows`` marks, inside a
    still interval, where the posture is its predecessor's), its contact force inside the
    friction cone (vertical component >= 0) where it is on the ground, zero elsewhere."""
    lam_lb = np.zeros((3, n_nodes))
    lam_ub = np.zeros((3, n_nodes))
    if foot is None:
        return FootRows([], 0, None, lam_lb, lam_ub)
    constraints = []
    hard = np.asarray(foot.bound).T  # (3, n_nodes)
    if follows is not None:
        hard = hard & ~np.asarray(follows, dtype=bool)[None, :]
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
