"""What the therapist and the device ask of the primary loop: compliance, weights, input scalings.

The sagittal extended system of Fig. 6 ([0046]-[0058]) is driven by unit-size disturbances; each
one is multiplied by a factor "chosen according to the characteristics of the specific
exoskeleton" ([0046]). ``DesignRequirements`` holds those factors together with the desired
visco-elastic reaction beta_o theta_o' + k_o theta_o = C_o of [0044] and the weight
W = diag(h / (s + lambda)) of [0051]. Every factor is the size of one physical signal:

- ``patient_torque_nm``: the range of the patient's voluntary joint torques C_o, derived from the
  patient's mass (``exotraj.design.scalings``: 10 % of a healthy leg's peak torque, 12, 18,
  18 N m for 75 kg).
- ``torque_disturbance_nm``: external torques t (pushes, unmodelled friction), 10 N m: the
  bell-shaped disturbance the patent applies in its simulations (Fig. 13-16).
- ``actuator_budget_nm``: the motor torque limits of the paired sagittal joints (300, 400,
  400 N m); the objective z_u = u / budget. At the standing design posture the reference's
  gravity torque is balanced, so the whole limit is the primary loop's. Holding a compliant
  deflection C_max / k_o of a standing patient against gravity (a toppling stiffness of
  800-1200 N m/rad) takes ~100 N m at the ankle: the earlier 200 N m on every joint left too
  little for the rest (gamma 1.75 on the real plant).
- ``torque_rate_budget_nm_s`` R: the motor torque rate budget, z_u = u / budget + tau_m' / R
  (``exotraj.design.extended_system``): the budget of u falls from the motor limit at low
  frequency to R T_m above the motor bandwidth. An ankle torque tau moves the ZMP by
  tau / (m g) at once, so a fast torque is a ZMP excursion: ``exotraj.design.scalings`` sets
  (admittance form) R = m g (L / 2) / T_m, the rate that moves the ZMP by half the foot
  plate's length L in one motor time constant (11 kN m/s, R T_m = 110 N m for the default
  patient and device).
  Default inf: no rate objective (z_u = u / budget, the earlier design).
- ``reference_range_rad``: the size of the joint-reference deviations the loop must track
  within its bandwidth. Default 0: the design is linearized about the reference posture, whose
  gravity torque the reference generator supplies; the controller of Fig. 4 only sees
  theta - theta_ref, so at low frequency it cannot tell a reference change from a patient
  motion against gravity, and a reference input would dominate gamma at DC.
- ``emg_noise_nm``: the error of the EMG estimate of C_o, 10 % of the patient torque range
  (1.2, 1.8, 1.8 N m).
- ``position_noise_rad`` 5e-4 rad (a 14-bit encoder plus joint play) and
  ``velocity_noise_rad_s`` 0.02 rad/s (the filtered 1 kHz difference of that encoder).
- ``weight_bandwidth_rad_s`` lambda = 3 rad/s (0.5 Hz, the pace of sit-to-stand and weight
  shifts) and ``viscosity_nms_rad`` 30 N m s/rad (corner k_o / beta_o = 5 rad/s): following
  1 / (k_o + beta_o s) means the motors carry the patient's inertia, M lambda^2 x deflection,
  about 70 N m at the ankle (M_11 ~ 90 kg m^2) for lambda = 3 rad/s; the patent's 10 rad/s
  would need ten times the actuator budget.
- ``inertia_uncertainty``: the relative spread of the inertia, 0.3 (mass matrix 0.7..1.3 x).
- ``uncertainty_torque_nm`` tau_D and ``uncertainty_bandwidth_rad_s`` omega_1: the scaling and
  the band of the inertia-uncertainty channel. The spread is M = M_0 (1 + delta Delta), a
  scalar Delta, so any matrix D-scaling commutes with it; exotraj scales by the inertia
  itself: w_1 enters as the torque tau_D w_1 and z_1 = (delta / tau_D) M_0 theta''_f, where
  theta''_f is the acceleration low-passed at omega_1. The loop w_1 -> z_1 is unchanged by
  tau_D, which only trades the robustness channel against the others (external torques t
  accelerate the links directly, t -> z_1 = delta t_max / tau_D above the loop bandwidth: the
  first try's floor of 1.76). tau_D is therefore a D-scale, chosen per plant to minimize the
  full-order gamma (``exotraj.design.scalings.choose_uncertainty_scale``, the D-step of
  mu-synthesis); the default 120 N m is that choice on the default patient (122.6 N m).
  The low-pass keeps the extended system strictly proper in w (D11 = 0: slycot's sb10ad
  refuses every gamma otherwise, and the Riccati test of ``hinf_reference`` assumes it);
  300 rad/s is three times the motor bandwidth, and the true inertia spread is verified
  separately (``exotraj.design.verify``).
- ``admittance_tolerance``: the relative error of the achieved admittance allowed at low
  frequency: W's DC gain h / lambda is 1 / (tolerance x patient deflection), with the patient
  deflection C_max / k_o; 0.3 keeps the achieved admittance within 3 dB for gamma near 1.
  So h = lambda k_o / (tolerance C_max) [1/(rad s)] follows the therapist's stiffness, and a
  stiffer setting asks for the same relative accuracy.

Readings of the case study ([0062]): omega_n = 10 rad/s is lambda, the bandwidth of W; k = 1e-2
is the desired viscosity beta_o [N m s/rad]; the "up to 20 rad/(N m)" admittance of [0063] is
k_o = 0.05 N m/rad. Those values show the range of the design, not a clinical setting: with
k_o = 0.05 N m/rad, 30 N m would move a joint by 600 rad. The case study therefore uses unit
patient torque (1 N m, the patent's plots are per N m) and scales the other inputs with it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from exotraj.arrays import read_only
from exotraj.errors import DesignError

__all__ = ["DesignRequirements", "Requirements"]


class Requirements(Protocol):
    """What the code shared by both planes reads of a design's requirements.

    ``ExtendedSystem.requirements`` holds a ``DesignRequirements`` (sagittal) or an
    ``exotraj.design.frontal.system.FrontalRequirements`` (frontal); the plane's own code narrows
    it with ``isinstance``. Per compliant joint: stiffness_nm_rad k_o [N m/rad],
    viscosity_nms_rad beta_o [N m s/rad]; the input scalings patient_torque_nm C_max and
    torque_disturbance_nm t_max [N m] (arrays once validated; typed as the fields accept them);
    weight_bandwidth_rad_s lambda [rad/s].
    """

    @property
    def stiffness_nm_rad(self) -> np.ndarray: ...

    @property
    def viscosity_nms_rad(self) -> np.ndarray: ...

    @property
    def patient_torque_nm(self) -> np.ndarray | float: ...

    @property
    def torque_disturbance_nm(self) -> np.ndarray | float: ...

    @property
    def weight_bandwidth_rad_s(self) -> float: ...

    @property
    def n_joints(self) -> int: ...

    def desired_admittance(self, s: complex | np.ndarray) -> np.ndarray: ...


def _per_joint(value: object, name: str, n: int | None) -> np.ndarray:
    arr = np.atleast_1d(np.array(value, dtype=float))
    if arr.ndim != 1 or (n is not None and arr.shape != (n,)):
        raise DesignError(f"{name} = {value!r}: expected one value per joint ({n} joints)")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise DesignError(f"{name} = {value!r}: expected finite values > 0")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, slots=True)
class DesignRequirements:
    """Per-joint compliance, weights and input scalings of the primary-loop design.

    stiffness_nm_rad k_o [N m/rad] and viscosity_nms_rad beta_o [N m s/rad]: the desired
    reaction per joint; weight_bandwidth_rad_s lambda [rad/s]; muscle_time_constant_s [s];
    the scalings are described in the module docstring. Per-joint fields are arrays of
    length n_joints (patient_torque_nm, torque_disturbance_nm, actuator_budget_nm,
    torque_rate_budget_nm_s [N m/s], inf for none).
    """

    stiffness_nm_rad: np.ndarray
    viscosity_nms_rad: np.ndarray
    weight_bandwidth_rad_s: float = 3.0
    admittance_tolerance: float = 0.3
    muscle_time_constant_s: float = 0.05
    # The per-joint defaults are factories: a dataclass refuses an array default (mutable), and
    # a tuple is not an "np.ndarray | float"; __post_init__ makes every one a read-only array.
    patient_torque_nm: np.ndarray | float = field(
        default_factory=lambda: np.array([12.0, 18.0, 18.0])
    )
    torque_disturbance_nm: np.ndarray | float = 10.0
    actuator_budget_nm: np.ndarray | float = field(
        default_factory=lambda: np.array([300.0, 400.0, 400.0])
    )
    reference_range_rad: float = 0.0
    emg_noise_nm: np.ndarray | float = field(
        default_factory=lambda: np.array([1.2, 1.8, 1.8])
    )
    position_noise_rad: float = 5e-4
    velocity_noise_rad_s: float = 0.02
    inertia_uncertainty: float = 0.3
    uncertainty_torque_nm: float = 120.0
    uncertainty_bandwidth_rad_s: float = 300.0
    torque_rate_budget_nm_s: np.ndarray | float = np.inf

    def __post_init__(self) -> None:
        k = _per_joint(self.stiffness_nm_rad, "stiffness_nm_rad", None)
        n = k.size
        object.__setattr__(self, "stiffness_nm_rad", k)
        for name in ("viscosity_nms_rad", "patient_torque_nm", "torque_disturbance_nm",
                     "actuator_budget_nm", "emg_noise_nm"):
            value = getattr(self, name)
            if isinstance(value, tuple):
                value = np.array(value, dtype=float)
            if np.ndim(value) == 0:
                value = np.full(n, float(value))
            object.__setattr__(self, name, _per_joint(value, name, n))
        rate = np.broadcast_to(np.asarray(self.torque_rate_budget_nm_s, dtype=float), (n,))
        if rate.shape != (n,) or np.any(np.isnan(rate)) or np.any(rate <= 0):
            raise DesignError(f"torque_rate_budget_nm_s = {self.torque_rate_budget_nm_s!r}: "
                              "expected one value or one per joint, > 0 (inf: no bound)")
        object.__setattr__(self, "torque_rate_budget_nm_s", read_only(rate))
        for name in ("weight_bandwidth_rad_s", "admittance_tolerance", "muscle_time_constant_s",
                     "position_noise_rad", "velocity_noise_rad_s", "uncertainty_torque_nm",
                     "uncertainty_bandwidth_rad_s"):
            value = float(getattr(self, name))
            if not (np.isfinite(value) and value > 0):
                raise DesignError(f"{name} = {getattr(self, name)!r}: expected a finite value > 0")
            object.__setattr__(self, name, value)
        if not 0 <= self.reference_range_rad < np.inf:
            raise DesignError(f"reference_range_rad = {self.reference_range_rad!r}: "
                              "expected >= 0 (0 removes the reference input)")
        if not 0 <= self.inertia_uncertainty < 1:
            raise DesignError(f"inertia_uncertainty = {self.inertia_uncertainty!r}: "
                              "expected 0 <= value < 1 (a relative spread)")

    @property
    def n_joints(self) -> int:
        return int(self.stiffness_nm_rad.size)

    @property
    def weight_gain(self) -> np.ndarray:
        """h of W = h / (s + lambda) per joint [1/(rad s)]: h / lambda = k_o / (tol C_max)."""
        return (self.weight_bandwidth_rad_s * self.stiffness_nm_rad
                / (self.admittance_tolerance * self.patient_torque_nm))

    def desired_admittance(self, s: complex | np.ndarray) -> np.ndarray:
        """diag(1 / (k_o + beta_o s)) at ``s`` [rad/(N m)], shape (..., n_joints)."""
        s = np.asarray(s)[..., None]
        return 1.0 / (self.stiffness_nm_rad + self.viscosity_nms_rad * s)

    @classmethod
    def therapist_default(cls, n_joints: int = 3, stiffness_nm_rad: float = 150.0,
                          viscosity_nms_rad: float = 30.0) -> DesignRequirements:
        """A realistic clinical setting: k_o 150 N m/rad, beta_o 30 N m s/rad on every joint,
        with the scalings of the default 75 kg patient on the default device (for 3 joints;
        ``exotraj.design.scalings.requirements_for`` derives them for any patient)."""
        if n_joints == 3:
            return cls(stiffness_nm_rad=np.full(n_joints, stiffness_nm_rad),
                       viscosity_nms_rad=np.full(n_joints, viscosity_nms_rad))
        return cls(stiffness_nm_rad=np.full(n_joints, stiffness_nm_rad),
                   viscosity_nms_rad=np.full(n_joints, viscosity_nms_rad),
                   patient_torque_nm=18.0, actuator_budget_nm=400.0, emg_noise_nm=1.8)

    @classmethod
    def patent_case_study(cls) -> DesignRequirements:
        """The case study of [0062]-[0063] (see the module docstring for the reading).

        k_o = 0.05 N m/rad (20 rad/(N m)), beta_o = 1e-2 N m s/rad, lambda = 10 rad/s, unit
        patient torque; the other inputs keep their ratio to the patient torque of the
        clinical default, and the actuator budget covers holding the 20 rad/(N m) deflection
        against gravity in the linear model (1e4 N m).
        """
        return cls(stiffness_nm_rad=np.full(3, 0.05), viscosity_nms_rad=np.full(3, 1e-2),
                   weight_bandwidth_rad_s=10.0, patient_torque_nm=1.0,
                   torque_disturbance_nm=1.0 / 3.0, actuator_budget_nm=1e4,
                   reference_range_rad=0.1, emg_noise_nm=0.1,
                   uncertainty_torque_nm=1.0 / 3.0)
