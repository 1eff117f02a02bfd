"""The design's input scalings, derived from the patient and the device, and the D-scale step.

Every disturbance of the extended system enters scaled by its physical size, so gamma measures
the design against the signals it must handle. Those sizes come from the patient and from the
exoskeleton, never from a hand-tuned constant:

- patient torque range C_max [N m]: the voluntary effort the compliance must render faithfully.
  A healthy adult's peak isometric torque of one leg, normalized by body mass, is about
  1.6 N m/kg (ankle plantarflexion), 2.4 N m/kg (knee extension) and 2.4 N m/kg (hip
  extension) (``HEALTHY_PEAK_TORQUE_NM_KG``, rounded from the isokinetic norms of the
  rehabilitation literature, e.g. Harbo, Brincks and Andersen 2012). A rehabilitation patient
  guided through an exercise uses a small part of it: ``PATIENT_EFFORT_FRACTION`` = 0.1 of one
  leg. For the default 75 kg patient: 12, 18, 18 N m. Larger efforts are the inhibitor's case
  ([0117]): the admittance is stiffened, not followed.
- actuator budget [N m]: the motor torque limit of each paired sagittal joint (the device's
  ``max_torque_nm``, 300, 400, 400 N m). The design is linearized at standing, where the
  reference's gravity torque is balanced, so the whole limit is available to the primary loop;
  z_u = u / limit <= 1 keeps the motors unsaturated for unit-size disturbances.
- torque rate budget [N m/s] (``torque_rate_budget_nm_s``, admittance form): m g (L / 2) / T_m,
  the rate of a motor torque that moves the ZMP (by tau / (m g)) over half the foot plate's
  length L within one motor time constant T_m; the high-frequency budget of u is then
  m g L / 2 (110 N m for 75 kg), a third of the ankle limit. Without it the NLP's ankle gains
  grew to -3.7e4 N m/rad and the designs lost ZMP margin in the nonlinear loop
  (``exotraj.design.synthesis``).
- EMG noise: ``EMG_NOISE_FRACTION`` = 0.1 of the patient torque range (an EMG-to-torque
  estimate calibrated on the patient).
- reference range: 0 (see ``DesignRequirements``: the reference generator supplies the
  reference's gravity torque; a reference input would dominate gamma at DC).
- torque disturbance t, encoder noises: the ``DesignRequirements`` defaults (10 N m, the
  patent's bell-shaped push; a 14-bit encoder).

The uncertainty channel's scale tau_D is not a physical size but a D-scaling: Delta is a
repeated scalar, so the closed loop from w_1 to z_1 does not depend on tau_D, while the other
channels do. ``choose_uncertainty_scale`` takes the tau_D that minimizes the full-order gamma
(a golden-section search on log tau_D): the D-step of a D-K iteration, the mu-synthesis of
[0059] with a static scalar D.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from exotraj.design.extended_system import build_extended_system
from exotraj.design.hinf_reference import BISECTION_RTOL, riccati_controller
from exotraj.design.requirements import DesignRequirements
from exotraj.errors import DesignError
from exotraj.model.exoskeleton import Footplate
from exotraj.model.linear_plant import JointSpacePlant

__all__ = [
    "EMG_NOISE_FRACTION",
    "GRAVITY_M_S2",
    "HEALTHY_PEAK_TORQUE_NM_KG",
    "PATIENT_EFFORT_FRACTION",
    "RATE_BUDGET_FORMS",
    "ZMP_SHIFT_PER_MOTOR_LAG_M",
    "choose_uncertainty_scale",
    "full_order_gamma",
    "golden_section_min",
    "patient_torque_range_nm",
    "requirements_for",
    "torque_rate_budget_nm_s",
]

#: Peak isometric torque of one healthy leg per body mass [N m/kg]: ankle, knee, hip (sagittal).
HEALTHY_PEAK_TORQUE_NM_KG = (1.6, 2.4, 2.4)
#: The part of it a rehabilitation patient applies while guided (see the module docstring).
PATIENT_EFFORT_FRACTION = 0.1
#: EMG-to-torque estimation error relative to the patient torque range.
EMG_NOISE_FRACTION = 0.1
#: Gravity [m/s^2], for the ZMP shift tau / (m g) of an ankle torque tau.
GRAVITY_M_S2 = 9.81
#: The ZMP shift [m] a motor torque may cause within one motor time constant: half the length
#: of the default foot plate's support region (-0.05..0.25 m), ``torque_rate_budget_nm_s``.
ZMP_SHIFT_PER_MOTOR_LAG_M = 0.5 * (Footplate().toe_m + Footplate().heel_m)
#: The forms whose requirements carry the torque-rate budget. Not the impedance form (Fig. 7)
#: yet: with it, its 9-state copy NLP stalls at 1.18 x gamma_opt (the 1 kHz loop binds from the
#: warm start on; 1.13 x after 6 rounds of 50 iterations, 74 s), outside the issue's 5 %.
RATE_BUDGET_FORMS = ("admittance",)
#: Search interval of the D-scale tau_D [N m] and the golden-section steps.
UNCERTAINTY_SCALE_RANGE_NM = (5.0, 2000.0)
UNCERTAINTY_SCALE_STEPS = 14
#: Upper end of the gamma bisection when scanning tau_D (a worse scale is rejected anyway).
GAMMA_SCAN_MAX = 100.0


def patient_torque_range_nm(mass_kg: float, n_joints: int = 3) -> np.ndarray:
    """C_max per sagittal joint [N m] for a patient of ``mass_kg`` [kg] (ankle, knee, hip)."""
    if not (np.isfinite(mass_kg) and mass_kg > 0):
        raise DesignError(f"mass_kg = {mass_kg!r}: expected a finite mass > 0 [kg]")
    if n_joints != len(HEALTHY_PEAK_TORQUE_NM_KG):
        raise DesignError(
            f"n_joints = {n_joints}: the torque norms are for the 3 sagittal "
            "joints (ankle, knee, hip)"
        )
    return PATIENT_EFFORT_FRACTION * mass_kg * np.array(HEALTHY_PEAK_TORQUE_NM_KG)


def torque_rate_budget_nm_s(mass_kg: float, motor_time_constant_s: float) -> float:
    """The motor torque rate budget [N m/s] of a patient of ``mass_kg`` [kg]: the rate of a
    torque that moves the ZMP by ``ZMP_SHIFT_PER_MOTOR_LAG_M`` (tau / (m g)) within one motor
    time constant ``motor_time_constant_s`` [s]: m g ZMP_SHIFT_PER_MOTOR_LAG_M / T_m."""
    if not (np.isfinite(mass_kg) and mass_kg > 0) or not motor_time_constant_s > 0:
        raise DesignError(
            f"mass_kg = {mass_kg!r}, motor_time_constant_s = {motor_time_constant_s!r}: "
            "expected both > 0"
        )
    return mass_kg * GRAVITY_M_S2 * ZMP_SHIFT_PER_MOTOR_LAG_M / motor_time_constant_s


def full_order_gamma(
    plant: JointSpacePlant,
    requirements: DesignRequirements,
    form: str = "admittance",
    gamma_max: float = GAMMA_SCAN_MAX,
) -> float:
    """The bisected full-order gamma_opt (inf if above ``gamma_max``)."""
    system = build_extended_system(plant, requirements, form)
    if riccati_controller(system, gamma_max) is None:
        return float("inf")
    lo, hi = 1e-3, gamma_max
    while hi / lo > 1 + BISECTION_RTOL:
        mid = np.sqrt(lo * hi)
        lo, hi = (lo, mid) if riccati_controller(system, mid) is not None else (mid, hi)
    return float(hi)


def golden_section_min(cost: Callable[[float], float], lo: float, hi: float, steps: int
                       ) -> tuple[float, float]:
    """(argument, value) of the smallest ``cost`` found by ``steps`` golden-section steps on
    [lo, hi] (the scale searches of both planes: one minimum, evaluations are expensive)."""
    ratio = (np.sqrt(5.0) - 1) / 2
    a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    fa, fb = cost(a), cost(b)
    for _ in range(steps):
        if fa <= fb:
            hi, b, fb = b, a, fa
            a = hi - ratio * (hi - lo)
            fa = cost(a)
        else:
            lo, a, fa = a, b, fb
            b = lo + ratio * (hi - lo)
            fb = cost(b)
    return (a, fa) if fa <= fb else (b, fb)


def choose_uncertainty_scale(
    plant: JointSpacePlant, requirements: DesignRequirements, form: str = "admittance"
) -> DesignRequirements:
    """``requirements`` with the D-scale tau_D [N m] that minimizes the full-order gamma."""
    lo, hi = np.log(UNCERTAINTY_SCALE_RANGE_NM[0]), np.log(UNCERTAINTY_SCALE_RANGE_NM[1])

    def cost(log_tau: float) -> float:
        req = dataclasses.replace(requirements, uncertainty_torque_nm=float(np.exp(log_tau)))
        return full_order_gamma(plant, req, form)

    best, value = golden_section_min(cost, lo, hi, UNCERTAINTY_SCALE_STEPS)
    if not np.isfinite(value):
        raise DesignError(
            f"no stabilizing H-infinity controller with gamma <= {GAMMA_SCAN_MAX:g}"
            " for any uncertainty scale: check the plant and the requirements"
        )
    return dataclasses.replace(requirements, uncertainty_torque_nm=float(np.exp(best)))


def requirements_for(
    plant: JointSpacePlant,
    mass_kg: float,
    max_torque_nm: np.ndarray,
    stiffness_nm_rad: np.ndarray | float = 150.0,
    viscosity_nms_rad: np.ndarray | float = 30.0,
    form: str = "admittance",
    **overrides: object,
) -> DesignRequirements:
    """The requirements for a patient of ``mass_kg`` [kg] on a device with ``max_torque_nm``.

    stiffness_nm_rad k_o [N m/rad] and viscosity_nms_rad beta_o [N m s/rad]: one value (all
    joints) or one per joint. ``overrides`` are other ``DesignRequirements`` fields, passed
    unchanged; the D-scale is then chosen on ``plant`` (``choose_uncertainty_scale``).
    """
    n = plant.n_joints
    torque = patient_torque_range_nm(mass_kg, n)
    budget = np.asarray(max_torque_nm, dtype=float)
    if budget.shape != (n,) or not np.all(budget > 0):
        raise DesignError(f"max_torque_nm = {max_torque_nm!r}: expected {n} limits > 0 [N m]")
    fields = {
        "stiffness_nm_rad": np.broadcast_to(np.asarray(stiffness_nm_rad, float), (n,)),
        "viscosity_nms_rad": np.broadcast_to(np.asarray(viscosity_nms_rad, float), (n,)),
        "patient_torque_nm": torque,
        "emg_noise_nm": EMG_NOISE_FRACTION * torque,
        "actuator_budget_nm": budget,
    }
    if form in RATE_BUDGET_FORMS:
        fields["torque_rate_budget_nm_s"] = torque_rate_budget_nm_s(
            mass_kg, plant.motor_time_constant_s
        )
    unknown = set(overrides) - {f.name for f in dataclasses.fields(DesignRequirements)}
    if unknown:
        raise DesignError(f"unknown requirement fields {sorted(unknown)}")
    fields.update(overrides)
    req = DesignRequirements(**fields)
    if "uncertainty_torque_nm" in overrides:
        return req
    return choose_uncertainty_scale(plant, req, form)
