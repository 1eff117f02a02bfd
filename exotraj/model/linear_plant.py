"""Linearized plants: the patent's link-attitude form and the joint-space state-space model.

The patent ([0041]-[0043]) writes the sagittal dynamics linearized at an equilibrium as

    J q'' + beta q' - mgb q + w = B (C_m + C_o),     theta = M q,

with q the link attitudes (q1 = theta1, q2 = theta1 + theta2, q3 = theta1 + theta2 + theta3),
M = [[1, 0, 0], [-1, 1, 0], [0, -1, 1]] and B = [[1, -1, 0], [0, 1, -1], [0, 0, 1]] = M^T.
Multiplying the joint-space linearization M_j theta'' + D_j theta' + K_j theta = tau by M^T
and substituting theta = M q gives exactly that form with

    J = M^T M_j M,   beta = M^T D_j M,   mgb = -M^T K_j M,

where K_j = d(gravity torque)/d theta (negative-definite part = the inverted pendulum's
toppling stiffness). ``LinkAttitudePlant`` holds the patent form, ``JointSpacePlant`` the
joint-space one; each converts to the other and gives the state-space model with first-order
motor dynamics. All matrices are SI: [kg m^2], [N m s/rad], [N m/rad].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from exotraj.errors import ModelError

__all__ = [
    "ATTITUDE_MAP",
    "GRAVITY_M_S2",
    "JointSpacePlant",
    "LinkAttitudePlant",
    "StateSpace",
    "case_study_plant",
]

GRAVITY_M_S2 = 9.81

#: theta = ATTITUDE_MAP @ q for a serial planar chain of three links ([0041]).
ATTITUDE_MAP = np.array([[1.0, 0.0, 0.0], [-1.0, 1.0, 0.0], [0.0, -1.0, 1.0]])


def _frozen(a: np.ndarray | list, name: str, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.array(a, dtype=float)
    if arr.shape != shape or not np.all(np.isfinite(arr)):
        raise ModelError(f"{name}: expected a finite array of shape {shape}, got {arr.shape}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, slots=True)
class StateSpace:
    """x' = A x + B u, y = C x + D u, with named states, inputs and outputs."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class JointSpacePlant:
    """M_j theta'' + D_j theta' + K_j theta = tau_motor + tau_patient, about ``posture_rad``.

    mass_matrix [kg m^2], damping [N m s/rad], gravity_stiffness K_j = d g / d theta [N m/rad]
    (Pinocchio's generalized gravity g; the toppling inverted pendulum has K_j with negative
    eigenvalues), motor_time_constant_s: the motors' first-order lag [s].
    """

    joint_names: tuple[str, ...]
    posture_rad: np.ndarray
    mass_matrix: np.ndarray
    damping: np.ndarray
    gravity_stiffness: np.ndarray
    motor_time_constant_s: float

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        object.__setattr__(self, "posture_rad", _frozen(self.posture_rad, "posture_rad", (n,)))
        for name in ("mass_matrix", "damping", "gravity_stiffness"):
            object.__setattr__(self, name, _frozen(getattr(self, name), name, (n, n)))
        if not self.motor_time_constant_s > 0:
            raise ModelError(f"motor_time_constant_s = {self.motor_time_constant_s}: expected > 0")

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    def state_space(self) -> StateSpace:
        """States [theta, theta', tau_motor], inputs [u_motor, tau_patient], outputs [theta,
        theta'].

        The motor obeys T tau_motor' = u_motor - tau_motor (u_motor is the torque command [N m]).
        """
        n = self.n_joints
        minv = np.linalg.inv(self.mass_matrix)
        eye, zero = np.eye(n), np.zeros((n, n))
        tau = self.motor_time_constant_s
        a = np.block([
            [zero, eye, zero],
            [-minv @ self.gravity_stiffness, -minv @ self.damping, minv],
            [zero, zero, -eye / tau],
        ])
        b = np.block([[zero, zero], [zero, minv], [eye / tau, zero]])
        c = np.block([[eye, zero, zero], [zero, eye, zero]])
        d = np.zeros((2 * n, 2 * n))
        names = self.joint_names
        return StateSpace(
            a, b, c, d,
            state_names=tuple(f"{j}_rad" for j in names) + tuple(f"{j}_rad_s" for j in names)
            + tuple(f"{j}_motor_nm" for j in names),
            input_names=tuple(f"{j}_motor_cmd_nm" for j in names)
            + tuple(f"{j}_patient_nm" for j in names),
            output_names=tuple(f"{j}_rad" for j in names) + tuple(f"{j}_rad_s" for j in names),
        )

    def to_link_attitude(self) -> LinkAttitudePlant:
        """The patent's form J q'' + beta q' - mgb q = B (C_m + C_o) (three-joint chains only)."""
        if self.n_joints != 3:
            raise ModelError(f"the link-attitude form is for the 3-joint sagittal chain, "
                             f"not {self.n_joints} joints {self.joint_names}")
        m = ATTITUDE_MAP
        return LinkAttitudePlant(
            joint_names=self.joint_names,
            posture_rad=self.posture_rad,
            J=m.T @ self.mass_matrix @ m,
            beta=m.T @ self.damping @ m,
            mgb=-(m.T @ self.gravity_stiffness @ m),
            motor_time_constant_s=self.motor_time_constant_s,
        )


