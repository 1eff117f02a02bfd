"""The keys of a device file, and the ranges its values must be in.

A device file (TOML, ``docs/device.md``) describes the exoskeleton as built: its joint ranges,
motors, footplate and frame masses (`exotraj.model.exoskeleton.Exoskeleton`). Each table has a
tuple of `exotraj.protocol.schema.Key`s, as a protocol's tables do; a key "required" in every
plane (``required_in=PLANES``) is required in the file. The ranges here catch unit slips (grams
written as kilograms, millimetres as metres, degrees per second as radians per second); the
device's own rules (a joint range holds the standing posture, the plates do not overlap) are
checked by `exotraj.protocol.device`.
"""

from __future__ import annotations

from exotraj.model.exoskeleton import JOINT_KINDS
from exotraj.protocol.rules import PLANES
from exotraj.protocol.schema import Key

__all__ = [
    "ANGLE_RANGE_DEG",
    "DAMPING_RANGE_NMS_RAD",
    "DEVICE_TOP_KEYS",
    "FOOTPLATE_KEYS",
    "FOOTPLATE_RANGE_M",
    "FRAME_KEYS",
    "FRAME_MASS_RANGE_KG",
    "FRAME_NAMES",
    "HIP_HOUSING_KEYS",
    "HOUSING_SIZE_RANGE_M",
    "JOINT_KEYS",
    "MOTOR_LAG_RANGE_S",
    "SPEED_RANGE_RAD_S",
    "TORQUE_RANGE_NM",
]

#: The exoskeleton's frame segments, as named in ``[frames]`` (`Exoskeleton` fields).
FRAME_NAMES = ("foot", "shank", "thigh", "pelvis")

#: A joint's end stops [deg]: a revolute joint of a leg turns less than half a turn either way.
ANGLE_RANGE_DEG = (-180.0, 180.0)
#: A motor's torque limit [N m]: above 2000 N m (ten times the default 200 N m, four times a
#: 200 kg patient's whole weight moment at a 0.25 m toe) it is a unit slip (N cm, N mm).
TORQUE_RANGE_NM = (0.0, 2000.0)
#: A motor's speed limit [rad/s]: above 50 rad/s (ten times the default; 480 rpm at the joint)
#: it is degrees per second written as radians per second (the default 4 rad/s is 229 deg/s).
SPEED_RANGE_RAD_S = (0.0, 50.0)
#: The motors' first-order lag [s]: above 1 s it is milliseconds written as seconds (a motor that
#: slow cannot react within a patient's fall, which takes about 1 s from the edge of the support).
MOTOR_LAG_RANGE_S = (0.0, 1.0)
#: Each leg joint's viscous friction [N m s/rad]: 0 (frictionless) .. 1000 (a joint that takes a
#: motor's 200 N m to turn at 0.2 rad/s; more would be a brake, not a joint).
DAMPING_RANGE_NMS_RAD = (0.0, 1000.0)
#: A frame segment's mass [kg]: 0 .. 100 kg (a heavier leg frame is grams written as kilograms).
FRAME_MASS_RANGE_KG = (0.0, 100.0)
#: Footplate dimensions [m]: a plate holds one shoe; above 0.5 m it is millimetres or centimetres
#: written as metres.
FOOTPLATE_RANGE_M = (0.0, 0.5)
#: The hip housing's size and offset [m] (a motor housing beside the hip, not a second pelvis).
HOUSING_SIZE_RANGE_M = (0.0, 0.5)

_REQUIRED = PLANES  # a device file has no plane: "required in every plane" is "required"

DEVICE_TOP_KEYS = (
    Key("name", "string", "an optional one-line name of the device (reported by the commands)"),
    Key("description", "string", "an optional one-line description"),
    Key("motor_time_constant_s", "number", "the motors' first-order lag [s], > 0 and <= 1",
        required_in=_REQUIRED),
    Key("joint_damping_nms_rad", "number",
        "each leg joint's viscous friction [N m s/rad], 0..1000", required_in=_REQUIRED),
    Key("footplate", "table", "the footplate { heel_m, toe_m, width_m, ankle_separation_m }",
        required_in=_REQUIRED),
    Key("frames", "table", f"the frame segments, one {{ mass_kg, ... }} each of "
        f"{', '.join(FRAME_NAMES)}", required_in=_REQUIRED),
    Key("joints", "table", "one { lower_deg, upper_deg, max_torque_nm, max_speed_rad_s } per "
        f"joint kind: {', '.join(JOINT_KINDS)}", required_in=_REQUIRED),
    Key("hip_housing", "table", "optional hip-pitch motor housing { pelvis_mass_fraction, "
        "lateral_offset_m, radius_m, width_m }"),
)

FOOTPLATE_KEYS = (
    Key("heel_m", "number", "how far the plate reaches behind the ankle axis [m], > 0",
        required_in=_REQUIRED),
    Key("toe_m", "number", "how far it reaches ahead of the ankle axis [m], > 0",
        required_in=_REQUIRED),
    Key("width_m", "number", "its full width, centred on the ankle [m], > 0",
        required_in=_REQUIRED),
    Key("ankle_separation_m", "number", "the lateral distance between the two ankle axes in "
        "double stance [m], more than width_m", required_in=_REQUIRED),
)

FRAME_KEYS = (
    Key("mass_kg", "number", "the frame segment's mass [kg], 0..100", required_in=_REQUIRED),
    Key("com_fraction", "number", "its COM along the segment from the lower joint, a fraction "
        "0..1 of the segment's length (default 0.5)"),
    Key("radius_of_gyration_fraction", "number", "its radius of gyration about its COM, a "
        "fraction 0..1 of the segment's length (default 0.3)"),
)

JOINT_KEYS = (
    Key("lower_deg", "number", "the lower end stop [deg], < 0 (standing, 0, is inside)",
        required_in=_REQUIRED),
    Key("upper_deg", "number", "the upper end stop [deg], > 0", required_in=_REQUIRED),
    Key("max_torque_nm", "number", "the motor's torque limit, one leg [N m], > 0",
        required_in=_REQUIRED),
    Key("max_speed_rad_s", "number", "the motor's speed limit [rad/s], > 0",
        required_in=_REQUIRED),
)

HIP_HOUSING_KEYS = (
    Key("pelvis_mass_fraction", "number", "each housing's share of the pelvis frame's mass, "
        "0 <= f < 0.5 (default 1/6)"),
    Key("lateral_offset_m", "number", "its centre outward of the hip joint centre [m], >= 0 "
        "(default 0)"),
    Key("radius_m", "number", "its cylinder's radius [m], > 0 (default 0.05)"),
    Key("width_m", "number", "its cylinder's width along the hip pitch axis [m], > 0 "
        "(default 0.06)"),
)
