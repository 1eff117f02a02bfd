"""The postural loop: the weighted COG-Jacobian pseudo-inverse, the CLIK step, the gains."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.control import (
    STRATEGY_WEIGHTS,
    PostureGains,
    PostureLoop,
    postural_poles,
    small_gain_margin,
    weighted_pseudo_inverse,
)
from exotraj.errors import DesignError

#: A 1 mm COG step through J^+ is exact to second order: (1e-3 m)^2 x curvature ~ 1e-6 m.
LINEAR_STEP_TOL_M = 2e-6
#: The CLIK reaches x_des to this after 0.1 s at k_p = 100 /s (e^-10 of the start error) [m].
CLIK_TOL_M = 1e-4
POSTURE = np.radians([20.0, -60.0, 100.0])


def test_pseudo_inverse_step_moves_the_cog_as_commanded(robots: dict) -> None:
    robot = robots["sagittal"]
    row = robot.com_jacobian(POSTURE)[0]
    for strategy, weights in STRATEGY_WEIGHTS.items():
        step = weighted_pseudo_inverse(row, np.array(weights), 0.0) * 1e-3
        moved = robot.com(POSTURE + step)[0] - robot.com(POSTURE)[0]
        assert moved == pytest.approx(1e-3, abs=LINEAR_STEP_TOL_M), strategy
    ankle = weighted_pseudo_inverse(row, np.array(STRATEGY_WEIGHTS["ankle"]), 0.0)
    hip = weighted_pseudo_inverse(row, np.array(STRATEGY_WEIGHTS["hip"]), 0.0)
    assert abs(ankle[0]) > abs(ankle[1]) + abs(ankle[2])
    assert abs(hip[0]) < 0.1 * (abs(hip[1]) + abs(hip[2]))


def test_clik_drives_the_commanded_cog_to_x_des(robots: dict) -> None:
    """With x_des held (no error in the estimates), COG_x(theta_ref + delta) -> x_des."""
    robot = robots["sagittal"]
    loop = PostureLoop(robot, PostureGains(), "ankle", (-0.05, 0.25), 1e-3)
    start = robot.com(POSTURE)[0]
    target = start + 0.03
    loop.reset(target)
    zero = np.zeros(3)
    for _ in range(100):
        # x_r = x^ = x_des and p_r = p^: the velocity law asks for no motion of x_des
        loop.step(target, 0.0, target, target, target, POSTURE, zero, zero)
    assert loop.x_des == pytest.approx(target)
    assert robot.com(POSTURE + loop.delta)[0] == pytest.approx(target, abs=CLIK_TOL_M)


def test_gains_must_satisfy_the_lyapunov_condition() -> None:
    with pytest.raises(DesignError, match="must exceed"):
        PostureGains(k_x_1_s=1.0, k_z_1_s=1.5)
    with pytest.raises(DesignError, match="k_z_1_s"):
        PostureGains(k_z_1_s=-1.5)


@pytest.mark.parametrize("z_c_m", [0.6, 0.95])
def test_default_gains_are_stable_and_pass_the_small_gain_test(z_c_m: float) -> None:
    gains = PostureGains()
    assert np.all(postural_poles(gains, z_c_m).real < 0)
    assert small_gain_margin(gains, z_c_m, 12.0, 0.9, 25.0) < 1.0


#: The default primary PD's slowest, least damped error pole over the sit-stand postures
#: (seated squat, ``tests/control/test_primary.py``): 8.9 rad/s, zeta 0.63; a PD designed
#: standing only: 3.8 rad/s, zeta 0.13 there [rad/s, -].
CROUCHED_PRIMARY_POLE = (8.9, 0.63)
STANDING_DESIGN_CROUCHED_POLE = (3.8, 0.13)
#: The seated squat's COG height, 0.626 m (``Robot.com`` at 25, -100, 120 deg) [m].
CROUCHED_Z_C_M = 0.626


def test_small_gain_holds_with_the_crouched_primary_loop() -> None:
    """The postural loop's small-gain test with the primary loop's crouched poles: it holds
    for the default PD (averaged over standing and the seated squat) and fails for a PD
    designed standing only, whose crouched mode sits in the postural band."""
    gains = PostureGains()
    assert small_gain_margin(gains, CROUCHED_Z_C_M, *CROUCHED_PRIMARY_POLE, 25.0) < 1.0
    assert small_gain_margin(gains, CROUCHED_Z_C_M, *STANDING_DESIGN_CROUCHED_POLE, 25.0) > 1.0


#: The patient's ankle offset rate of the unit test below [rad/s]: about what the 35 N m
#: ankle push gives the soft ankle (11.4 deg in ~0.35 s).
OFFSET_RATE_RAD_S = 0.5
#: The commanded COG's lag behind x_des while the offset ramps, with the offset rate in the
#: feedforward [m]: the backward difference is exact on a ramp; what is left after 50 ms
#: (e^-5 of the first sample's k_p transient) is the Jacobian's curvature over a sample.
OFFSET_LAG_TOL_M = 1e-4
#: Without the feedforward the lag is J theta'_o / k_p to first order (4.41 mm with J at the
#: upright posture); measured 3.97 mm, J changing along the 0.15 rad ramp [-].
OFFSET_LAG_RTOL = 0.15


def _offset_ramp_errors(robot, offset_feedforward: bool) -> list[float]:  # type: ignore[no-untyped-def]
    """|COG_x(theta_c) - x_des| [m] per sample while the ankle offset ramps at
    ``OFFSET_RATE_RAD_S``, upright, hip strategy, x_des held."""
    dt = 1e-3
    loop = PostureLoop(robot, PostureGains(), "hip", (-0.05, 0.25), dt,
                       offset_feedforward=offset_feedforward)
    upright = np.zeros(3)
    target = robot.com(upright)[0]
    loop.reset(target)
    zero = np.zeros(3)
    errors = []
    for k in range(300):
        offset = np.array([OFFSET_RATE_RAD_S * k * dt, 0.0, 0.0])
        # the posture the primary loop is commanded at this sample: this offset, the last delta
        errors.append(abs(robot.com(upright + offset + loop.delta)[0] - target))
        loop.step(target, 0.0, target, target, target, upright, zero, offset)
    assert abs(loop.delta[1]) > 3 * abs(loop.delta[0])  # the knee corrects, not the ankle
    return errors


def test_clik_feedforward_cancels_the_patients_offset_rate(robots: dict) -> None:
    """The patient's compliant motion theta_o (an ankle ramp) is cancelled by the knee and hip
    at once: the commanded COG stays on x_des to 0.1 mm. Corrected by the k_p term alone (the
    loop before the offset-rate feedforward, the root cause of the standing ankle-push
    losses: ``exotraj.control.sagittal.posture``, 2.) it lags by J theta'_o / k_p: measured 3.97
    mm."""
    robot = robots["sagittal"]
    lag_bound = abs(robot.com_jacobian(np.zeros(3))[0, 0]) * OFFSET_RATE_RAD_S / \
        PostureGains().clik_gain_1_s
    with_feedforward = _offset_ramp_errors(robot, True)
    without = _offset_ramp_errors(robot, False)
    assert max(with_feedforward[50:]) < OFFSET_LAG_TOL_M < 0.1 * lag_bound  # after e^-5
    assert max(without[50:]) == pytest.approx(lag_bound, rel=OFFSET_LAG_RTOL)
