"""The robust controller of ``exotraj design`` as the simulator's primary law.

``exotraj design`` writes ``controller.npz`` + ``controller.json`` (``exotraj.design.folder``
reads them as a ``DesignedController``): a 2-DOF controller
u = K(s) [y_o; theta - theta_ref; theta'] designed on the joint-space linearization of the
patient in the device about ``plant_posture_rad`` (standing), discretised at 1 kHz (Tustin).
The simulator (``exotraj.control.sagittal.primary``) runs a ``DiscreteController`` with inputs
w = [y_o, theta_ref - theta, theta'_ref - theta'] and outputs [u_m, theta_o].
``design.folder.read_design`` reads and validates the two files; ``adapt_design`` turns what
it read into that interface; ``load_designed_controller`` does both (the inhibited design
beside them: ``exotraj.control.sagittal.inhibited_pair``).

How the design's signals are read in the nonlinear loop (documented choices):

- Inputs. The design's measurement is theta_error = theta - theta_ref (its reference range is
  0: the reference is the linearization posture, whose gravity the reference feedforward
  supplies) and theta_dot_meas = theta' (a zero reference velocity). In the moving exercise the
  reference's own motion is the feedforward's (``ReferenceFeedforward``), so the design's
  velocity input is read as the velocity error theta' - theta'_ref. Both error columns of the
  design's B and D are therefore negated: [y_o, -(theta_ref - theta), -(theta'_ref - theta')].
- theta_o. The design's purpose is that the achieved admittance C_o -> theta follows the
  desired visco-elastic reaction beta_o theta_o' + k_o theta_o = C_o ([0044], [0049]-[0050]);
  the design itself has no theta_o output. The adapter adds one: diag(1 / (k_o + beta_o s))
  applied to y_o, zero-order hold at the sample time, one state per joint, the k_o, beta_o the
  design was made for (``controller.json`` ``requirements``). The postural loop and the
  inhibitor use it as the offset the patient is allowed. Where the achieved admittance differs
  from the desired one (``dc_admittance_rad_per_nm`` in the json: about -3 dB at DC for the
  default design) the postural loop's model of the deflection is off by that much.
- Gravity at the offset. The simulator adds the inverse dynamics at the commanded posture
  theta_ref + delta + theta_o. The design's u already holds the deflection against gravity
  (its plant M theta'' + D theta' + K theta = u + c_p has the gravity stiffness K in it), so
  the feedforward's K theta_o would be counted twice. The adapter subtracts it: u_m = u -
  K theta_o, with K the design's ``plant_gravity_stiffness`` (exact to first order about the
  design posture). ``feedforward_offset_correction=False`` keeps the raw u.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from exotraj.control.sagittal.primary import DiscreteController
from exotraj.design.folder import (
    SAGITTAL_JOINT_NAMES,
    SAMPLE_TIME_S,
    DesignedController,
    read_design,
)

__all__ = [
    "adapt_design",
    "desired_admittance_filter",
    "load_designed_controller",
]


def desired_admittance_filter(
    stiffness_nm_rad: np.ndarray, viscosity_nms_rad: np.ndarray, dt_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """(a, b) per joint of the zero-order hold of theta_o = y_o / (k_o + beta_o s):
    theta_o[k+1] = a theta_o[k] + b y_o[k], a = exp(-k_o dt / beta_o), b = (1 - a) / k_o."""
    a = np.exp(-np.asarray(stiffness_nm_rad) * dt_s / np.asarray(viscosity_nms_rad))
    return a, (1.0 - a) / np.asarray(stiffness_nm_rad)


def adapt_design(
    design: DesignedController, feedforward_offset_correction: bool = True
) -> DiscreteController:
    """The design in the simulator's interface (module docstring): inputs [y_o, theta_ref -
    theta, theta'_ref - theta'], outputs [u_m, theta_o]; its states are the design's, then
    one theta_o per joint."""
    n, ns = design.n_joints, design.n_states
    eye, zero = np.eye(n), np.zeros((n, n))
    flip = np.diag(np.concatenate([np.ones(n), -np.ones(2 * n)]))
    a_o, b_o = desired_admittance_filter(
        design.stiffness_nm_rad, design.viscosity_nms_rad, design.sample_time_s
    )
    correction = -design.gravity_stiffness_nm_rad if feedforward_offset_correction else zero
    a = np.block([[design.A_d, np.zeros((ns, n))], [np.zeros((n, ns)), np.diag(a_o)]])
    b = np.vstack([design.B_d @ flip, np.hstack([np.diag(b_o), zero, zero])])
    c = np.block([[design.C_d, correction], [np.zeros((n, ns)), eye]])
    d = np.vstack([design.D_d @ flip, np.zeros((n, 3 * n))])
    j = design.joint_names
    inputs = (
        tuple(f"{x}_emg_nm" for x in j)
        + tuple(f"{x}_error_rad" for x in j)
        + tuple(f"{x}_error_rad_s" for x in j)
    )
    outputs = tuple(f"{x}_motor_cmd_nm" for x in j) + tuple(f"{x}_offset_rad" for x in j)
    return DiscreteController(a, b, c, d, design.sample_time_s, inputs, outputs)


def load_designed_controller(
    path: Path | str,
    joint_names: tuple[str, ...] = SAGITTAL_JOINT_NAMES,
    dt_s: float = SAMPLE_TIME_S,
    feedforward_offset_correction: bool = True,
) -> DiscreteController:
    """The controller ``exotraj design`` wrote in ``path`` (folder or file), validated for a
    model with ``joint_names`` at ``dt_s`` [s], as the simulator's primary law."""
    return adapt_design(read_design(path, joint_names, dt_s), feedforward_offset_correction)
