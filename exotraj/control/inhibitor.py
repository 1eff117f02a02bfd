"""The inhibitor of [0117] (and [0076]): near the equilibrium limits, bind the patient.

Input: the ZMP (the estimate of the force-sensor measure [m]). It switches ON when the ZMP
comes within ``on_margin_m`` of either edge of the support region, and OFF only once the ZMP
is back more than ``off_margin_m`` inside AND at least ``hold_s`` have passed (hysteresis: a
ZMP that hovers at the threshold does not chatter). While on, the primary loop switches to
its inhibited variant (``ControllerRunner.inhibited``): for the default law, a stiffer
admittance (``exotraj.simulation.simulator.build_controllers``), while the EMG cancellation
stays (the patient's torque must not reach the ankle torque, hence the ZMP).
For a controller without such a variant the EMG input gain ramps from 1 to 0 in ``ramp_s``
instead (and back when off).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from exotraj.errors import DesignError

__all__ = ["Inhibitor", "InhibitorSettings"]


@dataclass(frozen=True, slots=True)
class InhibitorSettings:
    """on_margin_m < off_margin_m [m]: distances to the edge; hold_s: minimum on time [s];
    ramp_s: EMG gain ramp time [s] (for controllers without an inhibited variant)."""

    on_margin_m: float = 0.03
    off_margin_m: float = 0.06
    hold_s: float = 0.3
    ramp_s: float = 0.1

    def __post_init__(self) -> None:
        for name in ("on_margin_m", "off_margin_m", "hold_s", "ramp_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise DesignError(f"InhibitorSettings.{name} = {value!r}: expected > 0")
        if not self.off_margin_m > self.on_margin_m:
            raise DesignError("InhibitorSettings: off_margin_m must exceed on_margin_m "
                              "(hysteresis)")


class Inhibitor:
    """``update(zmp_x_m)`` -> (on, EMG gain in 0..1), once per sample of ``dt_s`` [s]."""

    def __init__(self, settings: InhibitorSettings, support_m: tuple[float, float],
                 dt_s: float) -> None:
        self.settings = settings
        lo, hi = support_m
        self._on_lo, self._on_hi = lo + settings.on_margin_m, hi - settings.on_margin_m
        self._off_lo, self._off_hi = lo + settings.off_margin_m, hi - settings.off_margin_m
        self._hold = int(round(settings.hold_s / dt_s))
        self._rate = dt_s / settings.ramp_s
        self.on = False
        self.gain = 1.0
        self._count = 0

    def reset(self) -> None:
        self.on, self.gain, self._count = False, 1.0, 0

    def update(self, zmp_x_m: float) -> tuple[bool, float]:
        if self.on:
            self._count += 1
            inside = self._off_lo < zmp_x_m < self._off_hi
            if inside and self._count >= self._hold:
                self.on = False
        elif not self._on_lo < zmp_x_m < self._on_hi:
            self.on, self._count = True, 0
        if self.on:
            self.gain = max(0.0, self.gain - self._rate)
        else:
            self.gain = min(1.0, self.gain + self._rate)
        return self.on, self.gain
