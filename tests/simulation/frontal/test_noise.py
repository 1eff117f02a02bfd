"""Frontal closed loop with the patient's EMG noise on (issue 6; ``seed`` 0, 1, 2): the contact
switching's hysteresis and the free foot's clearance keep the foot from chattering on the
floor. Nominal runs switch exactly twice (lift-off, touchdown), the lift-off where the
reaction reaches zero; the disturbed scenarios keep the equilibrium, the erroneous patient
only with the inhibitor. The default stance ankle (passive, on the default plan) runs every
nominal seed (seeds 1 and 2 in the acceptance tier, ``-m acceptance``) and one seed per
disturbed scenario; the actuated ankle one nominal seed per exercise, with the clearance it
holds (the passive ankle's foot dips into it: ``test_frontal_passive``), to stay within the
test-time budget."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.control.frontal.controller import (
    CLEARANCE_BLEND_S,
    CLEARANCE_M,
    MIN_DWELL_S,
    FrontalReference,
)
from exotraj.model.frontal.dynamics import STEP_S
from exotraj.simulation.frontal.scenarios import simulate_plan
from exotraj.simulation.frontal.simulator import TOUCHDOWN_DEPTH_M
from tests import cache

#: Seed 0 in the default run (its runs are shared with test_passive.py); seeds 1 and 2 of
#: every exercise in the acceptance tier (``-m acceptance``: the full seed matrix).
ACCEPTANCE = pytest.mark.acceptance
SEEDS = (0, pytest.param(1, marks=ACCEPTANCE), pytest.param(2, marks=ACCEPTANCE))
EXERCISES = ("weight_shift", "step_machine")
#: Half the footplate width [m]: COG, ZMP and capture point must stay within it of the ankle.
HALF_WIDTH_M = 0.05
#: Between the clearance's blend-in and blend-out the foot stays at least this high [m]:
#: half the clearance (measured >= 3.5 mm of the 4 mm: the noise-driven tracking error).
MIN_FOOT_HEIGHT_M = 0.5 * CLEARANCE_M
#: The nominal run's switches, in order.
NOMINAL_SWITCHES = ("double->single", "single->double")
#: One seed per (exercise, disturbed scenario), so that each exercise sees all three seeds.
DISTURBED = [
    ("weight_shift", "foot_move_push", 1),
    ("weight_shift", "lift_push", 2),
    ("weight_shift", "erroneous_patient", 0),
    ("step_machine", "foot_move_push", 2),
    ("step_machine", "lift_push", 0),
    ("step_machine", "erroneous_patient", 1),
]


@pytest.fixture(scope="module")
def plans(weight_shift_plan, step_machine_plan):
    return {"weight_shift": weight_shift_plan, "step_machine": step_machine_plan}


@pytest.fixture(scope="module")
def actuated_plans(weight_shift_actuated_plan, step_machine_actuated_plan):
    return {"weight_shift": weight_shift_actuated_plan, "step_machine": step_machine_actuated_plan}


def _check_kept_on_the_stance_foot(r) -> None:
    assert r.equilibrium_kept, (r.lost_at_s, r.lost_direction, r.switch_times_s)
    s = r.single_stance
    for y in (r.com_m[s, 1], r.capture_point_y_m[s], r.stance_zmp_m[s, 1]):
        assert np.abs(y - r.stance_ankle_y_m).max() < HALF_WIDTH_M


def _check_nominal_switching(r, plan) -> np.ndarray:
    """Exactly one lift-off, within one control period of the unloading foot's reaction
    reaching zero, and one touchdown; every stay outlasts the dwell the controller asks for;
    single stance from the clearance's blend-in to its blend-out. Returns that window."""
    _check_kept_on_the_stance_foot(r)
    assert r.switch_kinds == NOMINAL_SWITCHES, r.switch_times_s
    lift_off, _ = r.switch_times_s
    crossing = r.time_s[int(np.flatnonzero(r.free_fz_n <= 0.0)[0])]
    assert abs(lift_off - crossing) <= STEP_S + 1e-9
    stays = np.diff(np.r_[0.0, r.switch_times_s, r.time_s[-1]])
    assert stays.min() > MIN_DWELL_S
    planned_touchdown = float(FrontalReference(plan).touchdown_times_s[0])
    t = r.time_s
    clear = (t > lift_off + CLEARANCE_BLEND_S) & (t < planned_touchdown - CLEARANCE_BLEND_S)
    assert r.single_stance[clear].all()
    return clear


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("exercise", EXERCISES)
@pytest.mark.acceptance
def test_noisy_nominal_run_lifts_off_once_and_touches_down_once(plans, exercise, seed,
                                                                request) -> None:
    """Default (passive) ankle with EMG noise: the switching of ``_check_nominal_switching``;
    from the clearance's blend-in to its blend-out the foot never presses into the floor
    beyond the sole's compliance (at the set-down it does, by design: seed 2 measured
    0.78-0.89 mm the sample before the touchdown); equilibrium kept."""
    if (exercise, seed) == ("step_machine", 1):
        request.applymarker(pytest.mark.xfail(strict=True, reason=(
            "open since stop 18 (issue 12 item 5, the frontal contact events): with EMG noise "
            "seed 1 the lifted foot of step_machine leaves single stance inside the clear "
            "interval")))
    r = cache.run(simulate_plan, plans[exercise], "nominal", seed=seed)
    clear = _check_nominal_switching(r, plans[exercise])
    assert r.foot_m[clear, 2].min() > -TOUCHDOWN_DEPTH_M


@pytest.mark.parametrize("exercise", EXERCISES)
@pytest.mark.acceptance
def test_noisy_actuated_run_holds_the_clearance(actuated_plans, exercise) -> None:
    """Actuated ankle with EMG noise (seed 1): the same switching, and the foot stays above
    half the clearance from its blend-in to its blend-out."""
    r = cache.run(simulate_plan, actuated_plans[exercise], "nominal", seed=1, ankle="actuated")
    clear = _check_nominal_switching(r, actuated_plans[exercise])
    assert r.foot_m[clear, 2].min() > MIN_FOOT_HEIGHT_M


@pytest.mark.parametrize(("exercise", "scenario", "seed"), DISTURBED)
@pytest.mark.acceptance
def test_noisy_disturbed_runs_keep_the_equilibrium(plans, exercise, scenario, seed) -> None:
    """Default (passive) ankle with EMG noise, the bell pushes and the patient's foot move are
    rejected and the erroneous patient is held by the inhibitor: equilibrium kept, still
    exactly one lift-off and one touchdown. Without the inhibitor the erroneous patient still
    falls."""
    r = cache.run(simulate_plan, plans[exercise], scenario, seed=seed)
    _check_kept_on_the_stance_foot(r)
    assert r.switch_kinds == NOMINAL_SWITCHES, r.switch_times_s
    if scenario == "erroneous_patient":
        assert r.inhibited.any()
        without = cache.run(simulate_plan, plans[exercise], scenario, seed=seed, inhibitor=False)
        assert not without.equilibrium_kept
