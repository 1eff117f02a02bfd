"""The frontal design pipeline: patient + device -> single-stance plant -> requirements -> design.

``prepare_frontal`` builds the hips-only roll model of the patient at the balanced
single-stance posture (``model.frontal.plant``) and the requirements derived from the patient and
the device; ``design_frontal`` builds the Fig. 12 extended system and designs it through
``pipeline.design_controller`` (the same reduced full-order design and verification as the
sagittal one).

Scalings (every disturbance at its physical size, as in ``scalings``):

- patient hip-roll torque range C_max: ``HEALTHY_HIP_ABDUCTION_NM_KG`` = 1.6 N m/kg, the peak
  isometric hip abduction torque of one healthy leg per body mass (rounded from the
  isokinetic norms, e.g. Harbo, Brincks and Andersen 2012), times the same
  ``PATIENT_EFFORT_FRACTION`` 0.1 as the sagittal joints: 12 N m per hip for 75 kg.
- actuator budget: each hip's motor limit minus the gravity torque it already holds at the
  posture (the reference supplies that torque; the stance hip carries the pelvis, trunk and
  free leg: ~86 N m of its 200 N m for the default patient).
- velocity loop (block 52): K_v = ``VELOCITY_LOOP_BANDWIDTH_RAD_S`` x the hip's own inertia
  M_ii: a 30 rad/s local loop, a third of the 100 rad/s motor lag.
- torque disturbances t: 10 N m on each joint (the patent's bell-shaped 10 N m push on the
  standing ankle, Fig. 14-16).
- lambda = ``FRONTAL_WEIGHT_BANDWIDTH_RAD_S`` = 1 rad/s: the hips-to-foot model has a
  right-half-plane zero at ~3.1 rad/s next to an unstable pole at ~3.0 rad/s (the body must
  first lean the wrong way to move the foot: measured in the tests), which bounds the
  achievable foot bandwidth to about half the zero. The sagittal 3 rad/s is out of reach.
- the uncertainties: inertia 0.3 (as sagittal) and actuator gain 0.2; their scales tau_D,
  tau_G are D-scales chosen to minimize the full-order gamma (coordinate golden-section
  search on their logarithms, the D-step of mu-synthesis).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from exotraj.design.extended_system import ExtendedSystem
from exotraj.design.frontal.stance import frontal_robot, single_stance_posture
from exotraj.design.frontal.system import (
    FrontalPlant,
    FrontalRequirements,
    build_frontal_system,
)
from exotraj.design.hinf_reference import BISECTION_RTOL, riccati_controller
from exotraj.design.scalings import (
    EMG_NOISE_FRACTION,
    PATIENT_EFFORT_FRACTION,
    golden_section_min,
)
from exotraj.design.verify import DesignResult
from exotraj.errors import DesignError
from exotraj.model.exoskeleton import Exoskeleton
from exotraj.model.frontal.plant import (
    Controllability,
    controllability,
    linearize_single_stance,
)

__all__ = [
    "FRONTAL_WEIGHT_BANDWIDTH_RAD_S",
    "HEALTHY_HIP_ABDUCTION_NM_KG",
    "VELOCITY_LOOP_BANDWIDTH_RAD_S",
    "FrontalProblem",
    "choose_frontal_scales",
    "design_frontal",
    "frontal_full_order_gamma",
    "frontal_requirements_for",
    "lifted_hold_posture",
    "prepare_frontal",
]

#: Peak isometric hip abduction torque of one healthy leg per body mass [N m/kg].
HEALTHY_HIP_ABDUCTION_NM_KG = 1.6
#: Bandwidth of the hips' local velocity loop, K_v / M_ii [rad/s].
VELOCITY_LOOP_BANDWIDTH_RAD_S = 30.0
#: lambda of the frontal weight W [rad/s] (module docstring).
FRONTAL_WEIGHT_BANDWIDTH_RAD_S = 1.0
#: Search intervals of the D-scales tau_D, tau_G [N m], and golden-section steps per pass.
SCALE_RANGE_NM = (0.5, 500.0)
SCALE_STEPS = 10
SCALE_PASSES = 2
#: ``lifted_hold_posture``: the hold is where the foot is within this of its top [m].
HOLD_LIFT_BAND_M = 0.001
#: Upper end of the gamma bisection while scanning the D-scales.
GAMMA_SCAN_MAX = 1e3


@dataclass(frozen=True, slots=True)
class FrontalProblem:
    """The single-stance plant of one patient, its requirements and the facts behind them.

    posture_rad: the full five-joint posture [rad] (``robot_joint_names``); max_torque_nm:
    the hips' motor limits [N m]; controllability: [0074] by the two hips.
    """

    plant: FrontalPlant
    requirements: FrontalRequirements
    posture_rad: np.ndarray
    robot_joint_names: tuple[str, ...]
    max_torque_nm: np.ndarray
    controllability: Controllability


def frontal_full_order_gamma(
    plant: FrontalPlant, requirements: FrontalRequirements, gamma_max: float = GAMMA_SCAN_MAX
) -> float:
    """The bisected full-order gamma_opt of the frontal system (inf above ``gamma_max``)."""
    system = build_frontal_system(plant, requirements)
    if riccati_controller(system, gamma_max) is None:
        return float("inf")
    lo, hi = 1e-3, gamma_max
    while hi / lo > 1 + BISECTION_RTOL:
        mid = np.sqrt(lo * hi)
        lo, hi = (lo, mid) if riccati_controller(system, mid) is not None else (mid, hi)
    return float(hi)


def _with_scale(req: FrontalRequirements, field: str, tau_nm: float) -> FrontalRequirements:
    """``req`` with the D-scale ``field`` (tau_D or tau_G) set to ``tau_nm`` [N m]."""
    if field == "uncertainty_torque_nm":
        return dataclasses.replace(req, uncertainty_torque_nm=tau_nm)
    if field == "gain_uncertainty_torque_nm":
        return dataclasses.replace(req, gain_uncertainty_torque_nm=tau_nm)
    raise DesignError(f"{field!r} is not a D-scale of FrontalRequirements")


def choose_frontal_scales(
    plant: FrontalPlant, requirements: FrontalRequirements
) -> FrontalRequirements:
    """``requirements`` with the D-scales tau_D, tau_G [N m] minimizing the full-order gamma."""
    req = requirements
    lo, hi = np.log(SCALE_RANGE_NM[0]), np.log(SCALE_RANGE_NM[1])
    best = np.inf
    for _ in range(SCALE_PASSES):
        for field in ("uncertainty_torque_nm", "gain_uncertainty_torque_nm"):

            def cost(log_tau: float, field: str = field, start: FrontalRequirements = req) -> float:
                trial = _with_scale(start, field, float(np.exp(log_tau)))
                return frontal_full_order_gamma(plant, trial)

            log_tau, value = golden_section_min(cost, lo, hi, SCALE_STEPS)
            if value <= best:
                best = value
                req = _with_scale(req, field, float(np.exp(log_tau)))
    if not np.isfinite(best):
        raise DesignError(
            f"no stabilizing H-infinity controller with gamma <= "
            f"{GAMMA_SCAN_MAX:g} for any uncertainty scale at the posture "
            f"{np.degrees(plant.posture_rad).round(2)} deg"
        )
    return req


def frontal_requirements_for(
    plant: FrontalPlant,
    mass_kg: float,
    max_torque_nm: np.ndarray,
    stiffness_nm_rad: np.ndarray | float = 150.0,
    viscosity_nms_rad: np.ndarray | float = 30.0,
    **overrides: object,
) -> FrontalRequirements:
    """The frontal requirements for a patient of ``mass_kg`` [kg] (module docstring); the hips'
    k_o [N m/rad], beta_o [N m s/rad] one or per hip; ``overrides``: other fields, unchanged
    (the D-scales are chosen unless both are given)."""
    if not (np.isfinite(mass_kg) and mass_kg > 0):
        raise DesignError(f"mass_kg = {mass_kg!r}: expected a finite mass > 0 [kg]")
    limits = np.asarray(max_torque_nm, dtype=float)
    hips = list(plant.actuated)
    if limits.shape != (len(hips),):
        raise DesignError(f"max_torque_nm = {max_torque_nm!r}: expected {len(hips)} hip limits")
    budget = limits - np.abs(plant.gravity_torque_nm[hips])
    if np.any(budget <= 0):
        raise DesignError(
            f"the hips' gravity torque {plant.gravity_torque_nm[hips].round(1)} "
            f"N m at this posture exceeds their limits {limits} N m"
        )
    torque = np.full(2, PATIENT_EFFORT_FRACTION * HEALTHY_HIP_ABDUCTION_NM_KG * mass_kg)
    fields: dict[str, object] = {
        "stiffness_nm_rad": np.broadcast_to(np.asarray(stiffness_nm_rad, float), (2,)),
        "viscosity_nms_rad": np.broadcast_to(np.asarray(viscosity_nms_rad, float), (2,)),
        "patient_torque_nm": torque,
        "emg_noise_nm": EMG_NOISE_FRACTION * torque,
        "actuator_budget_nm": budget,
        "velocity_gain_nms_rad": VELOCITY_LOOP_BANDWIDTH_RAD_S * np.diag(plant.mass_matrix)[hips],
        "weight_bandwidth_rad_s": FRONTAL_WEIGHT_BANDWIDTH_RAD_S,
    }
    unknown = set(overrides) - {f.name for f in dataclasses.fields(FrontalRequirements)}
    if unknown:
        raise DesignError(f"unknown frontal requirement fields {sorted(unknown)}")
    fields.update(overrides)
    req = FrontalRequirements(**fields)  # type: ignore[arg-type]
    if {"uncertainty_torque_nm", "gain_uncertainty_torque_nm"} <= set(overrides):
        return req
    return choose_frontal_scales(plant, req)


def prepare_frontal(
    height_m: float = 1.75,
    mass_kg: float = 75.0,
    stiffness_nm_rad: np.ndarray | float = 150.0,
    viscosity_nms_rad: np.ndarray | float = 30.0,
    posture_rad: np.ndarray | None = None,
    stance: str = "right",
    exercise: str = "weight_shift",
    exoskeleton: Exoskeleton | None = None,
    **overrides: object,
) -> FrontalProblem:
    """The single-stance plant of a patient of ``height_m`` [m], ``mass_kg`` [kg] on the
    ``stance`` foot and its requirements (hips' k_o [N m/rad], beta_o [N m s/rad]).

    posture_rad: the start of the balance search, (stance ankle roll, stance hip roll, free
    hip roll) [rad] with the free leg straight, or all five joints; default: where
    ``exercise`` enters single stance. The design posture is that start moved along the
    parallelogram until the passive ankle is balanced (``single_stance_posture``).
    exoskeleton: the device (None: the default), its motor limits and lag."""
    exo = exoskeleton or Exoskeleton()
    robot = frontal_robot(height_m, mass_kg, stance, exo)
    start = None
    if posture_rad is not None:
        start = np.zeros(robot.nq)
        given = np.asarray(posture_rad, dtype=float)
        if given.shape not in ((3,), (robot.nq,)):
            raise DesignError(
                f"posture_rad = {posture_rad!r}: expected 3 roll angles or "
                f"{robot.nq} angles {robot.joint_names} [rad]"
            )
        start[: given.size] = given
    posture = single_stance_posture(robot, start, exercise)
    plant = linearize_single_stance(robot, posture, exo.motor_time_constant_s)
    limits = np.asarray(robot.max_torque_nm, dtype=float)[[1, 2]]
    req = frontal_requirements_for(
        plant, mass_kg, limits, stiffness_nm_rad, viscosity_nms_rad, **overrides
    )
    return FrontalProblem(
        plant,
        req,
        posture,
        robot.joint_names,
        limits,
        controllability(plant, req.actuator_budget_nm),
    )


def design_frontal(
    problem: FrontalProblem,
    order: int = 12,
    nlp=None,
    progress: Callable[[str], None] | None = None,
) -> tuple[ExtendedSystem, DesignResult, list[DesignResult]]:
    """(system, best, tried): the Fig. 12 system of ``problem`` through ``design_controller``."""
    from exotraj.design.pipeline import design_controller

    system = build_frontal_system(problem.plant, problem.requirements)
    best, tried = design_controller(system, order, nlp, progress)
    return system, best, tried


def lifted_hold_posture(
    height_m: float = 1.75, mass_kg: float = 75.0, exercise: str = "weight_shift",
    exoskeleton: Exoskeleton | None = None,
) -> np.ndarray:
    """The posture [rad] (all five joints: the step machine folds the free leg) of
    ``exercise``'s passive-ankle plan (``PlanSettings(passive_stance_ankle=True)``) for the
    patient, at the middle of its lifted hold: the single-stance samples whose foot is within
    ``HOLD_LIFT_BAND_M`` of its highest lift."""
    from exotraj.model import Patient
    from exotraj.protocol import load_exercise
    from exotraj.reference.plan import PlanSettings, plan_protocol

    settings = PlanSettings(passive_stance_ankle=True)
    exo = exoskeleton or Exoskeleton()
    plan = plan_protocol(load_exercise(exercise, exo), Patient(height_m, mass_kg), exo, settings)
    single = ~np.asarray(plan.double_stance)
    lift = np.where(single, np.asarray(plan.foot_m)[:, 2], -np.inf)
    held = np.flatnonzero(lift >= lift.max() - HOLD_LIFT_BAND_M)
    if not single.any() or held.size == 0:
        raise DesignError(f"exercise {exercise!r} has no single stance to hold a lift in")
    return np.asarray(plan.angle_rad)[held[held.size // 2]].copy()
