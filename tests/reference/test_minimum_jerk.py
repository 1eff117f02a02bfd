"""The keyframe path: minimum jerk between rest points, through the way-points between."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.reference.minimum_jerk import minimum_jerk, minimum_jerk_through

#: Round-off of a 6 x 6 to 18 x 18 solve on values of order 1 [rad].
ROUND_OFF = 1e-9
T = np.linspace(0.0, 4.0, 4001)


def _quintic(tau: np.ndarray) -> np.ndarray:
    return 10 * tau**3 - 15 * tau**4 + 6 * tau**5


def test_with_every_keyframe_at_rest_it_is_the_per_phase_minimum_jerk() -> None:
    times = np.array([0.0, 1.0, 2.5, 4.0])
    keys = np.array([[0.0, 1.0], [0.5, -1.0], [2.0, 0.0], [1.0, 0.5]])
    rest = np.ones(keys.shape, dtype=bool)
    for ours, theirs in zip(minimum_jerk_through(times, keys, rest, T),
                            minimum_jerk(times, keys, T), strict=True):
        np.testing.assert_allclose(ours, theirs, atol=ROUND_OFF)


@pytest.mark.parametrize("tau", [0.2, 0.45, 0.7])
def test_a_way_point_on_one_movement_keeps_that_movement(tau: float) -> None:
    """A way-point that lies on the single minimum-jerk movement from rest to rest leaves it
    unchanged: that quintic passes the way-point and is smooth there, so it satisfies every
    condition of the way-point curve (an independent closed form)."""
    times = np.array([0.0, 4.0 * tau, 4.0])
    keys = np.array([[0.0], [-1.7 * _quintic(np.array(tau))], [-1.7]])
    q, v, _ = minimum_jerk_through(times, keys, np.array([[1], [0], [1]], bool), T)
    np.testing.assert_allclose(q[:, 0], -1.7 * _quintic(T / 4.0), atol=ROUND_OFF)
    assert abs(v[int(round(tau * 4000)), 0]) > 0.1  # passed with velocity, not a stop


def test_a_way_point_is_passed_smoothly_and_the_ends_are_at_rest() -> None:
    """Through the sit-to-stand knee keyframes (-100, -60 at 30 % of the time, 0 deg):
    velocity and acceleration continuous (finite differences of the sampled curve), at rest
    at both ends, and between 10 % and 90 % of the travel above a quarter of the peak speed
    (one minimum-jerk movement stays above 0.5 of it)."""
    times = np.array([0.0, 1.2, 4.0])
    keys = np.radians([[-100.0], [-60.0], [0.0]])
    q, v, a = minimum_jerk_through(times, keys, np.array([[1], [0], [1]], bool), T)
    np.testing.assert_allclose(q[[0, 1200, -1], 0], keys[:, 0], atol=ROUND_OFF)
    np.testing.assert_allclose([v[0, 0], v[-1, 0], a[0, 0], a[-1, 0]], 0.0, atol=ROUND_OFF)
    dt = T[1] - T[0]
    np.testing.assert_allclose(np.gradient(q[:, 0], dt)[5:-5], v[5:-5, 0], atol=1e-5)
    np.testing.assert_allclose(np.gradient(v[:, 0], dt)[5:-5], a[5:-5, 0], atol=1e-4)
    travel = (q[:, 0] - keys[0, 0]) / (keys[-1, 0] - keys[0, 0])
    middle = (travel >= 0.1) & (travel <= 0.9)
    assert np.abs(v[middle, 0]).min() > 0.25 * np.abs(v[:, 0]).max()
    single = np.gradient(_quintic(T / 4.0), dt)
    inner = (_quintic(T / 4.0) >= 0.1) & (_quintic(T / 4.0) <= 0.9)
    assert single[inner].min() > 0.5 * single.max()


#: Piecewise-constant jerk on 400 intervals of 0.01 s converges to the continuous curve as
#: dt^2: 2.3e-5 of a unit travel here, 9.2e-5 at 200 intervals, 5.8e-6 at 800 (measured).
DISCRETE_TOLERANCE = 1e-4


def test_it_is_the_least_squared_jerk_of_a_triple_integrator() -> None:
    """An independent method: the jerk, constant on each of 400 intervals, of least sum of
    squares (the minimum-norm solution of the linear conditions: from rest, through the
    way-point, at rest at the end) of an exact triple integrator, as in the joint NLP."""
    n, via = 400, 120  # 0.01 s intervals; the way-point at t = 1.2 s
    t = np.linspace(0.0, 4.0, n + 1)
    dt, starts = t[1] - t[0], t[:-1]

    def responses(m: int) -> list[np.ndarray]:  # angle, velocity, acceleration at t[m]
        elapsed = np.where(starts < t[m] - 1e-12, t[m] - starts, 0.0)
        lag = np.maximum(elapsed - dt, 0.0)
        return [(elapsed**3 - lag**3) / 6, (elapsed**2 - lag**2) / 2, np.where(elapsed > 0, dt,
                                                                               0.0)]

    conditions = np.array([responses(via)[0], *responses(n)])
    jerk = np.linalg.lstsq(conditions, np.array([0.9, 1.0, 0.0, 0.0]), rcond=None)[0]
    discrete = np.array([responses(m)[0] @ jerk for m in range(n + 1)])
    ours = minimum_jerk_through(np.array([0.0, 1.2, 4.0]), np.array([[0.0], [0.9], [1.0]]),
                                np.array([[1], [0], [1]], bool), t)[0][:, 0]
    np.testing.assert_allclose(ours, discrete, atol=DISCRETE_TOLERANCE)
