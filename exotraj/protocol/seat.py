"""The chair of a sagittal protocol: where the patient sits, and which phases are seated.

A sagittal phase's ``support`` is "feet" (the default: the feet on the footplate carry the
patient) or "seat" (sitting: the thighs on the seat and the feet on the footplate carry the
patient together). Seat-off is the end of a run of "seat" phases followed by a "feet" phase;
touchdown the end of a "feet" phase followed by a "seat" one. ``[seat]`` places the chair:
``height_m`` (default: the patient's knee height, as clinical sit-to-stand tests set it) and
``x_m`` (where the thighs rest, from the ankle axis forward; default: where the first seated
posture puts them). Which model carries the seat is `exotraj.model.seat`'s.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from exotraj.errors import ProtocolError
from exotraj.protocol.rules import check_number

__all__ = ["SAGITTAL_SUPPORTS", "SEAT_HEIGHT_RANGE_M", "SEAT_X_RANGE_M", "SeatSpec",
           "seat_problems", "seated_phases"]

#: Sagittal support phases: the feet alone, or the seat with the feet.
SAGITTAL_SUPPORTS = ("feet", "seat")
#: Seat heights [m]: a low stool (0.3 m) to a high perching stool (0.8 m); chairs are 0.4-0.5 m.
SEAT_HEIGHT_RANGE_M = (0.3, 0.8)
#: Where the thighs rest [m] from the ankle axis: at most 0.8 m behind it (a patient's thigh
#: is under 0.5 m long) and at most 0.1 m in front of it (the shanks then lean far back).
SEAT_X_RANGE_M = (-0.8, 0.1)


@dataclass(frozen=True, slots=True)
class SeatSpec:
    """The protocol's chair: ``height_m`` above the floor [m] and ``x_m`` of the thighs' rest
    from the ankle axis [m]; None: the default (module docstring)."""

    height_m: float | None = None
    x_m: float | None = None

    def __post_init__(self) -> None:
        problems: list[str] = []
        for name, (low, high) in (("height_m", SEAT_HEIGHT_RANGE_M), ("x_m", SEAT_X_RANGE_M)):
            value = getattr(self, name)
            if value is not None:
                check_number(problems, f"SeatSpec.{name}", value, low=low, high=high, unit="m")
        if problems:
            raise ProtocolError(problems)
        for name in ("height_m", "x_m"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, float(getattr(self, name)))


def seated_phases(supports: Sequence[str | None]) -> np.ndarray:
    """(n_phases,) True for the phases whose support is "seat"."""
    return np.array([support == "seat" for support in supports], dtype=bool)


def seat_problems(plane: str, supports: Sequence[str | None], seat: Any) -> list[str]:
    """What is wrong with a protocol's seat and supports: a seat or "seat"/"feet" outside
    the sagittal plane, a seat that is not a `SeatSpec`, a support that is not one of
    ``SAGITTAL_SUPPORTS`` (the frontal supports are `Protocol`'s)."""
    problems = []
    if seat is not None and not isinstance(seat, SeatSpec):
        problems.append(f"Protocol.seat = {seat!r} is invalid: expected a SeatSpec or None")
    if plane != "sagittal":
        if seat is not None:
            problems.append(f"Protocol.seat is invalid with plane {plane!r}: expected None (a "
                            "chair is modelled in the sagittal plane)")
        return problems
    for index, support in enumerate(supports):
        if support is not None and support not in SAGITTAL_SUPPORTS:
            problems.append(f"Protocol.phases[{index}].support = {support!r} is invalid with "
                            f"plane 'sagittal': expected one of {SAGITTAL_SUPPORTS} or None")
    return problems
