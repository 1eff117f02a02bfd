"""Frontal closed loop (issue 6): switched dynamics, controllability, scenarios, inhibitor."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.control.frontal.controller import (
    FrontalReference,
    design_single_stance,
    single_stance_controllability,
)
from exotraj.model import Patient
from exotraj.model.frontal.dynamics import STEP_S, build_frontal_dynamics
from exotraj.simulation.frontal.scenarios import simulate_plan
from tests import cache

#: pin.constraintDynamics (mu = 1e-10) vs the exact KKT solve: round-off plus mu's effect.
KKT_AGREEMENT = 1e-8
#: The foot must reach its commanded lift within this [m] (no noise; measured 2.2 mm with the
#: passive ankle, ~1 mm actuated).
LIFT_ERROR_M = 3e-3
#: Half the footplate width [m]: COG, ZMP and capture point must stay within it of the ankle.
HALF_WIDTH_M = 0.05


def test_constrained_dynamics_match_exact_kkt() -> None:
    """Pinocchio's 3-D contact dynamics equal the exact KKT solution at random states."""
    dyn = build_frontal_dynamics(Patient())
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, v, tau = rng.normal(0, 0.1, 5), rng.normal(0, 0.5, 5), rng.normal(0, 20, 5)
        dyn.set_anchor(dyn.foot_position(q))
        a, f = dyn.acceleration(q, v, tau, True)
        a2, f2 = dyn.kkt_acceleration(q, v, tau - dyn.damping * v, np.arange(3))
        assert np.abs(a - a2).max() < KKT_AGREEMENT
        assert np.abs(f - f2).max() < KKT_AGREEMENT * 1e3  # forces are ~1e3 x larger


@pytest.mark.acceptance
def test_single_stance_controllable_by_the_hips_alone(weight_shift_plan) -> None:
    """[0074]: with the stance ankle passive the linearization is controllable by the hips."""
    dyn = build_frontal_dynamics(weight_shift_plan.patient)
    q0 = weight_shift_plan.angle_rad[int(6.0 * weight_shift_plan.protocol.rate_hz)]
    assert single_stance_controllability(dyn, q0, np.array([1, 2])).full_rank
    design = design_single_stance(dyn, q0, np.array([1, 2, 3, 4]))
    assert np.all(design.closed_loop_poles.real < 0)


def _check_single_stance_within_foot(r) -> None:
    s = r.single_stance
    assert s.any()
    ankle = r.stance_ankle_y_m
    for y in (r.com_m[s, 1], r.capture_point_y_m[s], r.stance_zmp_m[s, 1]):
        assert np.abs(y - ankle).max() < HALF_WIDTH_M


@pytest.mark.parametrize(
    ("ankle", "plan_name"),
    [("passive", "weight_shift_plan"), ("actuated", "weight_shift_actuated_plan")],
)
@pytest.mark.acceptance
def test_weight_shift_nominal_switches_where_the_force_is_zero(ankle, plan_name, request) -> None:
    """Both stance ankles (passive: the default, on the default plan; actuated: on its own
    plan): COG/ZMP/CP move to the stance foot and stay on it; the lift-off happens within one
    control period of the unloading foot's vertical reaction reaching zero; the 4 cm lift is
    reached (passive, no noise: 2.2 mm lift error measured; actuated ~1 mm)."""
    r = cache.run(simulate_plan, request.getfixturevalue(plan_name), "nominal", ankle=ankle)
    assert r.equilibrium_kept
    _check_single_stance_within_foot(r)
    assert r.com_m[0, 1] == pytest.approx(0.0, abs=2e-3)
    k = int(np.flatnonzero(r.single_stance)[0])
    crossing = (
        r.time_s[int(np.flatnonzero(r.free_fz_n[: k + 1] <= 0.0)[0])]
        if np.any(r.free_fz_n[: k + 1] <= 0.0)
        else r.time_s[k]
    )
    assert r.switch_kinds == ("double->single", "single->double")
    assert abs(r.switch_times_s[0] - crossing) <= STEP_S + 1e-9
    assert abs(r.free_fz_n[k - 1]) < 1.0  # the force was ~0 just before the switch
    assert r.foot_m[:, 2].max() == pytest.approx(0.04, abs=LIFT_ERROR_M)
    assert r.foot_lift_error_m < LIFT_ERROR_M


