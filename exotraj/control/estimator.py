"""The state estimator of [0104]: COG position, velocity, acceleration and the ZMP.

A Kalman filter on the cart-table model of [0101] (state s = [x, x', x''] [m, m/s, m/s^2],
white jerk of spectral density ``jerk_psd``), measuring

    z = [x_COG (kinematics of the measured joint angles), p_ZMP (force sensors)],
    H(z_c) = [[1, 0, 0], [1, 0, -z_c / g]],

so the estimated ZMP is p^ = H_2 s^. The filter is ``filterpy.kalman.KalmanFilter``
(``make_kalman_filter``). In the 1 kHz loop the same filter runs in its steady state: its gain
converges within ~0.1 s and does not depend on the data, so ``CartTableEstimator`` uses the
gain of the discrete Riccati equation, scheduled on the measured COG height z_c (which goes
from ~0.95 m standing to ~0.6 m seated): a grid of gains, the nearest one each step (a
constant cost of a few microseconds instead of filterpy's ~40 us predict + update). The tests
check that it equals the converged filterpy filter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from filterpy.common import Q_continuous_white_noise
from filterpy.kalman import KalmanFilter

from exotraj.errors import DesignError
from exotraj.model import GRAVITY_M_S2

__all__ = ["CartTableEstimator", "EstimatorSettings", "make_kalman_filter"]


@dataclass(frozen=True, slots=True)
class EstimatorSettings:
    """Noise model of the filter.

    jerk_psd: spectral density of the COG jerk [m^2/s^5], the tuning knob: 5000 puts the
    estimator's slow poles near 25 rad/s, five times the postural loop's; com_noise_m: std
    of the kinematic COG (encoder noise and model error) [m];
    zmp_noise_m: std of the force-sensor ZMP [m]; z_c_grid_m: the COG heights the gain is
    scheduled on [m]; dt_s: sample time [s].
    """

    jerk_psd: float = 5000.0
    com_noise_m: float = 1e-3
    zmp_noise_m: float = 3e-3
    z_c_grid_m: tuple[float, ...] = tuple(np.round(np.arange(0.40, 1.30, 0.025), 3))
    dt_s: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("jerk_psd", "com_noise_m", "zmp_noise_m", "dt_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise DesignError(f"EstimatorSettings.{name} = {value!r}: expected > 0")

    def transition(self) -> np.ndarray:
        dt = self.dt_s
        return np.array([[1.0, dt, dt**2 / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])

    def process_noise(self) -> np.ndarray:
        return Q_continuous_white_noise(dim=3, dt=self.dt_s, spectral_density=self.jerk_psd)

    def measurement_noise(self) -> np.ndarray:
        return np.diag([self.com_noise_m**2, self.zmp_noise_m**2])


def measurement_matrix(z_c_m: float) -> np.ndarray:
    """H(z_c): [x_COG, p_ZMP] from [x, x', x''] ([0101])."""
    return np.array([[1.0, 0.0, 0.0], [1.0, 0.0, -z_c_m / GRAVITY_M_S2]])


def make_kalman_filter(settings: EstimatorSettings, z_c_m: float,
                       x0_m: float = 0.0) -> KalmanFilter:
    """A filterpy Kalman filter of the cart-table at COG height ``z_c_m`` [m], started at rest
    at ``x0_m`` [m]."""
    kf = KalmanFilter(dim_x=3, dim_z=2)
    kf.F = settings.transition()
    kf.H = measurement_matrix(z_c_m)
    kf.Q = settings.process_noise()
    kf.R = settings.measurement_noise()
    kf.x = np.array([[x0_m], [0.0], [0.0]])
    kf.P = np.diag([1e-4, 1e-2, 1.0])
    return kf


def steady_state_gain(settings: EstimatorSettings, z_c_m: float) -> np.ndarray:
    """The converged Kalman gain (3, 2) (update after predict), from the Riccati equation."""
    f, h = settings.transition(), measurement_matrix(z_c_m)
    p = scipy.linalg.solve_discrete_are(f.T, h.T, settings.process_noise(),
                                        settings.measurement_noise())
    return p @ h.T @ np.linalg.inv(h @ p @ h.T + settings.measurement_noise())


class CartTableEstimator:
    """The steady-state filter, gain-scheduled on z_c (module docstring).

    ``update(com_x_m, zmp_x_m, com_z_m)`` predicts, corrects and returns (x^, x'^, x''^, p^)
    as floats; ``state`` is [x, x', x''].
    """

    def __init__(self, settings: EstimatorSettings | None = None) -> None:
        self.settings = settings or EstimatorSettings()
        grid = np.array(self.settings.z_c_grid_m, dtype=float)
        self._grid0, self._step = float(grid[0]), float(grid[1] - grid[0])
        self._gains = [steady_state_gain(self.settings, z) for z in grid]
        # x+ = (I - K H) F x + K z: one (3, 3) and one (3, 2) matrix per grid point.
        f = self.settings.transition()
        self._a = [(np.eye(3) - k @ measurement_matrix(z)) @ f
                   for k, z in zip(self._gains, grid, strict=True)]
        self._n = len(grid)
        self.state = np.zeros(3)
        self._z = np.zeros(2)

    def reset(self, x0_m: float) -> None:
        self.state = np.array([x0_m, 0.0, 0.0])

    def gain(self, z_c_m: float) -> np.ndarray:
        return self._gains[self._index(z_c_m)]

    def _index(self, z_c_m: float) -> int:
        i = int(round((z_c_m - self._grid0) / self._step))
        return min(max(i, 0), self._n - 1)

    def update(self, com_x_m: float, zmp_x_m: float,
               com_z_m: float) -> tuple[float, float, float, float]:
        i = self._index(com_z_m)
        z = self._z
        z[0] = com_x_m
        z[1] = zmp_x_m
        s = self._a[i].dot(self.state) + self._gains[i].dot(z)
        self.state = s
        x, xd, xdd = float(s[0]), float(s[1]), float(s[2])
        return x, xd, xdd, x - com_z_m / GRAVITY_M_S2 * xdd
