"""The copy structure and the pieces of the gain NLP, each against an independent computation."""

from __future__ import annotations

import control
import numpy as np
import pytest

from exotraj.design import (
    DesignRequirements,
    SynthesisOptions,
    build_extended_system,
    close_loop,
    synthesize_full_order,
)
from exotraj.design.gain_nlp import (
    SQUARINGS,
    GainProblem,
    GridBounds,
    bound_functions,
    discrete_loop,
)
from exotraj.design.hinf_reference import state_feedback_gain
from exotraj.design.structured import (
    augmented_plant,
    copy_structure,
    gain_from_state_feedback,
)
from exotraj.design.verify import SAMPLE_TIME_S, frequency_response
from exotraj.errors import DesignError

#: Exact copies: the copy error from the signal disturbances is zero up to rounding, relative
#: to the size of the same disturbances' effect on the copied states.
COPY_RTOL = 1e-9
#: H-infinity state feedback at gamma: the closed-loop norm is below gamma (strictly, in
#: theory); linfnorm is asked for 1e-6 relative accuracy.
NORM_RTOL = 1e-6
#: Central finite differences with step 1e-6 of a smooth bound of size ~1: error ~1e-6.
FD_TOL = 1e-5
#: Two computations of the same frequency response in double precision.
RESPONSE_RTOL = 1e-8
FREQUENCIES_RAD_S = np.array([0.05, 2.0, 40.0, 700.0])


@pytest.fixture(scope="module", params=["admittance", "impedance"])
def system(plant, request):
    return build_extended_system(plant, DesignRequirements.therapist_default(), request.param)


@pytest.fixture(scope="module")
def structure(system):
    return copy_structure(system)


@pytest.fixture(scope="module")
def feedback(system):
    full = synthesize_full_order(system, cross_check_slycot=False)
    return 1.02 * full.gamma_opt, state_feedback_gain(system, 1.02 * full.gamma_opt)


def _signal_columns(system) -> np.ndarray:
    """The w channels that are not measurement noise (C_o, w_1, t)."""
    n_w = system.n_w
    return np.concatenate([np.arange(n_w)[system.group(g)] for g in ("C_o", "w_1", "t")])


def test_copy_structure_order_and_exactness(system, structure):
    """12 states with theta_o (admittance), 9 without (impedance); exact least squares."""
    assert structure.order == (12 if system.form == "admittance" else 9)
    assert structure.copy_residual < 1e-12


def test_copies_reproduce_the_states_they_copy(system, structure):
    """With any gain, the copy error x_c - x[copied] does not depend on C_o, w_1 or t."""
    a, b, c, _ = augmented_plant(system, structure)
    rng = np.random.default_rng(0)
    gain = 1e-3 * rng.standard_normal((system.n_u, system.n_y + structure.order))
    n_z, n_w, n_y = system.n_z, system.n_w, system.n_y
    # Close u = gain [y; x_c] on the augmented plant, then read the copy error.
    m_rows = slice(n_z, n_z + n_y + structure.order)
    a_cl = a + b[:, n_w:] @ gain @ c[m_rows]
    cols = _signal_columns(system)
    n = system.A.shape[0]
    err = np.zeros((structure.order, a.shape[0]))
    err[:, n:] = np.eye(structure.order)
    err[:, list(structure.state_index)] -= np.eye(structure.order)
    copied = np.zeros((structure.order, a.shape[0]))
    copied[:, list(structure.state_index)] = np.eye(structure.order)
    e = frequency_response(
        a_cl, b[:, cols], err, np.zeros((structure.order, cols.size)), FREQUENCIES_RAD_S
    )
    x = frequency_response(
        a_cl, b[:, cols], copied, np.zeros((structure.order, cols.size)), FREQUENCIES_RAD_S
    )
    assert np.abs(e).max() <= COPY_RTOL * np.abs(x).max()


def test_state_feedback_gain_meets_its_gamma(system, feedback):
    """u = F x with every state measured: ||T_zw||_inf < gamma (Zhou et al., thm 16.9)."""
    gamma, f = feedback
    a, b1, b2, c1, _, d11, d12, _, _ = system.partition()
    norm, _ = control.linfnorm(control.ss(a + b2 @ f, b1, c1 + d12 @ f, d11), tol=NORM_RTOL)
    assert norm < gamma * (1 + NORM_RTOL)


