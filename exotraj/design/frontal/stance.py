"""The single-stance frontal plant of the design: posture, linearization, controllability.

- ``single_stance_posture``: the posture at which the shipped protocol (``weight_shift``;
  ``step_machine`` has the same) enters single stance, moved along the parallelogram direction
  (stance ankle +a, stance hip -a, free hip +a: the pelvis stays level, the legs stay parallel)
  until the passive stance ankle carries no gravity torque (the COG exactly over the ankle).
  Only such a posture is an equilibrium of the under-actuated model ([0073]-[0074]).
- ``linearize_single_stance``: M, D, K of the roll joints (Pinocchio ``crba``, the gravity
  derivatives, the URDF damping) with the free hip pitch and knee pitch held (locked: the roll
  block of the five-joint matrices), the free foot's y, z Jacobian from the CasADi symbolic
  model (``SymbolicModel.frame_position``, checked in the tests against Pinocchio's frame
  Jacobian and finite differences), and the hips as the only actuators.
- ``controllability``: [0074] "the system is controllable by the torques at the two hip
  joints": the rank of [B, AB, ..., A^5 B] and the smallest eigenvalue of the finite-horizon
  controllability Gramian W(T) = int_0^T e^{At} B B^T e^{A^T t} dt (Van Loan's block
  exponential; the model is unstable, so the infinite-horizon Gramian does not exist), inputs
  scaled by the hips' torque budget.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy import linalg

from exotraj.design.frontal.system import FrontalPlant
from exotraj.errors import DesignError
from exotraj.model.robot import Robot

__all__ = [
    "BALANCE_TOLERANCE_NM",
    "GRAMIAN_HORIZON_S",
    "Controllability",
    "controllability",
    "frontal_robot",
    "gramian",
    "linearize_single_stance",
    "mechanics",
    "protocol_single_stance",
    "single_stance_posture",
]

#: The balanced posture's passive-ankle gravity torque is below this [N m] (Newton converges
#: quadratically; 1e-9 N m is ~1e-12 of the body weight's moment).
BALANCE_TOLERANCE_NM = 1e-9
#: Horizon of the controllability Gramian [s]: the one-second foot lift of the protocols.
GRAMIAN_HORIZON_S = 1.0
#: Relative singular-value threshold of the rank test (round-off is ~1e-16 x the largest).
RANK_RTOL = 1e-10
#: Joints of the frontal URDF kept in the design model (the rest are held at the posture).
ROLL_KINDS = ("ankle_roll", "hip_roll")


def frontal_robot(height_m: float = 1.75, mass_kg: float = 75.0, stance: str = "right") -> Robot:
    """The single-stance Pinocchio model of a patient in the default exoskeleton."""
    from exotraj.model import Exoskeleton, Patient, build_urdf, robot_from_xml

    name = f"frontal_{stance}"
    return robot_from_xml(build_urdf(name, Patient(height_m, mass_kg), Exoskeleton()).xml, name)


def _roll_indices(robot: Robot) -> list[int]:
    idx = [i for i, n in enumerate(robot.joint_names) if n.endswith(ROLL_KINDS)]
    if len(idx) != 3 or not robot.joint_names[idx[0]].endswith("ankle_roll"):
        raise DesignError(
            f"{robot.name}: expected a stance ankle roll and two hip rolls, got {robot.joint_names}"
        )
    return idx


def protocol_single_stance(robot: Robot, exercise: str = "weight_shift") -> np.ndarray:
    """The posture [rad] (``robot``'s joints) at which ``exercise`` enters single stance; for
    a robot standing on the other foot, the mirrored posture (the URDF mirrors the roll axes,
    so the same angles of the mirrored joints are the mirrored posture)."""
    from exotraj.protocol.catalogue import load_exercise

    protocol = load_exercise(exercise)
    for i, phase in enumerate(protocol.phases):
        if phase.support == "single":
            angles = dict(zip(protocol.joint_names, protocol.keyframes_rad[i], strict=True))
            if robot.joint_names[0] not in angles:
                swap = {"right": "left", "left": "right"}
                angles = {
                    swap[n.split("_", 1)[0]] + "_" + n.split("_", 1)[1]: a
                    for n, a in angles.items()
                }
            missing = [n for n in robot.joint_names if n not in angles]
            if missing:
                raise DesignError(
                    f"exercise {exercise!r} has no angle for {missing} of {robot.name}"
                )
            return np.array([angles[n] for n in robot.joint_names])
    raise DesignError(f"exercise {exercise!r} has no single-stance phase")


def single_stance_posture(
    robot: Robot, start_rad: np.ndarray | None = None, exercise: str = "weight_shift"
) -> np.ndarray:
    """The balanced single-stance posture [rad] (module docstring), from ``start_rad`` (all
    joints of ``robot``) or from where ``exercise`` enters single stance."""
    q = protocol_single_stance(robot, exercise) if start_rad is None else np.array(start_rad, float)
    if q.shape != (robot.nq,):
        raise DesignError(
            f"start_rad: expected {robot.nq} angles {robot.joint_names}, got shape {q.shape}"
        )
    from exotraj.model.linearize import check_within_limits

    check_within_limits(robot, q, "single-stance start posture")
    ankle, hip_s, hip_f = _roll_indices(robot)
    direction = np.zeros(robot.nq)
    direction[[ankle, hip_s, hip_f]] = (1.0, -1.0, 1.0)
    data = robot.model.createData()
    for _ in range(20):
        g = pin.computeGeneralizedGravity(robot.model, data, q)[ankle]
        if abs(g) < BALANCE_TOLERANCE_NM:
            return q
        slope = pin.computeGeneralizedGravityDerivatives(robot.model, data, q)[ankle] @ direction
        q = q - g / slope * direction
    raise DesignError(
        f"no balanced single-stance posture near {np.degrees(q).round(2)} deg: "
        f"the stance ankle keeps {g:.3g} N m of gravity torque"
    )


def linearize_single_stance(
    robot: Robot, posture_rad: np.ndarray, motor_time_constant_s: float = 0.01
) -> FrontalPlant:
    """The hips-only roll model of ``robot`` at ``posture_rad`` (module docstring)."""
    from exotraj.model.linearize import check_within_limits
    from exotraj.model.symbolic import SymbolicModel

    q0 = np.asarray(posture_rad, dtype=float)
    check_within_limits(robot, q0, "single-stance posture")
    idx = _roll_indices(robot)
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


@dataclass(frozen=True, slots=True)
class Controllability:
    """rank of [B, AB, ...] of n_states; gramian_min_eig / gramian_max_eig of W(T) (inputs per
    unit budget, states in rad and rad/s) [rad^2, (rad/s)^2 mixed]; horizon_s [s]."""

    rank: int
    n_states: int
    gramian_min_eig: float
    gramian_max_eig: float
    horizon_s: float

    @property
    def controllable(self) -> bool:
        return self.rank == self.n_states


def mechanics(plant: FrontalPlant) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of x = (theta, theta'), inputs the hip torques [N m]."""
    n = plant.n_joints
    minv = np.linalg.inv(plant.mass_matrix)
    a = np.block(
        [[np.zeros((n, n)), np.eye(n)], [-minv @ plant.gravity_stiffness, -minv @ plant.damping]]
    )
    return a, np.vstack([np.zeros((n, len(plant.actuated))), minv @ plant.selection])


def gramian(a: np.ndarray, b: np.ndarray, horizon_s: float) -> np.ndarray:
    """W(T) = int_0^T e^{At} B B^T e^{A^T t} dt by Van Loan's block exponential."""
    n = a.shape[0]
    block = np.block([[-a, b @ b.T], [np.zeros((n, n)), a.T]]) * horizon_s
    e = linalg.expm(block)
    w = e[n:, n:].T @ e[:n, n:]
    return 0.5 * (w + w.T)


def controllability(
    plant: FrontalPlant, budget_nm: np.ndarray, horizon_s: float = GRAMIAN_HORIZON_S
) -> Controllability:
    """[0074]: controllability of the roll model by the two hips alone (module docstring)."""
    a, b = mechanics(plant)
    b = b * np.asarray(budget_nm, dtype=float)
    n = a.shape[0]
    blocks, cur = [], b
    for _ in range(n):
        blocks.append(cur)
        cur = a @ cur
    sv = np.linalg.svd(np.hstack(blocks), compute_uv=False)
    ev = np.linalg.eigvalsh(gramian(a, b, horizon_s))
    return Controllability(
        int(np.sum(sv > RANK_RTOL * sv[0])), n, float(ev[0]), float(ev[-1]), horizon_s
    )
