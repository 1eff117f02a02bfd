"""The primary law's seam: a controller is fed measurements and references, never simulator
types, and returns the motor torque command.

``Controller`` is what a closed loop (``exotraj.simulate``, or a real device's 1 kHz task)
calls every control period: ``reset()`` once before the run, then ``step(measurement,
reference)`` once per sample, which returns the motor torque command [N m] per actuated joint,
in the model's joint order (sagittal: ankle, knee, hip; frontal: the frontal model's joints,
``exotraj.control.frontal.external``). The loop saturates it at the motor limits and holds
it over the sample.

``Measurement`` is what the sensors give at that sample (joint encoders with their noise, the
EMG estimate of the patient's torque, the Kalman filter's COG/ZMP estimate along the plane's
axis); ``Reference`` is what the plan asks for at that sample: the joint references (with the
postural loop's correction where it runs) and the feedforward torque that realises them
(inverse dynamics at the reference + joint damping, one motor lag ahead). A plain joint PD on
the errors plus ``reference.feedforward_nm`` is a complete law.

exotraj's own laws (the discrete 2-DOF ``DiscreteController``) satisfy the protocol through
``exotraj.control.sagittal.primary.DiscreteLaw``; in the frontal plane a ``Controller`` runs
inside ``ExternalFrontalLaw``, which schedules the stances from the plan.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Controller", "Measurement", "Reference"]


def _vector(value: object, name: str, owner: str, n: int | None = None) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.ndim != 1 or (n is not None and arr.shape[0] != n):
        expected = f"{n} values" if n is not None else "a vector"
        raise ValueError(f"{owner}.{name}: expected {expected}, got shape {arr.shape}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, slots=True)
class Measurement:
    """What the sensors give at ``time_s`` [s]: angle_rad [rad] and velocity_rad_s [rad/s] of
    every joint (encoders, with their noise), emg_nm: the EMG estimate of the patient's torque
    per joint [N m]; com_m and zmp_m: the estimated COG and ZMP along the plane's axis [m]
    (x sagittal; NaN where the loop has no estimate); inhibition: the inhibitor's level in
    0..1 (0: the patient is free, 1: bind the patient, [0117]; how is the law's own choice:
    ``DiscreteLaw`` blends in its stiff variant, or ramps its EMG input down by it);
    double_stance: the footplates' contact state (True: both feet on the floor; None: the
    plane has one contact, sagittal)."""

    time_s: float
    angle_rad: np.ndarray
    velocity_rad_s: np.ndarray
    emg_nm: np.ndarray
    com_m: float = float("nan")
    zmp_m: float = float("nan")
    inhibition: float = 0.0
    double_stance: bool | None = None

    def __post_init__(self) -> None:
        angle = _vector(self.angle_rad, "angle_rad", "Measurement")
        n = angle.shape[0]
        object.__setattr__(self, "angle_rad", angle)
        object.__setattr__(self, "velocity_rad_s",
                           _vector(self.velocity_rad_s, "velocity_rad_s", "Measurement", n))
        object.__setattr__(self, "emg_nm", _vector(self.emg_nm, "emg_nm", "Measurement", n))
        if not 0.0 <= self.inhibition <= 1.0:
            raise ValueError(f"Measurement.inhibition = {self.inhibition!r}: expected 0..1")


@dataclass(frozen=True, slots=True)
class Reference:
    """What the plan asks for at ``time_s`` [s]: angle_rad [rad], velocity_rad_s [rad/s] per
    joint (the plan's, plus the postural loop's correction delta where it runs: what the law
    should track); feedforward_nm: the motor torque that realises them [N m] (inverse dynamics
    at angle_rad with the reference's velocity and acceleration one motor lag ahead, plus the
    joint damping; the patient passive); double_stance: the plan's contact at ``time_s``
    (True: both feet down; None: the plane has one contact, sagittal)."""

    time_s: float
    angle_rad: np.ndarray
    velocity_rad_s: np.ndarray
    feedforward_nm: np.ndarray
    double_stance: bool | None = None

    def __post_init__(self) -> None:
        angle = _vector(self.angle_rad, "angle_rad", "Reference")
        n = angle.shape[0]
        object.__setattr__(self, "angle_rad", angle)
        object.__setattr__(self, "velocity_rad_s",
                           _vector(self.velocity_rad_s, "velocity_rad_s", "Reference", n))
        object.__setattr__(self, "feedforward_nm",
                           _vector(self.feedforward_nm, "feedforward_nm", "Reference", n))


@runtime_checkable
class Controller(Protocol):
    """A primary law (module docstring): ``reset()`` before a run, ``step`` every sample."""

    def reset(self) -> None:
        """Forget the state of a previous run."""
        ...

    def step(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        """The motor torque command [N m] per actuated joint for this sample."""
        ...
