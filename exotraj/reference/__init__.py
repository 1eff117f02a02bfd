"""exotraj.reference: COG/ZMP reference generation ([0099]-[0105]).

Model-independent: it takes a COG height and ZMP targets, not a robot. ``cart_table`` is the
linear inverted pendulum of [0101]; ``preview`` the Kajita preview controller of [0103];
``cog_qp`` the whole-trajectory QP with the support region as hard bounds, whose plans
``cog_qp_scoring`` scores by re-simulation.
"""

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
