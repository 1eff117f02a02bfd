"""Device files -> `Exoskeleton`: read the TOML, check all of it, build the device.

A device file describes the exoskeleton as built (``docs/device.md``): its joint ranges, motor
torques, speeds and lag, footplate and frame masses. It is the one source of limits of every
command that takes ``--device FILE``: the protocol checks, the planner, the simulation's checks,
the controllers' design and every exported file take the `Exoskeleton` it gives. As a protocol,
a file is validated whole: every problem at once, one line each, naming the file, the key path,
the value and what is allowed, e.g.

    devices/light.toml: joints.knee_pitch.max_torque_nm = -80 is not allowed: expected a number
    > 0 [N m]

Angles are degrees in the file (``lower_deg``) and radians in the `Exoskeleton`; every other
value is SI with its unit in the key's name. The shipped default device
(`default_device_file`) loads equal to ``Exoskeleton()``.
"""

from __future__ import annotations

import importlib.resources
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from exotraj.errors import ExotrajError, ProtocolError
from exotraj.model.exoskeleton import (
    JOINT_KINDS,
    Exoskeleton,
    Footplate,
    FrameSegment,
    HipHousing,
    JointSpec,
)
from exotraj.protocol.checker import Checker
from exotraj.protocol.device_schema import (
    DEVICE_TOP_KEYS,
    FOOTPLATE_KEYS,
    FRAME_KEYS,
    FRAME_NAMES,
    HIP_HOUSING_KEYS,
    JOINT_KEYS,
)
from exotraj.protocol.problem import Problem
from exotraj.protocol.rules import PLANES
from exotraj.protocol.schema import Key, kind_of, show
from exotraj.protocol.toml_file import read_toml

__all__ = ["DeviceError", "check_device_file", "default_device_file", "device_toml",
           "load_device", "parse_device"]


class DeviceError(ProtocolError):
    """A device file is invalid; ``problems`` one line per problem, ``details`` the `Problem`s."""


def default_device_file() -> Path:
    """The shipped device file of the default exoskeleton (``exotraj/data/devices/``)."""
    path = importlib.resources.files("exotraj").joinpath("data", "devices", "default.toml")
    if not isinstance(path, Path) or not path.is_file():
        raise ExotrajError(f"the shipped device file is missing: {path}; reinstall exotraj")
    return path


def load_device(path: str | os.PathLike[str]) -> Exoskeleton:
    """Read, validate and build the device in the TOML file ``path``; DeviceError listing every
    problem, each line starting with ``path`` as given."""
    return parse_device(read_toml(path, "a UTF-8 TOML device file", DeviceError), os.fspath(path))


def check_device_file(path: str | os.PathLike[str]
                      ) -> tuple[Exoskeleton | None, tuple[Problem, ...]]:
    """The device of the file ``path`` and its problems: (device, ()) if it is valid, else
    (None, every problem)."""
    try:
        return load_device(path), ()
    except DeviceError as err:
        return None, tuple(d for d in err.details if isinstance(d, Problem))


def parse_device(mapping: Mapping[str, Any], source: str) -> Exoskeleton:
    """Validate the parsed TOML ``mapping`` of a device and build its `Exoskeleton` (``source``
    names it in messages). Raises DeviceError listing every problem."""
    checker = _DeviceChecker(source, Exoskeleton())
    checked = checker.check_device(mapping)
    if checker.problems or checked is None:
        raise DeviceError(checker.messages, checker.problems)
    try:
        return _build(checked)
    except ExotrajError as err:  # the mapping passed every check: a gap between the two
        gap = Problem(source, "", None, "", f"is not a device exotraj can build: {err}")
        raise DeviceError([gap.message], [gap]) from err


@dataclass(frozen=True, slots=True)
class _CheckedDevice:
    """The checked values of one device file, as written (angles in degrees)."""

    top: dict[str, Any]
    footplate: dict[str, Any]
    frames: dict[str, dict[str, Any]]
    joints: dict[str, dict[str, Any]]
    hip_housing: dict[str, Any]


