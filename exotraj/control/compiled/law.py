"""The compiled primary law as an ``exotraj.control.interface.Controller``: ``CompiledLaw``
steps ``exotraj_law`` of a built C library (``exotraj.control.compiled.build``) with the
sample's ``Measurement`` and ``Reference``, in place of ``DiscreteLaw`` (whose step, followed
by the loop's saturation, it is: ``exotraj.control.compiled.law_function``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from exotraj.control.compiled.build import CompiledStep, build_library
from exotraj.control.compiled.spec import StepSpec
from exotraj.control.interface import Measurement, Reference

__all__ = ["CompiledLaw"]


class CompiledLaw:
    """``reset()``, ``step(measurement, reference)`` -> the saturated motor command [N m]
    (a new array). ``faults``: the samples answered by a fault (u = 0, the state held);
    ``saturated``: per sample, which joints' commands were at their limit; ``library``: the
    C library it runs. ``dt_s``: the law's sample time [s]."""

    def __init__(self, spec: StepSpec, cache_dir: Path | None = None) -> None:
        self.spec = spec
        self.library = build_library(spec, cache_dir)
        self._compiled = CompiledStep(self.library, spec)
        self._n = spec.robot.nq
        self.faults: list[float] = []
        self.saturated: list[np.ndarray] = []

    @property
    def dt_s(self) -> float:
        return self.spec.dt_s

    def reset(self) -> None:
        self._compiled.law_x[:] = 0.0
        self.faults.clear()
        self.saturated.clear()

    def step(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        n, compiled = self._n, self._compiled
        m, r = compiled.law_m, compiled.law_r
        m[:n], m[n:2 * n], m[2 * n:3 * n] = (measurement.angle_rad, measurement.velocity_rad_s,
                                             measurement.emg_nm)
        m[3 * n] = measurement.inhibition
        r[:n], r[n:2 * n], r[2 * n:] = (reference.angle_rad, reference.velocity_rad_s,
                                        reference.feedforward_nm)
        if compiled.law():
            self.faults.append(measurement.time_s)
        self.saturated.append(compiled.law_flags[:n] != 0.0)
        return compiled.u.copy()
