"""exotraj.design: linearized plant + requirements -> extended system -> robust 2-DOF controller.

``build_extended_system`` (Fig. 6 admittance / Fig. 7 impedance), ``synthesize_full_order`` (the
full-order H-infinity yardstick), ``synthesize_reduced`` (its residualized, balanced-truncated
reduction), ``synthesize_controller`` (the fixed-structure CasADi/Ipopt NLP, experimental) and
``verify_design`` (norm, sweep, poles, inertia spread, 1 kHz discretisation); the scalings
derived from the patient and the device (``requirements_for``), the Fig. 8-11 responses, and
the ``exotraj design`` pipeline (``prepare_sagittal``, ``design_controller``); the frontal
single-stance system of Fig. 12 (``build_frontal_system``, ``prepare_frontal``,
``design_frontal``).
"""

from exotraj.design.extended_system import ExtendedSystem, build_extended_system
from exotraj.design.frontal.pipeline import FrontalProblem, design_frontal, prepare_frontal
from exotraj.design.frontal.system import (
    FrontalPlant,
    FrontalRequirements,
    build_frontal_system,
)
from exotraj.design.hinf_reference import FullOrderResult, synthesize_full_order
from exotraj.design.pipeline import (
    SagittalProblem,
    check_design,
    design_controller,
    prepare_sagittal,
)
from exotraj.design.requirements import DesignRequirements
from exotraj.design.sagittal.responses import (
    admittance_response,
    dc_admittance,
    disturbance_response,
    loop_sensitivities,
)
from exotraj.design.scalings import choose_uncertainty_scale, requirements_for
from exotraj.design.synthesis import (
    SynthesisOptions,
    synthesize_controller,
    synthesize_reduced,
)
from exotraj.design.verify import DesignResult, close_loop, verify_design

__all__ = [
    "DesignRequirements",
    "DesignResult",
    "ExtendedSystem",
    "FrontalPlant",
    "FrontalProblem",
    "FrontalRequirements",
    "FullOrderResult",
    "SagittalProblem",
    "SynthesisOptions",
    "admittance_response",
    "build_extended_system",
    "build_frontal_system",
    "check_design",
    "choose_uncertainty_scale",
    "close_loop",
    "dc_admittance",
    "design_controller",
    "design_frontal",
    "disturbance_response",
    "loop_sensitivities",
    "prepare_frontal",
    "prepare_sagittal",
    "requirements_for",
    "synthesize_controller",
    "synthesize_full_order",
    "synthesize_reduced",
    "verify_design",
]