@dataclass(slots=True)
class _DeviceChecker(Checker):
    """Walks one parsed device file (`Checker` for the generic checks)."""

    def check_device(self, mapping: Mapping[str, Any]) -> _CheckedDevice | None:
        if not isinstance(mapping, Mapping):
            self.add("", f"is not a TOML table of keys: got {kind_of(mapping)}", None,
                     "a TOML table of keys")
            return None
        top = self.typed_table("", mapping, DEVICE_TOP_KEYS, "a device file")
        for name in ("name", "description"):
            if name in top:
                self.one_line(name, top[name], empty_ok=False)
        self.check_bounds("", top, DEVICE_TOP_KEYS)
        footplate = self.sub_table("footplate", top.get("footplate"), FOOTPLATE_KEYS,
                                   "the footplate table")
        if all(isinstance(footplate.get(k), float) for k in ("width_m", "ankle_separation_m")) \
                and footplate["ankle_separation_m"] <= footplate["width_m"]:
            value = footplate["ankle_separation_m"]
            self.add("footplate.ankle_separation_m", f"= {show(value)} is not allowed: expected "
                     f"more than width_m = {show(footplate['width_m'])} (the two footplates "
                     "would overlap)", value, f"> {footplate['width_m']:g} m")
        frames = self.named_tables("frames", top.get("frames"), FRAME_NAMES, FRAME_KEYS,
                                   "a frame segment")
        joints = self.named_tables("joints", top.get("joints"), JOINT_KINDS, JOINT_KEYS,
                                   "a joint")
        for kind, joint in joints.items():
            self.check_range(f"joints.{kind}", joint)
        housing = self.sub_table("hip_housing", top.get("hip_housing", {}), HIP_HOUSING_KEYS,
                                 "the hip housing table")
        fraction = housing.get("pelvis_mass_fraction")
        if isinstance(fraction, float) and fraction >= 0.5:
            self.add("hip_housing.pelvis_mass_fraction", f"= {show(fraction)} is not allowed: "
                     "expected less than 0.5 (two housings are part of the pelvis frame)",
                     fraction, "0 <= f < 0.5")
        return _CheckedDevice(top, footplate, frames, joints, housing)

    def sub_table(self, path: str, table: Any, keys: tuple[Key, ...], what: str
                  ) -> dict[str, Any]:
        """The typed, range-checked entries of the table at ``path`` ({} if it is absent)."""
        return {} if table is None else self.checked_table(path, table, keys, what)

    def named_tables(self, path: str, table: Any, names: tuple[str, ...],
                     keys: tuple[Key, ...], what: str) -> dict[str, dict[str, Any]]:
        """``[frames]`` / ``[joints]``: one sub-table per name, every name required."""
        if table is None:
            return {}
        entries = tuple(Key(name, "table", f"{what} {{ {', '.join(k.name for k in keys)} }}",
                            required_in=PLANES) for name in names)
        typed = self.typed_table(path, table, entries, f"the {path} table")
        return {name: self.sub_table(f"{path}.{name}", entry, keys, what)
                for name, entry in typed.items()}

    def check_range(self, path: str, joint: dict[str, Any]) -> None:
        """A joint range holds the standing posture (0, every model's reference posture)."""
        for name, ok, allowed in (("lower_deg", lambda v: v < 0.0, "< 0"),
                                  ("upper_deg", lambda v: v > 0.0, "> 0")):
            value = joint.get(name)
            if isinstance(value, float) and not ok(value):
                self.add(f"{path}.{name}", f"= {show(value)} is not allowed: expected a limit "
                         f"{allowed} deg (standing, all joints at 0, is inside every range)",
                         value, f"{allowed} deg")


def _build(checked: _CheckedDevice) -> Exoskeleton:
    """The `Exoskeleton` of a file that passed the checks (degrees -> radians)."""
    frames = {name: FrameSegment(**entry) for name, entry in checked.frames.items()}
    joints = {kind: JointSpec(math.radians(entry["lower_deg"]), math.radians(entry["upper_deg"]),
                              entry["max_torque_nm"], entry["max_speed_rad_s"])
              for kind, entry in checked.joints.items()}
    top = checked.top
    return Exoskeleton(**frames, footplate=Footplate(**checked.footplate), joints=joints,
                       joint_damping_nms_rad=top["joint_damping_nms_rad"],
                       motor_time_constant_s=top["motor_time_constant_s"],
                       hip_housing=HipHousing(**checked.hip_housing))


def _toml_number(value: float) -> str:
    """A float as TOML reads it back exactly (``repr``: the shortest round-tripping form)."""
    return repr(float(value))


def _toml_degrees(angle_rad: float) -> str:
    """An angle [rad] in degrees, to 12 significant digits: a limit written in round degrees
    reads back as the same double (``math.radians`` of the rounded value), any other within
    1e-12 of it, far below ``JOINT_RANGE_TOLERANCE_RAD``."""
    return repr(float(f"{math.degrees(angle_rad):.12g}"))


def device_toml(exoskeleton: Exoskeleton, name: str = "", description: str = "") -> str:
    """The device file of ``exoskeleton``: what `parse_device` reads back equal to it (the file
    that exotraj writes into an output folder, ``device.toml``)."""
    lines = [f"name = {show(name, 10**6)}"] if name else []
    lines += [f"description = {show(description, 10**6)}"] if description else []
    lines += [f"motor_time_constant_s = {_toml_number(exoskeleton.motor_time_constant_s)}",
              f"joint_damping_nms_rad = {_toml_number(exoskeleton.joint_damping_nms_rad)}",
              "", "[footplate]"]
    plate = exoskeleton.footplate
    lines += [f"{key.name} = {_toml_number(getattr(plate, key.name))}" for key in FOOTPLATE_KEYS]
    lines += ["", "[frames]"]
    for frame in FRAME_NAMES:
        segment = getattr(exoskeleton, frame)
        entries = ", ".join(f"{key.name} = {_toml_number(getattr(segment, key.name))}"
                            for key in FRAME_KEYS)
        lines.append(f"{frame} = {{ {entries} }}")
    lines += ["", "[joints]"]
    for kind in JOINT_KINDS:
        spec = exoskeleton.joint(kind)
        lines.append(f"{kind} = {{ lower_deg = {_toml_degrees(spec.lower_rad)}, upper_deg = "
                     f"{_toml_degrees(spec.upper_rad)}, max_torque_nm = "
                     f"{_toml_number(spec.max_torque_nm)}, max_speed_rad_s = "
                     f"{_toml_number(spec.max_speed_rad_s)} }}")
    lines += ["", "[hip_housing]"]
    housing = exoskeleton.hip_housing
    lines += [f"{key.name} = {_toml_number(getattr(housing, key.name))}"
              for key in HIP_HOUSING_KEYS]
    return "\n".join(lines) + "\n"