@dataclass(frozen=True, slots=True)
class LinkAttitudePlant:
    """The patent's sagittal model J q'' + beta q' - mgb q = B (C_m + C_o), theta = M q."""

    joint_names: tuple[str, ...]
    posture_rad: np.ndarray
    J: np.ndarray
    beta: np.ndarray
    mgb: np.ndarray
    motor_time_constant_s: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        object.__setattr__(self, "posture_rad", _frozen(self.posture_rad, "posture_rad", (3,)))
        for name in ("J", "beta", "mgb"):
            object.__setattr__(self, name, _frozen(getattr(self, name), name, (3, 3)))

    @property
    def M(self) -> np.ndarray:
        """theta = M q ([0041])."""
        return ATTITUDE_MAP.copy()

    @property
    def B(self) -> np.ndarray:
        """Input torque matrix of [0042]; equal to M^T (virtual work)."""
        return ATTITUDE_MAP.T.copy()

    def to_joint_space(self) -> JointSpacePlant:
        minv = np.linalg.inv(ATTITUDE_MAP)
        return JointSpacePlant(
            joint_names=self.joint_names,
            posture_rad=self.posture_rad,
            mass_matrix=minv.T @ self.J @ minv,
            damping=minv.T @ self.beta @ minv,
            gravity_stiffness=-(minv.T @ self.mgb @ minv),
            motor_time_constant_s=self.motor_time_constant_s,
        )


def case_study_plant(inertia: str = "pendulum", motor_time_constant_s: float = 0.01
                     ) -> LinkAttitudePlant:
    """The patent's case-study plant ([0062]) in link-attitude form, upright posture.

    Reading of the terse text: m = (10, 20, 50) kg for leg, thigh and trunk; "b_i = 0.6 m_i"
    is a link length b = 0.6 m (a length of 0.6 x mass makes no sense dimensionally);
    J_i = m_i b_i^2 / 12 is each link's inertia about its own centre (a uniform rod);
    beta = 5 N m s/rad is the damping matrix 5 I in link coordinates, as written. The COM of
    each rod is at mid-length. omega_n = 10 rad/s and k = 1e-2 belong to the design weights
    (see ``exotraj.design``), not to the plant. The motor lag (10 ms) is not in the text.

    inertia="patent" keeps the patent's diagonal J = diag(m_i b_i^2 / 12); "pendulum" (the
    default) is the true inertia of that triple inverted pendulum in link attitudes (full, e.g.
    J_11 = m1 b^2/12 + m1 (b/2)^2 + (m2 + m3) b^2 = 26.4 kg m^2). The gravity stiffness mgb
    is that of the rods either way: diag(g (m1 b/2 + (m2+m3) b), g (m2 b/2 + m3 b), g m3 b/2).
    """
    m = np.array([10.0, 20.0, 50.0])
    b = 0.6
    g = GRAVITY_M_S2
    if inertia == "patent":
        j = np.diag(m * b**2 / 12.0)
    elif inertia == "pendulum":
        j = np.zeros((3, 3))
        for i in range(3):
            for k in range(3):
                lo = max(i, k)
                # Link lo's own mass, seen by the two lever arms; links above lo carry full b.
                j[i, k] = m[lo] * (b / 2 if i == k else b) * (b / 2) + m[lo + 1:].sum() * b * b
            j[i, i] += m[i] * b**2 / 12.0
    else:
        raise ModelError(f"inertia = {inertia!r}: expected 'patent' or 'pendulum'")
    mgb = np.diag([g * (m[0] * b / 2 + (m[1] + m[2]) * b), g * (m[1] * b / 2 + m[2] * b),
                   g * m[2] * b / 2])
    return LinkAttitudePlant(
        joint_names=("ankle_pitch", "knee_pitch", "hip_pitch"),
        posture_rad=np.zeros(3),
        J=j,
        beta=5.0 * np.eye(3),
        mgb=mgb,
        motor_time_constant_s=motor_time_constant_s,
    )
