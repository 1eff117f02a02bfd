"""The rules a protocol follows: allowed sets, ranges, the joints of each plane.

Shared by the dataclasses of `exotraj.protocol.protocol` and the file checks of
`exotraj.protocol.validate`, so each rule is stated once.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from typing import Any

import numpy as np

from exotraj.arrays import read_only
from exotraj.errors import ProtocolError
from exotraj.model.exoskeleton import Exoskeleton, Footplate, within_joint_range

__all__ = [
    "DEFAULT_RATE_HZ",
    "FOOT_LIFT_RANGE_M",
    "HEIGHT_RANGE_M",
    "MASS_RANGE_KG",
    "MAX_DURATION_S",
    "NAME_PATTERN",
    "PLANES",
    "RATE_RANGE_HZ",
    "SAGITTAL_JOINTS",
    "SEXES",
    "STANCES",
    "STIFFNESS_RANGE_NM_RAD",
    "STRATEGIES",
    "SUPPORTS",
    "TABLES",
    "VISCOSITY_RANGE_NMS_RAD",
    "check_choice",
    "check_number",
    "check_one_line",
    "duration_problem",
    "frozen_array",
    "in_joint_range",
    "is_number",
    "name_stem_problem",
    "plane_joint_names",
    "posture_pairs",
    "support_region_m",
]

PLANES = ("sagittal", "frontal")
STANCES = ("right", "left")
#: Equilibrium strategies the COG-Jacobian redundancy can enforce ([0110]).
STRATEGIES = ("ankle", "hip")
#: Frontal support phases: both feet on their footplates, or the stance foot only.
SUPPORTS = ("double", "single")
#: The same sets and ranges as `exotraj.model.patient.Patient`.
SEXES = ("male", "female")
TABLES = ("winter", "deleva")
HEIGHT_RANGE_M = (1.0, 2.3)
MASS_RANGE_KG = (20.0, 250.0)
#: Output sample rate [Hz]: trajectory layers run at 100-500 Hz, joint loops up to 1 kHz.
DEFAULT_RATE_HZ = 200.0
RATE_RANGE_HZ = (50.0, 1000.0)
#: Free-foot lift [m]: the step machine raises it about 0.1 m ([0092]); more than 0.25 m is no
#: longer a rehabilitation step for a foot bound to a footplate.
FOOT_LIFT_RANGE_M = (0.0, 0.25)
#: An exercise name is also its file stem and the stem of its outputs.
NAME_PATTERN = re.compile(r"[a-z][a-z0-9_]*")
#: The paired-leg joints of the sagittal model, from the ground up ([0024]).
SAGITTAL_JOINTS = ("ankle_pitch", "knee_pitch", "hip_pitch")
#: The therapist's range of a joint's stiffness k_o [N m/rad], from the device: above 1e5, the
#: encoders' 1e-3 rad resolution alone asks 100 N m, half a motor's 200 N m, so a stiffer joint
#: is a rigid position hold that only feeds sensor noise to the motor; below 1, a patient's
#: 1 N m (less than a foot's own weight moment) moves the joint 1 rad, half the knee's range:
#: the reference no longer holds any posture. (At 1e12 or 1e-12 the admittance's states
#: overflow in simulation.)
STIFFNESS_RANGE_NM_RAD = (1.0, 1e5)
#: The therapist's range of a joint's viscosity beta_o [N m s/rad]: above 1e4, moving a joint
#: at 0.02 rad/s (about 1 deg/s) takes 200 N m, a motor's limit, so the patient could not move
#: it at all; below 0.1, the viscosity is 25 times under the device's own joint friction
#: (2.5 N m s/rad, `Exoskeleton.joint_damping_nms_rad`) and cannot be felt.
VISCOSITY_RANGE_NMS_RAD = (0.1, 1e4)
#: Longest exercise [s]: one hour. A protocol longer than 30 s is planned in windows joined
#: at rest (`exotraj.reference.windows`), so planning time and memory grow linearly with the
#: duration: an hour of a repeated sit-stand cycle plans in under 1 GB (benchmarks/
#: bench_plan.py); a longer session is a sequence of exercises (write one file each).
MAX_DURATION_S = 3600.0


def plane_joint_names(plane: str, stance: str | None = None) -> tuple[str, ...]:
    """The URDF joint names a protocol in ``plane`` moves, in the model's order.

    Sagittal: the paired joints (stance must be None). Frontal (the step machine model,
    [0087]): the stance ankle and both hips in roll, then the free hip and knee in pitch.
    """
    if plane == "sagittal" and stance is None:
        return SAGITTAL_JOINTS
    if plane == "frontal" and stance in STANCES:
        free = "left" if stance == "right" else "right"
        return (f"{stance}_ankle_roll", f"{stance}_hip_roll", f"{free}_hip_roll",
                f"{free}_hip_pitch", f"{free}_knee_pitch")
    raise ProtocolError([f"plane_joint_names({plane!r}, {stance!r}): expected plane 'sagittal' "
                         f"with stance None, or plane 'frontal' with stance in {STANCES}"])


def support_region_m(footplate: Footplate, plane: str, stance: str | None = None,
                     support: str | None = None) -> tuple[float, float, str]:
    """Where the ZMP may be: (low, high) [m] along the plane's axis, and what that region is.

    Sagittal: the footplate along x from the ankle, (-heel, +toe). Frontal, y from the midpoint
    between the ankles (right ankle at -ankle_separation/2): "double" support spans the outer
    edges of both footplates; "single" support the stance footplate's width around its ankle.
    """
    if plane == "sagittal":
        low, high = footplate.sagittal_support_m
        return low, high, "the footplate along x, ankle at 0"
    half_separation, half_width = 0.5 * footplate.ankle_separation_m, footplate.frontal_half_width_m
    if plane == "frontal" and support == "double":
        edge = half_separation + half_width
        return -edge, edge, "double stance: between the outer edges of the two footplates"
    if plane == "frontal" and support == "single" and stance in STANCES:
        ankle_y = -half_separation if stance == "right" else half_separation
        return (ankle_y - half_width, ankle_y + half_width,
                f"single stance on the {stance} footplate, ankle at y = {ankle_y:g}")
    raise ProtocolError([f"support_region_m: plane {plane!r}, stance {stance!r}, support "
                         f"{support!r}: expected 'sagittal', or 'frontal' with a stance in "
                         f"{STANCES} and a support in {SUPPORTS}"])


def in_joint_range(exoskeleton: Exoskeleton, joint: str, angle_rad: float) -> bool:
    """True if ``angle_rad`` is inside the device's range of the URDF joint ``joint``, limits
    included (`exotraj.model.exoskeleton.within_joint_range`: the one range rule)."""
    spec = exoskeleton.joint(joint)
    return bool(within_joint_range(angle_rad, spec.lower_rad, spec.upper_rad))


def name_stem_problem(name: object, stem: str) -> str | None:
    """The problem text if the exercise ``name`` is not its file ``stem`` (problems/README.md:
    the file name is the exercise's name plus .toml), else None."""
    if name == stem:
        return None
    shown = f'"{name}"' if isinstance(name, str) else repr(name)
    rename = f"rename the file to {name}.toml or " if isinstance(name, str) else ""
    return (f'= {shown} is not allowed: expected "{stem}", the file stem ({rename}set '
            f'name = "{stem}")')


def duration_problem(duration_s: float) -> str | None:
    """The problem text if an exercise of ``duration_s`` [s] is longer than MAX_DURATION_S."""
    if duration_s <= MAX_DURATION_S:
        return None
    return (f"last {duration_s:g} s in all (the sum of their duration_s), above the maximum "
            f"{MAX_DURATION_S:g} s (an hour, the longest plan measured within 1 GB of "
            f"memory); split it into exercises of at most {MAX_DURATION_S:g} s")


def is_number(value: Any) -> bool:
    """True for a TOML/Python int or float (booleans are not numbers here)."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def check_number(problems: list[str], key: str, value: Any, *, low: float | None = None,
                 high: float | None = None, positive: bool = False, unit: str = "") -> None:
    """Append a problem unless ``value`` is a finite number, > 0 if ``positive``, in low..high."""
    suffix = f" {unit}" if unit else ""
    if not is_number(value) or not math.isfinite(value):
        problems.append(f"{key} = {value!r} is invalid: expected a finite number{suffix}")
    elif positive and value <= 0:
        problems.append(f"{key} = {value!r} is invalid: expected a number > 0{suffix}")
    elif low is not None and high is not None and not low <= value <= high:
        problems.append(f"{key} = {value!r} is outside {low:g}..{high:g}{suffix}")


def check_choice(problems: list[str], key: str, value: Any, allowed: Iterable[str]) -> None:
    """Append a problem unless ``value`` is one of ``allowed``."""
    allowed = tuple(allowed)
    if value not in allowed:
        problems.append(f"{key} = {value!r} is not allowed: expected one of {allowed}")


def check_one_line(problems: list[str], key: str, value: Any, *, empty_ok: bool) -> None:
    """Append a problem unless ``value`` is a string of one line (not blank unless empty_ok)."""
    if not isinstance(value, str) or "\n" in value or (not empty_ok and not value.strip()):
        need = "a one-line string" + ("" if empty_ok else ", not empty")
        problems.append(f"{key} = {value!r} is invalid: expected {need}")


def posture_pairs(problems: list[str], key: str, value: Any) -> tuple[tuple[str, float], ...]:
    """Normalise a posture (pairs, or a mapping joint name -> angle [rad]) to a tuple of pairs."""
    try:
        pairs = tuple(dict(value).items())
    except (TypeError, ValueError):
        problems.append(f"{key} = {value!r} is invalid: expected (joint name, angle [rad]) pairs")
        return ()
    if len(pairs) != len(tuple(value)):
        problems.append(f"{key} = {value!r} names a joint twice")
    for name, angle in pairs:
        if not isinstance(name, str):
            problems.append(f"{key}: joint name {name!r} is invalid: expected a string")
        check_number(problems, f"{key}[{name!r}]", angle, unit="[rad]")
    return tuple((name, float(angle) if is_number(angle) else angle) for name, angle in pairs)


def frozen_array(values: Iterable[float] | Iterable[Iterable[float]]) -> np.ndarray:
    """A new read-only float array of ``values``."""
    return read_only(values)
