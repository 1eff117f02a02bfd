"""The passive stance ankle of [0074] in single stance (issue 6): a dynamically feasible plan
(zero stance-ankle torque, recomputed with Pinocchio), controllability by the hips (rank and
Gramian), the hips' local velocity loop of [0080] (the cascade equals the torque LQR and
tolerates the motor lag), and the closed loop keeping the free foot off the floor."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import scipy.integrate
import scipy.linalg

from exotraj.control.frontal.controller import CLEARANCE_BLEND_S, CLEARANCE_M
from exotraj.control.frontal.lqr import (
    LQR_ANGLE_SCALE_RAD,
    LQR_FOOT_SCALE_M,
    LQR_RATE_SCALE_RAD_S,
    LQR_TORQUE_SCALE_NM,
    PASSIVE_LQR_ANGLE_SCALE_RAD,
    PASSIVE_LQR_TORQUE_SCALE_NM,
    VELOCITY_LOOP_BANDWIDTH_RAD_S,
    bryson_scales,
    controllability_gramian,
    design_single_stance,
    linear_single_stance,
    single_stance_controllability,
)
from exotraj.control.frontal.reference import FrontalReference
from exotraj.model import Exoskeleton, robot_from_xml
from exotraj.model.frontal.dynamics import STEP_S, build_frontal_dynamics
from exotraj.reference.plan import PlanSettings
from exotraj.simulation.frontal.scenarios import (
    BELL_LIFT_S,
    BELL_PEAK_NM,
    DEFAULT_ANKLE,
    FrontalScenarioError,
    simulate_plan,
)
from exotraj.simulation.frontal.simulator import TOUCHDOWN_DEPTH_M
from tests import cache

#: Ipopt's constraint tolerance on the node-wise torque band (constr_viol_tol 1e-9 on the
#: torque / max torque rows: 1e-9 x 200 N m), with round-off: [N m].
NODE_TOLERANCE_NM = 1e-6
#: The cascade's total gain vs the LQR solved directly on the torques: two Riccati solves of
#: a 10-state problem whose gains span ~1e4 (relative).
CASCADE_AGREEMENT = 1e-8
#: Van Loan's Gramian vs Simpson's rule on 2001 points over 1 s: the open-loop poles are
#: below 10 rad/s, so Simpson's error (h^4 / 180) |f''''| ~ 1e-13 relative; round-off of
#: the block exponential ~1e-12 (relative).
GRAMIAN_AGREEMENT = 1e-8
#: Smallest singular value of the Bryson-scaled 1 s Gramian [-] above which a set of inputs
#: controls the single stance (1 / sigma: the (40 N m)^2 s input energy for the hardest
#: unit-scaled state: <= 1e5), and below which it does not (>= 1e7: not reachable with the
#: motors). Measured at 6 s of weight_shift: hips 6.1e-5, hips + free leg 4.7e-3, the free
#: leg's sagittal joints alone 1.1e-9 (at a straight leg they barely move the rolls).
CONTROLLABLE_SV = 1e-5
UNCONTROLLABLE_SV = 1e-7
#: Lift error of the passive-ankle loop [m]: measured 2.2-4.2 mm (nominal, seed 0, three
#: patients, both exercises; the right-half-plane zero of the foot outputs lets the EMG noise
#: through; the actuated ankle: < 1 mm); 5 mm, an eighth of the 4 cm lift.
PASSIVE_LIFT_ERROR_M = 5e-3
#: The lift-off happens within this of the planned one [s] (the unloading force reaches zero
#: at the planned lift-off, ``FrontalReference.unload_at_liftoff``; measured 1 ms early).
LIFTOFF_TIMING_S = 0.01


def _single_stance_rnea(plan) -> tuple[np.ndarray, np.ndarray]:
    """(time [s], stance-ankle roll torque [N m]) of the plan's single stance samples, from
    Pinocchio's RNEA (+ joint damping) on the plan's own URDF."""
    robot = robot_from_xml(plan.urdf_xml, "frontal")
    data = robot.model.createData()
    single = ~np.asarray(plan.double_stance)
    torque = np.array(
        [
            pin.rnea(robot.model, data, q, v, a)[0] + robot.damping_nms_rad[0] * v[0]
            for q, v, a in zip(
                plan.angle_rad[single],
                plan.velocity_rad_s[single],
                plan.acceleration_rad_s2[single],
                strict=True,
            )
        ]
    )
    return plan.time_s[single], torque


@pytest.mark.parametrize("name", ["weight_shift", "step_machine"])
@pytest.mark.acceptance
def test_planned_single_stance_needs_no_stance_ankle_torque(name, request) -> None:
    """The plan's stance-ankle roll torque, recomputed with RNEA at the output rate: within
    the NLP's band at its nodes, and between them within the band plus the interpolation
    bound h^2 / 8 max|tau''| of a smooth function sampled at the nodes (tau'' from the
    recomputed samples)."""
    plan = request.getfixturevalue(f"{name}_passive_plan")
    band = PlanSettings().joint.passive_torque_band_nm
    h = plan.nodes.interval_s
    t, tau = _single_stance_rnea(plan)
    on_node = np.abs(t / h - np.round(t / h)) < 1e-9
    assert np.abs(tau[on_node]).max() <= band + NODE_TOLERANCE_NM
    dt = 1.0 / plan.protocol.rate_hz
    curvature = np.abs(np.diff(tau, 2)).max() / dt**2
    assert np.abs(tau).max() <= band + h**2 / 8.0 * curvature
    # The lift-off node is unloaded (no contact force), so the torque is continuous there.
    k_lift = int(np.flatnonzero(~plan.double_stance)[0]) - 1
    assert np.abs(plan.contact_force_n[k_lift]).max() < 1e-6


@pytest.mark.acceptance
def test_without_the_constraint_the_plan_leans_on_the_ankle_motor(
    weight_shift_actuated_plan,
) -> None:
    """The actuated ankle's plan (``passive_stance_ankle=False``) puts several N m on the
    stance ankle in single stance, and the default ankle (passive) refuses it: the constraint
    is what makes a plan feasible for a passive ankle."""
    _, tau = _single_stance_rnea(weight_shift_actuated_plan)
    assert np.abs(tau).max() > 100 * PlanSettings().joint.passive_torque_band_nm
    assert DEFAULT_ANKLE == "passive" and PlanSettings().passive_stance_ankle
    with pytest.raises(FrontalScenarioError, match="passive_stance_ankle=True"):
        simulate_plan(weight_shift_actuated_plan, "nominal")


def _posture(plan) -> np.ndarray:
    return plan.angle_rad[int(6.0 * plan.protocol.rate_hz)]


def test_single_stance_is_controllable_by_the_hips(weight_shift_passive_plan) -> None:
    """[0074] at the hold posture: the hips (with or without the free leg's sagittal motors)
    control all ten states, the Gramian's smallest singular value clear of zero; the free
    leg's sagittal motors alone do not (the test can fail)."""
    dyn = build_frontal_dynamics(weight_shift_passive_plan.patient)
    q0 = _posture(weight_shift_passive_plan)
    hips = single_stance_controllability(dyn, q0, np.array([1, 2]))
    assert hips.full_rank and hips.gramian_sv[-1] > CONTROLLABLE_SV
    all_but_ankle = single_stance_controllability(dyn, q0, np.array([1, 2, 3, 4]))
    assert all_but_ankle.full_rank and all_but_ankle.gramian_sv[-1] > hips.gramian_sv[-1]
    sagittal = single_stance_controllability(dyn, q0, np.array([3, 4]))
    assert sagittal.gramian_sv[-1] < UNCONTROLLABLE_SV


@pytest.mark.acceptance
def test_gramian_agrees_with_quadrature(weight_shift_passive_plan) -> None:
    """Van Loan's block exponential equals int_0^T e^{At} B B^T e^{A^T t} dt by Simpson."""
    dyn = build_frontal_dynamics(weight_shift_passive_plan.patient)
    a, b, _ = linear_single_stance(dyn, _posture(weight_shift_passive_plan), np.array([1, 2]))
    horizon = 1.0
    t = np.linspace(0.0, horizon, 2001)
    values = []
    for ti in t:
        e = scipy.linalg.expm(a * ti) @ b
        values.append(e @ e.T)
    quad = scipy.integrate.simpson(np.array(values), x=t, axis=0)
    gram = controllability_gramian(a, b, horizon)
    assert np.abs(gram - quad).max() <= GRAMIAN_AGREEMENT * np.abs(quad).max()


@pytest.mark.parametrize("binding", ["free", "vertical"])
@pytest.mark.acceptance
def test_velocity_loop_cascade_is_the_torque_lqr_and_tolerates_the_motor_lag(
    weight_shift_passive_plan, binding
) -> None:
    """[0080]: local loops k_v = w M_ii, outer LQR on velocity commands: its total gain equals
    the LQR designed directly on the torques; ``torque`` realises it; the loop with the
    motors' first-order lag added is stable; the local loops are a decade faster than the
    slowest (balance) poles and three times slower than the motors."""
    dyn = build_frontal_dynamics(weight_shift_passive_plan.patient, binding=binding)
    q0 = _posture(weight_shift_passive_plan)
    d = design_single_stance(dyn, q0)
    nz = d.basis.shape[1]
    # The vertical guide leans (``lean_fraction`` 1); the free binding at the default
    # patient's hold posture holds (static hip load below PASSIVE_LEAN_LOAD_RANGE).
    angle, rate, torque = bryson_scales(dyn, d.actuated, q0)
    expected = (
        (PASSIVE_LQR_ANGLE_SCALE_RAD, PASSIVE_LQR_TORQUE_SCALE_NM)
        if binding == "vertical"
        else (LQR_ANGLE_SCALE_RAD, LQR_TORQUE_SCALE_NM)
    )
    assert (angle, torque) == pytest.approx(expected) and rate == LQR_RATE_SCALE_RAD_S
    q_w = np.diag([1 / angle**2] * nz + [1 / rate**2] * nz)
    c_foot = dyn.foot_jacobian(q0)[1:3] @ d.basis
    q_w[:nz, :nz] += c_foot.T @ c_foot / LQR_FOOT_SCALE_M**2
    r_w = np.eye(len(d.actuated)) / torque**2
    p = scipy.linalg.solve_continuous_are(d.a, d.b, q_w, r_w)
    direct = np.linalg.solve(r_w, d.b.T @ p)
    to_reduced = scipy.linalg.block_diag(d.basis, d.basis)
    cascade = d.gain @ to_reduced
    assert np.abs(cascade - direct).max() <= CASCADE_AGREEMENT * np.abs(direct).max()
    mass = pin.crba(dyn.model, dyn.data, q0)
    assert d.velocity_gain == pytest.approx(
        VELOCITY_LOOP_BANDWIDTH_RAD_S * np.diag(mass)[d.actuated]
    )
    rng = np.random.default_rng(1)  # a state on the binding's manifold (q = q0 + N z)
    v, v_ref = d.basis @ rng.normal(size=nz), d.basis @ rng.normal(size=nz)
    x = np.r_[d.basis @ rng.normal(size=nz), v - v_ref]
    ff = rng.normal(size=dyn.model.nv)
    assert d.torque(ff, x, v, v_ref) == pytest.approx(ff[d.actuated] - d.gain @ x)
    lag = dyn.motor_time_constant_s
    m = len(d.actuated)
    with_motors = np.block([[d.a, d.b], [-cascade / lag, -np.eye(m) / lag]])
    assert np.linalg.eigvals(with_motors).real.max() < 0.0
    slowest = np.abs(d.closed_loop_poles).min()
    assert VELOCITY_LOOP_BANDWIDTH_RAD_S >= 5.0 * slowest
    assert VELOCITY_LOOP_BANDWIDTH_RAD_S <= 1.0 / (3.0 * lag)


@pytest.fixture(scope="module")
def passive_run(weight_shift_passive_plan):
    """weight_shift with the passive ankle, EMG noise seed 0 (as ``exotraj check``)."""
    return cache.run(simulate_plan, weight_shift_passive_plan, "nominal", ankle="passive", seed=0)


@pytest.mark.acceptance
def test_passive_ankle_lift_keeps_the_foot_off_the_floor(
    passive_run, weight_shift_passive_plan
) -> None:
    """One lift-off, at the planned instant, and one touchdown; the foot never presses into
    the floor beyond the sole's compliance in single stance; the ankle motor only decays
    from its lift-off torque with the motor lag (zero command); the lift is reached."""
    r = passive_run
    assert r.equilibrium_kept
    assert r.switch_kinds == ("double->single", "single->double")
    planned = float(FrontalReference(weight_shift_passive_plan).liftoff_times_s[0])
    assert abs(r.switch_times_s[0] - planned) <= LIFTOFF_TIMING_S
    s = r.single_stance
    assert r.foot_m[s, 2].min() > -TOUCHDOWN_DEPTH_M
    k0 = int(np.flatnonzero(s)[0])
    lag = build_frontal_dynamics(weight_shift_passive_plan.patient).motor_time_constant_s
    envelope = abs(r.motor_torque_nm[k0, 0]) * np.exp(-(r.time_s[s] - r.time_s[k0]) / lag)
    # RK4's decay factor exceeds e^(-h/T) by ~1e-7 per step (h/T = 0.1): 1e-4 relative.
    assert np.all(np.abs(r.motor_torque_nm[s, 0]) <= envelope * (1.0 + 1e-4) + 1e-9)
    assert r.foot_lift_error_m < PASSIVE_LIFT_ERROR_M


@pytest.mark.xfail(
    strict=True,
    reason="passive ankle: under EMG noise the foot dips to "
    "0.24 mm (seed 0) in the hold before the lift, not above half CLEARANCE_M",
)
def test_passive_ankle_holds_half_the_clearance(passive_run, weight_shift_passive_plan) -> None:
    """Target (met by the actuated ankle, ``test_frontal_noise``): between the clearance's
    blend-in and blend-out the noisy foot stays above half the clearance."""
    r = passive_run
    planned_touchdown = float(FrontalReference(weight_shift_passive_plan).touchdown_times_s[0])
    t = r.time_s
    clear = (t > r.switch_times_s[0] + CLEARANCE_BLEND_S) & (
        t < planned_touchdown - CLEARANCE_BLEND_S
    )
    assert r.foot_m[clear, 2].min() > 0.5 * CLEARANCE_M


@pytest.mark.acceptance
def test_passive_erroneous_patient_needs_the_inhibitor(step_machine_passive_plan) -> None:
    """The patient's lean: without the inhibitor the passive-ankle loop loses the
    equilibrium; with it (the lean caught at ``LEAN_LIMIT_RAD``, the ankle motor engaged)
    the equilibrium is kept."""
    without = cache.run(simulate_plan,
        step_machine_passive_plan, "erroneous_patient", ankle="passive", seed=0, inhibitor=False
    )
    with_inhibitor = cache.run(simulate_plan,
        step_machine_passive_plan, "erroneous_patient", ankle="passive", seed=0
    )
    assert not without.equilibrium_kept
    assert with_inhibitor.equilibrium_kept
    assert with_inhibitor.inhibited.any()


@pytest.mark.acceptance
def test_passive_lift_push_free_binding(step_machine_passive_plan) -> None:
    """Fig. 18 on the passive ankle (5-DOF binding): the foot reaches its 0.1 m lift before
    the bell, the bell at 6 s is rejected (the hips swing the foot, it stays up), one
    lift-off and one touchdown."""
    r = cache.run(simulate_plan, step_machine_passive_plan, "lift_push", ankle="passive", seed=0)
    assert r.equilibrium_kept
    assert r.switch_kinds == ("double->single", "single->double")
    i = int(np.searchsorted(r.time_s, BELL_LIFT_S - 0.5))
    assert r.foot_m[i, 2] == pytest.approx(r.foot_ref_m[i, 2], abs=PASSIVE_LIFT_ERROR_M)
    assert r.foot_m[r.single_stance, 2].min() > -TOUCHDOWN_DEPTH_M


def test_the_guide_cannot_hold_the_posture_against_the_bell(step_machine_passive_plan) -> None:
    """Why the vertical binding's passive-ankle LQR lets the body lean (``frontal_design``
    module docstring): at the 0.1 m lift the guide's sideways force acts about 3 cm from the
    stance ankle's roll axis, so holding the posture against the 10 N m bell through it costs
    the free hip more than its motor limit (quasi-static: the ankle row of
    g(q) + d e_0 = J^T lambda + tau with tau_0 = 0 fixes lambda_y), while a COG lean within the
    foot's half width balances it by gravity."""
    plan = step_machine_passive_plan
    dyn = build_frontal_dynamics(plan.patient, binding="vertical")
    q = plan.angle_rad[int(BELL_LIFT_S * plan.protocol.rate_hz)]
    jac = dyn.foot_jacobian(q)
    gravity = pin.computeGeneralizedGravity(dyn.model, dyn.data, q)
    lam_y = (gravity[0] + BELL_PEAK_NM) / jac[1, 0]  # lambda_x: J_x0 = 0 (a roll axis along x)
    assert abs(jac[0, 0]) < 1e-9
    free_hip = gravity[2] - jac[1, 2] * lam_y
    assert abs(free_hip) > dyn.tau_max[2]
    weight = float(pin.computeTotalMass(dyn.model)) * 9.81
    assert BELL_PEAK_NM / weight < 0.5 * Exoskeleton().footplate.frontal_half_width_m


@pytest.mark.acceptance
def test_passive_lift_push_vertical_binding(step_machine_passive_plan) -> None:
    """Fig. 18 with the 3-DOF binding on the passive ankle: the equilibrium kept, the hips
    within their motor limits (the guided LQR leans instead of pushing on the guide), one
    lift-off and one touchdown."""
    r = cache.run(simulate_plan,
        step_machine_passive_plan, "lift_push", ankle="passive", seed=0, binding="vertical"
    )
    assert r.equilibrium_kept
    assert r.switch_kinds == ("double->single", "single->double")
    dyn = build_frontal_dynamics(step_machine_passive_plan.patient, binding="vertical")
    assert np.all(np.abs(r.motor_torque_nm[:, 1:3]) < dyn.tau_max[1:3])


#: How late the set-down foot may touch down [s]: since the holds-at-rest, load-split and
#: device merges of stop 18 it closed 62 ms (weight_shift) and 69 ms (step_machine) after the
#: planned instant; with the unilateral floor (a touchdown where the foot meets the floor)
#: within one control period again (the test below).
SET_DOWN_LATE_S = 0.1


def _set_down_run(name, request):  # type: ignore[no-untyped-def]
    plan = request.getfixturevalue(f"{name}_passive_plan")
    r = cache.run(simulate_plan, plan, "nominal", ankle="passive", seed=None)
    return r, float(FrontalReference(plan).touchdown_times_s[0])


@pytest.mark.parametrize("name", ["weight_shift", "step_machine"])
@pytest.mark.acceptance
def test_a_foot_being_set_down_touches_down_at_the_floor(name, request) -> None:
    """Without noise the passive loop brings the foot to the floor at the planned touchdown
    (within the sole's compliance, above or below): the contact closes once, at most
    ``SET_DOWN_LATE_S`` after the planned instant, and the equilibrium is kept (a loop
    waiting for the foot to press in chased the plan's double stance and fell: 1.95 m / 110
    kg step_machine)."""
    r, planned = _set_down_run(name, request)
    assert r.equilibrium_kept
    assert r.switch_kinds == ("double->single", "single->double")
    assert r.switch_times_s[1] <= planned + SET_DOWN_LATE_S


@pytest.mark.parametrize("name", ["weight_shift", "step_machine"])
@pytest.mark.acceptance
def test_the_set_down_closes_within_one_control_period(name, request) -> None:
    r, planned = _set_down_run(name, request)
    assert r.switch_times_s[1] <= planned + STEP_S + 1e-9

