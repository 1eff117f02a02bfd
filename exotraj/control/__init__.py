"""Run-time loops: the primary 2-DOF law (Fig. 4), the COG/ZMP estimator (Kalman filter),
the postural loop (velocity law, weighted COG-Jacobian pseudo-inverse, delta theta_ref) and the
inhibitor of the EMG feedforward (Fig. 19)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from exotraj._lazy import lazy_exports

if TYPE_CHECKING:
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

#: Each public name -> the module that defines it, imported on first use (PEP 562), so
#: that importing one light submodule does not import the whole stage.
_HOMES = {
    "CartTableEstimator": "exotraj.control.sagittal.estimator",
    "EstimatorSettings": "exotraj.control.sagittal.estimator",
    "make_kalman_filter": "exotraj.control.sagittal.estimator",
    "Inhibitor": "exotraj.control.sagittal.inhibitor",
    "InhibitorSettings": "exotraj.control.sagittal.inhibitor",
    "STRATEGY_WEIGHTS": "exotraj.control.sagittal.posture",
    "PostureGains": "exotraj.control.sagittal.posture",
    "PostureLoop": "exotraj.control.sagittal.posture",
    "postural_poles": "exotraj.control.sagittal.posture",
    "small_gain_margin": "exotraj.control.sagittal.posture",
    "weighted_pseudo_inverse": "exotraj.control.sagittal.posture",
    "AdmittanceDesign": "exotraj.control.sagittal.primary",
    "ControllerRunner": "exotraj.control.sagittal.primary",
    "DiscreteController": "exotraj.control.sagittal.primary",
    "ReferenceFeedforward": "exotraj.control.sagittal.primary",
    "design_admittance_controller": "exotraj.control.sagittal.primary",
    "pd_gains": "exotraj.control.sagittal.primary",
}

__getattr__, __dir__ = lazy_exports(__name__, _HOMES)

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
