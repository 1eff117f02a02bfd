"""The design pipeline of ``exotraj design``: patient + device -> plant -> requirements -> design.

``prepare_sagittal`` builds the Pinocchio linearization of the patient in the exoskeleton and
the requirements derived from both (``exotraj.design.scalings``); ``design_controller`` runs
the reduced full-order design and the fixed-structure NLP, and keeps the controller that
verifies best; ``check_design`` lists what a design fails.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from exotraj.design.extended_system import ExtendedSystem, build_extended_system
from exotraj.design.hinf_reference import synthesize_full_order
from exotraj.design.requirements import DesignRequirements
from exotraj.design.scalings import requirements_for
from exotraj.design.synthesis import SynthesisOptions, synthesize_controller, synthesize_reduced
from exotraj.design.verify import DISCRETE_RTOL, POLE_LIMIT_RAD_S, DesignResult, check_design
from exotraj.errors import DesignError
from exotraj.model.exoskeleton import Exoskeleton
from exotraj.model.linear_plant import JointSpacePlant

__all__ = [
    "DISCRETE_RTOL",
    "POLE_LIMIT_RAD_S",
    "SagittalProblem",
    "build_system",
    "check_design",
    "design_controller",
    "prepare_sagittal",
]



@dataclass(frozen=True, slots=True)
class SagittalProblem:
    """The linearized plant of one patient in the device, and the requirements derived for it.

    max_torque_nm: the device's motor limits per paired joint [N m].
    """

    plant: JointSpacePlant
    requirements: DesignRequirements
    max_torque_nm: np.ndarray


def prepare_sagittal(
    height_m: float = 1.75,
    mass_kg: float = 75.0,
    stiffness_nm_rad: np.ndarray | float = 150.0,
    viscosity_nms_rad: np.ndarray | float = 30.0,
    form: str = "admittance",
    posture_rad: np.ndarray | None = None,
    exoskeleton: Exoskeleton | None = None,
) -> SagittalProblem:
    """The sagittal plant of a patient of ``height_m`` [m], ``mass_kg`` [kg] in ``exoskeleton``
    (None: the default; its motor limits and lag), linearized at ``posture_rad`` (default
    standing, all 0) [rad], and its requirements (k_o [N m/rad], beta_o [N m s/rad]: one or per
    joint).

    The design holds near its posture only: a standing design loses the seated squat (its
    mass matrix there is 0.36-22.5 x the standing one, far outside the verified 0.7-1.3
    spread); design at the exercise's posture, e.g. the seated squat for sit-to-stand."""
    from exotraj.model import Patient, build_urdf, linearize, robot_from_xml

    exo = exoskeleton or Exoskeleton()
    patient = Patient(height_m, mass_kg)
    robot = robot_from_xml(build_urdf("sagittal", patient, exo).xml, "sagittal")
    plant = linearize(robot, posture_rad, exo.motor_time_constant_s)
    req = requirements_for(
        plant, mass_kg, robot.max_torque_nm, stiffness_nm_rad, viscosity_nms_rad, form
    )
    return SagittalProblem(plant, req, np.array(robot.max_torque_nm, dtype=float))


def design_controller(
    system: ExtendedSystem,
    order: int = 12,
    nlp: SynthesisOptions | None = None,
    progress: Callable[[str], None] | None = None,
    with_nlp: bool = True,
) -> tuple[DesignResult, list[DesignResult]]:
    """(best, all tried): the reduced full-order design and the fixed-structure NLP
    (``synthesize_controller``, options ``nlp`` or the defaults at ``order``), both verified;
    ``with_nlp=False``: the reduced design only (balanced truncation, a few seconds).

    The best is the one with the smallest verified norm among those ``check_design`` passes
    (or the first that verified if none does). The full-order optimum is computed once and is
    the reference of both. A design that cannot be posed (the reduction does not stabilize,
    the copy structure does not fit ``order``) is reported through ``progress`` and skipped.
    """
    say = progress or (lambda message: None)
    say("full-order H-infinity (gamma bisection)")
    full = synthesize_full_order(system, cross_check_slycot=False)
    options = nlp or SynthesisOptions(order=order, pole_limit_rad_s=POLE_LIMIT_RAD_S)
    tried, skipped = [], []
    steps = [
        (
            f"reduction to {order} states",
            lambda: synthesize_reduced(
                system, order=order, pole_limit_rad_s=POLE_LIMIT_RAD_S, full=full
            ),
        )
    ]
    if with_nlp:
        steps.append(
            (
                "fixed-structure NLP (CasADi/Ipopt)",
                lambda: synthesize_controller(system, options, full=full),
            )
        )
    for name, step in steps:
        say(name)
        try:
            result = step()
        except DesignError as err:
            say(f"{name}: skipped ({err})")
            skipped.append(f"{name}: {err}")
            continue
        say(
            f"{name}: verified norm {result.hinf_norm:.4g} (full order {full.gamma_opt:.4g}), "
            f"{result.controller_order} states, {result.solve_time_s:.1f} s"
        )
        tried.append(result)
    if not tried:
        raise DesignError("no design could be posed: " + "; ".join(skipped))
    passing = [r for r in tried if not check_design(r)]
    best = min(passing or tried[:1], key=lambda r: r.hinf_norm)
    return best, tried


def build_system(problem: SagittalProblem, form: str) -> ExtendedSystem:
    """The extended system of ``problem`` in ``form``."""
    return build_extended_system(problem.plant, problem.requirements, form)
