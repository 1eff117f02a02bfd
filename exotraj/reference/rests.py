"""Where a protocol's motion is at rest, and the keyframe path between those rest points.

A **hold** is a phase that changes nothing: its end posture, ZMP target and free-foot lift
are those of its start (a phase with only a ``duration_s``). The motion is at rest (every
joint, and the COG, with zero velocity and acceleration) at a **rest keyframe**: the start,
the end, the end of a phase with ``stop = true``, and both ends of every hold. Any other
keyframe is a **way-point** of the movement from one rest keyframe to the next, passed with
the velocity that movement has there (``minimum_jerk_through``), so that a therapist's
intermediate posture does not make the patient stop and go again.

Per joint, a way-point is also a rest point of that joint where it does not move in the phase
before or after it (its movement starts or ends there), or where it turns back (a keyframe
that is the joint's extreme is reached, not overshot).
"""

from __future__ import annotations

import numpy as np

from exotraj.protocol import Protocol
from exotraj.reference.layout import PlanLayout
from exotraj.reference.minimum_jerk import minimum_jerk_through

__all__ = ["channel_rest_keyframes", "foot_lift_path", "hold_phases", "keyframe_path",
           "known_postures", "on_passive_ankle", "rest_keyframes", "rest_samples"]


def hold_phases(protocol: Protocol) -> np.ndarray:
    """(n_phases,) True for the phases that hold: posture, ZMP target and foot lift unchanged."""
    keys = protocol.keyframes_rad
    posture = np.all(keys[1:] == keys[:-1], axis=1)
    target = protocol.zmp_targets_m[1:] == protocol.zmp_targets_m[:-1]
    lift = protocol.foot_lifts_m[1:] == protocol.foot_lifts_m[:-1]
    return posture & target & lift


def rest_keyframes(protocol: Protocol) -> np.ndarray:
    """(n_phases + 1,) True at the keyframes where the whole motion is at rest (module
    docstring): the start, the end, after a ``stop = true`` phase, around every hold."""
    holds = hold_phases(protocol)
    rest = np.zeros(len(holds) + 1, dtype=bool)
    rest[[0, -1]] = True
    rest[1:] |= holds | np.array([phase.stop for phase in protocol.phases])
    rest[:-1] |= holds
    return rest


def channel_rest_keyframes(protocol: Protocol, values: np.ndarray) -> np.ndarray:
    """(n_phases + 1, n_channels) True where a channel of keyframe ``values`` (n_phases + 1,
    n_channels) is at rest: the rest keyframes, and where its own movement starts, ends or
    turns back."""
    rest = np.repeat(rest_keyframes(protocol)[:, None], values.shape[1], axis=1)
    step = np.sign(np.diff(values, axis=0))  # (n_phases, n_channels): -1, 0 or +1 per phase
    before, after = step[:-1], step[1:]  # around the inner keyframes
    rest[1:-1] |= (before == 0) | (after == 0) | (before * after < 0)
    return rest


def keyframe_path(protocol: Protocol, time_s: np.ndarray, values: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The keyframe path at ``time_s`` [s] of ``values`` (n_phases + 1, n_channels), by
    default the joints' angles [rad]: value, velocity and acceleration, each (n_samples,
    n_channels), one minimum-jerk movement per channel between its rest keyframes
    (``channel_rest_keyframes``) through the way-points between."""
    keys = protocol.keyframes_rad if values is None else np.asarray(values, dtype=float)
    return minimum_jerk_through(protocol.keyframe_times_s, keys,
                                channel_rest_keyframes(protocol, keys), time_s)


def rest_samples(samples: tuple[int, ...], at_rest: list[bool], n_samples: int
                 ) -> tuple[int, ...]:
    """The waypoint ``samples`` where the COG is at rest, at least 3 samples from each other
    and from the ends (closer, the rest rows of the COG QP would repeat each other)."""
    kept: list[int] = []
    for k, still in zip(samples, at_rest, strict=True):
        if still and 3 <= k <= n_samples - 4 and (not kept or k - kept[-1] >= 3):
            kept.append(k)
    return tuple(kept)


def known_postures(protocol: Protocol) -> np.ndarray:
    """(n_keyframes,) True where the protocol gives the whole posture: the start, a phase that
    states a posture (the joints it leaves out keep theirs), a hold of a known posture; not
    after a phase that moves the ZMP target alone (the plan finds that posture)."""
    known = np.ones(len(protocol.phases) + 1, dtype=bool)
    holds = hold_phases(protocol)
    for i, phase in enumerate(protocol.phases):
        known[i + 1] = bool(phase.posture_rad) or (holds[i] and known[i])
    return known


def on_passive_ankle(protocol: Protocol, layout: PlanLayout, passive: bool) -> np.ndarray:
    """(n_keyframes,) True at the rest keyframes next to a single stance on a passive stance
    ankle, where at rest the COG is over that ankle."""
    single = ~np.asarray(layout.double, dtype=bool)
    near = np.r_[False, single] | np.r_[single, False]
    return near & rest_keyframes(protocol) & passive & (layout.free_foot is not None)


def foot_lift_path(protocol: Protocol, time_s: np.ndarray) -> np.ndarray:
    """The free foot's height above its footplate at ``time_s`` [s] [m], (n_samples,): from
    rest to rest in each phase. Off the ground and back it follows the square of the
    minimum-jerk profile s (up: h1 s^2; down: h0 (1 - s)^2), as a leg that leaves its plate
    straight raises the foot with the square of its flexion: a foot height with a nonzero
    third derivative where the leg starts from rest would ask the joints for an infinite
    acceleration (the height is flat to first order in the flexion of a straight leg)."""
    times, lifts = protocol.keyframe_times_s, protocol.foot_lifts_m
    t = np.asarray(time_s, dtype=float)
    phase = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    h0, h1 = lifts[phase], lifts[phase + 1]
    tau = np.clip((t - times[phase]) / (times[phase + 1] - times[phase]), 0.0, 1.0)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5  # the minimum-jerk profile
    shape = np.where((h0 == 0) & (h1 > 0), s**2, np.where((h1 == 0) & (h0 > 0),
                                                          1 - (1 - s) ** 2, s))
    return h0 + (h1 - h0) * shape
