"""The full-order yardstick, its reduction, and the verification of both."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.design import (
    DesignRequirements,
    build_extended_system,
    check_design,
    design_controller,
    synthesize_full_order,
    synthesize_reduced,
    verify_design,
)
from exotraj.design.verify import (
    INERTIA_SCALES,
    _scaled_plant,
    close_loop,
    frequency_response,
)
from tests import cache

#: The controller is taken at 1.02 gamma_opt: its closed-loop norm lies in [gamma_opt, that].
BACKOFF_SLACK = 1e-3
#: linfnorm and a 200-per-decade sweep agree within this (the sweep can only miss the top).
SWEEP_RTOL = 1e-3
#: Tustin at 1 kHz vs the continuous loop: the issue's 5 %.
DISCRETE_RTOL = 0.05
#: The achieved admittance must follow the desired one within 3 dB below lambda.
ADMITTANCE_DB = 3.0
#: The issue's target for the <= 12-state controller: <= 1.05 x the full-order gamma_opt.
ORDER_RATIO_TARGET = 1.05
#: No controller of any order beats gamma_opt; the bisection brackets it within 1e-3.
BISECTION_RTOL = 1e-3
#: The NLP's gamma bounds sigma_max on its grid from above by <= 0.43 % (Schatten p = 256,
#: 9 outputs); the grid holds the dense sweep's peaks, so the verified norm can exceed it only
#: between grid points: 1 % covers both.
NLP_GAMMA_RTOL = 1e-2


@pytest.fixture(scope="module")
def system(plant):  # this and the designs below: once for the suite (tests/cache.py)
    return cache.run(build_extended_system, plant, DesignRequirements.therapist_default())


@pytest.fixture(scope="module")
def full(system):
    return cache.run(synthesize_full_order, system, cross_check_slycot=False)


@pytest.fixture(scope="module")
def reduced(system):
    return cache.run(synthesize_reduced, system, order=12)


@pytest.fixture(scope="module")
def design(system):
    """(best, tried) of the default ``exotraj design`` pipeline: reduction, then the NLP."""
    return cache.run(design_controller, system)


@pytest.mark.acceptance
def test_full_order_norm_matches_gamma(system, full):
    """The central controller at 1.02 gamma_opt: gamma_opt <= verified norm <= 1.02 gamma_opt."""
    result = verify_design(system, (full.A, full.B, full.C, full.D), full.gamma)
    assert result.closed_loop_stable
    assert full.gamma_opt * (1 - BACKOFF_SLACK) <= result.hinf_norm <= full.gamma
    assert result.hinf_norm_sweep == pytest.approx(result.hinf_norm, rel=SWEEP_RTOL)


@pytest.mark.acceptance
def test_slycot_agrees_where_it_accepts(system, full):
    """sb10ad (with zero disturbance columns) accepts exactly the Riccati gamma_opt here."""
    res = synthesize_full_order(system, cross_check_slycot=True)
    assert res.slycot_gamma == pytest.approx(full.gamma_opt, rel=2e-3)


@pytest.mark.acceptance
def test_reduced_controller_meets_the_implementation_limits(reduced):
    assert reduced.controller_order <= 12
    assert reduced.max_controller_pole_rad_s < 2 * np.pi * 100
    assert reduced.closed_loop_stable and reduced.stable_over_inertia_spread
    assert reduced.hinf_norm_sweep == pytest.approx(reduced.hinf_norm, rel=SWEEP_RTOL)
    assert reduced.gamma == pytest.approx(reduced.hinf_norm, rel=SWEEP_RTOL)


@pytest.mark.xfail(
    reason="open for balanced truncation alone: the 12-state reduction costs "
    "more than 8 % on both plants (synthetic 1.94 vs 1.44); the default design "
    "(copy structure + NLP) meets 5 %, see the test below",
    strict=True,
)
@pytest.mark.acceptance
def test_reduced_controller_is_close_to_the_full_order_optimum(reduced):
    """Residualization + balanced truncation to 12 states costs less than 8 % of gamma."""
    assert reduced.hinf_norm <= 1.08 * reduced.reference_gamma


@pytest.mark.acceptance
def test_default_design_meets_the_issue_targets(design):
    """The default design: <= 12 states, verified norm <= 1.05 x gamma_opt, every check of
    ``check_design`` (poles < 2 pi 100 rad/s, 1 kHz loop within 5 %, inertia spread)."""
    best, _ = design
    assert best.controller_order <= 12
    assert check_design(best) == []
    assert best.hinf_norm <= ORDER_RATIO_TARGET * best.reference_gamma
    assert best.hinf_norm >= best.reference_gamma * (1 - BISECTION_RTOL)


def test_nlp_gamma_is_its_verified_norm_and_beats_the_reduction(design):
    """The NLP (the second design tried) is the one kept; its gamma matches the norm routine
    and the dense sweep, and it improves on balanced truncation at the same order."""
    best, tried = design
    reduced, nlp = tried
    assert best is nlp and nlp.iterations > 0
    assert nlp.hinf_norm == pytest.approx(nlp.gamma, rel=NLP_GAMMA_RTOL)
    assert nlp.hinf_norm_sweep == pytest.approx(nlp.hinf_norm, rel=SWEEP_RTOL)
    assert nlp.hinf_norm < reduced.hinf_norm


def test_discrete_loop_is_stable_and_within_five_percent(reduced):
    assert reduced.discrete_stable
    assert abs(reduced.hinf_norm_discrete / reduced.hinf_norm - 1) <= DISCRETE_RTOL


@pytest.mark.acceptance
def test_achieved_admittance_follows_desired_below_lambda(system, reduced, request):
    """|C_o -> theta| within 3 dB of 1 / |k_o + beta_o s| per joint, over the inertia spread.
    Met on the realistic (synthetic) plant; not on the patent's case study, whose gamma is
    above 1 with the default weights, so its DC error reaches gamma x tolerance."""
    if request.node.callspec.params.get("plant") == "case_study":
        request.applymarker(
            pytest.mark.xfail(
                reason="open: on the case-study plant gamma > 1 makes the DC admittance 4-8 dB "
                "stiffer than asked",
                strict=True,
            )
        )
    req = system.requirements
    omega = np.logspace(-2, np.log10(req.weight_bandwidth_rad_s), 15)
    desired = np.abs(req.desired_admittance(1j * omega))
    for scale in INERTIA_SCALES[::3]:
        es = build_extended_system(_scaled_plant(system.plant, scale), req)
        a, b, _, _ = close_loop(es, reduced.A, reduced.B, reduced.C, reduced.D)
        theta = np.zeros((3, a.shape[0]))
        theta[:, es.state_group("theta")] = np.eye(3)
        cols = es.group("C_o")
        g = frequency_response(
            a, b[:, cols] / req.patient_torque_nm, theta, np.zeros((3, 3)), omega
        )
        achieved = np.abs(np.diagonal(g, axis1=1, axis2=2))
        err_db = 20 * np.log10(achieved / desired)
        assert np.max(np.abs(err_db)) <= ADMITTANCE_DB, (scale, err_db.max(), err_db.min())


def test_design_result_is_frozen(reduced):
    with pytest.raises(ValueError):
        reduced.A[0, 0] = 1.0
