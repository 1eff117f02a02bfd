"""The free-flying device: placement on a sole, standing weight, unequal legs."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from exotraj.errors import ModelError
from exotraj.model import Exoskeleton, Patient
from exotraj.model.linear_plant import GRAVITY_M_S2
from exotraj.model.spatial.contact import FootContacts
from exotraj.model.spatial.device import Asymmetry, build_spatial_device

LEG_LINKS = ("hip", "thigh", "shank", "ankle", "foot")


def test_standing_on_both_soles_the_ground_carries_the_weight_under_the_cog(
        default_patient: Patient, exoskeleton: Exoskeleton) -> None:
    """At rest the contact forces sum to m g and their ZMP is under the COG (statics)."""
    device = build_spatial_device(default_patient, exoskeleton)
    q = device.place(np.zeros(10))
    for side in ("left", "right"):
        np.testing.assert_allclose(device.sole_placement(q, side).translation,
                                   device.sole_home_m(side), atol=1e-12)
    contacts = FootContacts(device)
    contacts.hold(("left", "right"), q)
    a = contacts.acceleration(q, np.zeros(device.nv), np.zeros(device.nv))
    np.testing.assert_allclose(a, 0.0, atol=1e-9)
    ground = contacts.ground_wrench(q)
    weight = device.total_mass_kg * GRAVITY_M_S2
    np.testing.assert_allclose(ground.force_n, [0.0, 0.0, weight], atol=1e-9 * weight)
    np.testing.assert_allclose(ground.zmp_m, device.com(q)[:2], atol=1e-12)


def test_asymmetry_adds_a_tenth_of_the_legs_mass_and_lifts_the_short_legs_sole(
        default_patient: Patient, exoskeleton: Exoskeleton) -> None:
    even = build_spatial_device(default_patient, exoskeleton)
    uneven = build_spatial_device(default_patient, exoskeleton,
                                  Asymmetry("left", 1.1, "left", 0.01))
    model = even.model
    leg = sum(model.inertias[model.frames[model.getFrameId(f"left_{n}")].parentJoint].mass
              for n in LEG_LINKS)
    assert uneven.total_mass_kg == pytest.approx(even.total_mass_kg + 0.1 * leg, rel=1e-12)
    q = uneven.place(np.zeros(10), "right")
    left = uneven.sole_placement(q, "left").translation
    # the shank is 1 cm shorter along the leg's line, which slants ~1 deg inward
    along = model.jointPlacements[model.getJointId("left_ankle_pitch")].translation
    assert left[2] == pytest.approx(0.01 * abs(along[2]) / np.linalg.norm(along), abs=1e-12)
    standing = uneven.start_posture(np.zeros(10), "right")
    np.testing.assert_allclose(uneven.sole_placement(standing, "left").translation,
                               uneven.sole_home_m("left"), atol=1e-10)
    rotation = uneven.sole_placement(standing, "left").rotation
    np.testing.assert_allclose(pin.log3(rotation), 0.0, atol=1e-10)


def test_a_start_with_the_cog_held_stands_both_soles_flat_with_the_cog_where_asked(
        default_patient: Patient, exoskeleton: Exoskeleton) -> None:
    """Unequal legs: the least change of the joints that stands both soles flat leans the
    body (the COG's y 32 mm from the plan's); with the COG's y row added the soles are flat
    and the COG's y is the plan's, to the Newton steps' tolerance; equal legs stand on the
    plan's joints either way."""
    uneven = build_spatial_device(default_patient, exoskeleton,
                                  Asymmetry("left", 1.1, "left", 0.01))
    target = float(uneven.com(uneven.place(np.zeros(10), "right"))[1])
    free = uneven.start_posture(np.zeros(10), "right")
    assert abs(uneven.com(free)[1] - target) > 0.02
    held = uneven.start_posture(np.zeros(10), "right", com_y_m=target)
    assert uneven.com(held)[1] == pytest.approx(target, abs=1e-10)
    sole = uneven.sole_placement(held, "left")
    np.testing.assert_allclose(sole.translation, uneven.sole_home_m("left"), atol=1e-10)
    np.testing.assert_allclose(pin.log3(sole.rotation), 0.0, atol=1e-10)
    even = build_spatial_device(default_patient, exoskeleton)
    q = even.place(np.zeros(10), "right")
    started = even.start_posture(np.zeros(10), "right", com_y_m=float(even.com(q)[1]))
    np.testing.assert_allclose(started, q, atol=1e-12)


@pytest.mark.parametrize("kwargs", [{"heavier_side": "middle"}, {"mass_factor": 3.0},
                                    {"shorter_m": 0.2}])
def test_asymmetry_refuses_what_is_not_a_leg_difference(kwargs: dict) -> None:
    with pytest.raises(ModelError):
        Asymmetry(**kwargs)
