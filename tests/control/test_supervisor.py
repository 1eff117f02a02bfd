"""The safety supervisor's per-cycle rules, each fed the measurement that must trip it and the
one just inside its threshold; the self-test's refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from exotraj.control.supervisor import (
    SelfTestRefused,
    Supervisor,
    SupervisorSettings,
    self_test,
)
from exotraj.model import GRAVITY_M_S2

DT = 1e-3
SUPPORT = (-0.05, 0.25)
SETTINGS = SupervisorSettings()


def _supervisor() -> Supervisor:
    return Supervisor(SETTINGS, np.full(3, -1.0), np.full(3, 1.0), np.full(3, 100.0), SUPPORT,
                      DT)


def _quiet(s: Supervisor, n: int, **change) -> list[str | None]:  # type: ignore[no-untyped-def]
    """``n`` cycles of a quiet stance (COG and ZMP at 0.05 m, z 0.9 m), with ``change``."""
    rng = np.random.default_rng(0)
    out = []
    for _ in range(n):
        values = {"angle": [0.0, 0.0, 0.0], "command": [10.0, 10.0, 10.0],
                  "emg": list(rng.normal(0.0, 0.3, 3)), "com": (0.05, 0.0, 0.9),
                  "zmp_m": 0.05, "com_enc_x_m": 0.05, "on_feet": True}
        values |= {k: (v() if callable(v) else v) for k, v in change.items()}
        out.append(s.watch(**values))
    return out


def test_a_quiet_stance_never_trips() -> None:
    assert set(_quiet(_supervisor(), 2000)) == {None}


def test_a_flat_emg_channel_trips_after_flat_s() -> None:
    s = _supervisor()
    _quiet(s, 10)
    flat = _quiet(s, 60, emg=[0.0, 0.1, -0.2])
    first = next(i for i, r in enumerate(flat) if r is not None)
    assert first == int(round(SETTINGS.flat_s / DT))  # 50 equal readings after the first
    assert flat[first].startswith("emg_flat")


@pytest.mark.parametrize(("step_nm", "trips"), [(29.0, False), (31.0, True)])
def test_an_emg_jump_faster_than_the_rate_trips(step_nm: float, trips: bool) -> None:
    s = _supervisor()
    assert s.watch([0.0] * 3, [0.0] * 3, [0.0, 0.0, 0.1], (0.05, 0.0, 0.9), 0.05, 0.05,
                   True) is None
    reason = s.watch([0.0] * 3, [0.0] * 3, [step_nm, 0.0, 0.2], (0.05, 0.0, 0.9), 0.05, 0.05,
                     True)
    assert (reason is not None and reason.startswith("emg_rate")) is trips


def test_a_joint_beyond_its_range_trips() -> None:
    inside = _quiet(_supervisor(), 1, angle=[1.0 + 0.9 * SETTINGS.joint_tolerance_rad, 0, 0])
    beyond = _quiet(_supervisor(), 1, angle=[1.0 + 1.1 * SETTINGS.joint_tolerance_rad, 0, 0])
    assert inside == [None] and beyond[0].startswith("joint_limits")


def test_torque_saturation_trips_after_saturation_s() -> None:
    reasons = _quiet(_supervisor(), 60, command=[100.0, 0.0, 0.0])
    first = next(i for i, r in enumerate(reasons) if r is not None)
    assert first + 1 == int(round(SETTINGS.saturation_s / DT))
    assert reasons[first].startswith("torque_saturation")


def test_the_capture_point_at_the_edge_trips_once_settled_on_the_feet() -> None:
    z = 0.9
    omega = math.sqrt(GRAVITY_M_S2 / z)
    # the COG at 0.05 m moving backward: capture point 10 mm inside the heel edge
    speed = (-0.05 + 0.010 - 0.05) * omega
    s = _supervisor()
    reasons = _quiet(s, 600, com=(0.05, speed, z))
    first = next(i for i, r in enumerate(reasons) if r is not None)
    assert first == int(round(SETTINGS.feet_settle_s / DT))  # not before the filter settled
    assert reasons[first].startswith("zmp_margin: capture point")
    safe = (-0.05 + 1.1 * SETTINGS.capture_margin_m - 0.05) * omega
    assert set(_quiet(_supervisor(), 600, com=(0.05, safe, z))) == {None}


def test_a_force_sensor_that_disagrees_with_the_encoders_trips() -> None:
    gap = SETTINGS.consistency_m * 1.5
    reasons = _quiet(_supervisor(), 3000, zmp_m=0.05 + gap)
    first = next(i for i, r in enumerate(reasons) if r is not None)
    # watched from feet_settle_s on, the low-pass reaches consistency_m / gap = 2/3 of the
    # gap after tau ln 3 = 0.55 s
    expected = SETTINGS.feet_settle_s + SETTINGS.consistency_s * math.log(3.0)
    assert first * DT == pytest.approx(expected, abs=0.01)
    assert reasons[first].startswith("sensor_consistency")


def test_self_test_refuses_a_motor_that_cannot_carry_the_plan() -> None:
    need = np.array([[50.0, 80.0, 20.0], [-60.0, 10.0, 5.0]])
    self_test(need, np.array([60.0, 80.0, 20.0]), ("a", "k", "h"), 80.0, 80.0)
    with pytest.raises(SelfTestRefused, match="a: needs 60.0 N m, delivers 59.0"):
        self_test(need, np.array([59.0, 80.0, 20.0]), ("a", "k", "h"), 80.0, 80.0)


def test_self_test_refuses_a_patient_heavier_than_the_model() -> None:
    need, limit = np.zeros((1, 3)), np.ones(3)
    self_test(need, limit, ("a", "k", "h"), 80.0, 87.9)
    with pytest.raises(SelfTestRefused, match=r"\+30 %"):
        self_test(need, limit, ("a", "k", "h"), 80.0, 104.0)


def test_the_measured_zmp_outside_the_footplate_trips_once_settled() -> None:
    inside = _quiet(_supervisor(), 600, zmp_m=SUPPORT[0] + 0.001, com_enc_x_m=SUPPORT[0])
    assert set(inside) == {None}
    outside = _quiet(_supervisor(), 600, zmp_m=SUPPORT[0] - 0.001, com_enc_x_m=SUPPORT[0])
    first = next(i for i, r in enumerate(outside) if r is not None)
    assert first == int(round(SETTINGS.feet_settle_s / DT))
    assert outside[first].startswith("zmp_margin: measured ZMP")


@pytest.mark.parametrize(("zmp_m", "zmp_ref_m", "trips"), [
    (-0.035, -0.035, False),  # 15 mm from the heel edge, as planned
    (-0.035, -0.020, False),  # 15 mm beyond the plan's ZMP: within plan_excess_m
    (-0.035, -0.010, True),  # 25 mm beyond it, inside plan_zone_m of the edge
    (-0.025, +0.010, False),  # 35 mm beyond it, but 25 mm from the edge: outside the zone
    (+0.235, +0.200, True),  # the toe edge alike
])
def test_a_zmp_near_an_edge_far_beyond_the_plan_trips(zmp_m: float, zmp_ref_m: float,
                                                       trips: bool) -> None:
    s = _supervisor()
    settle = int(round(SETTINGS.feet_settle_s / DT))
    out = _quiet(s, settle + 50, zmp_m=zmp_m, com_enc_x_m=zmp_m, zmp_ref_m=zmp_ref_m,
                 com=(0.05 if zmp_m < 0.1 else 0.2, 0.0, 0.9))
    assert set(out[:settle]) == {None}  # on the feet for feet_settle_s first
    reasons = {r for r in out if r is not None}
    assert bool(reasons) is trips
    assert all(r.startswith("zmp_margin: measured ZMP") and "beyond the plan" in r
               for r in reasons)


@pytest.mark.parametrize(("factor", "trips"), [(1.0, False), (1.5, False), (3.0, True)])
def test_encoders_noisier_than_their_specification_trip(factor: float, trips: bool) -> None:
    # white encoder noise sigma: the second difference's rms is sqrt(6) sigma; the rule
    # fires beyond noise_factor (2) times the specified sigma
    rng = np.random.default_rng(1)
    sigma = factor * SETTINGS.encoder_noise_rad
    out = _quiet(_supervisor(), 3000, angle=lambda: list(rng.normal(0.0, sigma, 3)))
    reasons = [r for r in out if r is not None]
    assert bool(reasons) is trips
    if trips:
        assert reasons[0].startswith("sensor_noise")
        assert out.index(reasons[0]) < 0.3 / DT  # within three filter time constants
