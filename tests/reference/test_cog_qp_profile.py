"""The bounded COG QP with a COG height that changes along the motion, and with waypoints."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.model.linear_plant import GRAVITY_M_S2
from exotraj.reference import build_cog_qp

DT_S = 0.005
N = 1201  # 6 s
T = np.arange(N) * DT_S
#: OSQP runs at eps 1e-5 with polishing; two solves of one optimum agree far better than 1 um.
SAME_OPTIMUM_TOL_M = 1e-6


def _shift(t: np.ndarray) -> np.ndarray:
    s = np.clip((t - 2.0) / 2.0, 0.0, 1.0)
    return (0.10 * s**3 * (10 - 15 * s + 6 * s**2))[:, None]


def test_a_constant_profile_is_the_scalar_height() -> None:
    ref = _shift(T)
    scalar = build_cog_qp(N, DT_S, 0.9).solve(ref)
    profile = build_cog_qp(N, DT_S, np.full(N, 0.9)).solve(ref)
    np.testing.assert_allclose(profile.com_m, scalar.com_m, atol=SAME_OPTIMUM_TOL_M)
    np.testing.assert_allclose(profile.zmp_m, scalar.zmp_m, atol=SAME_OPTIMUM_TOL_M)


def test_a_height_profile_is_used_in_the_zmp() -> None:
    """With z_c(t) from 0.6 to 0.95 m (a sit-to-stand), the reported ZMP is
    x - z_c(t)/g x'' sample by sample, and it tracks the reference as well as at constant z."""
    ref = _shift(T)
    z = 0.6 + 0.35 * np.clip((T - 1.5) / 3.0, 0.0, 1.0)
    result = build_cog_qp(N, DT_S, z).solve(ref)
    expected = result.com_m - (z / GRAVITY_M_S2)[:, None] * result.com_acc_m_s2
    np.testing.assert_allclose(result.zmp_m, expected, atol=1e-12)
    assert result.max_tracking_error_m() < 1e-3


def test_waypoints_put_the_cog_where_the_keyframe_holds_it() -> None:
    ref = _shift(T)
    k = int(round(3.0 / DT_S))
    result = build_cog_qp(N, DT_S, 0.9, waypoint_samples=(k,)).solve(
        ref, com_waypoints_m=np.array([[0.08]]))
    assert result.com_m[k, 0] == pytest.approx(0.08, abs=1e-6)
    with pytest.raises(ValueError, match="waypoint_samples"):
        build_cog_qp(N, DT_S, 0.9, waypoint_samples=(0,))


def test_rest_samples_hold_the_cog_still_over_a_hold() -> None:
    """A ZMP step (0 -> 0.1 m at t = 3 s) that the COG must meet at rest at t = 3.5 s and
    leave at rest at t = 4.5 s (a hold): at those samples velocity and acceleration vanish,
    and between them the COG, at rest over its target, does not move (the cart-table with
    zero jerk); without the rest rows the same QP moves through the hold."""
    ref = np.where(T >= 3.0, 0.1, 0.0)[:, None]
    k0, k1 = int(round(3.5 / DT_S)), int(round(4.5 / DT_S))
    qp = build_cog_qp(N, DT_S, 0.9, waypoint_samples=(k0, k1), rest_samples=(k0, k1))
    held = qp.solve(ref, -0.05, 0.25, com_waypoints_m=np.array([[0.1], [0.1]]))
    for k in (k0, k1):
        assert abs(held.com_vel_m_s[k, 0]) < 1e-6 and abs(held.com_acc_m_s2[k, 0]) < 1e-6
    assert np.ptp(held.com_m[k0:k1 + 1, 0]) < 1e-6
    assert np.ptp(held.zmp_m[k0:k1 + 1, 0]) < 1e-6
    free = build_cog_qp(N, DT_S, 0.9).solve(ref, -0.05, 0.25)
    assert np.ptp(free.com_m[k0:k1 + 1, 0]) > 1e-3
    with pytest.raises(ValueError, match="rest_samples"):
        build_cog_qp(N, DT_S, 0.9, waypoint_samples=(k0,), rest_samples=(k1,))
