"""The keys of a device file, and the ranges its values must be in.

A device file (TOML, ``docs/device.md``) describes the exoskeleton as built: its joint ranges,
motors, footplate and frame masses (`exotraj.model.exoskeleton.Exoskeleton`). Each table has a
tuple of `exotraj.protocol.schema.Key`s, as a protocol's tables do, built here by `_number` and
`_table`; a key "required" in every plane (``required_in=PLANES``) is required in the file, and
a number's `Bounds` are checked by the protocol's `Checker`. The ranges catch unit slips (grams
written as kilograms, millimetres as metres, degrees per second as radians per second); the
device's own rules (a joint range holds the standing posture, the plates do not overlap) are
checked by `exotraj.protocol.device`.
"""

from __future__ import annotations

from exotraj.model.exoskeleton import JOINT_KINDS
from exotraj.protocol.rules import PLANES
from exotraj.protocol.schema import Bounds, Key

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


def _number(name: str, meaning: str, limits: tuple[float, float], unit: str, *,
            required: bool = True, low_ok: bool = True, detail: str = "") -> Key:
    """A number key of a device table, in ``limits`` (``low_ok``: the lower limit included;
    else the number must be > 0); ``detail``: why a number above the range is a slip."""
    return Key(name, "number", meaning, required_in=_REQUIRED if required else (),
               bounds=Bounds.of(limits, unit, positive=not low_ok, detail=detail))


def _table(name: str, meaning: str, *, required: bool = True) -> Key:
    return Key(name, "table", meaning, required_in=_REQUIRED if required else ())


_FRACTION = (0.0, 1.0)

DEVICE_TOP_KEYS = (
    Key("name", "string", "an optional one-line name of the device (reported by the commands)"),
    Key("description", "string", "an optional one-line description"),
    _number("motor_time_constant_s", "the motors' first-order lag [s], > 0 and <= 1",
            MOTOR_LAG_RANGE_S, "s", low_ok=False,
            detail="slower is milliseconds written as seconds"),
    _number("joint_damping_nms_rad", "each leg joint's viscous friction [N m s/rad], 0..1000",
            DAMPING_RANGE_NMS_RAD, "N m s/rad"),
    _table("footplate", "the footplate { heel_m, toe_m, width_m, ankle_separation_m }"),
    _table("frames", f"the frame segments, one {{ mass_kg, ... }} each of "
           f"{', '.join(FRAME_NAMES)}"),
    _table("joints", "one { lower_deg, upper_deg, max_torque_nm, max_speed_rad_s } per "
           f"joint kind: {', '.join(JOINT_KINDS)}"),
    _table("hip_housing", "optional hip-pitch motor housing { pelvis_mass_fraction, "
           "lateral_offset_m, radius_m, width_m }", required=False),
)

FOOTPLATE_KEYS = tuple(
    _number(name, meaning, FOOTPLATE_RANGE_M, "m", low_ok=False) for name, meaning in (
        ("heel_m", "how far the plate reaches behind the ankle axis [m], > 0"),
        ("toe_m", "how far it reaches ahead of the ankle axis [m], > 0"),
        ("width_m", "its full width, centred on the ankle [m], > 0"),
        ("ankle_separation_m", "the lateral distance between the two ankle axes in double "
         "stance [m], more than width_m")))

FRAME_KEYS = (
    _number("mass_kg", "the frame segment's mass [kg], 0..100", FRAME_MASS_RANGE_KG, "kg",
            detail="heavier is grams written as kilograms"),
    _number("com_fraction", "its COM along the segment from the lower joint, a fraction "
            "0..1 of the segment's length (default 0.5)", _FRACTION, "", required=False),
    _number("radius_of_gyration_fraction", "its radius of gyration about its COM, a "
            "fraction 0..1 of the segment's length (default 0.3)", _FRACTION, "",
            required=False),
)

JOINT_KEYS = (
    _number("lower_deg", "the lower end stop [deg], < 0 (standing, 0, is inside)",
            ANGLE_RANGE_DEG, "deg"),
    _number("upper_deg", "the upper end stop [deg], > 0", ANGLE_RANGE_DEG, "deg"),
    _number("max_torque_nm", "the motor's torque limit, one leg [N m], > 0", TORQUE_RANGE_NM,
            "N m", low_ok=False),
    _number("max_speed_rad_s", "the motor's speed limit [rad/s], > 0", SPEED_RANGE_RAD_S,
            "rad/s", low_ok=False,
            detail="faster is degrees per second written as radians per second"),
)

HIP_HOUSING_KEYS = (
    _number("pelvis_mass_fraction", "each housing's share of the pelvis frame's mass, "
            "0 <= f < 0.5 (default 1/6)", (0.0, 0.5), "", required=False),
    _number("lateral_offset_m", "its centre outward of the hip joint centre [m], >= 0 "
            "(default 0)", HOUSING_SIZE_RANGE_M, "m", required=False),
    _number("radius_m", "its cylinder's radius [m], > 0 (default 0.05)", HOUSING_SIZE_RANGE_M,
            "m", required=False, low_ok=False),
    _number("width_m", "its cylinder's width along the hip pitch axis [m], > 0 "
            "(default 0.06)", HOUSING_SIZE_RANGE_M, "m", required=False, low_ok=False),
)
