"""The COG reference for a plan: the bounded whole-trajectory QP on the cart-table model."""

from __future__ import annotations

import numpy as np

from exotraj.reference.cart_table import discretize_cart_table
from exotraj.reference.cog_reference import CogReference
from exotraj.reference.preview import compute_preview_gains, plan_preview

__all__ = ["plan_cog_reference"]


def plan_cog_reference(
    zmp_ref_m: np.ndarray,
    dt_s: float,
    z_c_m: float,
    support_m: tuple[float, float],
    margin_m: float,
) -> CogReference:
    """COG reference (n_samples, 1) tracking ``zmp_ref_m`` inside ``support_m`` shrunk by
    ``margin_m``."""
    gains = compute_preview_gains(discretize_cart_table(z_c_m, dt_s))
    return plan_preview(
        np.asarray(zmp_ref_m, dtype=float),
        gains,
        zmp_lower_m=support_m[0] + margin_m,
        zmp_upper_m=support_m[1] - margin_m,
    )
