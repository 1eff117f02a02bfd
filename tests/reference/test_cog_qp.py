"""The whole-trajectory bounded COG QP: agreement with the preview, hard bounds, terminal rest,
infeasibility reports, reuse of a built problem."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.errors import InfeasiblePlan, PatientError
from exotraj.reference import (
    TERMINAL_TOLERANCE,
    ZMP_BOUND_TOLERANCE_M,
    CartTable,
    build_cog_qp,
    compute_preview_gains,
    plan_preview,
)

DT_S = 0.005
Z_C_M = 1.0
N = 2001  # 10 s at 200 Hz
T_S = np.arange(N) * DT_S

#: On a 2 s weight shift both track to < 0.4 mm (measured: preview 0.36 mm, QP 0.03 mm), so
#: their COG and ZMP agree within the sum of their errors, with margin.
AGREEMENT_TOL_M = 1e-3
#: Two solves of one optimum from different warm starts: both polished, so equal to rounding
#: of the polished KKT solve (measured ~1e-13 m).
SAME_OPTIMUM_TOL_M = 1e-8


def ramp(t: np.ndarray, t0: float, t1: float, start: float, end: float) -> np.ndarray:
    """Minimum-jerk transition from ``start`` to ``end`` over [t0, t1]."""
    s = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    return start + (end - start) * s**3 * (10 - 15 * s + 6 * s**2)


@pytest.fixture(scope="module")
def qp():
    return build_cog_qp(N, DT_S, Z_C_M)


@pytest.fixture(scope="module")
def gains():
    return compute_preview_gains(CartTable(Z_C_M, DT_S))


def test_qp_agrees_with_preview_on_slow_reference(qp, gains) -> None:
    """Bounds inactive: the bounded QP and Kajita's preview give the same COG and ZMP."""
    ref = ramp(T_S, 2.0, 4.0, 0.0, 0.1)[:, None]
    bounded = qp.solve(ref)
    preview = plan_preview(ref, gains)
    assert bounded.max_bound_excess_m() < -0.01  # inactive by a centimetre
    np.testing.assert_allclose(bounded.com_m, preview.com_m, rtol=0, atol=AGREEMENT_TOL_M)
    np.testing.assert_allclose(bounded.zmp_m, preview.zmp_m, rtol=0, atol=AGREEMENT_TOL_M)
    assert bounded.max_tracking_error_m() < preview.max_tracking_error_m()


def test_qp_keeps_the_zmp_inside_where_the_preview_leaves(qp, gains) -> None:
    """A reference pushing past the toe edge: the preview's ZMP overshoots the shrunk region,
    the QP's re-simulated ZMP stays inside it (to ZMP_BOUND_TOLERANCE_M) and rides the bound."""
    ref = np.where((T_S > 2.0) & (T_S < 6.0), 0.245, 0.0)[:, None]
    bounded = qp.solve(ref)
    preview = plan_preview(
        ref, gains, zmp_lower_m=bounded.zmp_lower_m, zmp_upper_m=bounded.zmp_upper_m
    )
    assert bounded.zmp_upper_m[0, 0] == pytest.approx(0.25 - qp.margin_m)
    assert bounded.max_bound_excess_m() <= ZMP_BOUND_TOLERANCE_M
    assert preview.max_bound_excess_m() > 5e-3
    assert np.max(bounded.zmp_m) == pytest.approx(0.24, abs=ZMP_BOUND_TOLERANCE_M)


def test_plan_starts_and_ends_at_rest_on_target(qp, gains) -> None:
    """Initial state fixed at rest over the first target; with a transition ending 0.2 s before
    the end, the QP still ends at rest over the last target, the preview does not."""
    ref = ramp(T_S, 7.0, 9.8, 0.1, 0.05)[:, None]
    bounded = qp.solve(ref)
    assert bounded.com_m[0, 0] == 0.1
    assert bounded.com_vel_m_s[0, 0] == 0.0 and bounded.com_acc_m_s2[0, 0] == 0.0
    assert abs(bounded.com_m[-1, 0] - 0.05) <= TERMINAL_TOLERANCE
    assert abs(bounded.com_vel_m_s[-1, 0]) <= TERMINAL_TOLERANCE
    assert abs(bounded.com_acc_m_s2[-1, 0]) <= TERMINAL_TOLERANCE
    assert abs(bounded.zmp_m[-1, 0] - 0.05) <= TERMINAL_TOLERANCE
    preview = plan_preview(ref, gains)
    assert abs(preview.com_vel_m_s[-1, 0]) > 1e-3  # still moving