@pytest.mark.acceptance
def test_foot_move_push_rejects_the_bell(weight_shift_actuated_plan) -> None:
    """Fig. 14-16, actuated ankle: foot moved 4 cm in y and z; the 10 N m bell moves the COG
    < 1 cm. (The passive ankle's numbers: ``test_frontal_passive``.)"""
    r = cache.run(simulate_plan, weight_shift_actuated_plan, "foot_move_push", ankle="actuated")
    assert r.equilibrium_kept
    _check_single_stance_within_foot(r)
    i = np.searchsorted(r.time_s, 6.9)
    assert r.foot_m[i, 1] == pytest.approx(0.14, abs=LIFT_ERROR_M)
    assert r.foot_m[i, 2] == pytest.approx(0.04, abs=LIFT_ERROR_M)
    window = (r.time_s > 6.5) & (r.time_s < 7.8)
    assert np.abs(r.com_m[window, 1] - r.com_m[np.searchsorted(r.time_s, 6.5), 1]).max() < 0.01


@pytest.mark.parametrize("binding", ["free", "vertical"])
@pytest.mark.acceptance
def test_lift_push_both_bindings(step_machine_actuated_plan, binding) -> None:
    """Fig. 18, actuated ankle: the foot reaches ~0.1 m; the bell at 6 s is rejected;
    equilibrium kept. (The passive ankle's numbers: ``test_frontal_passive``.)"""
    r = cache.run(
        simulate_plan, step_machine_actuated_plan, "lift_push", binding=binding, ankle="actuated"
    )
    assert r.equilibrium_kept
    _check_single_stance_within_foot(r)
    assert r.foot_m[:, 2].max() == pytest.approx(0.10, abs=LIFT_ERROR_M * 2)


@pytest.mark.acceptance
def test_erroneous_patient_needs_the_inhibitor(step_machine_actuated_plan) -> None:
    """Actuated ankle: without the inhibitor the patient's action loses the equilibrium;
    with it, kept. (The passive ankle, the default: ``test_frontal_passive``.)"""
    plan = step_machine_actuated_plan
    run = cache.run
    without = run(simulate_plan, plan, "erroneous_patient", inhibitor=False, ankle="actuated")
    with_inhibitor = run(simulate_plan, plan, "erroneous_patient", inhibitor=True, ankle="actuated")
    assert not without.equilibrium_kept
    assert with_inhibitor.equilibrium_kept
    assert with_inhibitor.inhibited.any()


def test_reference_unload_force_crosses_zero_before_liftoff(weight_shift_actuated_plan) -> None:
    """Actuated ankle: the commanded force on the unloading foot is pulled below zero by the
    planned lift-off (the contact opens where the reaction crosses zero, before it)."""
    ref = FrontalReference(weight_shift_actuated_plan)
    t_lift = float(ref.liftoff_times_s[0])
    assert ref.unload_force_n(t_lift - 1.0) > 0.0
    assert ref.unload_force_n(t_lift) < 0.0


def test_passive_reference_unloads_exactly_at_the_planned_liftoff(weight_shift_plan) -> None:
    """Passive ankle (the default): the commanded force reaches zero at the planned lift-off,
    not before (the plan's single stance starts from the state there)."""
    ref = FrontalReference(weight_shift_plan, unload_at_liftoff=True)
    t_lift = float(ref.liftoff_times_s[0])
    assert ref.unload_force_n(t_lift - 1.0) > 0.0
    assert ref.unload_force_n(t_lift - STEP_S) > 0.0
    assert ref.unload_force_n(t_lift) == pytest.approx(0.0, abs=1e-9)
