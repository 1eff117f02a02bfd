"""The linearized single-stance frontal plant: one home for the posture, the linearization and
the controllability that the frontal design (``design.frontal``) and the run-time LQR
(``control.frontal.lqr``) both use.

- ``FrontalPlant``, ``linearize_single_stance``: the roll joints (stance ankle, both hips) of
  the single-stance model at a posture: M, D, K (Pinocchio ``crba``, the gravity derivatives,
  the URDF damping) with the free hip pitch and knee pitch held (locked: the roll block of the
  five-joint matrices), the free foot's y, z Jacobian from the CasADi symbolic model
  (``SymbolicModel.frame_position``), and the hips as the only actuators. ``balance_foot_map``:
  the hips' deflections -> the free foot's y, z with the passive ankle balanced.
- ``linear_single_stance``: (A, B, N) of the whole single-stance chain of a ``FrontalDynamics``
  (all five joints; on the vertical guide of the step machine in the null-space coordinates
  q = q0 + N z of the guide), inputs the ``actuated`` joints' torques.
- Controllability ([0074]: "the system is controllable by the torques at the two hip
  joints"): the rank of [B, AB, ..., A^(n-1) B] (rows scaled to unit norm, so that angles and
  rates weigh alike) and the finite-horizon Gramian W(T) = int_0^T e^{At} B B^T e^{A^T t} dt
  (Van Loan's block exponential; the model is unstable, so the infinite-horizon Gramian does
  not exist). ``controllability`` for a ``FrontalPlant`` (inputs per unit torque budget),
  ``single_stance_controllability`` for the chain (Bryson-scaled by the caller's scales).
- Balanced postures, the two entry points of the same idea (the COG over the passive stance
  ankle: only such a posture is an equilibrium of the under-actuated model, [0073]-[0074]):
  ``balance_along_parallelogram`` moves a posture along stance ankle +a, stance hip -a, free
  hip +a (the pelvis stays level, the legs parallel) until the ankle carries no gravity
  torque; ``balance_holding_foot`` re-solves the three roll joints for that zero torque with
  the free foot's y, z held at a given point (Newton on three equations).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg

from exotraj.arrays import read_only
from exotraj.errors import DesignError
from exotraj.model.frontal.dynamics import FrontalDynamics
from exotraj.model.linear_plant import JointSpacePlant
from exotraj.model.robot import Robot

__all__ = [
    "BALANCE_TOLERANCE",
    "BALANCE_TOLERANCE_NM",
    "GRAMIAN_HORIZON_S",
    "RANK_TOLERANCE",
    "ChainControllability",
    "Controllability",
    "FrontalPlant",
    "balance_along_parallelogram",
    "balance_foot_map",
    "balance_holding_foot",
    "controllability",
    "controllability_gramian",
    "controllability_rank",
    "linear_single_stance",
    "linearize_single_stance",
    "mechanics",
    "roll_indices",
    "single_stance_controllability",
]

#: Horizon of the controllability Gramian [s]: the one-second foot lift of the shipped protocols.
GRAMIAN_HORIZON_S = 1.0
#: A controllability matrix is of full rank when its singular values, relative to the largest,
#: are above this (rows scaled; the state scales differ by ~1e2; round-off is ~1e-16).
RANK_TOLERANCE = 1e-10
#: ``balance_along_parallelogram`` stops when the passive-ankle gravity torque is below this
#: [N m] (Newton converges quadratically; 1e-9 N m is ~1e-12 of the body weight's moment).
BALANCE_TOLERANCE_NM = 1e-9
#: ``balance_holding_foot`` stops when the residual (foot y/z [m], ankle gravity torque / body
#: weight [m]) is below this [m]: 1e-3 of a millimetre.
BALANCE_TOLERANCE = 1e-6
_NEWTON_ITERATIONS = 20
#: Joints of the frontal URDF kept in the roll plant (the rest are held at the posture).
ROLL_KINDS = ("ankle_roll", "hip_roll")


@dataclass(frozen=True, slots=True)
class FrontalPlant(JointSpacePlant):
    """The single-stance roll model M theta'' + D theta' + K theta = S tau, about ``posture_rad``.

    Joints (stance ankle roll, stance hip roll, free hip roll); the free hip pitch and knee
    pitch held at ``held_posture_rad`` [rad]. foot_jacobian_m_rad: d(y, z of the free foot's
    sole point, world axes)/d theta [m/rad], (2, 3); actuated: indices of the hips (the ankle
    is passive); gravity_torque_nm: the generalized gravity at the posture [N m] (0 at the
    ankle for a balanced posture).
    """

    foot_jacobian_m_rad: np.ndarray
    actuated: tuple[int, ...]
    gravity_torque_nm: np.ndarray
    held_joint_names: tuple[str, ...] = ()
    held_posture_rad: np.ndarray = ()  # type: ignore[assignment]

    def __post_init__(self) -> None:
        JointSpacePlant.__post_init__(self)
        n = self.n_joints
        jac = read_only(self.foot_jacobian_m_rad)
        if jac.shape != (2, n):
            raise DesignError(f"foot_jacobian_m_rad has shape {jac.shape}: expected (2, {n})")
        object.__setattr__(self, "foot_jacobian_m_rad", jac)
        act = tuple(int(i) for i in self.actuated)
        if not act or any(not 0 <= i < n for i in act) or len(set(act)) != len(act):
            raise DesignError(
                f"actuated = {self.actuated!r}: expected distinct joint indices in 0..{n - 1}"
            )
        object.__setattr__(self, "actuated", act)
        object.__setattr__(self, "gravity_torque_nm", read_only(self.gravity_torque_nm))
        object.__setattr__(self, "held_joint_names", tuple(self.held_joint_names))
        object.__setattr__(self, "held_posture_rad", read_only(self.held_posture_rad))

    @property
    def selection(self) -> np.ndarray:
        """S (n_joints, n_actuated): actuator torques to generalized torques."""
        sel = np.zeros((self.n_joints, len(self.actuated)))
        sel[list(self.actuated), np.arange(len(self.actuated))] = 1.0
        return sel

    @property
    def passive(self) -> tuple[int, ...]:
        return tuple(i for i in range(self.n_joints) if i not in self.actuated)


def balance_foot_map(plant: FrontalPlant) -> np.ndarray:
    """J_bal (2, 2) [m/rad]: hip deflections -> free-foot y, z with the passive ankle balanced:
    a static deflection satisfies K_0 dtheta = 0 (K_0 the passive joint's row of the gravity
    stiffness), so the ankle follows the hips by E = [-K_0[1:] / K_00; I] and J_bal = J_yz E."""
    k = plant.gravity_stiffness
    passive, act = list(plant.passive), list(plant.actuated)
    if len(passive) != 1:
        raise DesignError(f"balance_foot_map needs one passive joint, got {plant.passive}")
    p = passive[0]
    if abs(k[p, p]) < 1e-9 * np.abs(k).max():
        raise DesignError(
            f"the passive {plant.joint_names[p]} has no gravity stiffness: its "
            "static angle is not set by the hips"
        )
    embed = np.zeros((plant.n_joints, len(act)))
    embed[act, np.arange(len(act))] = 1.0
    embed[p] = -k[p, act] / k[p, p]
    return plant.foot_jacobian_m_rad @ embed


def roll_indices(robot: Robot) -> list[int]:
    """The indices of the stance ankle roll and the two hip rolls in ``robot``'s joints."""
    idx = [i for i, n in enumerate(robot.joint_names) if n.endswith(ROLL_KINDS)]
    if len(idx) != 3 or not robot.joint_names[idx[0]].endswith("ankle_roll"):
        raise DesignError(
            f"{robot.name}: expected a stance ankle roll and two hip rolls, got {robot.joint_names}"
        )
    return idx


