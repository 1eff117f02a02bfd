"""One frontal design from the patient to its verified result and summary (what ``exotraj design
--plane frontal`` writes, and what ``exotraj.design_controller`` returns for a frontal plan).

``design_frontal_at`` prepares the single-stance plant at a posture (``pipeline.prepare_frontal``),
designs it (``pipeline.design_frontal``: the reduced full-order design and, with ``with_nlp``,
the fixed-structure NLP, both verified) and gathers the numbers a design folder records: the
hips' DC admittance (C_o -> hip angle, desired 1 / k_o), the free foot's DC admittance against
the balanced-posture map, the controllability test and the verification problems.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from exotraj.design.extended_system import ExtendedSystem
from exotraj.design.frontal.pipeline import FrontalProblem, prepare_frontal
from exotraj.design.frontal.responses import dc_foot_admittance, dc_hip_admittance
from exotraj.design.frontal.system import balance_foot_map, build_frontal_system
from exotraj.design.pipeline import check_design, design_controller
from exotraj.design.verify import DesignResult, result_summary
from exotraj.model.exoskeleton import Exoskeleton

__all__ = ["FrontalDesignRun", "design_frontal_at"]


@dataclass(frozen=True, slots=True)
class FrontalDesignRun:
    """A frontal design: its ``problem`` (plant, requirements, posture), the extended
    ``system``, the best verified ``result``, every design ``tried``, and ``summary``: the
    JSON-ready numbers a design folder records (module docstring)."""

    problem: FrontalProblem
    system: ExtendedSystem
    result: DesignResult
    tried: list[DesignResult]
    summary: dict[str, Any]


def design_frontal_at(
    height_m: float,
    mass_kg: float,
    stiffness_nm_rad: np.ndarray | float,
    viscosity_nms_rad: np.ndarray | float,
    posture_rad: np.ndarray | None = None,
    *,
    order: int = 12,
    with_nlp: bool = True,
    stance: str = "right",
    exercise: str = "weight_shift",
    progress: Callable[[str], None] | None = None,
    exoskeleton: Exoskeleton | None = None,
) -> FrontalDesignRun:
    """The design of the patient (``height_m`` [m], ``mass_kg`` [kg]) on the ``stance`` foot
    for the hips' k_o ``stiffness_nm_rad`` [N m/rad] and beta_o ``viscosity_nms_rad``
    [N m s/rad] at ``posture_rad`` [rad] (None: where ``exercise`` enters single stance);
    ``progress`` is told each step's name; ``exoskeleton``: the device (None: the default)."""
    say = progress or (lambda message: None)
    t0 = time.perf_counter()
    problem = prepare_frontal(height_m, mass_kg, stiffness_nm_rad, viscosity_nms_rad,
                              posture_rad, stance, exercise, exoskeleton)
    say(f"posture {np.round(np.degrees(problem.posture_rad[:3]), 2).tolist()} deg")
    system = build_frontal_system(problem.plant, problem.requirements)
    result, tried = design_controller(system, order, None, say, with_nlp=with_nlp)
    controller = (result.A, result.B, result.C, result.D)
    plant = problem.plant
    summary = {
        "plane": "frontal",
        "form": "admittance",
        "joint_names": list(plant.joint_names),
        "actuated_joint_names": [plant.joint_names[i] for i in plant.actuated],
        "posture_deg": np.degrees(problem.posture_rad).tolist(),
        **result_summary(result),
        "dc_admittance_rad_per_nm": dc_hip_admittance(system, controller).tolist(),
        "desired_dc_admittance_rad_per_nm": (1.0 / problem.requirements.stiffness_nm_rad).tolist(),
        "dc_foot_admittance_m_per_nm": dc_foot_admittance(system, controller).tolist(),
        "desired_dc_foot_admittance_m_per_nm": (
            balance_foot_map(plant) / problem.requirements.stiffness_nm_rad).tolist(),
        "controllability": asdict(problem.controllability),
        "solve_time_s": result.solve_time_s,
        "design_time_s": time.perf_counter() - t0,
        "verification_problems": check_design(result),
    }
    return FrontalDesignRun(problem, system, result, tried, summary)
