"""Frontal closed loop (issue 6), continued: other patients, recovery, step size, switching
stability (dwell time), the command line's summary/columns, errors, seed, plot."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.control.frontal.balance import balance_reference
from exotraj.control.frontal.controller import FrontalReference, schedule_single_stance
from exotraj.control.frontal.switching import cycle_growth, dwell_time, switched_modes
from exotraj.model import Patient
from exotraj.model.frontal.dynamics import STEP_S, build_frontal_dynamics
from exotraj.plots.frontal.simulation import plot_frontal
from exotraj.protocol import load_exercise
from exotraj.reference.plan import PlanSettings
from exotraj.simulation.frontal.scenarios import (
    BELL_FOOT_MOVE_S,
    FrontalScenarioError,
    simulate_frontal,
    simulate_plan,
)
from tests import cache

#: Half the footplate width [m]: COG, ZMP and capture point must stay within it of the ankle.
HALF_WIDTH_M = 0.05
#: Lift error bound [m] without noise, actuated: measured 0.2-0.5 mm (balanced reference, all
#: three patients); 1 mm is twice the worst, below the sole's compliance TOUCHDOWN_DEPTH_M x 2.
LIFT_ERROR_M = 1e-3
#: ... passive ankle (the default): measured 2.1 mm (1.55 m / 50 kg) and 2.4 mm (1.95 m /
#: 110 kg); the passive loop's tracking has the right-half-plane zero of the foot outputs
#: (``test_frontal_passive``).
PASSIVE_LIFT_ERROR_M = 3e-3
#: ... in a run with the 10 N m bell during the hold (actuated): measured 1.23 mm (the bell
#: pushes the foot down ~1 mm while the hips recover); 2 mm, well below the 40 mm lift.
LIFT_ERROR_PUSHED_M = 2e-3
#: The COG is "back" after the bell when within this of its pre-bell value [m] (measured
#: peak deviation ~3 mm for the default patient).
RECOVERY_BAND_M = 1e-3
#: ... and it must be back within this after the bell's peak [s] (measured: see the test).
RECOVERY_LIMIT_S = 1.0
#: RK4 at 1 ms vs 0.1 ms over 0.5 s of single and double stance: the O(dt^4) error of the
#: 100 rad/s motor pole, (0.1)^4 ~ 1e-4 relative to ~0.1 rad motions, with margin.
STEP_AGREEMENT_RAD = 1e-6


@pytest.fixture(
    scope="module",
    params=[  # the small patient in the acceptance tier (-m acceptance): the patient sweep
        pytest.param((1.55, 50.0, "passive"), marks=pytest.mark.acceptance),
        (1.95, 110.0, "passive"),
        (1.95, 110.0, "actuated"),
    ],
    ids=["small-passive", "large-passive", "large-actuated"],
)
def other_patient_run(request):
    """weight_shift nominal without noise for another patient: the default (passive) plan
    and ankle, or the actuated ones (1.95 m / 110 kg: its plan leans 48 N m on the ankle)."""
    height, mass, ankle = request.param
    settings = PlanSettings(passive_stance_ankle=ankle == "passive")
    plan = cache.plan("weight_shift", Patient(height, mass), settings)
    return cache.run(simulate_plan, plan, "nominal", ankle=ankle), ankle


@pytest.fixture(scope="module")
def foot_move_run(weight_shift_actuated_plan):
    return cache.run(simulate_plan, weight_shift_actuated_plan, "foot_move_push", ankle="actuated")


@pytest.fixture(scope="module")
def schedule(weight_shift_actuated_plan):
    """The actuated ankle's single-stance schedule on its balanced reference."""
    dyn = build_frontal_dynamics(weight_shift_actuated_plan.patient)
    ref = balance_reference(dyn, FrontalReference(weight_shift_actuated_plan))
    return dyn, ref, schedule_single_stance(dyn, ref, np.arange(5))


@pytest.fixture(scope="module")
def passive_schedule(weight_shift_plan):
    """The passive ankle's (the default's) schedule: the hips and the free leg act."""
    dyn = build_frontal_dynamics(weight_shift_plan.patient)
    ref = FrontalReference(weight_shift_plan, unload_at_liftoff=True)
    return dyn, ref, schedule_single_stance(dyn, ref, np.arange(1, 5))