def linearize_single_stance(
    robot: Robot, posture_rad: np.ndarray, motor_time_constant_s: float = 0.01
) -> FrontalPlant:
    """The hips-only roll model of ``robot`` at ``posture_rad`` (module docstring)."""
    from exotraj.model.linearize import check_within_limits
    from exotraj.model.symbolic import SymbolicModel

    q0 = np.asarray(posture_rad, dtype=float)
    check_within_limits(robot, q0, "single-stance posture")
    idx = roll_indices(robot)
    held = [i for i in range(robot.nq) if i not in idx]
    data = robot.model.createData()
    mass = pin.crba(robot.model, data, q0)
    mass = np.triu(mass) + np.triu(mass, 1).T
    stiff = np.array(pin.computeGeneralizedGravityDerivatives(robot.model, data, q0))
    gravity = np.array(pin.computeGeneralizedGravity(robot.model, data, q0))
    free = "left" if robot.joint_names[idx[0]].startswith("right") else "right"
    _, jac_fun = SymbolicModel(robot).frame_position(f"{free}_foot")
    jac = np.array(jac_fun(q0))
    ix = np.ix_(idx, idx)
    return FrontalPlant(
        joint_names=tuple(robot.joint_names[i] for i in idx),
        posture_rad=q0[idx],
        mass_matrix=mass[ix],
        damping=np.diag(robot.damping_nms_rad[idx]),
        gravity_stiffness=stiff[ix],
        motor_time_constant_s=motor_time_constant_s,
        foot_jacobian_m_rad=jac[1:3][:, idx],
        actuated=(1, 2),
        gravity_torque_nm=gravity[idx],
        held_joint_names=tuple(robot.joint_names[i] for i in held),
        held_posture_rad=q0[held],
    )


