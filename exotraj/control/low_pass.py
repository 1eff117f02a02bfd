"""The first-order low-pass of the run-time watchers (the inhibitor's ZMP input, the
supervisor's ZMP and sensor-consistency gap): the exact discretisation at ``dt_s`` of
tau y' = x - y, y[k] = y[k-1] + alpha (x[k] - y[k-1]), alpha = 1 - exp(-dt / tau).

Without an initial value the first sample after a reset passes through (the filter starts
at the signal, not at zero: a ZMP held 5 cm inside the heel edge would otherwise start at
the edge).
"""

from __future__ import annotations

import math

__all__ = ["LowPass", "low_pass_gain"]


def low_pass_gain(time_constant_s: float, dt_s: float) -> float:
    """alpha = 1 - exp(-dt / tau) (module docstring) [-]."""
    return 1.0 - math.exp(-dt_s / time_constant_s)


class LowPass:
    """``update(x)`` -> the filtered value, once per sample of ``dt_s`` [s], time constant
    ``time_constant_s`` [s]; ``initial``: the value before the first sample (None: the
    first sample's). ``value``: the last output (None: no sample since the reset)."""

    __slots__ = ("_alpha", "_initial", "value")

    def __init__(self, time_constant_s: float, dt_s: float,
                 initial: float | None = None) -> None:
        self._alpha = low_pass_gain(time_constant_s, dt_s)
        self._initial = initial
        self.value: float | None = initial

    def reset(self) -> None:
        self.value = self._initial

    def update(self, x: float) -> float:
        y = self.value
        y = x if y is None else y + self._alpha * (x - y)
        self.value = y
        return y
