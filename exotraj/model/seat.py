"""The chair a patient sits on in the sagittal model: a seat fixed to the ground.

The patient sits on the ischial tuberosities, under the hips: the contact point is a frame
``seat_contact`` on the thighs, ``SEAT_CONTACT_DEPTH_FRACTION`` of the thigh's length
below the hip joint centre across the thigh (the tuberosities and the soft tissue between the
hip joint centre and the seat: ~8.5 cm for a 1.75 m patient's 0.43 m thigh). The seat is the
frame ``seat`` welded to the ground at (x_m, 0, height_m), x from the ankle axis forward,
height above the floor [m]. The contact is unilateral (the seat only pushes up) with Coulomb
``friction`` (thigh and clothing on a chair's seat: 0.5).

The default height is the patient's knee height (the ankle above the sole plus the shank:
floor to the knee joint centre), as clinical sit-to-stand tests set the chair
(e.g. the five-times sit-to-stand test with the chair at knee height).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from exotraj.errors import ModelError
from exotraj.model.patient import BodySegments

__all__ = ["SEAT_CONTACT_DEPTH_FRACTION", "SEAT_CONTACT_FRAME", "SEAT_FRAME",
           "SEAT_FRICTION_COEFFICIENT", "Seat", "knee_height_m", "seat_contact_offset_m"]

#: Depth of the ischial contact below the hip joint centre, as a fraction of the thigh [-].
SEAT_CONTACT_DEPTH_FRACTION = 0.2
#: Coulomb friction between the thighs (clothing) and the seat [-].
SEAT_FRICTION_COEFFICIENT = 0.5
#: The frames of the sagittal URDF with a seat.
SEAT_FRAME = "seat"
SEAT_CONTACT_FRAME = "seat_contact"


@dataclass(frozen=True, slots=True)
class Seat:
    """A seat welded to the ground: its contact surface at ``height_m`` above the floor [m],
    where the thighs rest at ``x_m`` from the ankle axis (forward positive) [m], with Coulomb
    ``friction`` [-]."""

    height_m: float
    x_m: float
    friction: float = SEAT_FRICTION_COEFFICIENT

    def __post_init__(self) -> None:
        for name, low, high in (("height_m", 0.2, 1.2), ("x_m", -1.0, 0.5),
                                ("friction", 0.0, 2.0)):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value)
                    and low <= value <= high):
                raise ModelError(f"Seat.{name} = {value!r}: expected a number in {low}..{high}")
            object.__setattr__(self, name, float(value))

    @property
    def position_m(self) -> np.ndarray:
        """The seat's contact point (x, y, z) in the world [m]."""
        return np.array([self.x_m, 0.0, self.height_m])


def knee_height_m(body: BodySegments) -> float:
    """Floor to the knee joint centre, standing [m]: the default seat height."""
    return body.ankle_height_m + body.shank.length_m


def seat_contact_offset_m(body: BodySegments) -> np.ndarray:
    """The contact point in the thighs' frame [m]: under the hip joint centre (at the
    thigh's length along +z from the knee), ``SEAT_CONTACT_DEPTH_FRACTION`` x the thigh's
    length across it, on its back (-x: the side facing down when seated, thighs pointing
    back)."""
    length = body.thigh.length_m
    return np.array([-SEAT_CONTACT_DEPTH_FRACTION * length, 0.0, length])
