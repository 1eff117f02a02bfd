"""Exceptions of exotraj: one base class, one subclass per stage.

Every message names what was wrong (the field or file), the value, and what is allowed.
"""

from __future__ import annotations

__all__ = [
    "DesignError",
    "EquilibriumLost",
    "ExotrajError",
    "InfeasiblePlan",
    "ModelError",
    "PatientError",
    "ProtocolError",
    "SimulationInputError",
]


class ExotrajError(Exception):
    """Base class of every error exotraj raises on purpose."""


class PatientError(ExotrajError, ValueError):
    """A patient or exoskeleton parameter is outside its allowed range."""

    def __init__(self, field: str, value: object, allowed: str) -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r} is invalid: expected {allowed}")


class ModelError(ExotrajError, ValueError):
    """A URDF or Pinocchio model does not have the structure exotraj needs."""


class ProtocolError(ExotrajError, ValueError):
    """A protocol file is invalid; ``problems`` holds one line per problem found."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class InfeasiblePlan(ExotrajError):
    """A protocol cannot be planned within the support region and the device limits."""


class DesignError(ExotrajError):
    """The robust controller design failed or could not be verified."""


class EquilibriumLost(ExotrajError):
    """The ZMP left the support region during a simulation."""

    def __init__(self, time_s: float, direction: str, zmp_m: float) -> None:
        self.time_s = time_s
        self.direction = direction
        self.zmp_m = zmp_m
        super().__init__(
            f"equilibrium lost {direction} at t = {time_s:.3f} s (ZMP = {zmp_m:+.4f} m)"
        )


class SimulationInputError(ExotrajError, ValueError):
    """An option of ``simulate`` / ``check`` is invalid (the message says what is allowed)."""
