"""The COG reference for a plan: the bounded whole-trajectory QP on the cart-table model."""

from __future__ import annotations

import numpy as np

from exotraj.reference.cog_qp import build_cog_qp
from exotraj.reference.cog_reference import CogReference

__all__ = ["plan_cog_reference"]


def plan_cog_reference(zmp_ref_m: np.ndarray, dt_s: float, z_c_m: float | np.ndarray,
                       lower_m: float | np.ndarray, upper_m: float | np.ndarray,
                       margin_m: float, waypoint_samples: tuple[int, ...] = (),
                       com_waypoints_m: np.ndarray | None = None,
                       rest_samples: tuple[int, ...] = ()) -> CogReference:
    """COG reference (n_samples, 1) tracking ``zmp_ref_m`` (n_samples, 1) inside the support
    region [``lower_m``, ``upper_m``] (scalars or per-sample (n_samples, 1)) shrunk by
    ``margin_m`` [m], through ``com_waypoints_m`` (n_waypoints, 1) [m] at
    ``waypoint_samples``, at rest at ``rest_samples`` (some of them)."""
    ref = np.asarray(zmp_ref_m, dtype=float)
    qp = build_cog_qp(ref.shape[0], dt_s, z_c_m, margin_m=margin_m,
                      waypoint_samples=waypoint_samples, rest_samples=rest_samples)
    return qp.solve(ref, lower_m, upper_m, com_waypoints_m=com_waypoints_m)
