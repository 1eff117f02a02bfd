"""The fixed controller structure of the NLP: copies of the unmeasured subsystems + a static gain.

The extended system's states split into what the controller measures (theta, theta' through
the encoders), what it cannot measure but can reproduce exactly from known signals, and what
only shapes the objectives. The reproducible ones are the ``COPIED_GROUPS``: the motor (driven
by u), the muscle (driven by C_o, measured by the EMG y_o), the desired deflection theta_o
(driven by the muscle) and the weight W (driven by theta - theta_o). The acceleration filter
of the uncertainty channel is not copied: it only feeds the objective z_1. The controller is

    x_c' = A_c x_c + B_cy y + B_cu u,       u = K [y; x_c] = D_k y + C_k x_c,

(A_c, B_cy, B_cu) the plant's own rows for these states, so with no noise x_c equals the plant
states it copies (the copy error is driven by the noise only, through stable dynamics). Its
state-space form is A_k = A_c + B_cu C_k, B_k = B_cy + B_cu D_k: of order 12 for the sagittal
admittance form (3 joints x motor, muscle, theta_o, weight), 9 for the impedance form (no
theta_o). The design variables are the 3 x (9 + n_c) entries of K: u is linear in them, which
conditions the NLP far better than a pole/residue parameterization.

B_cy is found by least squares on the plant's rows: B_cy [C2, D21] = [A_(c,other), B1_c] on
the state columns and on the disturbance columns that drive the copies (C_o), which has an
exact solution for the sagittal systems (``copy_residual`` = 0); the noise columns are left
out, so the EMG noise enters the copies as it enters the measurement.

Warm start: the H-infinity state-feedback gain F (u = F x at gamma >= gamma_opt) read on this
structure, theta and theta' from the encoders and the copied states from the copies; the
accelerations' filter state is dropped from F.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from exotraj.arrays import read_only
from exotraj.design.extended_system import ExtendedSystem
from exotraj.design.verify import StateSpace
from exotraj.errors import DesignError

__all__ = [
    "COPIED_GROUPS",
    "MEASURED_GROUPS",
    "CopyStructure",
    "augmented_plant",
    "copy_structure",
    "gain_from_state_feedback",
]

#: State groups the controller reproduces, in this order, when the system has them.
COPIED_GROUPS = ("motor", "muscle", "theta_o", "weight")
#: State groups the encoders measure (theta_error = theta - theta_ref, theta_dot_meas).
MEASURED_GROUPS = ("theta", "theta_dot")
#: Rows of B1 below this (relative to B1's largest entry) do not drive the copies.
DRIVE_RTOL = 1e-12


@dataclass(frozen=True, slots=True)
class CopyStructure:
    """The copy dynamics x_c' = A_c x_c + B_cy y + B_cu u of ``system`` (module docstring).

    state_index: the extended-system states the copies reproduce; copy_residual: the relative
    least-squares residual of B_cy (0: the copies are exact with no noise).
    """

    A_c: np.ndarray
    B_cy: np.ndarray
    B_cu: np.ndarray
    state_index: tuple[int, ...]
    groups: tuple[str, ...]
    copy_residual: float

    def __post_init__(self) -> None:
        for name in ("A_c", "B_cy", "B_cu"):
            object.__setattr__(self, name, read_only(getattr(self, name)))

    @property
    def order(self) -> int:
        return self.A_c.shape[0]

    def controller(self, gain: np.ndarray) -> StateSpace:
        """(A_k, B_k, C_k, D_k) of u = gain [y; x_c], gain of shape (n_u, n_y + order)."""
        gain = np.asarray(gain, dtype=float)
        n_y = self.B_cy.shape[1]
        if gain.shape != (self.B_cu.shape[1], n_y + self.order):
            raise DesignError(
                f"gain has shape {gain.shape}, expected "
                f"{(self.B_cu.shape[1], n_y + self.order)} (u from [y; x_c])"
            )
        d_k, c_k = gain[:, :n_y], gain[:, n_y:]
        return self.A_c + self.B_cu @ c_k, self.B_cy + self.B_cu @ d_k, c_k.copy(), d_k.copy()


def _indices(system: ExtendedSystem, groups: tuple[str, ...]) -> np.ndarray:
    n = system.A.shape[0]
    return np.concatenate([np.arange(n)[system.state_group(g)] for g in groups]).astype(int)


def copy_structure(system: ExtendedSystem) -> CopyStructure:
    """The copies of ``COPIED_GROUPS`` in ``system`` (raises DesignError if it has none)."""
    present = tuple(name for name, _, _ in system.state_groups)
    groups = tuple(g for g in COPIED_GROUPS if g in present)
    if not groups or any(g not in present for g in MEASURED_GROUPS):
        raise DesignError(
            f"the copy structure needs the state groups {MEASURED_GROUPS} and some "
            f"of {COPIED_GROUPS}; the system has {present}"
        )
    a, b1, b2, _, c2, _, _, d21, _ = system.partition()
    idx = _indices(system, groups)
    other = np.setdiff1d(np.arange(a.shape[0]), idx)
    drive = np.flatnonzero(np.abs(b1[idx]).max(axis=0) > DRIVE_RTOL * np.abs(b1).max())
    lhs = np.hstack([c2[:, other], d21[:, drive]])  # (n_y, columns)
    rhs = np.hstack([a[np.ix_(idx, other)], b1[np.ix_(idx, drive)]])
    b_cy = np.linalg.lstsq(lhs.T, rhs.T, rcond=None)[0].T
    residual = float(np.linalg.norm(b_cy @ lhs - rhs) / max(float(np.linalg.norm(rhs)), 1e-300))
    return CopyStructure(
        A_c=a[np.ix_(idx, idx)].copy(),
        B_cy=b_cy,
        B_cu=b2[idx].copy(),
        state_index=tuple(int(i) for i in idx),
        groups=groups,
        copy_residual=residual,
    )


def augmented_plant(system: ExtendedSystem, structure: CopyStructure) -> StateSpace:
    """(A, B, C, D) of the plant with the copies appended: inputs [w; u], outputs
    [z; y; x_c]; the controller is then the static gain u = K [y; x_c] (D22 = 0)."""
    a, b1, b2, c1, c2, d11, d12, d21, _ = system.partition()
    n, nc, n_y = a.shape[0], structure.order, c2.shape[0]
    n_w, n_u = b1.shape[1], b2.shape[1]
    a_aug = np.block([[a, np.zeros((n, nc))], [structure.B_cy @ c2, structure.A_c]])
    b_aug = np.block([[b1, b2], [structure.B_cy @ d21, structure.B_cu]])
    c_aug = np.block(
        [
            [c1, np.zeros((c1.shape[0], nc))],
            [c2, np.zeros((n_y, nc))],
            [np.zeros((nc, n)), np.eye(nc)],
        ]
    )
    d_aug = np.block(
        [[d11, d12], [d21, np.zeros((n_y, n_u))], [np.zeros((nc, n_w)), np.zeros((nc, n_u))]]
    )
    return a_aug, b_aug, c_aug, d_aug


def gain_from_state_feedback(
    system: ExtendedSystem, structure: CopyStructure, feedback: np.ndarray
) -> np.ndarray:
    """The gain K (n_u, n_y + order) that applies u = F x with theta, theta' read from the
    encoders (theta_error, theta_dot_meas) and the copied states from the copies; F's other
    columns (the acceleration filter) are dropped. No feedforward of y_o beyond the copies."""
    feedback = np.asarray(feedback, dtype=float)
    n_y = system.n_y
    gain = np.zeros((feedback.shape[0], n_y + structure.order))
    for state, measurement in zip(MEASURED_GROUPS, ("theta_error", "theta_dot_meas"), strict=True):
        gain[:, system.group(measurement)] = feedback[:, system.state_group(state)]
    gain[:, n_y:] = feedback[:, list(structure.state_index)]
    return gain
