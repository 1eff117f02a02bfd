"""The seat of the sagittal model: frames where `exotraj.model.seat` puts them, no dynamics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from exotraj.errors import ModelError
from exotraj.model import Exoskeleton, Patient, Seat, build_urdf, knee_height_m, robot_from_xml
from exotraj.model.seat import SEAT_CONTACT_DEPTH_FRACTION

#: URDF numbers carry 10 significant digits.
URDF_TOL = 1e-9


def test_seat_frames_are_where_the_seat_and_the_thighs_put_them() -> None:
    """The seat frame is welded at (x, 0, height); the contact frame, seated with the shanks
    vertical, the thighs horizontal and the trunk upright, lies the contact depth under the
    hip, which is the shank's length above the ankle and the thigh's length behind it."""
    body = Patient().segments()
    seat = Seat(height_m=knee_height_m(body), x_m=-0.4)
    robot = robot_from_xml(build_urdf("sagittal", body, Exoskeleton(), seat).xml, "sagittal")
    data = robot.model.createData()
    q = np.radians([0.0, -90.0, 90.0])
    pin.framesForwardKinematics(robot.model, data, q)
    np.testing.assert_allclose(data.oMf[robot.frame_id("seat")].translation,
                               [-0.4, 0.0, knee_height_m(body)], atol=URDF_TOL)
    hip_z = body.ankle_height_m + body.shank.length_m
    depth = SEAT_CONTACT_DEPTH_FRACTION * body.thigh.length_m
    np.testing.assert_allclose(data.oMf[robot.frame_id("seat_contact")].translation,
                               [-body.thigh.length_m, 0.0, hip_z - depth], atol=URDF_TOL)


def test_a_seat_adds_no_mass_and_leaves_the_dynamics_unchanged() -> None:
    """The seat frames are massless: the mass matrix and gravity equal the chair-less model's."""
    body, exo = Patient().segments(), Exoskeleton()
    plain = robot_from_xml(build_urdf("sagittal", body, exo).xml, "sagittal")
    seated = robot_from_xml(build_urdf("sagittal", body, exo, Seat(0.45, -0.35)).xml, "sagittal")
    q = np.radians([10.0, -80.0, 70.0])
    for robot in (plain, seated):
        assert robot.total_mass_kg == pytest.approx(plain.total_mass_kg, abs=1e-12)
    np.testing.assert_allclose(pin.crba(seated.model, seated.model.createData(), q),
                               pin.crba(plain.model, plain.model.createData(), q), atol=1e-12)
    np.testing.assert_allclose(
        pin.computeGeneralizedGravity(seated.model, seated.model.createData(), q),
        pin.computeGeneralizedGravity(plain.model, plain.model.createData(), q), atol=1e-12)


@pytest.mark.parametrize(("field", "value"), [("height_m", 0.1), ("x_m", 2.0),
                                              ("friction", -0.1), ("height_m", float("nan"))])
def test_bad_seats_are_refused(field: str, value: float) -> None:
    """A seat outside its ranges is a ModelError naming the field."""
    kwargs = {"height_m": 0.45, "x_m": -0.3, field: value}
    with pytest.raises(ModelError, match=f"Seat.{field}"):
        Seat(**kwargs)


def test_only_the_sagittal_model_has_a_seat() -> None:
    with pytest.raises(ModelError, match="only modelled in the sagittal model"):
        build_urdf("frontal_right", Patient(), Exoskeleton(), Seat(0.45, -0.3))
