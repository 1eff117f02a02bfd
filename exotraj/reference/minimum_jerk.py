"""Minimum-jerk interpolation through posture keyframes (the patent's pre-programmed joint
trajectories, [0118]). It knows nothing of balance.

``minimum_jerk``: between consecutive keyframes each value follows the quintic
s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, at rest (zero velocity and acceleration) at every
keyframe. ``minimum_jerk_through``: at rest only where told (``rest``); the keyframes between
two rest points are way-points of one movement, passed with the velocity it has there. The
curve that minimises the integral of the squared jerk through way-points at given times is a
quintic on each segment, continuous with its first four derivatives at every way-point
(Flash and Hogan 1985, the Euler-Lagrange condition of the 3rd order), at rest at both ends.
"""

from __future__ import annotations

import numpy as np

__all__ = ["minimum_jerk", "minimum_jerk_peak_speed_factor", "minimum_jerk_through"]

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


def _derivative_row(tau: float, order: int, span_s: float) -> np.ndarray:
    """d^order/dt^order of the monomials tau^0..tau^5 at ``tau``, time scaled by ``span_s``."""
    row = np.zeros(6)
    for k in range(order, 6):
        row[k] = np.prod(np.arange(k - order + 1, k + 1)) * tau ** (k - order)
    return row / span_s**order


def _movement_coefficients(times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(n_segments, 6) monomial coefficients in each segment's tau of the minimum-jerk curve
    through ``values`` at ``times`` (n_segments + 1), at rest at both ends."""
    m = len(times) - 1
    spans = np.diff(times)
    a = np.zeros((6 * m, 6 * m))
    b = np.zeros(6 * m)
    rows = 0

    def put(segment: int, tau: float, order: int, sign: float = 1.0) -> None:
        a[rows, 6 * segment:6 * segment + 6] += sign * _derivative_row(tau, order, spans[segment])

    for order in (1, 2):  # at rest at both ends
        put(0, 0.0, order)
        rows += 1
        put(m - 1, 1.0, order)
        rows += 1
    for s in range(m):  # through the keyframes
        put(s, 0.0, 0)
        b[rows] = values[s]
        rows += 1
        put(s, 1.0, 0)
        b[rows] = values[s + 1]
        rows += 1
    for s in range(m - 1):  # velocity .. snap continuous at the way-points
        for order in (1, 2, 3, 4):
            put(s, 1.0, order)
            put(s + 1, 0.0, order, -1.0)
            rows += 1
    return np.linalg.solve(a, b).reshape(m, 6)


def minimum_jerk_through(
    keyframe_times_s: np.ndarray, keyframes: np.ndarray, rest: np.ndarray, time_s: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration at ``time_s``, each (n_samples, n_joints): per
    joint, one minimum-jerk movement from each rest keyframe to the next through the
    keyframes between (module docstring).

    keyframe_times_s: (n_keys,) strictly increasing [s]; keyframes: (n_keys, n_joints);
    rest: (n_keys, n_joints) True where the joint is at rest at the keyframe (the first and
    the last keyframes always are). With every keyframe at rest this is ``minimum_jerk``.
    """
    times = np.asarray(keyframe_times_s, dtype=float)
    keys = np.asarray(keyframes, dtype=float)
    stops = np.array(rest, dtype=bool)
    if stops.shape != keys.shape:
        raise ValueError(f"rest: expected shape {keys.shape}, got {stops.shape}")
    q, v, a = minimum_jerk(times, keys, time_s)
    t = np.asarray(time_s, dtype=float)
    stops[[0, -1]] = True
    segment = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    for j in range(keys.shape[1]):
        anchors = np.flatnonzero(stops[:, j])
        for first, last in zip(anchors[:-1], anchors[1:], strict=True):
            if last - first < 2:
                continue  # one segment: the quintic of ``minimum_jerk``
            coef = _movement_coefficients(times[first:last + 1], keys[first:last + 1, j])
            inside = (segment >= first) & (segment < last)
            s = segment[inside]
            span = times[s + 1] - times[s]
            tau = np.clip((t[inside] - times[s]) / span, 0.0, 1.0)
            c = coef[s - first]
            powers = tau[:, None] ** np.arange(6)
            q[inside, j] = np.sum(c * powers, axis=1)
            v[inside, j] = np.sum(c[:, 1:] * np.arange(1, 6) * powers[:, :5], axis=1) / span
            a[inside, j] = np.sum(c[:, 2:] * np.array([2, 6, 12, 20]) * powers[:, :4],
                                  axis=1) / span**2
    return q, v, a
