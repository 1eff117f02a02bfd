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

import functools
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


@functools.lru_cache(maxsize=8)
def _scheduled_filter(settings: EstimatorSettings) -> tuple[tuple[float, ...], ...]:
    """Per grid point of z_c, the 15 coefficients of x+ = (I - K H) F x + K z, row by row
    ((3, 3) then (3, 2)), as floats: solved once per settings (36 Riccati equations, ~0.6 s)."""
    f = settings.transition()
    rows = []
    for z_c in settings.z_c_grid_m:
        gain = steady_state_gain(settings, float(z_c))
        a = (np.eye(3) - gain @ measurement_matrix(float(z_c))) @ f
        rows.append(tuple(float(c) for c in np.hstack([a, gain]).ravel()))
    return tuple(rows)


class CartTableEstimator:
    """The steady-state filter, gain-scheduled on z_c (module docstring).

    ``update(com_x_m, zmp_x_m, com_z_m)`` predicts, corrects and returns (x^, x'^, x''^, p^)
    as floats; ``state`` is [x, x', x'']. The 3-state update runs on Python floats (a few
    hundred nanoseconds, where two NumPy products of this size cost microseconds).
    """

    def __init__(self, settings: EstimatorSettings | None = None) -> None:
        self.settings = settings or EstimatorSettings()
        grid = self.settings.z_c_grid_m
        self._grid0, self._step = float(grid[0]), float(grid[1] - grid[0])
        self._coefficients = _scheduled_filter(self.settings)
        self._n = len(grid)
        self._x = (0.0, 0.0, 0.0)

    @property
    def state(self) -> np.ndarray:
        return np.array(self._x)

    def reset(self, x0_m: float) -> None:
        self._x = (float(x0_m), 0.0, 0.0)

    def gain(self, z_c_m: float) -> np.ndarray:
        return np.array(self._coefficients[self._index(z_c_m)]).reshape(3, 5)[:, 3:]

    def _index(self, z_c_m: float) -> int:
        i = int((z_c_m - self._grid0) / self._step + 0.5)
        return 0 if i < 0 else (i if i < self._n else self._n - 1)

    def update(self, com_x_m: float, zmp_x_m: float,
               com_z_m: float) -> tuple[float, float, float, float]:
        i = int((com_z_m - self._grid0) / self._step + 0.5)  # ``_index``, inlined
        last = self._n - 1
        a00, a01, a02, k00, k01, a10, a11, a12, k10, k11, a20, a21, a22, k20, k21 = \
            self._coefficients[0 if i < 0 else (i if i < last else last)]
        x0, x1, x2 = self._x
        x = a00 * x0 + a01 * x1 + a02 * x2 + k00 * com_x_m + k01 * zmp_x_m
        xd = a10 * x0 + a11 * x1 + a12 * x2 + k10 * com_x_m + k11 * zmp_x_m
        xdd = a20 * x0 + a21 * x1 + a22 * x2 + k20 * com_x_m + k21 * zmp_x_m
        self._x = (x, xd, xdd)
        return x, xd, xdd, x - com_z_m / GRAVITY_M_S2 * xdd
