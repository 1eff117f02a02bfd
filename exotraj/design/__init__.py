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

from __future__ import annotations

from typing import TYPE_CHECKING

from exotraj._lazy import lazy_exports

if TYPE_CHECKING:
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

#: Each public name -> the module that defines it, imported on first use (PEP 562), so
#: that importing one light submodule does not import the whole stage.
_HOMES = {
    "ExtendedSystem": "exotraj.design.extended_system",
    "build_extended_system": "exotraj.design.extended_system",
    "FrontalProblem": "exotraj.design.frontal.pipeline",
    "design_frontal": "exotraj.design.frontal.pipeline",
    "prepare_frontal": "exotraj.design.frontal.pipeline",
    "FrontalPlant": "exotraj.design.frontal.system",
    "FrontalRequirements": "exotraj.design.frontal.system",
    "build_frontal_system": "exotraj.design.frontal.system",
    "FullOrderResult": "exotraj.design.hinf_reference",
    "synthesize_full_order": "exotraj.design.hinf_reference",
    "SagittalProblem": "exotraj.design.pipeline",
    "check_design": "exotraj.design.pipeline",
    "design_controller": "exotraj.design.pipeline",
    "prepare_sagittal": "exotraj.design.pipeline",
    "DesignRequirements": "exotraj.design.requirements",
    "admittance_response": "exotraj.design.sagittal.responses",
    "dc_admittance": "exotraj.design.sagittal.responses",
    "disturbance_response": "exotraj.design.sagittal.responses",
    "loop_sensitivities": "exotraj.design.sagittal.responses",
    "choose_uncertainty_scale": "exotraj.design.scalings",
    "requirements_for": "exotraj.design.scalings",
    "SynthesisOptions": "exotraj.design.synthesis",
    "synthesize_controller": "exotraj.design.synthesis",
    "synthesize_reduced": "exotraj.design.synthesis",
    "DesignResult": "exotraj.design.verify",
    "close_loop": "exotraj.design.verify",
    "verify_design": "exotraj.design.verify",
}

__getattr__, __dir__ = lazy_exports(__name__, _HOMES)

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
