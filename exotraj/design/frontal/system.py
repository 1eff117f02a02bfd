"""The frontal extended system of Fig. 12: single stance, under-actuated by the two hips.

Reading of [0077]-[0082] (with [0066]-[0076] for the model), in the joint space of the
Pinocchio linearization of the single-stance quadrilateral (``FrontalPlant`` and
``balance_foot_map`` of ``model.frontal.plant``, re-exported here):

- model (block 53, [0081]): states the stance ankle roll and the two hip rolls and their
  velocities (six integrators, block 56). The free leg's hip pitch and knee pitch are HELD at
  the posture by their own position loops (not part of the frontal exercise, [0037]): the
  reduced model is the roll block of M, D, K, i.e. those joints locked. The stance ankle is
  PASSIVE ([0074]): no motor, no motor state, zero generalized torque from every actuator
  channel; only the two hips act (selection S, 3 x 2).
- local velocity loop (block 52, [0080]): u are the hips' velocity commands [rad/s];
  T_m tau_m' = K_v (u - S^T theta') - tau_m (block 57, C2 = S^T, closes the loop through the
  motor lag). K_v [N m s/rad] is a device setting in ``FrontalRequirements``, so it does not
  move with the inertia spread of the verification.
- patient (block 30): intended hip torques C_o (two components, [0078]) through the muscle
  lag, tau_musc c_p' = C_o - c_p; the EMG measures the intention, y_o = C_o + n_o.
- desired admittance (block 50): theta_o = diag(1 / (k_o + beta_o s)) c_p are the hip
  deflections the compliance would give; yz_0 = J_bal theta_o is the free foot's y, z
  displacement they cause. J_bal = J_yz E is the foot Jacobian on the balance manifold: the
  passive ankle carries no static torque, so a static deflection satisfies K_0 dtheta = 0
  (K_0 = first row of the gravity stiffness), the ankle follows the hips by
  E = [-K_0[1:] / K_00; I]. This is the only steady state an unactuated ankle allows.
- blocks 32-34: the weighted error z_e = W (yz - yz_ref - yz_0), yz = J_yz theta (block 58,
  Cyz2), W = diag(h / (s + lambda)) with h per foot coordinate from the tolerance
  (``foot_weight_gain``).
- uncertainties ([0079]): the DYNAMIC multiplicative pair (z_1, w_1) is the inertia spread,
  read as in Fig. 6: M_0 theta'' = ... - tau_D w_1, z_1 = (delta / tau_D) M_0 theta''_f with
  theta''_f the acceleration low-passed at omega_1 (mass matrix x (1 + delta Delta F(s)));
  the GAIN multiplicative pair (z_2, w_2) is the hip actuators' torque gain, off by up to
  +- delta_g (torque constant, gear efficiency): z_2 = (delta_g / tau_G) tau_m and the torque
  tau_G w_2 added at the hips. tau_D, tau_G are D-scales (``frontal_pipeline``).
- z_u = K_v (u - S^T theta') / actuator budget: the hip torque command against what is left
  of the motor limit beside the posture's gravity torque (``frontal_pipeline``).
- measurements: y = [y_o [N m], theta - theta_ref + n_theta [rad], theta' + n_v [rad/s]] on
  all three joints (the passive ankle has its encoder); yz is computed from them (kinematics,
  [0078]). A foot reference yz_ref enters as the joint reference theta_ref = G yz_ref, G the
  balance-consistent inverse of the foot map ([J_yz; K_0] G = [I; 0]), when
  ``reference_range_m`` > 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from exotraj.design.extended_system import (
    ExtendedSystem,
    _Builder,
    add_mechanics,
    scaled_system,
)
from exotraj.errors import DesignError
from exotraj.model.frontal.plant import FrontalPlant, balance_foot_map

__all__ = [
    "FRONTAL_FORM",
    "FrontalPlant",
    "FrontalRequirements",
    "balance_foot_map",
    "build_frontal_system",
    "foot_reference_gain",
    "foot_weight_gain",
]

FRONTAL_FORM = "frontal"


def _positive(value: object, name: str, n: int) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise DesignError(f"{name} = {value!r}: expected {n} finite values > 0")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, slots=True)
class FrontalRequirements:
    """Compliance, weights and input scalings of the frontal design (Fig. 12), SI units.

    Per hip (2): stiffness_nm_rad k_o [N m/rad], viscosity_nms_rad beta_o [N m s/rad],
    patient_torque_nm C_max [N m], emg_noise_nm [N m], actuator_budget_nm [N m],
    velocity_gain_nms_rad K_v [N m s/rad] (block 52). Per joint (3): torque_disturbance_nm
    t_max [N m] (pushes, e.g. the patent's 10 N m on the standing ankle). weight_bandwidth_rad_s
    lambda [rad/s]; admittance_tolerance: the relative foot-position error allowed at low
    frequency (sets h); muscle_time_constant_s [s]; reference_range_m: the foot reference's
    size [m] (0: no reference input, as in the sagittal design); position_noise_rad [rad],
    velocity_noise_rad_s [rad/s]; inertia_uncertainty delta (mass matrix x 1 +- delta);
    uncertainty_torque_nm tau_D [N m] and uncertainty_bandwidth_rad_s omega_1 [rad/s] of the
    dynamic uncertainty; gain_uncertainty delta_g (actuator gain x 1 +- delta_g) and
    gain_uncertainty_torque_nm tau_G [N m]. ``frontal_pipeline.frontal_requirements_for``
    derives them from the patient and the device.
    """

    stiffness_nm_rad: np.ndarray
    viscosity_nms_rad: np.ndarray
    patient_torque_nm: np.ndarray
    actuator_budget_nm: np.ndarray
    velocity_gain_nms_rad: np.ndarray
    emg_noise_nm: np.ndarray | float | None = None
    torque_disturbance_nm: np.ndarray | float = 10.0
    weight_bandwidth_rad_s: float = 3.0
    admittance_tolerance: float = 0.3
    muscle_time_constant_s: float = 0.05
    reference_range_m: float = 0.0
    position_noise_rad: float = 5e-4
    velocity_noise_rad_s: float = 0.02
    inertia_uncertainty: float = 0.3
    uncertainty_torque_nm: float = 100.0
    uncertainty_bandwidth_rad_s: float = 300.0
    gain_uncertainty: float = 0.2
    gain_uncertainty_torque_nm: float = 50.0

    def __post_init__(self) -> None:
        for name in (
            "stiffness_nm_rad",
            "viscosity_nms_rad",
            "patient_torque_nm",
            "actuator_budget_nm",
            "velocity_gain_nms_rad",
        ):
            object.__setattr__(self, name, _positive(getattr(self, name), name, 2))
        emg = self.emg_noise_nm
        emg = 0.1 * self.patient_torque_nm if emg is None else emg
        object.__setattr__(self, "emg_noise_nm", _positive(emg, "emg_noise_nm", 2))
        object.__setattr__(
            self,
            "torque_disturbance_nm",
            _positive(self.torque_disturbance_nm, "torque_disturbance_nm", 3),
        )
        for name in (
            "weight_bandwidth_rad_s",
            "admittance_tolerance",
            "muscle_time_constant_s",
            "position_noise_rad",
            "velocity_noise_rad_s",
            "uncertainty_torque_nm",
            "uncertainty_bandwidth_rad_s",
            "gain_uncertainty_torque_nm",
        ):
            value = float(getattr(self, name))
            if not (np.isfinite(value) and value > 0):
                raise DesignError(f"{name} = {getattr(self, name)!r}: expected a finite value > 0")
            object.__setattr__(self, name, value)
        for name in ("inertia_uncertainty", "gain_uncertainty"):
            value = float(getattr(self, name))
            if not 0 <= value < 1:
                raise DesignError(
                    f"{name} = {value!r}: expected 0 <= value < 1 (a relative spread)"
                )
            object.__setattr__(self, name, value)
        if not 0 <= self.reference_range_m < np.inf:
            raise DesignError(
                f"reference_range_m = {self.reference_range_m!r}: expected >= 0 "
                "[m] (0 removes the reference input)"
            )

    @property
    def n_joints(self) -> int:
        """The number of compliant (actuated) joints: the two hips."""
        return 2

    def desired_admittance(self, s: complex | np.ndarray) -> np.ndarray:
        """diag(1 / (k_o + beta_o s)) per hip at ``s`` [rad/(N m)], shape (..., 2)."""
        s = np.asarray(s)[..., None]
        return 1.0 / (self.stiffness_nm_rad + self.viscosity_nms_rad * s)


def foot_reference_gain(plant: FrontalPlant) -> np.ndarray:
    """G (3, 2) [rad/m]: the joint reference for a foot displacement, [J_yz; K_0] G = [I; 0]."""
    p = plant.passive[0]
    rows = np.vstack([plant.foot_jacobian_m_rad, plant.gravity_stiffness[p]])
    return np.linalg.solve(rows, np.vstack([np.eye(2), np.zeros((1, 2))]))


def foot_weight_gain(plant: FrontalPlant, requirements: FrontalRequirements) -> np.ndarray:
    """h per foot coordinate (y, z) [1/(m s)]: h / lambda = 1 / (tolerance x d), d [m] the
    foot displacement the patient's full torque range gives through the desired compliance,
    d_i = || J_bal[i] diag(C_max / k_o) ||."""
    req = requirements
    deflection = np.linalg.norm(
        balance_foot_map(plant) * (req.patient_torque_nm / req.stiffness_nm_rad), axis=1
    )
    if np.any(deflection <= 0):
        raise DesignError("the hips do not move the free foot in y or z at this posture")
    return req.weight_bandwidth_rad_s / (req.admittance_tolerance * deflection)


def _frontal_layout(n: int, na: int, with_ref: bool) -> _Builder:
    """The state and channel groups of Fig. 12 (yz_ref only with a foot reference)."""
    states = [
        ("theta", n),
        ("theta_dot", n),
        ("motor", na),
        ("muscle", na),
        ("theta_o", na),
        ("weight", 2),
        ("accel_filter", n),
    ]
    w_groups = [("C_o", na), ("n_o", na), ("n", 2 * n), ("w_1", n), ("w_2", na), ("t", n)]
    w_groups += [("yz_ref", 2)] if with_ref else []
    return _Builder(
        {
            "x": states,
            "w": w_groups,
            "u": [("u", na)],
            "z": [("z_e", 2), ("z_1", n), ("z_2", na), ("z_u", na)],
            "y": [("y_o", na), ("theta_error", n), ("theta_dot_meas", n)],
        },
        n,
    )


def _add_frontal_mechanics(bld: _Builder, plant: FrontalPlant, req: FrontalRequirements) -> None:
    """M0 theta'' = S (tau_m + c_p + tau_G w_2) + t - D theta' - K theta - tau_D w_1, the
    filtered acceleration and z_1; z_2 the hips' torque gain uncertainty."""
    n, na, sel = plant.n_joints, len(plant.actuated), plant.selection
    m0_inv = np.linalg.inv(plant.mass_matrix)
    tau_d, tau_g = req.uncertainty_torque_nm, req.gain_uncertainty_torque_nm
    accel = {
        "theta": -m0_inv @ plant.gravity_stiffness,
        "theta_dot": -m0_inv @ plant.damping,
        "motor": m0_inv @ sel,
        "muscle": m0_inv @ sel,
        "w_2": tau_g * m0_inv @ sel,
        "t": m0_inv @ np.diag(req.torque_disturbance_nm),
        "w_1": -m0_inv * tau_d,
    }
    add_mechanics(bld, accel, n, req.uncertainty_bandwidth_rad_s,
                  req.inertia_uncertainty / tau_d * plant.mass_matrix)
    bld.add("z_2", "motor", req.gain_uncertainty / tau_g * np.eye(na))


def _add_velocity_loop(bld: _Builder, plant: FrontalPlant, req: FrontalRequirements) -> None:
    """The hips' local velocity loop through the motor lag (blocks 52, 57) and z_u."""
    na, sel, t_motor = len(plant.actuated), plant.selection, plant.motor_time_constant_s
    k_v = np.diag(req.velocity_gain_nms_rad)
    bld.add("motor", "motor", -np.eye(na) / t_motor)
    bld.add("motor", "u", k_v / t_motor)
    bld.add("motor", "theta_dot", -k_v @ sel.T / t_motor)
    bld.add("z_u", "u", np.diag(1.0 / req.actuator_budget_nm) @ k_v)
    bld.add("z_u", "theta_dot", -np.diag(1.0 / req.actuator_budget_nm) @ k_v @ sel.T)


def _add_patient_and_admittance(bld: _Builder, req: FrontalRequirements, na: int) -> None:
    """The patient's muscle lag and the desired admittance (blocks 30, 50)."""
    bld.add("muscle", "muscle", -np.eye(na) / req.muscle_time_constant_s)
    bld.add("muscle", "C_o", np.diag(req.patient_torque_nm) / req.muscle_time_constant_s)
    b_inv = np.linalg.inv(np.diag(req.viscosity_nms_rad))
    bld.add("theta_o", "theta_o", -b_inv @ np.diag(req.stiffness_nm_rad))
    bld.add("theta_o", "muscle", b_inv)


def _add_foot_weight(bld: _Builder, plant: FrontalPlant, h: np.ndarray, lam: float) -> None:
    """Weighted foot error x_w' = -lambda x_w + h (J_yz theta - J_bal theta_o - yz_ref)."""
    bld.add("weight", "weight", -lam * np.eye(2))
    bld.add("weight", "theta", h @ plant.foot_jacobian_m_rad)
    bld.add("weight", "theta_o", -h @ balance_foot_map(plant))
    bld.add("z_e", "weight", np.eye(2))


def _emg_noise_nm(req: FrontalRequirements) -> np.ndarray:
    """The hips' EMG noise [N m] (2,): set in ``__post_init__`` (None only before it)."""
    return np.asarray(req.emg_noise_nm, dtype=float)


def _add_frontal_measurements(bld: _Builder, req: FrontalRequirements, n: int) -> None:
    """y = [y_o, theta - theta_ref + n_theta, theta' + n_v] on all three joints."""
    eye = np.eye(n)
    bld.add("y_o", "C_o", np.diag(req.patient_torque_nm))
    bld.add("y_o", "n_o", np.diag(_emg_noise_nm(req)))
    bld.add("theta_error", "theta", eye)
    bld.add("theta_error", "n", np.hstack([req.position_noise_rad * eye, np.zeros((n, n))]))
    bld.add("theta_dot_meas", "theta_dot", eye)
    bld.add("theta_dot_meas", "n", np.hstack([np.zeros((n, n)), req.velocity_noise_rad_s * eye]))


def build_frontal_system(plant: FrontalPlant, requirements: FrontalRequirements) -> ExtendedSystem:
    """The Fig. 12 extended system of ``plant`` (module docstring); form "frontal"."""
    if not isinstance(plant, FrontalPlant) or not isinstance(requirements, FrontalRequirements):
        raise DesignError(
            "build_frontal_system needs a FrontalPlant and FrontalRequirements, "
            f"got {type(plant).__name__} and {type(requirements).__name__}"
        )
    n, req = plant.n_joints, requirements
    na = len(plant.actuated)
    if n != 3 or na != 2:
        raise DesignError(
            f"the frontal design is for 3 joints with 2 actuated hips, got "
            f"{plant.joint_names} with actuated {plant.actuated}"
        )
    h = np.diag(foot_weight_gain(plant, req))
    with_ref = req.reference_range_m > 0
    bld = _frontal_layout(n, na, with_ref)
    _add_frontal_mechanics(bld, plant, req)
    _add_velocity_loop(bld, plant, req)
    _add_patient_and_admittance(bld, req, na)
    _add_foot_weight(bld, plant, h, req.weight_bandwidth_rad_s)
    _add_frontal_measurements(bld, req, n)
    if with_ref:
        ref = req.reference_range_m * np.eye(2)
        bld.add("weight", "yz_ref", -h @ ref)
        bld.add("theta_error", "yz_ref", -foot_reference_gain(plant) @ ref)
    scale = np.concatenate(
        [
            req.patient_torque_nm,
            _emg_noise_nm(req),
            np.full(n, req.position_noise_rad),
            np.full(n, req.velocity_noise_rad_s),
            np.full(n, req.uncertainty_torque_nm),
            np.full(na, req.gain_uncertainty_torque_nm),
            req.torque_disturbance_nm,
        ]
        + ([np.full(2, req.reference_range_m)] if with_ref else [])
    )
    return scaled_system(bld, FRONTAL_FORM, plant, req, scale)