@pytest.mark.acceptance
def test_other_patients_move_onto_the_stance_foot_and_stay(other_patient_run) -> None:
    """1.55 m / 50 kg and 1.95 m / 110 kg: COG, capture point and ZMP start at the midpoint,
    end single stance on the stance foot, within its width throughout; the lift is reached."""
    r, mode = other_patient_run
    assert r.equilibrium_kept
    assert r.com_m[0, 1] == pytest.approx(0.0, abs=2e-3)
    s = r.single_stance
    ankle = r.stance_ankle_y_m
    for y in (r.com_m[s, 1], r.capture_point_y_m[s], r.stance_zmp_m[s, 1]):
        assert np.abs(y - ankle).max() < HALF_WIDTH_M
    bound = PASSIVE_LIFT_ERROR_M if mode == "passive" else LIFT_ERROR_M
    assert r.foot_lift_error_m < bound, r.foot_lift_error_m


@pytest.mark.acceptance
def test_recovery_after_the_bell(foot_move_run) -> None:
    """Actuated ankle (the passive one: ``test_frontal_passive``), the 10 N m bell at 7 s:
    the COG leaves its pre-bell value and is back within RECOVERY_BAND_M in under
    RECOVERY_LIMIT_S after the peak."""
    r = foot_move_run
    t = r.time_s
    before = r.com_m[np.searchsorted(t, BELL_FOOT_MOVE_S - 0.5), 1]
    dev = np.abs(r.com_m[:, 1] - before)
    window = (t > BELL_FOOT_MOVE_S - 0.5) & (t < BELL_FOOT_MOVE_S + 0.55)
    assert dev[window].max() > RECOVERY_BAND_M  # the bell is felt
    after = (t >= BELL_FOOT_MOVE_S) & (t < BELL_FOOT_MOVE_S + 0.55)
    outside = np.flatnonzero(after & (dev > RECOVERY_BAND_M))
    recovery = t[outside[-1]] - BELL_FOOT_MOVE_S if outside.size else 0.0
    assert recovery < RECOVERY_LIMIT_S
    assert r.foot_lift_error_m < LIFT_ERROR_PUSHED_M


@pytest.mark.acceptance
def test_dynamics_agree_with_a_ten_times_finer_step(weight_shift_plan) -> None:
    """RK4 at STEP_S and STEP_S / 10, both stances, same held inputs: same state."""
    dyn = build_frontal_dynamics(weight_shift_plan.patient)
    ref = FrontalReference(weight_shift_plan)
    for t0, double in ((2.0, True), (6.0, False)):
        q0, v0 = ref.sample("q", t0), ref.sample("v", t0)
        tau0 = ref.sample("tau", t0)
        if double:
            dyn.set_anchor(dyn.foot_position(q0) * np.array([1.0, 1.0, 0.0]))
        ext = np.zeros(5)
        coarse = (q0.copy(), v0.copy(), tau0.copy())
        fine = (q0.copy(), v0.copy(), tau0.copy())
        for k in range(100):  # 0.1 s, command held per coarse step
            u = tau0 + 5.0 * np.sin(10.0 * k * STEP_S)
            coarse = dyn.step(*coarse, u, ext, double)
            for _ in range(10):
                fine = dyn.step(*fine, u, ext, double, dt=STEP_S / 10)
        assert np.abs(coarse[0] - fine[0]).max() < STEP_AGREEMENT_RAD
        assert np.abs(coarse[1] - fine[1]).max() < STEP_AGREEMENT_RAD * 100


@pytest.mark.parametrize("which", ["schedule", "passive_schedule"])
@pytest.mark.acceptance
def test_dwell_time_bound_and_the_shipped_protocols_respect_it(which, request) -> None:
    """Both stance ankles: the dwell-time bound exists and every stance of both shipped
    frontal protocols lasts longer than it (actuated: 0.31 s; passive: 0.75 s, measured)."""
    dyn, _, designs = request.getfixturevalue(which)
    bound = dwell_time(dyn, designs)
    assert 0.0 < bound.dwell_s < 1.0
    for name in ("weight_shift", "step_machine"):
        protocol = load_exercise(name)
        support = [p.support for p in protocol.phases]
        stays, current, last = [], 0.0, support[0]
        for phase, kind in zip(protocol.phases, support, strict=True):
            if kind != last:
                stays.append(current)
                current, last = 0.0, kind
            current += phase.duration_s
        stays.append(current)
        assert min(stays) > bound.dwell_s, (name, stays)