def _frontal(switch_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Weight shift onto the right foot (ankle at y = -0.10 m, feet 0.10 m wide): double-stance
    bounds over both feet, single-stance bounds over the stance foot from ``switch_s``."""
    ref = ramp(T_S, switch_s, switch_s + 1.0, 0.0, -0.10)[:, None]
    lower = np.full((N, 1), -0.15)
    upper = np.where(T_S < switch_s, 0.15, -0.05)[:, None]
    return ref, lower, upper


def test_timely_frontal_weight_shift_is_feasible(qp) -> None:
    """Single stance from 0.5 s: there is time to move the capture point over the stance foot."""
    plan = qp.solve(*_frontal(0.5))
    assert plan.max_bound_excess_m() <= ZMP_BOUND_TOLERANCE_M
    assert plan.com_m[-1, 0] == pytest.approx(-0.10, abs=TERMINAL_TOLERANCE)


@pytest.mark.parametrize(
    ("args", "match"),
    [
        # From rest at y = 0 the capture point xi obeys xi' = omega (xi - p): in 0.05 s it can
        # only reach -0.024 m, and once p <= -0.06 m it diverges away from the stance foot.
        (_frontal(0.05), r"primal infeasible.*upper bound -0\.0600 m by .* m at t = "),
        # Toe-only region from 0.1 s: the capture point is still behind it and runs away.
        (
            (
                ramp(T_S, 0.1, 0.5, 0.0, 0.2)[:, None],
                np.where(T_S < 0.1, -0.05, 0.15)[:, None],
                0.25,
            ),
            r"primal infeasible.*lower bound \+0\.1600 m by .* m at t = ",
        ),
        (
            (np.zeros((N, 1)), np.where(T_S < 5, -0.05, 0.10)[:, None], 0.115),
            r"empty at t = 5\.000",
        ),
        ((np.full((N, 1), 0.245), -0.05, 0.25), r"start at rest over .* at t = 0\.000 s"),
        ((ramp(T_S, 1, 2, 0.0, 0.3)[:, None], -0.05, 0.25), r"end at rest over .* at t = 10\.000"),
    ],
)
def test_infeasible_plans_say_when_which_bound_and_how_much(qp, args, match: str) -> None:
    """Infeasible bounds raise InfeasiblePlan naming the time, the bound and the amount."""
    with pytest.raises(InfeasiblePlan, match=match):
        qp.solve(*args)


def test_one_built_problem_solves_different_references(qp) -> None:
    """The same CogQP solves a sagittal then a frontal reference (new q, l, u only) and gives
    what freshly built problems give; solving the first again reproduces it."""
    sagittal = (ramp(T_S, 2, 3, 0.0, 0.12) + ramp(T_S, 6, 7, 0.0, -0.12))[:, None]
    first = qp.solve(sagittal)
    frontal = qp.solve(*_frontal(3.0))
    again = qp.solve(sagittal)
    fresh_sagittal = build_cog_qp(N, DT_S, Z_C_M).solve(sagittal)
    fresh_frontal = build_cog_qp(N, DT_S, Z_C_M).solve(*_frontal(3.0))
    for a, b in ((first, fresh_sagittal), (again, first), (frontal, fresh_frontal)):
        np.testing.assert_allclose(a.com_m, b.com_m, rtol=0, atol=SAME_OPTIMUM_TOL_M)
        np.testing.assert_allclose(a.zmp_m, b.zmp_m, rtol=0, atol=SAME_OPTIMUM_TOL_M)
    assert frontal.com_m[-1, 0] == pytest.approx(-0.10, abs=TERMINAL_TOLERANCE)


def test_axes_are_planned_independently(qp) -> None:
    """Two columns (sagittal x, frontal y) give the two one-axis plans; shapes are (n, 2)."""
    x_ref = ramp(T_S, 2, 3, 0.0, 0.12)[:, None]
    y_ref, y_lo, y_hi = _frontal(3.0)
    both = qp.solve(
        np.hstack([x_ref, y_ref]),
        np.hstack([np.full((N, 1), -0.05), y_lo]),
        np.hstack([np.full((N, 1), 0.25), y_hi]),
    )
    assert both.com_m.shape == both.jerk_m_s3.shape == (N, 2)
    assert len(both.solver_status) == 2
    np.testing.assert_allclose(both.com_m[:, :1], qp.solve(x_ref).com_m, atol=SAME_OPTIMUM_TOL_M)
    np.testing.assert_allclose(
        both.com_m[:, 1:], qp.solve(y_ref, y_lo, y_hi).com_m, atol=SAME_OPTIMUM_TOL_M
    )


@pytest.mark.parametrize("condensing", [1, 5, 13])
def test_condensing_changes_speed_not_the_optimum(condensing: int) -> None:
    """Fully sparse (1), divisor and non-divisor block sizes all reach the default's optimum,
    with the bound active."""
    n = 401
    t = np.arange(n) * DT_S
    ref = np.where((t > 0.5) & (t < 1.2), 0.26, 0.0)[:, None]
    default = build_cog_qp(n, DT_S, Z_C_M).solve(ref)
    other = build_cog_qp(n, DT_S, Z_C_M, condensing_samples=condensing).solve(ref)
    np.testing.assert_allclose(other.com_m, default.com_m, rtol=0, atol=1e-7)
    np.testing.assert_allclose(other.jerk_m_s3, default.jerk_m_s3, rtol=0, atol=1e-3)


def test_unconverged_solver_is_reported() -> None:
    """An OSQP run stopped early is not passed off as a plan."""
    qp = build_cog_qp(401, DT_S, Z_C_M, solver_options={"max_iter": 1})
    t = np.arange(401) * DT_S
    with pytest.raises(InfeasiblePlan, match="OSQP did not solve.*maximum iterations"):
        qp.solve(np.where((t > 0.5) & (t < 1.2), 0.26, 0.0)[:, None])


def test_result_is_frozen(qp) -> None:
    """Read-only arrays, bounds recorded shrunk, a status per axis."""
    plan = qp.solve(np.full((N, 1), 0.1))
    assert plan.method == "bounded_qp" and plan.solver_status == ("solved (polished)",)
    assert plan.zmp_lower_m[0, 0] == pytest.approx(-0.04)
    with pytest.raises(ValueError):
        plan.jerk_m_s3[0, 0] = 1.0
    with pytest.raises(AttributeError):
        plan.method = "preview"


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: build_cog_qp(3, DT_S, Z_C_M), "n_samples"),
        (lambda: build_cog_qp(100, 0.0, Z_C_M), "dt_s"),
        (lambda: build_cog_qp(100, DT_S, -1.0), "z_c_m"),
        (lambda: build_cog_qp(100, DT_S, Z_C_M, jerk_weight_s6=0.0), "jerk_weight_s6"),
        (lambda: build_cog_qp(100, DT_S, Z_C_M, condensing_samples=0), "condensing_samples"),
        (lambda: build_cog_qp(100, DT_S, Z_C_M, margin_m=-0.01), "margin_m"),
        (lambda: build_cog_qp(100, DT_S, Z_C_M, solver_options={"eps_abz": 1e-5}), "solver_opt"),
        (lambda: build_cog_qp(100, DT_S, Z_C_M).solve(np.zeros((99, 1))), "zmp_ref_m"),
        (lambda: build_cog_qp(100, DT_S, Z_C_M).solve(np.zeros(100)), "zmp_ref_m"),
        (lambda: build_cog_qp(100, DT_S, Z_C_M).solve(np.zeros((100, 1)), 0.3, 0.2), "lower_m"),
        (lambda: build_cog_qp(100, DT_S, Z_C_M).solve(np.zeros((100, 1)), np.zeros(7)), "lower_m"),
    ],
)
def test_bad_arguments_are_named(call, match: str) -> None:
    """Bad arguments raise PatientError (a ValueError) naming the argument."""
    with pytest.raises(PatientError, match=match):
        call()
