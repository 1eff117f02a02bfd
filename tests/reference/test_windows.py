"""Long protocols planned in windows (``exotraj.reference.windows``): where they are cut, and
joins that cannot be seen in the output.

Continuity is checked against the triple integrator the plan samples: between two samples dt
apart, q' = v and v' = a with a bounded jerk j, so q[k+1] - q[k] - dt v[k] - dt^2/2 a[k] =
dt^3/6 j, v[k+1] - v[k] - dt a[k] = dt^2/2 j and a[k+1] - a[k] = dt j. A jump of the angle,
velocity or acceleration at a join would show there as a residual far above the jerk's
everywhere else; the joins' residuals must be no larger than the largest away from them.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from exotraj.errors import InfeasiblePlan
from exotraj.model import Patient
from exotraj.protocol import Compliance, Phase, Protocol, list_exercises, load_exercise
from exotraj.reference import plan as plan_module
from exotraj.reference import windows
from exotraj.reference.plan import Plan, plan_protocol
from exotraj.reference.windows import Window, in_protocol_terms, split_windows
from tests import cache

#: The angle's jump a join may leave [rad]: the NLP's equality tolerance (1e-9) and more.
JOIN_ANGLE_TOL_RAD = 1e-7


def _repeated(exercise: str, repeats: int) -> Protocol:
    """The shipped ``exercise`` with its phases repeated ``repeats`` times (it ends where it
    starts)."""
    protocol = load_exercise(exercise)
    later = tuple(dataclasses.replace(p, start_posture_rad=(), start_zmp_target_m=None,
                                      start_zmp_target_y_m=None) for p in protocol.phases)
    return dataclasses.replace(protocol, phases=protocol.phases + later * (repeats - 1))


def _windowed_plan(protocol: Protocol, window_s: float) -> Plan:
    """``plan_protocol`` with windows of ``window_s`` [s] (a test's short windows)."""
    saved = windows.PLAN_WINDOW_S
    windows.PLAN_WINDOW_S = window_s
    try:
        return plan_protocol(protocol, Patient())
    finally:
        windows.PLAN_WINDOW_S = saved


def _residuals(plan: Plan) -> np.ndarray:
    """(n_samples - 1, 3) the largest residual over the joints of the angle, velocity and
    acceleration steps (module docstring), each divided by its jerk factor."""
    dt = float(plan.time_s[1] - plan.time_s[0])
    q, v, a = plan.angle_rad, plan.velocity_rad_s, plan.acceleration_rad_s2
    r_q = (q[1:] - q[:-1] - dt * v[:-1] - dt**2 / 2 * a[:-1]) / (dt**3 / 6)
    r_v = (v[1:] - v[:-1] - dt * a[:-1]) / (dt**2 / 2)
    r_a = (a[1:] - a[:-1]) / dt
    return np.column_stack([np.abs(r).max(axis=1) for r in (r_q, r_v, r_a)])


def _check_joins(plan: Plan, starts_s: list[float]) -> None:
    joins = [int(round(t * plan.protocol.rate_hz)) for t in starts_s[1:]]
    assert joins, "no join to check"
    residual = _residuals(plan)
    at_join = np.zeros(len(residual), dtype=bool)
    for k in joins:  # the steps into and out of the join sample
        at_join[k - 1:k + 1] = True
    elsewhere = residual[~at_join].max(axis=0)
    assert np.all(residual[at_join].max(axis=0) <= elsewhere + 1e-6), (
        residual[at_join].max(axis=0), elsewhere)
    dt = float(plan.time_s[1] - plan.time_s[0])
    for k in joins:  # at rest there: the angle barely moves, nothing jumps
        assert np.abs(plan.angle_rad[k] - plan.angle_rad[k - 1]).max() < (
            JOIN_ANGLE_TOL_RAD + dt**3 / 6 * elsewhere[0])
        assert np.abs(plan.velocity_rad_s[k]).max() < 1e-6
        assert np.abs(plan.acceleration_rad_s2[k]).max() < 1e-6
    cog = plan.cog.com_m[:, 0]  # the COG reference too (the cart-table's jerk is bounded)
    step = np.abs(np.diff(cog, 2))
    assert step[[k - 1 for k in joins]].max() <= step.max()


@pytest.mark.parametrize("name", [name for name, _ in list_exercises()])
def test_a_shipped_exercise_is_one_window(name: str) -> None:
    protocol = load_exercise(name)
    (window,) = split_windows(protocol)
    assert window.protocol is protocol and window.last and window.start_s == 0.0


def test_a_repeated_cycle_is_cut_where_it_is_back_at_rest() -> None:
    protocol = _repeated("sit_stand_cycle", 7)  # 63 s
    parts = split_windows(protocol)
    assert [w.start_s for w in parts] == [0.0, 28.0, 58.0]  # at rest (a hold), <= 30 s apart
    assert sum(w.protocol.duration_s for w in parts) == pytest.approx(63.0)
    for w in parts:
        assert w.protocol.duration_s <= windows.PLAN_WINDOW_S
        k = int(np.searchsorted(protocol.keyframe_times_s, w.start_s))
        np.testing.assert_array_equal(w.protocol.keyframes_rad,
                                      protocol.keyframes_rad[k:k + len(w.protocol.phases) + 1])
        np.testing.assert_array_equal(w.protocol.zmp_targets_m,
                                      protocol.zmp_targets_m[k:k + len(w.protocol.phases) + 1])
    frontal = split_windows(_repeated("weight_shift", 5))  # back at the start in double stance
    assert [w.start_s for w in frontal] == [0.0, 25.0, 49.0]


def test_a_one_hour_hold_is_planned_in_pieces() -> None:
    joints = ("ankle_pitch", "knee_pitch", "hip_pitch")
    protocol = Protocol("hold", "An hour", "sagittal", "ankle", (Phase(1.0), Phase(3599.0)),
                        tuple(Compliance(j, 300.0, 30.0) for j in joints))
    parts = split_windows(protocol)
    assert len(parts) == 121 and all(w.protocol.duration_s <= 30.0 for w in parts)
    assert parts[-1].phase_index == (1,) and parts[-1].last


def test_a_long_stretch_never_at_rest_is_refused() -> None:
    joints = ("ankle_pitch", "knee_pitch", "hip_pitch")
    sway = tuple(Phase(10.0, posture_rad=(("ankle_pitch", 0.05 * (-1) ** i),))
                 for i in range(70))
    protocol = Protocol("sway", "Sway", "sagittal", "ankle", sway,
                        tuple(Compliance(j, 300.0, 30.0) for j in joints))
    with pytest.raises(InfeasiblePlan, match=r"from t = 0 s to 700 s the motion is never at rest"):
        split_windows(protocol)


def test_messages_are_in_the_whole_protocols_terms() -> None:
    protocol = _repeated("sit_stand_cycle", 1)
    window = Window(28.0, protocol, (22, 23, 24), False)
    assert in_protocol_terms("phases[1] 'x' (t = 1.250 s): too fast", window) == (
        "phases[23] 'x' (t = 29.250 s): too fast")


@pytest.mark.acceptance
def test_the_joins_of_a_sagittal_plan_cannot_be_seen() -> None:
    protocol = _repeated("sit_stand_cycle", 3)  # 27 s in windows of <= 10 s
    plan = cache.run(_windowed_plan, protocol, 10.0)
    starts = [w.start_s for w in split_windows(protocol, 10.0)]
    assert starts == [0.0, 10.0, 19.0]
    assert len(plan.time_s) == 27 * 200 + 1
    np.testing.assert_allclose(plan.time_s, np.arange(len(plan.time_s)) / 200.0, atol=1e-9)
    assert plan.feasible and plan.zmp_margin_m > 0.009
    _check_joins(plan, starts)


@pytest.mark.acceptance  # three frontal plans: a minute of Ipopt on a quiet machine
def test_the_joins_of_a_frontal_plan_cannot_be_seen() -> None:
    protocol = _repeated("weight_shift", 2)  # 24 s in two windows of 12 s
    plan = cache.run(_windowed_plan, protocol, 12.0)
    starts = [w.start_s for w in split_windows(protocol, 12.0)]
    assert starts == [0.0, 12.0]
    assert plan.feasible
    _check_joins(plan, starts)
    whole = cache.plan("weight_shift")  # each window is the shipped exercise, planned alone
    n = len(whole.time_s)
    np.testing.assert_allclose(plan.angle_rad[:n], whole.angle_rad, atol=1e-6)


def _unshared_plan(protocol: Protocol, window_s: float) -> Plan:
    """``_windowed_plan`` with every window planned (no reuse of a repeated one)."""
    saved = plan_module.RECENT_WINDOWS
    plan_module.RECENT_WINDOWS = 0
    try:
        return _windowed_plan(protocol, window_s)
    finally:
        plan_module.RECENT_WINDOWS = saved


def test_a_repeated_window_is_planned_once_with_the_same_result() -> None:
    protocol = load_exercise("quiet_standing")  # a 20 s hold in four pieces of 5 s
    starts = [w.start_s for w in split_windows(protocol, 5.0)]
    assert starts == [0.0, 5.0, 10.0, 15.0]
    shared = cache.run(_windowed_plan, protocol, 5.0)
    planned = cache.run(_unshared_plan, protocol, 5.0)
    assert shared.nodes.iterations < planned.nodes.iterations  # two solves instead of four
    for name in ("angle_rad", "velocity_rad_s", "acceleration_rad_s2", "torque_nm", "zmp_m"):
        np.testing.assert_array_equal(getattr(shared, name), getattr(planned, name))
    _check_joins(planned, starts)
