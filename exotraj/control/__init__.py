"""Run-time loops: the primary 2-DOF law (Fig. 4), the COG/ZMP estimator (Kalman filter),
the postural loop (velocity law, weighted COG-Jacobian pseudo-inverse, delta theta_ref) and the
inhibitor of the EMG feedforward (Fig. 19)."""

from exotraj.control.sagittal.estimator import (
    CartTableEstimator,
    EstimatorSettings,
    make_kalman_filter,
)
from exotraj.control.sagittal.inhibitor import Inhibitor, InhibitorSettings
from exotraj.control.sagittal.posture import (
    STRATEGY_WEIGHTS,
    PostureGains,
    PostureLoop,
    postural_poles,
    small_gain_margin,
    weighted_pseudo_inverse,
)
from exotraj.control.sagittal.primary import (
    AdmittanceDesign,
    ControllerRunner,
    DiscreteController,
    ReferenceFeedforward,
    design_admittance_controller,
    pd_gains,
)

__all__ = [
    "STRATEGY_WEIGHTS",
    "AdmittanceDesign",
    "CartTableEstimator",
    "ControllerRunner",
    "DiscreteController",
    "EstimatorSettings",
    "Inhibitor",
    "InhibitorSettings",
    "PostureGains",
    "PostureLoop",
    "ReferenceFeedforward",
    "design_admittance_controller",
    "make_kalman_filter",
    "pd_gains",
    "postural_poles",
    "small_gain_margin",
    "weighted_pseudo_inverse",
]
