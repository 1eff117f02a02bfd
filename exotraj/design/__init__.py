"""exotraj.design: linearized plant + requirements -> extended system -> robust 2-DOF controller.

``build_extended_system`` (Fig. 6 admittance / Fig. 7 impedance), ``synthesize_full_order`` (the
full-order H-infinity yardstick), ``synthesize_reduced`` (its residualized, balanced-truncated
reduction), ``synthesize_controller`` (the fixed-structure CasADi/Ipopt NLP, experimental) and
``verify_design`` (norm, sweep, poles, inertia spread, 1 kHz discretisation).
"""

from exotraj.design.extended_system import ExtendedSystem, build_extended_system
from exotraj.design.hinf_reference import FullOrderResult, synthesize_full_order
from exotraj.design.requirements import DesignRequirements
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
    "FullOrderResult",
    "SynthesisOptions",
    "build_extended_system",
    "close_loop",
    "synthesize_controller",
    "synthesize_full_order",
    "synthesize_reduced",
    "verify_design",
]
