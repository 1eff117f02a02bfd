"""The inhibitor of [0117] (and [0076]): near the equilibrium limits, bind the patient.

Input: the ZMP (the estimate of the force-sensor measure [m]), low-passed with the time
constant ``filter_s`` (the estimate passes most of the force-sensor noise, ~3 mm rms, and a
ZMP held at the ankle, 5 cm from the heel edge, would otherwise trip the inhibitor on
single-sample spikes). It switches ON when the filtered ZMP comes within ``on_margin_m`` of
either edge of the support region, and OFF only once it is back more than ``off_margin_m``
inside AND at least ``hold_s`` have passed (hysteresis: a ZMP that hovers at the threshold
does not chatter).

The switch itself is never applied as a step: it drives the inhibition LEVEL s in 0..1, a
smoothstep s = r^2 (3 - 2 r) of a ramp r that moves toward 1 (on) or 0 (off) in ``ramp_s``.
The level is continuous with a continuous rate, so whatever it schedules (the primary loop
blends its nominal and inhibited variants by s, ``ControllerRunner.set_inhibition``) changes
the joint references smoothly: a step of the admittance's stiffness or of its EMG input
moves the reference the joint PD tracks by tens of N m within milliseconds, which throws the
ZMP across the footplate (this was measured: the ankle push was lost 30 ms after such a
switch). For a controller without an inhibited variant the EMG input gain is 1 - s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from exotraj.control.low_pass import LowPass
from exotraj.errors import DesignError

__all__ = ["Inhibitor", "InhibitorSettings"]


@dataclass(frozen=True, slots=True)
class InhibitorSettings:
    """on_margin_m < off_margin_m [m]: distances to the edge; hold_s: minimum on time [s];
    ramp_s: time of the inhibition level's smooth ramp from 0 to 1 and back [s]; filter_s:
    time constant of the input low-pass [s] (module docstring)."""

    on_margin_m: float = 0.03
    off_margin_m: float = 0.06
    hold_s: float = 0.5
    ramp_s: float = 0.3
    filter_s: float = 0.02

    def __post_init__(self) -> None:
        for name in ("on_margin_m", "off_margin_m", "hold_s", "ramp_s", "filter_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise DesignError(f"InhibitorSettings.{name} = {value!r}: expected > 0")
        if not self.off_margin_m > self.on_margin_m:
            raise DesignError("InhibitorSettings: off_margin_m must exceed on_margin_m "
                              "(hysteresis)")


class Inhibitor:
    """``update(zmp_x_m)`` -> (on, level s in 0..1), once per sample of ``dt_s`` [s]."""

    def __init__(self, settings: InhibitorSettings, support_m: tuple[float, float],
                 dt_s: float) -> None:
        self.settings = settings
        lo, hi = support_m
        self._on_lo, self._on_hi = lo + settings.on_margin_m, hi - settings.on_margin_m
        self._off_lo, self._off_hi = lo + settings.off_margin_m, hi - settings.off_margin_m
        self._hold = int(round(settings.hold_s / dt_s))
        self._rate = dt_s / settings.ramp_s
        self._filter = LowPass(settings.filter_s, dt_s)
        self.on = False
        self.level = 0.0
        self._ramp = 0.0
        self._count = 0

    def reset(self) -> None:
        self.on, self.level, self._ramp, self._count = False, 0.0, 0.0, 0
        self._filter.reset()

    def update(self, zmp_x_m: float) -> tuple[bool, float]:
        zmp_x_m = self._filter.update(zmp_x_m)
        if self.on:
            self._count += 1
            if self._off_lo < zmp_x_m < self._off_hi and self._count >= self._hold:
                self.on = False
        elif not self._on_lo < zmp_x_m < self._on_hi:
            self.on, self._count = True, 0
        r = self._ramp
        if self.on and r < 1.0:
            r = min(1.0, r + self._rate)
        elif not self.on and r > 0.0:
            r = max(0.0, r - self._rate)
        else:
            return self.on, self.level
        self._ramp = r
        self.level = r * r * (3.0 - 2.0 * r)
        return self.on, self.level
