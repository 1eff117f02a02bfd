"""The cart-table Kalman filter ([0104]): filterpy's filter and the 1 kHz steady-state one."""

from __future__ import annotations

import numpy as np

from exotraj.control import CartTableEstimator, EstimatorSettings, make_kalman_filter
from exotraj.control.sagittal.estimator import steady_state_gain
from exotraj.model import GRAVITY_M_S2

#: The Riccati gain and the gain filterpy converges to agree to round-off.
GAIN_TOL = 1e-8
#: After 0.5 s the COG estimate is within the kinematic COG noise std (1 mm) [m]; the ZMP
#: estimate within the force-sensor std (3 mm) + 20 %: the fast filter (poles ~25 rad/s, for
#: the postural loop's sake) passes most of the force-sensor noise on to p^ [m].
COM_TOL_M, ZMP_TOL_M = 1e-3, 3.6e-3


def _trajectory(z_c: float, n: int, dt: float):  # type: ignore[no-untyped-def]
    t = np.arange(n) * dt
    x = 0.05 * np.sin(2.0 * t) + 0.02 * t
    xdd = -0.2 * np.sin(2.0 * t)
    return t, x, x - z_c / GRAVITY_M_S2 * xdd


def test_steady_state_gain_is_filterpys_converged_gain() -> None:
    settings = EstimatorSettings()
    kf = make_kalman_filter(settings, 0.9)
    for _ in range(3000):
        kf.predict()
        kf.update(np.zeros(2))
    np.testing.assert_allclose(kf.K, steady_state_gain(settings, 0.9), atol=GAIN_TOL)


def test_filters_converge_on_a_known_cart_table_trajectory() -> None:
    settings = EstimatorSettings()
    z_c, dt, n = 0.9, settings.dt_s, 2000
    _, x, p = _trajectory(z_c, n, dt)
    rng = np.random.default_rng(3)
    com_meas = x + rng.normal(0, settings.com_noise_m, n)
    zmp_meas = p + rng.normal(0, settings.zmp_noise_m, n)
    kf = make_kalman_filter(settings, z_c, x0_m=0.03)
    fast = CartTableEstimator(settings)
    fast.reset(0.03)
    errors = []
    for k in range(n):
        kf.predict()
        kf.update(np.array([com_meas[k], zmp_meas[k]]))
        x_hat, _, _, p_hat = fast.update(com_meas[k], zmp_meas[k], z_c)
        errors.append((kf.x[0, 0] - x[k], x_hat - x[k], p_hat - p[k]))
    late = np.abs(np.array(errors[500:]))
    assert np.sqrt(np.mean(late[:, 0] ** 2)) < COM_TOL_M
    assert np.sqrt(np.mean(late[:, 1] ** 2)) < COM_TOL_M
    assert np.sqrt(np.mean(late[:, 2] ** 2)) < ZMP_TOL_M