def mechanics(plant: FrontalPlant) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the roll plant, x = (theta, theta'), inputs the hip torques [N m]."""
    n = plant.n_joints
    minv = np.linalg.inv(plant.mass_matrix)
    a = np.block(
        [[np.zeros((n, n)), np.eye(n)], [-minv @ plant.gravity_stiffness, -minv @ plant.damping]]
    )
    return a, np.vstack([np.zeros((n, len(plant.actuated))), minv @ plant.selection])


def linear_single_stance(
    dyn: FrontalDynamics, q0: np.ndarray, actuated: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, N) of the single-stance chain: x' = A x + B u in the coordinates q = q0 + N z of
    the binding (module docstring)."""
    model, data = dyn.model, dyn.data
    mass = pin.crba(model, data, q0)
    mass = np.triu(mass) + np.triu(mass, 1).T
    stiff = np.array(pin.computeGeneralizedGravityDerivatives(model, data, q0))
    n = model.nv
    if dyn.binding == "vertical":
        basis = scipy.linalg.null_space(dyn.foot_jacobian(q0)[:2])
    else:
        basis = np.eye(n)
    select = np.zeros((n, len(actuated)))
    select[actuated, np.arange(len(actuated))] = 1.0
    m_z = basis.T @ mass @ basis
    k_z = basis.T @ stiff @ basis
    d_z = basis.T @ np.diag(dyn.damping) @ basis
    minv = np.linalg.inv(m_z)
    nz = basis.shape[1]
    a = np.block([[np.zeros((nz, nz)), np.eye(nz)], [-minv @ k_z, -minv @ d_z]])
    b = np.vstack([np.zeros((nz, len(actuated))), minv @ basis.T @ select])
    return a, b, basis


def controllability_gramian(a: np.ndarray, b: np.ndarray, horizon_s: float) -> np.ndarray:
    """W(T) = int_0^T e^{At} B B^T e^{A^T t} dt by Van Loan's method: with
    C = [[-A, B B^T], [0, A^T]], expm(C T) = [[., F12], [0, F22]] and W = F22^T F12."""
    n = a.shape[0]
    block = np.block([[-a, b @ b.T], [np.zeros((n, n)), a.T]])
    f = scipy.linalg.expm(block * horizon_s)
    w = f[n:, n:].T @ f[:n, n:]
    return 0.5 * (w + w.T)


def controllability_rank(a: np.ndarray, b: np.ndarray) -> int:
    """The rank of [B, AB, ..., A^(n-1) B], rows scaled to unit norm (``RANK_TOLERANCE``)."""
    blocks, cur = [], b
    for _ in range(a.shape[0]):
        blocks.append(cur)
        cur = a @ cur
    ctrb = np.hstack(blocks)
    ctrb = ctrb / np.linalg.norm(ctrb, axis=1, keepdims=True)
    sv = np.linalg.svd(ctrb, compute_uv=False)
    return int(np.sum(sv / sv[0] > RANK_TOLERANCE))


@dataclass(frozen=True, slots=True)
class Controllability:
    """Of a ``FrontalPlant``: rank of [B, AB, ...] of n_states; gramian_min_eig /
    gramian_max_eig of W(T) (inputs per unit budget, states in rad and rad/s) [rad^2,
    (rad/s)^2 mixed]; horizon_s [s]."""

    rank: int
    n_states: int
    gramian_min_eig: float
    gramian_max_eig: float
    horizon_s: float

    @property
    def controllable(self) -> bool:
        return self.rank == self.n_states


def controllability(
    plant: FrontalPlant, budget_nm: np.ndarray, horizon_s: float = GRAMIAN_HORIZON_S
) -> Controllability:
    """[0074]: controllability of the roll plant by the two hips alone, inputs scaled by the
    hips' torque budget ``budget_nm`` [N m] (module docstring)."""
    a, b = mechanics(plant)
    b = b * np.asarray(budget_nm, dtype=float)
    ev = np.linalg.eigvalsh(controllability_gramian(a, b, horizon_s))
    return Controllability(
        controllability_rank(a, b), a.shape[0], float(ev[0]), float(ev[-1]), horizon_s
    )


@dataclass(frozen=True, slots=True)
class ChainControllability:
    """Of the single-stance chain: rank / n_states of [B, AB, ...] (``controllability_rank``);
    gramian_sv: singular values of the scaled W(horizon), descending."""

    rank: int
    n_states: int
    gramian_sv: np.ndarray

    @property
    def full_rank(self) -> bool:
        return self.rank == self.n_states


def single_stance_controllability(
    dyn: FrontalDynamics,
    q0: np.ndarray,
    actuated: np.ndarray,
    scales: tuple[float, float, float],
    horizon_s: float = GRAMIAN_HORIZON_S,
) -> ChainControllability:
    """[0074]: controllability of the linearized single stance with only the ``actuated``
    joints as inputs (the stance ankle passive); the Gramian of the model scaled by
    ``scales`` = (angle [rad], rate [rad/s], torque [N m]) (module docstring)."""
    a, b, basis = linear_single_stance(dyn, q0, actuated)
    nz = basis.shape[1]
    angle, rate, torque = scales
    states = np.r_[np.full(nz, angle), np.full(nz, rate)]
    inputs = np.full(b.shape[1], torque)
    a_s = a / states[:, None] * states[None, :]
    b_s = b / states[:, None] * inputs[None, :]
    gram = controllability_gramian(a_s, b_s, horizon_s)
    return ChainControllability(
        controllability_rank(a, b), a.shape[0], np.linalg.svd(gram, compute_uv=False)
    )


def balance_along_parallelogram(robot: Robot, q: np.ndarray) -> np.ndarray:
    """``q`` [rad] (all joints of ``robot``) moved along the parallelogram direction until the
    passive stance ankle carries no gravity torque (module docstring)."""
    ankle, hip_s, hip_f = roll_indices(robot)
    direction = np.zeros(robot.nq)
    direction[[ankle, hip_s, hip_f]] = (1.0, -1.0, 1.0)
    data = robot.model.createData()
    for _ in range(_NEWTON_ITERATIONS):
        g = pin.computeGeneralizedGravity(robot.model, data, q)[ankle]
        if abs(g) < BALANCE_TOLERANCE_NM:
            return q
        slope = pin.computeGeneralizedGravityDerivatives(robot.model, data, q)[ankle] @ direction
        q = q - g / slope * direction
    raise DesignError(
        f"no balanced single-stance posture near {np.degrees(q).round(2)} deg: "
        f"the stance ankle keeps {g:.3g} N m of gravity torque"
    )


def balance_holding_foot(dyn: FrontalDynamics, q: np.ndarray, foot_yz: np.ndarray) -> np.ndarray:
    """``q`` [rad] with its three roll joints re-solved so that the free foot's y, z are
    ``foot_yz`` [m] and the stance ankle carries no gravity torque (module docstring)."""
    model, data = dyn.model, dyn.data
    weight = float(pin.computeTotalMass(model)) * 9.81
    q = q.copy()
    for _ in range(_NEWTON_ITERATIONS):
        g = np.array(pin.computeGeneralizedGravity(model, data, q))
        res = np.r_[dyn.foot_position(q)[1:3] - foot_yz, g[0] / weight]
        if np.abs(res).max() < BALANCE_TOLERANCE:
            return q
        stiff = np.array(pin.computeGeneralizedGravityDerivatives(model, data, q))
        jac = np.vstack([dyn.foot_jacobian(q)[1:3, :3], stiff[0, :3] / weight])
        q[:3] -= np.linalg.solve(jac, res)
    raise DesignError(f"balanced posture: Newton did not converge (residual {res})")
