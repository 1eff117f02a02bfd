"""The patient's EMG noise in the frontal runs: a resting muscle's tone as low-passed noise."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from exotraj.model.frontal.dynamics import STEP_S

__all__ = ["EMG_FOOT_NOISE_N", "EMG_NOISE_CUTOFF_HZ", "EMG_NOISE_NM", "emg_noise"]

#: The patient's EMG noise on the intended stance-ankle torque [N m] and free-foot force [N]
#: (std, low-passed at ``EMG_NOISE_CUTOFF_HZ``): a resting muscle's tone, ~1 % of the action.
EMG_NOISE_NM = 0.5
EMG_FOOT_NOISE_N = 1.0
EMG_NOISE_CUTOFF_HZ = 2.0
_NOISE_RATE_HZ = 100.0


def emg_noise(
    rng: np.random.Generator, duration_s: float, std: float, dims: int
) -> Callable[[float], np.ndarray]:
    """Low-passed Gaussian noise of standard deviation ``std`` as a function of time [s]
    (linear interpolation of ``_NOISE_RATE_HZ`` samples; at the loop's instants k ``STEP_S``
    read from a table of the same interpolation, computed once). Do not write into the
    result."""
    n = int(duration_s * _NOISE_RATE_HZ) + 2
    white = rng.normal(0.0, 1.0, (n, dims))
    alpha = 1.0 - math.exp(-2.0 * math.pi * EMG_NOISE_CUTOFF_HZ / _NOISE_RATE_HZ)
    out = np.zeros_like(white)
    for k in range(1, n):
        out[k] = out[k - 1] + alpha * (white[k] - out[k - 1])
    out *= std / max(float(out.std()), 1e-12)
    grid = np.arange(n) / _NOISE_RATE_HZ
    n_table = int(round(duration_s / STEP_S)) + 1
    instants = np.arange(n_table) * STEP_S
    table = np.stack([np.interp(instants, grid, out[:, i]) for i in range(dims)], axis=1)
    table.setflags(write=False)

    def sample(t: float) -> np.ndarray:
        k = int(round(t / STEP_S))
        if 0 <= k < n_table and k * STEP_S == t:
            return table[k]
        return np.array([np.interp(t, grid, out[:, i]) for i in range(dims)])

    return sample
