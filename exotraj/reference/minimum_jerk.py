"""Minimum-jerk interpolation through posture keyframes (the patent's pre-programmed joint
trajectories, [0118]): between consecutive keyframes each joint follows the quintic
s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, at rest (zero velocity and acceleration) at every
keyframe. It knows nothing of balance.
"""

from __future__ import annotations

import numpy as np

__all__ = ["minimum_jerk", "minimum_jerk_peak_speed_factor"]

#: Peak of ds/dtau for the quintic: the peak speed is 1.875 x (distance / duration).
_PEAK_SPEED = 1.875


def minimum_jerk_peak_speed_factor() -> float:
    """max |theta'| = factor x |delta theta| / duration on a minimum-jerk segment."""
    return _PEAK_SPEED


def minimum_jerk(
    keyframe_times_s: np.ndarray, keyframes: np.ndarray, time_s: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration at ``time_s``, each (n_samples, n_joints).

    keyframe_times_s: (n_keys,) strictly increasing [s]; keyframes: (n_keys, n_joints).
    Before the first and after the last keyframe the posture is held.
    """
    times = np.asarray(keyframe_times_s, dtype=float)
    keys = np.asarray(keyframes, dtype=float)
    t = np.asarray(time_s, dtype=float)
    if keys.ndim != 2 or keys.shape[0] != times.shape[0]:
        raise ValueError(
            f"keyframes: expected shape ({times.shape[0]}, n_joints), got {keys.shape}"
        )
    if np.any(np.diff(times) < 0):
        raise ValueError("keyframe_times_s must be non-decreasing")
    seg = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    t0, t1 = times[seg], times[seg + 1]
    span = np.where(t1 > t0, t1 - t0, 1.0)
    tau = np.clip((t - t0) / span, 0.0, 1.0)[:, None]
    delta = keys[seg + 1] - keys[seg]
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    ds = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / span[:, None]
    dds = (60 * tau - 180 * tau**2 + 120 * tau**3) / span[:, None] ** 2
    inside = ((t >= times[0]) & (t <= times[-1]))[:, None]
    return (
        keys[seg] + delta * s,
        np.where(inside, delta * ds, 0.0),
        np.where(inside, delta * dds, 0.0),
    )
