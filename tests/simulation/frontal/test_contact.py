"""The free foot's floor contact on the step machine (issue 12 item 5, "honest contact"): the
floor pushes and never pulls, the foot does not go through it, a touchdown is a plastic impact,
and a touchdown off the plan is reported with its reason. The closed-loop runs (12 s of
step_machine, twice) are acceptance tests; the impulse law is checked in the default tier.
Asserted from physics: the impulse law of the impact, Newton's law of the whole body in double
stance (the feet's vertical forces against the weight and the COG's acceleration, by finite
differences of the logged COG), and the run's own force and penetration logs."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.model import Patient
from exotraj.model.frontal.dynamics import GRAVITY_M_S2, STEP_S, build_frontal_dynamics
from exotraj.simulation.frontal.result import TOUCHDOWN_TOLERANCE_S
from exotraj.simulation.frontal.scenarios import simulate_plan
from exotraj.simulation.frontal.simulator import PENETRATION_LIMIT_M
from tests import cache

#: The floor may "pull" at most this much [N] (issue 12).
PULL_LIMIT_N = 1.0
#: Impulse law residuals: a 5x5 solve of O(1) inertias, O(1) rad/s (relative round-off).
IMPULSE_TOLERANCE = 1e-9
#: Newton's law in double stance: the sum of the feet's vertical forces against
#: m (g + z_G''), z_G'' by central differences of the logged COG at 1 kHz: the truncation
#: error h^2/12 z'''' is below 1e-6 m/s^2 for these smooth motions; round-off of the second
#: difference of positions logged to 1e-16 m: 2e-16 / h^2 ~ 1e-9 m/s^2. 0.1 N is ~1e-4 of the
#: weight, so the check sees a missing or doubled 1 % of a foot's load.
NEWTON_TOLERANCE_N = 0.1


def _approaching_state(dyn, rng):  # type: ignore[no-untyped-def]
    """A random posture and a velocity whose free foot moves into the floor [rad, rad/s]."""
    q = rng.normal(0.0, 0.1, dyn.model.nq)
    v = rng.normal(0.0, 0.5, dyn.model.nv)
    jac = dyn.foot_jacobian(q)
    v = v - np.linalg.pinv(jac[2:3]) @ (jac[2:3] @ v + 0.05)  # foot z' = -5 cm/s
    return q, v


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_touchdown_is_a_plastic_impact(seed) -> None:
    """After ``touchdown`` the foot is at rest (J v+ = 0, restitution 0) and the momentum
    change is an impulse at the foot: M (v+ - v-) = J^T Lambda, with the floor pushing
    (Lambda_z > 0) and the kinetic energy lost, not gained."""
    dyn = build_frontal_dynamics(Patient())
    q, v = _approaching_state(dyn, np.random.default_rng(seed))
    v_plus = dyn.touchdown(q, v)
    jac = dyn.foot_jacobian(q)
    mass = dyn.mass_matrix(q)
    assert np.abs(jac @ v_plus).max() < IMPULSE_TOLERANCE
    jump = mass @ (v_plus - v)
    impulse, *_ = np.linalg.lstsq(jac.T, jump, rcond=None)
    assert np.abs(jac.T @ impulse - jump).max() < IMPULSE_TOLERANCE * np.abs(jump).max()
    assert impulse[2] > 0.0
    assert v_plus @ mass @ v_plus < v @ mass @ v
    assert np.allclose(dyn.anchor_m, dyn.foot_position(q) * [1.0, 1.0, 0.0], atol=1e-15)


@pytest.fixture(scope="module")
def step_machine_runs(step_machine_plan):  # type: ignore[no-untyped-def]
    """step_machine nominal as ``exotraj check`` runs it (EMG noise seed 0) and without noise."""
    return [cache.run(simulate_plan, step_machine_plan, "nominal", seed=0),
            cache.run(simulate_plan, step_machine_plan, "nominal", ankle="passive", seed=None)]


@pytest.mark.acceptance
def test_the_floor_never_pulls_and_is_not_gone_through(step_machine_runs) -> None:
    """Issue 12 item 5 on the step machine: while the foot is bound the floor's vertical force
    on it is never below -``PULL_LIMIT_N``; the foot never goes more than
    ``PENETRATION_LIMIT_M`` below the floor; the JSON summary says the same."""
    for r in step_machine_runs:
        bound = ~r.single_stance
        assert r.free_fz_n[bound].min() >= -PULL_LIMIT_N
        assert r.foot_m[:, 2].min() >= -PENETRATION_LIMIT_M
        summary = r.contact_summary()
        assert summary["free_foot_min_force_n"] >= -PULL_LIMIT_N
        assert summary["free_foot_max_penetration_m"] <= PENETRATION_LIMIT_M
        assert "single->double" in r.switch_kinds  # the foot did land


@pytest.mark.acceptance
def test_double_stance_feet_carry_the_weight(step_machine_runs, step_machine_plan) -> None:
    """Newton's law of the whole body in double stance: the two feet's vertical forces sum to
    m (g + z_G''), z_G'' from the logged COG by central differences (away from the contact
    switches, where the motor torques, and so the accelerations, have corners)."""
    dyn = build_frontal_dynamics(step_machine_plan.patient)
    mass = dyn.robot.total_mass_kg  # the welded stance foot's included, as in its reaction
    for r in step_machine_runs:
        z = r.com_m[:, 2]
        accel = np.full_like(z, np.nan)
        accel[1:-1] = (z[2:] - 2.0 * z[1:-1] + z[:-2]) / STEP_S**2
        double = ~r.single_stance
        near_switch = np.zeros(r.n_samples, dtype=bool)
        held = r.free_fz_n > 0.0  # double stance with the floor holding the foot (a bounce: 0)
        changes = np.flatnonzero(held[1:] != held[:-1]) * STEP_S
        for t in (*r.switch_times_s, *changes):
            k = int(round(t / STEP_S))
            near_switch[max(k - 3, 0):k + 4] = True
        rows = double & ~near_switch & np.isfinite(accel)
        total = r.stance_fz_n + r.free_fz_n
        newton = mass * (GRAVITY_M_S2 + accel)
        assert np.abs(total[rows] - newton[rows]).max() < NEWTON_TOLERANCE_N
        # At rest at t = 0 both feet carry the weight: the even split of the plan's stance.
        assert total[1] == pytest.approx(mass * GRAVITY_M_S2, rel=1e-3)


@pytest.mark.acceptance
def test_each_touchdown_is_on_time_or_reported_with_its_reason(step_machine_runs) -> None:
    """Issue 12 item 5: the simulated touchdown is within ``TOUCHDOWN_TOLERANCE_S`` (50 ms) of
    the plan's, or the JSON says why, and the reason is what the logs show: a late foot was
    still above the floor at the planned instant, an early one met the floor while its height
    reference was above it. The differences are printed (``pytest -s``)."""
    for r in step_machine_runs:
        summary = r.contact_summary()
        late = [d for d in summary["touchdown_vs_plan_s"] if abs(d) > TOUCHDOWN_TOLERANCE_S]
        print(r.scenario, "touchdown - plan [s]:", summary["touchdown_vs_plan_s"],
              summary["touchdown_notes"])
        assert len(summary["touchdown_notes"]) == len(late)
        for d, note in zip(late, summary["touchdown_notes"], strict=True):
            assert note.startswith(f"touchdown {d:+.3f} s")
        landed = [t for t, kind in zip(r.switch_times_s, r.switch_kinds, strict=True)
                  if kind == "single->double"]
        planned = np.asarray(r.planned_touchdowns_s)
        for t in landed:
            p = float(planned[np.argmin(np.abs(planned - t))])
            if t - p > TOUCHDOWN_TOLERANCE_S:
                assert r.foot_m[int(round(p / STEP_S)), 2] > 0.0  # not yet down at the plan's
            elif p - t > TOUCHDOWN_TOLERANCE_S:
                k = r.floor_met_index(t)
                assert r.foot_m[k, 2] <= 0.0 < r.foot_m[k - 1, 2]  # it met the floor there
                assert r.foot_ref_m[k, 2] > r.foot_m[k, 2]  # down before its reference
