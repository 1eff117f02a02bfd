"""Pushes off the planes: a horizontal force on the pelvis, in any direction.

``Push``: a bell-shaped force (a Gaussian of standard deviation ``width_s``, as the planar
scenarios' bells) of ``peak_n`` [N] at ``time_s`` [s], horizontal, ``angle_rad`` from the
forward axis x toward the left y (pi/4: forward and to the left alike), applied at the pelvis
(the mid-hip point, where the trunk's weight is carried). Its generalized force on the
free-flying device is the wrench in the pelvis frame (the free-flyer's velocity is the pelvis
twist in its own frame): only the pelvis's six entries.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from exotraj.errors import ModelError
from exotraj.model.spatial.device import SpatialDevice

__all__ = ["PUSH_WIDTH_S", "Push", "push_force"]

#: The bell's standard deviation [s] (a 0.1 s push, as the planar scenarios').
PUSH_WIDTH_S = 0.05


@dataclass(frozen=True, slots=True)
class Push:
    """A push on the pelvis (module docstring): at ``time_s`` [s], ``peak_n`` [N], horizontal
    at ``angle_rad`` [rad] from x toward y."""

    time_s: float
    peak_n: float
    angle_rad: float = math.pi / 4
    width_s: float = PUSH_WIDTH_S

    def __post_init__(self) -> None:
        if not (math.isfinite(self.peak_n) and self.width_s > 0.0 and self.time_s >= 0.0):
            raise ModelError(f"Push({self.time_s}, {self.peak_n}, {self.angle_rad}): expected "
                             "a time >= 0 s, a finite force and a width > 0 s")

    def force_n(self, t: float) -> np.ndarray:
        """The world force at ``t`` [N]."""
        size = self.peak_n * math.exp(-0.5 * ((t - self.time_s) / self.width_s) ** 2)
        return size * np.array([math.cos(self.angle_rad), math.sin(self.angle_rad), 0.0])


def push_force(device: SpatialDevice, pushes: tuple[Push, ...], time_s: np.ndarray
               ) -> Callable[[int, np.ndarray], np.ndarray | None]:
    """f(k, q): the pushes' generalized force on the pelvis at sample k (6) [N, N m], None
    when there is none."""
    if not pushes:
        return lambda k, q: None
    forces = np.array([sum((p.force_n(float(t)) for p in pushes), np.zeros(3))
                       for t in time_s])

    def at(k: int, q: np.ndarray) -> np.ndarray | None:
        if not np.any(forces[k]):
            return None
        rotation = pin.Quaternion(q[3:7]).toRotationMatrix()
        return np.concatenate([rotation.T @ forces[k], np.zeros(3)])

    del device
    return at
