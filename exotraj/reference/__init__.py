"""exotraj.reference: COG/ZMP reference generation ([0099]-[0105]).

Model-independent: it takes a COG height and ZMP targets, not a robot. ``cart_table`` is the
linear inverted pendulum of [0101]; ``preview`` the Kajita preview controller of [0103];
``cog_qp`` the whole-trajectory QP with the support region as hard bounds, whose plans
``cog_qp_scoring`` scores by re-simulation.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from exotraj._lazy import lazy_exports

if TYPE_CHECKING:
    from exotraj.reference.cart_table import (
        CartTable,
        CartTableTrajectory,
        discretize_cart_table,
        lift_cart_table,
        simulate_cart_table,
    )
    from exotraj.reference.cog_qp import (
        DEFAULT_CONDENSING_SAMPLES,
        DEFAULT_JERK_WEIGHT_S6,
        DEFAULT_MARGIN_M,
        SAGITTAL_LOWER_M,
        SAGITTAL_UPPER_M,
        CogQP,
        build_cog_qp,
    )
    from exotraj.reference.cog_qp_scoring import TERMINAL_TOLERANCE, ZMP_BOUND_TOLERANCE_M
    from exotraj.reference.cog_reference import CogReference, broadcast_bounds
    from exotraj.reference.preview import (
        DEFAULT_PREVIEW_S,
        DEFAULT_Q_E,
        DEFAULT_R,
        PreviewGains,
        compute_preview_gains,
        plan_preview,
    )

#: Each public name -> the module that defines it, imported on first use (PEP 562), so
#: that importing one light submodule does not import the whole stage.
_HOMES = {
    "CartTable": "exotraj.reference.cart_table",
    "CartTableTrajectory": "exotraj.reference.cart_table",
    "discretize_cart_table": "exotraj.reference.cart_table",
    "lift_cart_table": "exotraj.reference.cart_table",
    "simulate_cart_table": "exotraj.reference.cart_table",
    "DEFAULT_CONDENSING_SAMPLES": "exotraj.reference.cog_qp",
    "DEFAULT_JERK_WEIGHT_S6": "exotraj.reference.cog_qp",
    "DEFAULT_MARGIN_M": "exotraj.reference.cog_qp",
    "SAGITTAL_LOWER_M": "exotraj.reference.cog_qp",
    "SAGITTAL_UPPER_M": "exotraj.reference.cog_qp",
    "CogQP": "exotraj.reference.cog_qp",
    "build_cog_qp": "exotraj.reference.cog_qp",
    "TERMINAL_TOLERANCE": "exotraj.reference.cog_qp_scoring",
    "ZMP_BOUND_TOLERANCE_M": "exotraj.reference.cog_qp_scoring",
    "CogReference": "exotraj.reference.cog_reference",
    "broadcast_bounds": "exotraj.reference.cog_reference",
    "DEFAULT_PREVIEW_S": "exotraj.reference.preview",
    "DEFAULT_Q_E": "exotraj.reference.preview",
    "DEFAULT_R": "exotraj.reference.preview",
    "PreviewGains": "exotraj.reference.preview",
    "compute_preview_gains": "exotraj.reference.preview",
    "plan_preview": "exotraj.reference.preview",
}

__getattr__, __dir__ = lazy_exports(__name__, _HOMES)

__all__ = [
    "CartTable",
    "CartTableTrajectory",
    "CogQP",
    "CogReference",
    "DEFAULT_CONDENSING_SAMPLES",
    "DEFAULT_JERK_WEIGHT_S6",
    "DEFAULT_MARGIN_M",
    "DEFAULT_PREVIEW_S",
    "DEFAULT_Q_E",
    "DEFAULT_R",
    "PreviewGains",
    "SAGITTAL_LOWER_M",
    "SAGITTAL_UPPER_M",
    "TERMINAL_TOLERANCE",
    "ZMP_BOUND_TOLERANCE_M",
    "broadcast_bounds",
    "build_cog_qp",
    "compute_preview_gains",
    "discretize_cart_table",
    "lift_cart_table",
    "plan_preview",
    "simulate_cart_table",
]