def test_copy_controller_is_the_state_feedback_without_noise(system, structure, feedback):
    """With F's acceleration-filter columns zeroed, the copy controller applies u = F x
    exactly: its closed loop from C_o, w_1, t to z equals that of the state feedback."""
    _, f = feedback
    f = f.copy()
    f[:, system.state_group("accel_filter")] = 0.0
    controller = structure.controller(gain_from_state_feedback(system, structure, f))
    a_cl, b_cl, c_cl, d_cl = close_loop(system, *controller)
    cols = _signal_columns(system)
    a, b1, b2, c1, _, d11, d12, _, _ = system.partition()
    got = frequency_response(a_cl, b_cl[:, cols], c_cl, d_cl[:, cols], FREQUENCIES_RAD_S)
    want = frequency_response(
        a + b2 @ f, b1[:, cols], c1 + d12 @ f, d11[:, cols], FREQUENCIES_RAD_S
    )
    assert np.abs(got - want).max() <= RESPONSE_RTOL * np.abs(want).max()


def _random_blocks(rng, n_z, n_w, n_u, n_m, n_points=1):
    shapes = ((n_z, n_w), (n_z, n_u), (n_m, n_w), (n_m, n_u))
    return [
        rng.standard_normal((n_points, *s)) + 1j * rng.standard_normal((n_points, *s))
        for s in shapes
    ]


def test_schatten_bound_brackets_sigma_max():
    """log sigma_max^2 <= bound <= log sigma_max^2 + log(n_z) / p, sigma_max by numpy SVD of
    G = P11 + P12 (I - K P22)^-1 K P21."""
    rng = np.random.default_rng(1)
    n_z, n_w, n_u, n_m = 5, 7, 2, 4
    bound, _ = bound_functions(n_z, n_w, n_u, n_m)
    p = 2**SQUARINGS
    for _ in range(5):
        p11, p12, p21, p22 = (blk[0] for blk in _random_blocks(rng, n_z, n_w, n_u, n_m))
        k = 0.3 * rng.standard_normal((n_u, n_m))
        g = p11 + p12 @ np.linalg.solve(np.eye(n_u) - k @ p22, k @ p21)
        log_s2 = 2 * np.log(np.linalg.norm(g, 2))
        args = [k.ravel(order="F")]
        for blk in (p11, p12, p21, p22):
            args += [blk.real, blk.imag]
        value = float(bound(*args))
        assert log_s2 - 1e-12 <= value <= log_s2 + np.log(n_z) / p


def test_grid_bounds_jacobian_matches_finite_differences():
    rng = np.random.default_rng(2)
    n_z, n_w, n_u, n_m = 4, 5, 2, 3
    functions = bound_functions(n_z, n_w, n_u, n_m)
    bounds = GridBounds(functions, _random_blocks(rng, n_z, n_w, n_u, n_m, 6), n_u * n_m)
    k0 = 0.2 * rng.standard_normal(n_u * n_m)
    jac = np.array(bounds.jacobian()(k0, bounds(k0)))
    step = 1e-6
    fd = np.column_stack(
        [
            (np.array(bounds(k0 + step * e)).ravel() - np.array(bounds(k0 - step * e)).ravel())
            / (2 * step)
            for e in np.eye(k0.size)
        ]
    )
    np.testing.assert_allclose(jac, fd, atol=FD_TOL)


def test_discrete_blocks_are_the_verified_1khz_loop(system, structure, feedback):
    """The NLP's discrete constraints (ZOH plant at e^{jwT}, copies at the Tustin frequency)
    give the sigma_max of the discrete loop that ``verify_design`` checks."""
    gain = gain_from_state_feedback(system, structure, feedback[1])
    problem = GainProblem(system, structure)
    omega = np.array([1.0, 100.0, 2500.0])
    p11, p12, p21, p22 = problem.discrete_blocks(omega)
    got = [
        np.linalg.norm(
            p11[i] + p12[i] @ np.linalg.solve(np.eye(system.n_u) - gain @ p22[i], gain @ p21[i]), 2
        )
        for i in range(omega.size)
    ]
    loop = discrete_loop(system, structure.controller(gain))
    want = np.linalg.norm(frequency_response(*loop, omega, SAMPLE_TIME_S), ord=2, axis=(1, 2))
    np.testing.assert_allclose(got, want, rtol=RESPONSE_RTOL)


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("order", 0, "order = 0"),
        ("pole_limit_rad_s", -1.0, "pole_limit_rad_s = -1.0"),
        ("grid_points", 1, "grid_points = 1"),
        ("refine_rounds", -1, "refine_rounds = -1"),
        ("max_iter", 0, "max_iter = 0"),
        ("trust_region", 0.0, "trust_region = 0.0"),
    ],
)
def test_synthesis_options_are_validated(field, value, match):
    with pytest.raises(DesignError, match=match):
        SynthesisOptions(**{field: value})
