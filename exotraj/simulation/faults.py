"""The faults a clinical device meets, injected into the closed loop: ``Fault(name, size,
onset_s, joint)``, one per run, with a default size a clinic would meet.

=====================  ==========================================  ===========================
name                   what happens from the onset                 size (default)
=====================  ==========================================  ===========================
``emg_dropout``        the EMG channel(s) read zero                how long [s] (0.5)
``emg_spike``          2 ms motion-artefact spikes on the EMG      their size [N m] (40)
``sensor_noise``       encoder and force-sensor noise multiplied   the factor [-] (3)
``force_bias``         an offset on the footplate's toe sensor     the offset [N] (25)
``inertia_mismatch``   every segment of the plant heavier          the relative error [-]
                       (lighter if < 0) than the controller's      (+0.3)
                       model, mass and rotational inertia
``motor_weak``         the motor(s) deliver at most size x limit   the fraction [-] (0.7)
``latency``            the command reaches the motors late         the delay [s] (0.002)
=====================  ==========================================  ===========================

``joint``: the one joint a fault hits (``emg_dropout``, ``emg_spike``, ``motor_weak``;
None: every joint). ``onset_s``: when it starts [s]; None draws it from the run's seed
(``onset_of``), uniformly in the middle 20-70 % of the run, so that a cohort's seeds spread
the onsets over the exercise. ``inertia_mismatch`` and ``motor_weak`` are there from power-on
(onset 0: a patient or a motor is what it is); a weak motor is what the supervisor's
self-test finds before the start (``exotraj.control.supervisor``). The ``push`` of the
scenarios (``exotraj.simulation.names``) is the eighth disturbance a clinic meets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from exotraj.errors import SimulationInputError

__all__ = ["DEFAULT_SIZES", "FAULTS", "Fault", "onset_of", "parse_fault"]

#: Every fault's default size (module docstring).
DEFAULT_SIZES: dict[str, float] = {
    "emg_dropout": 0.5,
    "emg_spike": 40.0,
    "sensor_noise": 3.0,
    "force_bias": 25.0,
    "inertia_mismatch": 0.3,
    "motor_weak": 0.7,
    "latency": 0.002,
}
FAULTS = tuple(DEFAULT_SIZES)
#: The faults present from power-on (module docstring).
_FROM_START = ("inertia_mismatch", "motor_weak")
#: The fraction of the run a drawn onset falls in (module docstring).
_ONSET_WINDOW = (0.2, 0.7)


@dataclass(frozen=True, slots=True)
class Fault:
    """One fault of a run (module docstring); ``size`` None: the name's default."""

    name: str
    size: float | None = None
    onset_s: float | None = None
    joint: str | None = None

    def __post_init__(self) -> None:
        if self.name not in DEFAULT_SIZES:
            raise SimulationInputError(f"fault {self.name!r} is unknown: expected one of "
                                       f"{', '.join(FAULTS)}")
        if self.size is None:
            object.__setattr__(self, "size", DEFAULT_SIZES[self.name])
        size = float(self.size)  # type: ignore[arg-type]
        object.__setattr__(self, "size", size)
        if not math.isfinite(size):
            raise SimulationInputError(f"fault {self.name}: size {size!r} must be finite")
        if self.name == "motor_weak" and not 0.0 < size <= 1.0:
            raise SimulationInputError(f"fault motor_weak: size {size} is the fraction of the "
                                       "torque limit left, expected in (0, 1]")
        if self.name == "inertia_mismatch" and not -1.0 < size:
            raise SimulationInputError(f"fault inertia_mismatch: size {size} is the relative "
                                       "error of the segments' masses, expected > -1")
        if self.name in ("emg_dropout", "sensor_noise", "latency") and size < 0:
            raise SimulationInputError(f"fault {self.name}: size {size} must be >= 0")
        if self.onset_s is not None and not (math.isfinite(self.onset_s) and self.onset_s >= 0):
            raise SimulationInputError(f"fault {self.name}: onset {self.onset_s!r} s must be "
                                       ">= 0")

    @property
    def magnitude(self) -> float:
        """``size`` as a float (always set after ``__post_init__``)."""
        return float(self.size)  # type: ignore[arg-type]

    @property
    def label(self) -> str:
        """``name:size`` as the command line writes it."""
        return f"{self.name}:{self.magnitude:g}"


def onset_of(fault: Fault, duration_s: float, seed: int) -> float:
    """The fault's onset [s] in a run of ``duration_s`` [s] with noise seed ``seed``
    (module docstring): its own, 0 for the faults there from power-on, else drawn."""
    if fault.onset_s is not None:
        return fault.onset_s
    if fault.name in _FROM_START:
        return 0.0
    # a generator of its own (seed, fault): the run's noise draws stay what they were
    rng = np.random.default_rng([seed, FAULTS.index(fault.name)])
    return float(rng.uniform(*_ONSET_WINDOW) * duration_s)


def parse_fault(text: str) -> Fault:
    """``NAME[:SIZE]`` (``emg_dropout``, ``motor_weak:0.6``) as a ``Fault``."""
    name, _, size = text.partition(":")
    try:
        value = float(size) if size else None
    except ValueError:
        raise SimulationInputError(f"--fault {text!r}: SIZE {size!r} is not a number "
                                   "(NAME[:SIZE], e.g. motor_weak:0.7)") from None
    return Fault(name, value)