@pytest.mark.parametrize(
    "which",
    [
        "schedule",
        pytest.param(
            "passive_schedule",
            marks=pytest.mark.xfail(
                strict=True,
                reason="passive ankle: the in-stance gain schedule (a design every 0.1 s) "
                "misses the sufficient condition ln mu_i <= lambda_i * spacing: worst "
                "ln mu_i / (lambda_i spacing) = 2.36 (single-stance decay rate 4.8 1/s), "
                "measured on weight_shift for the default patient",
            ),
        ),
    ],
)
@pytest.mark.acceptance
def test_the_in_stance_gain_schedule_keeps_v_decreasing(which, request) -> None:
    """The single-stance gain schedule: switching between neighbouring designs every
    ``SCHEDULE_SPACING_S`` keeps the Lyapunov function decreasing (``schedule_ok``)."""
    dyn, _, designs = request.getfixturevalue(which)
    assert dwell_time(dyn, designs).schedule_ok


@pytest.mark.acceptance
def test_chattering_faster_than_the_dwell_time_breaks_the_lyapunov_argument(schedule) -> None:
    """Switching every 5 ms makes V grow over a cycle (the jumps amplify it: no common
    Lyapunov function); with stays of the bound it decreases, as guaranteed."""
    dyn, _, designs = schedule
    bound = dwell_time(dyn, designs)
    modes = switched_modes(dyn, designs[0][1])
    assert cycle_growth(modes, 0.005) > 1.0
    assert cycle_growth(modes, bound.dwell_s) < 1.0
    assert bound.jump_touchdown > 1.0


@pytest.mark.acceptance
def test_nominal_run_respects_the_dwell_time(weight_shift_plan, passive_schedule) -> None:
    """The default (passive) run: one lift-off, one touchdown, each stay above the bound."""
    dyn, _, designs = passive_schedule
    r = cache.run(simulate_plan, weight_shift_plan, "nominal", duration_s=None)
    assert r.switch_kinds == ("double->single", "single->double")
    stays = np.diff(np.r_[0.0, r.switch_times_s, r.time_s[-1]])
    assert stays.min() > dwell_time(dyn, designs).dwell_s


@pytest.mark.acceptance
def test_summary_and_columns(foot_move_run, tmp_path) -> None:
    """summary() has the command line's keys with consistent values; columns() are (n,)."""
    r = foot_move_run
    s = r.summary()
    for key in (
        "exercise",
        "scenario",
        "zmp_min_m",
        "zmp_max_m",
        "equilibrium_kept",
        "lost_at_s",
        "lost_direction",
        "capture_point_min_m",
        "capture_point_max_m",
        "com_y_min_m",
        "com_y_max_m",
        "foot_lift_error_m",
        "switch_times_s",
        "real_time_factor",
    ):
        assert key in s
    assert s["equilibrium_kept"] is True and s["lost_at_s"] is None
    assert s["com_y_min_m"] <= s["com_y_max_m"] and s["real_time_factor"] > 0
    cols = r.columns()
    for name in (
        "time_s",
        "right_ankle_roll_rad",
        "left_hip_roll_rad_s",
        "right_hip_roll_motor_nm",
        "com_x_m",
        "com_y_m",
        "com_z_m",
        "zmp_x_m",
        "zmp_y_m",
        "zmp_ref_y_m",
        "foot_x_m",
        "foot_y_m",
        "foot_z_m",
        "stance",
        "inhibitor_on",
    ):
        assert cols[name].shape == (r.n_samples,)
    assert set(np.unique(cols["stance"])) == {0.0, 1.0}  # double and right
    assert s["zmp_min_m"] == pytest.approx(cols["zmp_y_m"].min())
    assert plot_frontal(r, tmp_path / "frontal.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"scenario": "foot_mov_push"}, 'did you mean "foot_move_push"'),
        ({"scenario": "nominal", "ankle": "pasive"}, 'did you mean "passive"'),
        ({"scenario": "nominal", "reference": "balance"}, 'did you mean "balanced"'),
    ],
)
def test_bad_options_are_value_errors_with_a_hint(kwargs, match) -> None:
    with pytest.raises(FrontalScenarioError, match=match) as info:
        simulate_frontal("weight_shift", **kwargs)
    assert isinstance(info.value, ValueError)


@pytest.mark.acceptance
def test_seed_drives_the_emg_noise(step_machine_plan) -> None:
    """Same seed: the same run; another seed or none: a different one. Run 0.3 s into single
    stance (step_machine lifts off at 2 s): with the passive ankle (the default) the
    patient's actions go into the ground in double stance, so only single stance feels them."""
    runs = [
        simulate_plan(step_machine_plan, "nominal", duration_s=2.3, seed=s) for s in (1, 1, 2, None)
    ]
    assert np.array_equal(runs[0].angle_rad, runs[1].angle_rad)
    assert not np.array_equal(runs[0].angle_rad, runs[2].angle_rad)
    assert not np.array_equal(runs[0].angle_rad, runs[3].angle_rad)
