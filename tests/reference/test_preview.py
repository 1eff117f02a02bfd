"""Kajita preview control ([0103]): gains vs the DARE and a batch LQ, tracking, pre-roll."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.errors import PatientError
from exotraj.reference.cart_table import CartTable, discretize_cart_table
from exotraj.reference.preview import compute_preview_gains, plan_preview

#: The DARE solution is accurate to rounding relative to its norm (scipy's Schur method).
RICCATI_TOL = 1e-9
#: Batch normal equations with R = 1e-6 against gains ~1e5 (conditioning up to ~1e8): 1e-7 m/s^3
#: on a peak jerk of ~30 m/s^3 (measured: 1e-10).
BATCH_TOL_M_S3 = 1e-7
#: The Schur/lfilter recursion vs a per-sample loop: rounding on jerks of ~50 m/s^3.
RECURSION_TOL_M_S3 = 1e-8
#: After 8 s the slowest closed-loop pole (exp(-omega dt) ~ 0.984 per 5 ms) has decayed ~1e-11.
STEADY_STATE_TOL_M = 1e-8

DT_S = 0.005
Z_C_M = 1.0


@pytest.fixture(scope="module")
def gains():
    return compute_preview_gains(discretize_cart_table(Z_C_M, DT_S))


def _step(n: int, at_s: float, height_m: float, dt_s: float = DT_S) -> np.ndarray:
    return np.where(np.arange(n) * dt_s >= at_s, height_m, 0.0)[:, None]


def test_riccati_residual_is_zero(gains) -> None:
    """P solves the DARE of the augmented system (A~, B~, Q~, R)."""
    A, B, Q, R, P = gains.A_tilde, gains.B_tilde, gains.Q_tilde, gains.r, gains.P
    gain_term = A.T @ P @ B @ np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    residual = A.T @ P @ A - P - gain_term + Q
    assert np.max(np.abs(residual)) <= RICCATI_TOL * np.max(np.abs(P))
    np.testing.assert_allclose(P, P.T, rtol=0, atol=RICCATI_TOL * np.max(np.abs(P)))


def test_closed_loop_is_stable_and_gains_are_consistent(gains) -> None:
    """All closed-loop poles inside the unit circle; G_p(1) = -G_i; the slowest pole is
    exp(-omega dt), the mirror of the pendulum's unstable pole."""
    poles = np.linalg.eigvals(gains.A_closed)
    assert np.max(np.abs(poles)) < 1.0
    assert gains.G_p[0] == -gains.G_i
    omega = np.sqrt(9.81 / Z_C_M)
    assert np.max(np.abs(poles)) == pytest.approx(np.exp(-omega * DT_S), rel=1e-4)
    assert gains.n_preview == 320


def test_gains_reproduce_the_batch_lq_optimum() -> None:
    """Independent check of the preview gains: for a step inside the first preview window,
    started at rest (no pre-roll), the law is the exact optimum of
    sum Q_e e_k^2 + R (Delta v_k)^2, computed here by batch least squares over the samples
    up to the step with the DARE cost-to-go X_s' P X_s after it (the reference is constant
    from then on), then by the LQ regulator."""
    dt = 0.01
    g = compute_preview_gains(CartTable(Z_C_M, dt))
    s, n = 20, 200
    ref = _step(n, s * dt, 0.05, dt)
    plan = plan_preview(ref, g, pre_roll=False)
    A, B, Q, P, R = g.A_tilde, g.B_tilde[:, 0], g.Q_tilde, g.P, g.r
    I_e = np.array([1.0, 0.0, 0.0, 0.0])
    d_ref = np.diff(ref[:, 0], prepend=ref[0, 0])
    G = np.zeros((s + 1, 4, s))
    h = np.zeros((s + 1, 4))
    for k in range(s):
        G[k + 1] = A @ G[k]
        G[k + 1][:, k] = B
        h[k + 1] = A @ h[k] - I_e * d_ref[k + 1]
    H = R * np.eye(s) + G[s].T @ P @ G[s] + sum(G[k].T @ Q @ G[k] for k in range(s))
    f = G[s].T @ P @ h[s] + sum(G[k].T @ Q @ h[k] for k in range(s))
    d_jerk = list(-np.linalg.solve(H, f))
    X = G[s] @ np.array(d_jerk) + h[s]
    K = np.concatenate([[g.G_i], g.G_x])
    for _ in range(s, n):
        d_jerk.append(-K @ X)
        X = A @ X + B * d_jerk[-1]
    np.testing.assert_allclose(plan.jerk_m_s3[:, 0], np.cumsum(d_jerk), rtol=0, atol=BATCH_TOL_M_S3)


