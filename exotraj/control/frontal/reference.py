"""The frontal plan as the run-time loops see it: sampled at any time, its stance changes, and
the vertical force to command on the free foot in double stance ([0067]-[0069]).

**Unloading**: until a planned lift-off, the free foot keeps at least ``PRELOAD_N`` (the
contact does not open before it is meant to); over ``UNLOAD_RAMP_S`` before the planned lift-off
the commanded force is blended (smoothstep) to -``UNLOAD_PULL_N``, so the contact opens where
the measured reaction reaches zero. With ``unload_at_liftoff`` (the passive stance ankle) the
blend reaches exactly zero AT the planned lift-off, and the pull comes after it (the
controller's single-stance side): the plan's passive-ankle single stance starts from the
state at the planned lift-off, and a contact opening 0.2 s early would leave the ankle-less
loop that far behind its reference (measured: a touchdown 0.08 s later).
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from exotraj.errors import DesignError
from exotraj.model.frontal.dynamics import STEP_S
from exotraj.reference.plan import Plan

__all__ = ["PRELOAD_N", "UNLOAD_PULL_N", "UNLOAD_RAMP_S", "FrontalReference", "floor_lift_m",
           "nearest_index", "smoothstep"]

#: The vertical force commanded on the unloading foot ends this far below zero [N] (about 1 %
#: of body weight: the foot lifts off cleanly, without a torque jump).
UNLOAD_PULL_N = 8.0
#: Until the unloading ramp, the free foot keeps at least this vertical force [N] (about 2 %
#: of body weight), so that the contact does not open before it is meant to.
PRELOAD_N = 20.0
#: The pull ramps in over the last part of double stance before a planned single stance [s].
UNLOAD_RAMP_S = 0.6


def smoothstep(x: float) -> float:
    """3 s^2 - 2 s^3 of s = x clipped to 0..1."""
    s = min(max(x, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


def floor_lift_m(height_m: float, clearance_m: float) -> float:
    """What to add to a foot height reference ``height_m`` [m] to give it a smooth floor at
    ``clearance_m`` [m]: h = c for z <= 0, c + z^2 / (4 c) up to 2 c, then z (continuous in
    value and slope, never below c, unchanged above 2 c). Returns h(z) - z [m]."""
    c = clearance_m
    if c <= 0.0 or height_m >= 2.0 * c:
        return 0.0
    if height_m <= 0.0:
        return c - height_m
    return c + height_m * height_m / (4.0 * c) - height_m


class FrontalReference:
    """The plan sampled at any time by linear interpolation (held past its ends); at the
    loop's instants k ``STEP_S`` from a table of those samples, computed once per name with
    the same arithmetic (read-only rows: the loop samples each name several times per step).

    ``overrides``: arrays (n_samples, ...) that replace the plan's, by name ("q", "v", "a",
    "tau", ...): a re-solved reference on the plan's grid (``frontal_balance``);
    ``unload_at_liftoff``: the unloading force reaches zero at the planned lift-off (module
    docstring)."""

    def __init__(
        self,
        plan: Plan,
        overrides: dict[str, np.ndarray] | None = None,
        unload_at_liftoff: bool = False,
    ) -> None:
        self.plan = plan
        self.unload_at_liftoff = unload_at_liftoff
        self.rate_hz = float(plan.protocol.rate_hz)
        self.n = len(plan.time_s)
        self._arrays = {
            "q": np.asarray(plan.angle_rad),
            "v": np.asarray(plan.velocity_rad_s),
            "a": np.asarray(plan.acceleration_rad_s2),
            "tau": np.asarray(plan.torque_nm),
            "force": np.asarray(plan.contact_force_n),
            "foot": np.asarray(plan.foot_m),
            "com": np.asarray(plan.com_m),
            "zmp": np.asarray(plan.zmp_m),
        }
        for name, arr in (overrides or {}).items():
            if name not in self._arrays or np.shape(arr) != self._arrays[name].shape:
                raise DesignError(f"FrontalReference override {name!r}: unknown or misshapen")
            self._arrays[name] = np.asarray(arr, dtype=float)
        self.double = np.asarray(plan.double_stance, dtype=bool)
        changes = np.flatnonzero(self.double[1:] != self.double[:-1]) + 1
        self.change_times_s = plan.time_s[changes]
        self.liftoff_times_s = plan.time_s[changes[~self.double[changes]]]
        self.touchdown_times_s = plan.time_s[changes[self.double[changes]]]
        # Python lists for the per-step look-ups (sorted times: bisect)
        self._double_list = [bool(d) for d in self.double]
        self._liftoffs = [float(x) for x in self.liftoff_times_s]
        self._touchdowns = [float(x) for x in self.touchdown_times_s]
        self._grid: dict[str, np.ndarray] = {}
        self._last_t, self._last_k = math.nan, 0  # the last loop instant sampled, its row
        self._grid_n = int(round(self.duration_s / STEP_S)) + 1

    @property
    def duration_s(self) -> float:
        return float(self.plan.time_s[-1])

    def samples(self, name: str) -> np.ndarray:
        """The whole array ``name`` on the plan's grid, (n_samples, ...)."""
        return self._arrays[name]

    def sample(self, name: str, t: float) -> np.ndarray:
        """``name`` at ``t`` [s] (class docstring); do not write into the result."""
        if t == self._last_t:  # the loop samples several names at one instant
            k = self._last_k
        else:
            k = int(round(t / STEP_S))
            if not (0 <= k < self._grid_n and k * STEP_S == t):
                return self._interpolate(name, t)
            self._last_t, self._last_k = t, k
        table = self._grid.get(name)
        if table is None:
            table = self._grid[name] = self._tabulate(name)
        return table[k]

    def _interpolate(self, name: str, t: float) -> np.ndarray:
        x = min(max(t * self.rate_hz, 0.0), self.n - 1.0)
        k = min(int(x), self.n - 2)
        w = x - k
        arr = self._arrays[name]
        return (1.0 - w) * arr[k] + w * arr[k + 1]

    def _tabulate(self, name: str) -> np.ndarray:
        """``_interpolate`` at every k ``STEP_S`` of the plan, elementwise the same floats."""
        t = np.arange(self._grid_n) * STEP_S
        x = np.minimum(np.maximum(t * self.rate_hz, 0.0), self.n - 1.0)
        k = np.minimum(x.astype(int), self.n - 2)
        w = x - k
        arr = self._arrays[name]
        w = w.reshape((-1,) + (1,) * (arr.ndim - 1))
        table = (1.0 - w) * arr[k] + w * arr[k + 1]
        table.setflags(write=False)
        return table

    def is_double(self, t: float) -> bool:
        k = min(max(int(round(t * self.rate_hz)), 0), self.n - 1)
        return self._double_list[k]

    def _next_liftoff_s(self, t: float) -> float | None:
        """The first planned lift-off at or after ``t`` (1e-9 s tolerance) [s], None if none."""
        i = bisect.bisect_left(self._liftoffs, t - 1e-9)
        return self._liftoffs[i] if i < len(self._liftoffs) else None

    def unload_force_n(self, t: float) -> float:
        """The vertical force commanded on the free foot in double stance [N]: the plan's, at
        least ``PRELOAD_N``, blended (smoothstep over ``UNLOAD_RAMP_S``) to -``UNLOAD_PULL_N``
        at the planned lift-off; it crosses zero where the contact then opens."""
        planned = max(float(self.sample("force", t)[2]), PRELOAD_N)
        ahead = self._next_liftoff_s(t)
        if ahead is None:
            return planned
        s = 1.0 - (ahead - t) / UNLOAD_RAMP_S
        if s <= 0.0:
            return planned
        s = smoothstep(s)
        return (1.0 - s) * planned - (0.0 if self.unload_at_liftoff else s * UNLOAD_PULL_N)

    def in_unload_ramp(self, t: float) -> bool:
        """Whether ``t`` lies within ``UNLOAD_RAMP_S`` before a planned lift-off (the double
        stance force is being ramped through zero)."""
        ahead = self._next_liftoff_s(t)
        return ahead is not None and ahead - t < UNLOAD_RAMP_S

    def set_down_due(self, t: float) -> bool:
        """Whether the plan is in double stance outside an unloading ramp: a foot still in the
        air must be set down."""
        return self.is_double(t) and not self.in_unload_ramp(t)

    def until_touchdown_s(self, t: float) -> float:
        """Time to the next planned touchdown after ``t`` [s] (inf if none)."""
        i = bisect.bisect_right(self._touchdowns, t + 1e-9)
        return self._touchdowns[i] - t if i < len(self._touchdowns) else math.inf

    def since_touchdown_s(self, t: float) -> float:
        """Time since the last planned touchdown at or before ``t`` [s] (inf if none)."""
        i = bisect.bisect_right(self._touchdowns, t + 1e-9)
        return t - self._touchdowns[i - 1] if i > 0 else math.inf


def nearest_index(times: list[float], t: float) -> int:
    """The index of the time in the sorted ``times`` [s] nearest ``t`` (the first of equally
    near ones: ``np.argmin(np.abs(times - t))``), by bisection."""
    i = bisect.bisect_left(times, t)
    if i == 0:
        return 0
    if i == len(times) or abs(times[i - 1] - t) <= abs(times[i] - t):
        return bisect.bisect_left(times, times[i - 1])  # the first of equal times
    return i
