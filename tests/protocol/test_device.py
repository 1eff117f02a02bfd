"""Device files: the shipped default is ``Exoskeleton()``, degrees become radians, a written
device reads back equal, and a bad file is reported whole (file, key, value, what is allowed)."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import pytest

from exotraj.model.exoskeleton import Exoskeleton, Footplate, FrameSegment, HipHousing, JointSpec
from exotraj.protocol.device import (
    DeviceError,
    check_device_file,
    default_device_file,
    device_toml,
    load_device,
    parse_device,
)

DEFAULT_TEXT = default_device_file().read_text(encoding="utf-8")


def _variant(tmp_path: Path, *replacements: tuple[str, str], name: str = "device") -> Path:
    """The shipped default file with each (old, new) replaced once, written to tmp_path."""
    text = DEFAULT_TEXT
    for old, new in replacements:
        assert text.count(old) == 1, old  # the edit hits the one line meant
        text = text.replace(old, new)
    path = tmp_path / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_the_shipped_default_device_is_the_built_in_one() -> None:
    """Every value of the file is the dataclass default (== compares all of them exactly)."""
    assert load_device(default_device_file()) == Exoskeleton()


def test_angles_are_degrees_in_the_file_and_radians_inside(tmp_path: Path) -> None:
    path = _variant(tmp_path, ("knee_pitch = { lower_deg = -120, upper_deg = 5,",
                               "knee_pitch = { lower_deg = -100.5, upper_deg = 3,"))
    knee = load_device(path).joint("knee_pitch")
    assert knee.lower_rad == math.radians(-100.5) and knee.upper_rad == math.radians(3.0)


def test_a_written_device_reads_back_equal() -> None:
    """``device_toml`` (the device.toml of output folders) of a device unlike the default in
    every field parses back equal: the limits in degrees to 12 digits (1e-12 rad, below the
    range tolerance), every other number exactly."""
    odd = Exoskeleton(
        foot=FrameSegment(0.8, 0.45, 0.25), shank=FrameSegment(2.3), thigh=FrameSegment(2.9, 0.4),
        pelvis=FrameSegment(7.1, 0.25, 0.35),
        footplate=Footplate(0.06, 0.22, 0.11, 0.24),
        joints={"ankle_pitch": JointSpec(math.radians(-35.0), math.radians(28.0), 120.0, 3.5),
                "ankle_roll": JointSpec(-0.4, 0.4, 130.0, 3.0),
                "knee_pitch": JointSpec(math.radians(-110.0), math.radians(4.0), 180.0, 4.5),
                "hip_pitch": JointSpec(math.radians(-25.0), math.radians(120.0), 190.0, 4.8),
                "hip_roll": JointSpec(math.radians(-28.0), math.radians(28.0), 170.0, 3.9)},
        joint_damping_nms_rad=3.1, motor_time_constant_s=0.015,
        hip_housing=HipHousing(0.2, 0.02, 0.045, 0.07))
    back = parse_device(tomllib.loads(device_toml(odd, "odd", "a test device")), "<test>")
    roll = back.joint("ankle_roll")
    assert abs(roll.lower_rad + 0.4) < 1e-12 and abs(roll.upper_rad - 0.4) < 1e-12
    rounded = {kind: spec for kind, spec in odd.joints.items() if kind != "ankle_roll"}
    rounded["ankle_roll"] = roll
    assert back == Exoskeleton(**{f: getattr(odd, f) for f in (
        "foot", "shank", "thigh", "pelvis", "footplate", "joint_damping_nms_rad",
        "motor_time_constant_s", "hip_housing")}, joints=rounded)
    assert parse_device(tomllib.loads(device_toml(Exoskeleton())), "<test>") == Exoskeleton()


#: (old, new, the message's key path and its words): one problem each.
BAD = [
    ("upper_deg = 5, max_torque_nm = 200,", "upper_deg = 5, max_torque_nm = -80,",
     r"joints\.knee_pitch\.max_torque_nm = -80 is not allowed: expected a number > 0 \[N m\]"),
    ("hip_roll = { lower_deg = -30, upper_deg = 30, max_torque_nm = 200, max_speed_rad_s = 4.0",
     "hip_roll = { lower_deg = -30, upper_deg = 30, max_torque_nm = 200, max_speed_rad_s = 229",
     r"joints\.hip_roll\.max_speed_rad_s = 229 is outside the allowed range 0\.\.50 rad/s "
     r"\(faster is degrees per second"),
    ("ankle_roll = { lower_deg = -25", "ankle_roll = { lower_deg = 5",
     r"joints\.ankle_roll\.lower_deg = 5\.0 is not allowed: expected a limit < 0 deg"),
    ("toe_m = 0.25 ", "toe = 0.25 ",
     r'footplate\.toe = 0\.25 is not a key of the footplate table \(did you mean "toe_m"\?\)'),
    ("width_m = 0.10 ", "width_m = 0.25 ",
     r"footplate\.ankle_separation_m = 0\.2 is not allowed: expected more than width_m = 0\.25"),
    ("motor_time_constant_s = 0.01", "motor_time_constant_s = 10",
     r"motor_time_constant_s = 10 is outside the allowed range 0\.\.1 s \(slower is milli"),
    ("thigh = { mass_kg = 3.0 }", "thigh = { mass_kg = 3000.0 }",
     r"frames\.thigh\.mass_kg = 3000\.0 is outside the allowed range 0\.\.100 kg"),
    ("shank = { mass_kg = 2.0 }\n", "",
     r"frames\.shank is missing: a frame segment \{ mass_kg"),
    ("hip_roll = { lower_deg = -30, upper_deg = 30, max_torque_nm = 200, max_speed_rad_s = 4.0 }",
     'hip_roll = "strong"',
     r"joints\.hip_roll = \"strong\" has the wrong type: expected a table, got a string"),
    ("pelvis_mass_fraction = 0.16666666666666666", "pelvis_mass_fraction = 0.5",
     r"hip_housing\.pelvis_mass_fraction = 0\.5 is not allowed: expected less than 0\.5"),
    ("joint_damping_nms_rad = 2.5", "joint_damping_nm = 2.5",
     r'joint_damping_nm = 2\.5 is not a key of a device file \(did you mean '
     r'"joint_damping_nms_rad"\?\)'),
]


@pytest.mark.parametrize(("old", "new", "match"), BAD, ids=[m[:30] for *_, m in BAD])
def test_a_bad_device_names_the_file_and_the_key(old: str, new: str, match: str,
                                                 tmp_path: Path) -> None:
    path = _variant(tmp_path, (old, new))
    with pytest.raises(DeviceError, match=f"{path}: {match}"):
        load_device(path)


def test_every_problem_of_a_file_is_reported_at_once(tmp_path: Path) -> None:
    """Four problems in two tables: four lines, each a `Problem` with its key and value (the
    numbers first, then the ranges that need both ends)."""
    path = _variant(tmp_path, *((old, new) for old, new, _ in BAD[:3]), ("toe_m = 0.25 ",
                                                                         "toe_m = -0.25 "))
    device, problems = check_device_file(path)
    assert device is None
    assert [p.key for p in problems] == ["footplate.toe_m", "joints.knee_pitch.max_torque_nm",
                                         "joints.hip_roll.max_speed_rad_s",
                                         "joints.ankle_roll.lower_deg"]
    assert [p.value for p in problems] == [-0.25, -80, 229, 5]
    assert all(p.message.startswith(f"{path}: {p.key} ") for p in problems)


@pytest.mark.parametrize(("text", "match"), [
    ("name = [", "TOML syntax error"), (b"\xff\xfe", "is not UTF-8 text"),
])
def test_an_unreadable_device_file_is_one_problem(text: str | bytes, match: str,
                                                  tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_bytes(text.encode() if isinstance(text, str) else text)
    with pytest.raises(DeviceError, match=f"{path}: {match}"):
        load_device(path)
    assert check_device_file(tmp_path / "absent.toml")[1][0].text.startswith("cannot be read")