def test_step_is_tracked_with_zero_steady_state_error(gains) -> None:
    """Integral action: the ZMP and the COG settle on a step, the COG at rest."""
    plan = plan_preview(_step(2001, 2.0, 0.1), gains)
    assert abs(plan.zmp_m[-1, 0] - 0.1) < STEADY_STATE_TOL_M
    assert abs(plan.com_m[-1, 0] - 0.1) < STEADY_STATE_TOL_M
    assert abs(plan.com_vel_m_s[-1, 0]) < STEADY_STATE_TOL_M


def test_vectorised_plan_equals_the_per_sample_law(gains) -> None:
    """The Schur/lfilter recursion gives the jerk of the textbook per-sample loop of the law
    (with the pre-roll and the rest initialisation of the integral), for two axes at once."""
    n = 600
    t = np.arange(n) * DT_S
    ref = np.stack([np.where(t > 1.0, 0.08, 0.02), 0.05 * np.sin(2 * np.pi * t / 3)], axis=1)
    plan = plan_preview(ref, gains)
    m, N = gains.model, gains.n_preview
    padded = np.vstack([np.repeat(ref[:1], N, 0), ref, np.repeat(ref[-1:], N, 0)])
    x = np.stack([ref[0], np.zeros(2), np.zeros(2)])
    integral = -(gains.G_x[0] * ref[0] + gains.G_p @ padded[:N]) / gains.G_i
    jerk = []
    for k in range(N + n):
        integral = integral + m.C[0] @ x - padded[k]
        jerk.append(-gains.G_i * integral - gains.G_x @ x - gains.G_p @ padded[k + 1 : k + 1 + N])
        x = m.A @ x + m.B @ jerk[-1][None, :]
    np.testing.assert_allclose(plan.jerk_m_s3, np.array(jerk)[N:], rtol=0, atol=RECURSION_TOL_M_S3)
    assert plan.com_m.shape == (n, 2)


def test_pre_roll_makes_early_changes_like_late_ones(gains) -> None:
    """With pre-roll a step at 0.3 s gets exactly the jerk of the same step at 5 s, and the ZMP
    stays inside the sagittal region; without it the COG cannot anticipate and the ZMP dips
    behind the heel edge (-0.05 m)."""
    n = 2001
    early = plan_preview(_step(n, 0.3, 0.1), gains)
    late = plan_preview(_step(n, 5.0, 0.1), gains)
    shift = round(4.7 / DT_S)
    np.testing.assert_allclose(early.jerk_m_s3[: n - shift], late.jerk_m_s3[shift:], atol=1e-9)
    assert early.zmp_m.min() > -0.05
    cold = plan_preview(_step(n, 0.3, 0.1), gains, pre_roll=False)
    assert cold.zmp_m.min() < -0.05
    assert np.all(cold.com_vel_m_s[0] == 0.0)


def test_rest_away_from_the_origin_is_an_equilibrium(gains) -> None:
    """A constant reference at 0.1 m gives no jerk (the textbook zero integral would kick)."""
    plan = plan_preview(np.full((400, 1), 0.1), gains)
    assert np.max(np.abs(plan.jerk_m_s3)) < 1e-9
    assert np.max(np.abs(plan.com_m - 0.1)) < 1e-9


def test_result_is_frozen_and_records_bounds(gains) -> None:
    """(n, 1) arrays, never squeezed, read-only; the bounds are recorded for checking."""
    plan = plan_preview(_step(400, 1.0, 0.3), gains, zmp_lower_m=-0.04, zmp_upper_m=0.24)
    assert plan.zmp_lower_m.shape == (400, 1)
    assert plan.method == "preview" and plan.solver_status == ("closed_form",)
    assert plan.max_bound_excess_m() > 0.0  # a reference above the bound: the preview follows it
    with pytest.raises(ValueError):
        plan.com_m[0, 0] = 1.0


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda g: compute_preview_gains(g.model, q_e=0.0), "q_e"),
        (lambda g: compute_preview_gains(g.model, r=-1e-6), "r "),
        (lambda g: compute_preview_gains(g.model, preview_s=0.001), "preview_s"),
        (lambda g: compute_preview_gains("cart"), "model"),
        (lambda g: plan_preview(np.zeros(10), g), "zmp_ref_m"),
        (lambda g: plan_preview(np.full((10, 1), np.nan), g), "zmp_ref_m"),
        (lambda g: plan_preview(np.zeros((10, 1)), g, zmp_lower_m=1.0, zmp_upper_m=0.0), "lower"),
        (lambda g: plan_preview(np.zeros((10, 1)), g, zmp_lower_m=np.zeros(3)), "zmp_lower_m"),
        (lambda g: plan_preview(np.zeros((10, 1)), "gains"), "gains"),
    ],
)
def test_bad_arguments_are_named(gains, call, match: str) -> None:
    """Bad arguments raise PatientError (a ValueError) naming the argument."""
    with pytest.raises(PatientError, match=match):
        call(gains)
