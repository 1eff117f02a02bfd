"""The device as built: both legs, ten joints, rooted at the pelvis (``exotraj_device.urdf``).

The tree a robot stack (ROS 2 ``robot_state_publisher``, ``ros2_control``) expects of an
exoskeleton: the ``pelvis`` (HAT + pelvis frame, the root) with the ``shoulder`` frame above
it, and per side (``left``, ``right``) ``<side>_hip_roll`` -> ``<side>_hip`` (the hip housing)
-> ``<side>_hip_pitch`` -> ``<side>_thigh`` -> ``<side>_knee_pitch`` -> ``<side>_shank`` ->
``<side>_ankle_pitch`` -> ``<side>_ankle`` (the yoke) -> ``<side>_ankle_roll`` ->
``<side>_foot`` (with its footplate; origin at the ankle centre, the sole
``ankle_height_m`` below it). The joint names are the device's (``DEVICE_JOINT_NAMES``) and
their signs those of ``exotraj.model.exoskeleton`` on both sides: pitch > 0 flexes the hip and
dorsiflexes the ankle, knee < 0 flexes it, roll > 0 at the hip is abduction (the roll axes are
+x on the left, -x on the right).

The exercise models are reductions of this one: with both legs moved alike and the rolls at 0,
the paired sagittal model; with the stance leg's pitch joints and the free ankle at 0, the
single-stance frontal model (its stance foot on the ground). Every link is a rigid body of the
same masses (``tests/model/test_device_urdf.py`` checks the COG, gravity and mass matrix); the
one difference is the ankle yoke, which the sagittal model carries on its shanks (a sphere of
``ANKLE_YOKE_RADIUS_M`` whose own moment, 7e-5 kg m^2 by default, then turns with the shank).
Frames as in the exercise models: x forward, y left, z up, origin at the mid-hip point.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from exotraj.model.exoskeleton import Exoskeleton
from exotraj.model.patient import BodySegments, Patient
from exotraj.model.urdf import (
    UrdfModel,
    _Builder,
    _foot_inertia,
    _pelvis_less_housings,
    _segment,
    _shifted,
)
from exotraj.model.urdf_geometry import (
    ankle_yoke,
    check_physical,
    cylinder_between,
    foot_shapes,
    hip_housing,
    leg_lateral_m,
    segment_radius_m,
    trunk_shapes,
)

__all__ = ["DEVICE_JOINT_NAMES", "DEVICE_SIDES", "build_device_urdf"]

DEVICE_SIDES = ("left", "right")
_LEG_JOINTS = ("hip_roll", "hip_pitch", "knee_pitch", "ankle_pitch", "ankle_roll")
#: The ten joints of the device, in the device URDF's (and the ROS trajectory's) order.
DEVICE_JOINT_NAMES = tuple(f"{side}_{kind}" for side in DEVICE_SIDES for kind in _LEG_JOINTS)


def _hanging(inertia: pin.Inertia, down: np.ndarray, length_m: float) -> pin.Inertia:
    """A leg segment (COM measured up from its lower joint) hung from its upper joint along
    ``down``, a unit vector [m]."""
    return pin.Inertia(inertia.mass, down * (length_m - inertia.lever[2]), inertia.inertia)


def _add_leg(b: _Builder, body: BodySegments, exo: Exoskeleton, side_name: str) -> None:
    side = 1.0 if side_name == "left" else -1.0
    ankle_y, _, hip_y = leg_lateral_m(body, exo, side)
    shank_m, thigh_m = body.shank.length_m, body.thigh.length_m
    down = np.array([0.0, ankle_y - hip_y, -(shank_m + thigh_m)]) / (shank_m + thigh_m)
    roll_axis, pitch_axis = [side, 0.0, 0.0], [0.0, -1.0, 0.0]

    housing, housing_shape = hip_housing(exo, [0.0, side * exo.hip_housing.lateral_offset_m,
                                               0.0])
    b.link(f"{side_name}_hip", housing, [housing_shape])
    b.revolute(f"{side_name}_hip_roll", "pelvis", f"{side_name}_hip", [0.0, hip_y, 0.0],
               roll_axis, exo, paired=False)
    b.link(f"{side_name}_thigh", _hanging(_segment(body.thigh, exo.thigh), down, thigh_m),
           [cylinder_between([0, 0, 0], down * thigh_m, segment_radius_m(body, "thigh"))])
    b.revolute(f"{side_name}_hip_pitch", f"{side_name}_hip", f"{side_name}_thigh", [0, 0, 0],
               pitch_axis, exo, paired=False)
    yoke, yoke_shape = ankle_yoke(exo)
    shank = _hanging(_segment(body.shank, exo.shank), down, shank_m)
    b.link(f"{side_name}_shank",
           check_physical(f"{side_name}_shank", shank - _shifted(yoke, down * shank_m)),
           [cylinder_between([0, 0, 0], down * shank_m, segment_radius_m(body, "shank"))])
    b.revolute(f"{side_name}_knee_pitch", f"{side_name}_thigh", f"{side_name}_shank",
               down * thigh_m, pitch_axis, exo, paired=False)
    b.link(f"{side_name}_ankle", yoke, [yoke_shape])
    b.revolute(f"{side_name}_ankle_pitch", f"{side_name}_shank", f"{side_name}_ankle",
               down * shank_m, pitch_axis, exo, paired=False)
    b.link(f"{side_name}_foot", _foot_inertia(body, exo),
           foot_shapes(body, exo, [0.0, 0.0, -body.ankle_height_m]))
    b.revolute(f"{side_name}_ankle_roll", f"{side_name}_ankle", f"{side_name}_foot",
               [0, 0, 0], roll_axis, exo, paired=False)


def build_device_urdf(body: BodySegments | Patient, exo: Exoskeleton) -> UrdfModel:
    """The device as built, worn by the patient (see the module docstring)."""
    if isinstance(body, Patient):
        body = body.segments()
    b = _Builder("exotraj_device")
    outward = 0.5 * body.hip_separation_m + exo.hip_housing.lateral_offset_m
    b.link("pelvis", _pelvis_less_housings(body, exo, [0.0, 0.0, 0.0],
                                           [[0.0, outward, 0.0], [0.0, -outward, 0.0]]),
           trunk_shapes(body, exo))
    b.link("shoulder")
    b.fixed("shoulder_frame", "pelvis", "shoulder", [0.0, 0.0, body.hat.length_m])
    for side_name in DEVICE_SIDES:
        _add_leg(b, body, exo, side_name)
    return UrdfModel("device", b.xml(), body.total_mass_kg + exo.total_mass_kg)
