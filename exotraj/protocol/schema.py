"""The keys of a protocol file, and how problems with them are worded.

Each table of the file has a tuple of `Key`s: its name (with the unit as a suffix), the TOML
type it takes, what it means (quoted when it is missing), whether it is required, the planes
that accept it and, for a number with a fixed range, its `Bounds`. `problems/README.md`
documents the same keys for protocol authors. A device file's keys (`device_schema`) are
`Key`s too, checked by the same `exotraj.protocol.checker.Checker`.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from exotraj.protocol import rules
from exotraj.protocol.rules import PLANES, SEXES, STANCES, STRATEGIES, SUPPORTS, TABLES
from exotraj.protocol.seat import SAGITTAL_SUPPORTS, SEAT_HEIGHT_RANGE_M, SEAT_X_RANGE_M

__all__ = [
    "COMPLIANCE_KEYS",
    "KINDS",
    "PATIENT_KEYS",
    "PHASE_KEYS",
    "SEAT_KEYS",
    "TOP_LEVEL_KEYS",
    "Bounds",
    "Key",
    "closest",
    "did_you_mean",
    "format_choices",
    "format_range",
    "kind_of",
    "show",
]

#: TOML types a key can take, as worded in messages.
KINDS = {
    "string": "a string",
    "number": "a number",
    "boolean": "a boolean (true or false)",
    "table": "a table",
    "array of tables": "an array of tables ([[phases]])",
}


@dataclass(frozen=True, slots=True)
class Bounds:
    """The values a number key allows, as `Checker.number` words them.

    low, high: the closed range (None: any finite number); unit: shown in brackets;
    positive: > 0 is required first; what: the range's name in the message; detail: why a
    value outside is wrong, where the range alone does not say it.
    """

    low: float | None = None
    high: float | None = None
    unit: str = ""
    positive: bool = False
    what: str = "the allowed range"
    detail: str = ""

    @classmethod
    def of(cls, limits: tuple[float, float], unit: str = "", *, positive: bool = False,
           what: str = "the allowed range", detail: str = "") -> Bounds:
        """The bounds ``limits[0]..limits[1]`` (a range constant of the rules)."""
        return cls(limits[0], limits[1], unit, positive, what, detail)


@dataclass(frozen=True, slots=True)
class Key:
    """One key of a protocol (or device) table.

    kind: one of KINDS; meaning: what it states, with its unit or allowed values;
    required_in: the planes where it must be given; planes: the planes that accept it;
    bounds: for a number, what `Checker.checked_table` allows (None: checked by the caller).
    """

    name: str
    kind: str
    meaning: str
    required_in: tuple[str, ...] = ()
    planes: tuple[str, ...] = PLANES
    bounds: Bounds | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:  # a programming error in the tables below
            raise ValueError(f"Key {self.name!r}: kind {self.kind!r} is not one of {list(KINDS)}")
        if self.bounds is not None and self.kind != "number":
            raise ValueError(f"Key {self.name!r}: bounds are for numbers, not {self.kind!r}")


def _choices(values: Iterable[str]) -> str:
    return ", ".join(f'"{value}"' for value in values)


TOP_LEVEL_KEYS = (
    Key("name", "string", "the exercise name (the file stem: lowercase, digits, underscores)",
        required_in=PLANES),
    Key("description", "string", "a one-line summary for the catalogue", required_in=PLANES),
    Key("plane", "string", f"the plane of the exercise, one of {_choices(PLANES)}",
        required_in=PLANES),
    Key("stance", "string", f"the stance foot the weight moves to, one of {_choices(STANCES)}",
        required_in=("frontal",), planes=("frontal",)),
    Key("strategy", "string", f"the equilibrium strategy, one of {_choices(STRATEGIES)}",
        required_in=PLANES),
    Key("rate_hz", "number", "the output sample rate [Hz], 50..1000 (default 200)",
        bounds=Bounds.of(rules.RATE_RANGE_HZ, "Hz")),
    Key("compliance", "table", "one { stiffness_nm_rad, viscosity_nms_rad } per joint",
        required_in=PLANES),
    Key("patient", "table", "optional patient overrides (height_m, mass_kg, sex, table)"),
    Key("seat", "table", "optional chair of the \"seat\" phases (height_m, x_m)",
        planes=("sagittal",)),
    Key("phases", "array of tables", "the phases, in order ([[phases]] tables)",
        required_in=PLANES),
)

PHASE_KEYS = (
    Key("label", "string", "an optional one-line label"),
    Key("duration_s", "number", "the phase duration [s], a finite number > 0",
        required_in=PLANES, bounds=Bounds(unit="s", positive=True)),
    Key("start_posture_deg", "table",
        "first phase only: joint angles at t = 0 [deg], by URDF joint name"),
    Key("posture_deg", "table", "joint angles at the end of the phase [deg], by URDF joint name"),
    Key("start_zmp_target_m", "number", "first phase only: ZMP target along x at t = 0 [m]",
        planes=("sagittal",)),
    Key("zmp_target_m", "number", "ZMP target along x at the end of the phase [m]",
        planes=("sagittal",)),
    Key("start_zmp_target_y_m", "number", "first phase only: ZMP target along y at t = 0 [m]",
        planes=("frontal",)),
    Key("zmp_target_y_m", "number", "ZMP target along y at the end of the phase [m]",
        planes=("frontal",)),
    Key("support", "string", f"the support during the phase, frontal one of "
        f"{_choices(SUPPORTS)}, sagittal one of {_choices(SAGITTAL_SUPPORTS)} (default "
        '"feet"; "seat": sitting on the [seat])', required_in=("frontal",)),
    Key("foot_lift_m", "number", "free-foot height at the end of the phase [m]",
        planes=("frontal",)),
    Key("stop", "boolean", "true: the motion comes to rest at the end of the phase (default: "
        "a posture between two rest points is a way-point, passed with velocity)"),
)

_THERAPIST = "the therapist's range"

COMPLIANCE_KEYS = (
    Key("stiffness_nm_rad", "number", "the joint stiffness k_o [N m/rad], > 0",
        required_in=PLANES, bounds=Bounds.of(rules.STIFFNESS_RANGE_NM_RAD, "N m/rad",
                                             positive=True, what=_THERAPIST)),
    Key("viscosity_nms_rad", "number", "the joint viscosity beta_o [N m s/rad], > 0",
        required_in=PLANES, bounds=Bounds.of(rules.VISCOSITY_RANGE_NMS_RAD, "N m s/rad",
                                             positive=True, what=_THERAPIST)),
)

SEAT_KEYS = (
    Key("height_m", "number", "the seat's height above the floor [m], "
        f"{SEAT_HEIGHT_RANGE_M[0]:g}..{SEAT_HEIGHT_RANGE_M[1]:g} (default: the patient's knee "
        "height)", bounds=Bounds.of(SEAT_HEIGHT_RANGE_M, "m")),
    Key("x_m", "number", "where the thighs rest on the seat, from the ankle axis forward [m], "
        f"{SEAT_X_RANGE_M[0]:g}..{SEAT_X_RANGE_M[1]:g} (default: under the first seated "
        "posture)", bounds=Bounds.of(SEAT_X_RANGE_M, "m")),
)

PATIENT_KEYS = (
    Key("height_m", "number", "the patient's height [m], 1.0..2.3",
        bounds=Bounds.of(rules.HEIGHT_RANGE_M, "m")),
    Key("mass_kg", "number", "the patient's mass [kg], 20..250",
        bounds=Bounds.of(rules.MASS_RANGE_KG, "kg")),
    Key("sex", "string", f"one of {_choices(SEXES)}"),
    Key("table", "string", f"the anthropometric table, one of {_choices(TABLES)}"),
)


def show(value: object, limit: int = 60) -> str:
    """A value as it would be written in TOML (strings quoted), shortened to ``limit`` chars."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, str):
        text = '"' + value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    elif isinstance(value, float):
        text = "nan" if math.isnan(value) else repr(value)
    elif isinstance(value, dict):
        text = "{ " + ", ".join(f"{k} = {show(v, limit)}" for k, v in value.items()) + " }"
    elif isinstance(value, list):
        text = "[" + ", ".join(show(item, limit) for item in value) + "]"
    else:
        text = str(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def kind_of(value: object) -> str:
    """The TOML type of a parsed value, as worded in messages."""
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    return "a date/time"


def closest(word: str, choices: Sequence[str]) -> str | None:
    """The choice ``word`` most likely meant: the closest by difflib, else the first choice that
    starts with or contains it (``knee`` -> ``knee_pitch``); None if none is close."""
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    if close:
        return close[0]
    for choice in choices:
        if word and (choice.startswith(word) or word in choice):
            return choice
    return None


def did_you_mean(word: str, choices: Sequence[str]) -> str:
    """' (did you mean "x"?)' for the `closest` of ``choices``, or '' if none is close."""
    match = closest(word, choices)
    return f' (did you mean "{match}"?)' if match else ""


def format_choices(values: Iterable[str]) -> str:
    """'"a", "b"': allowed string values as written in TOML."""
    return _choices(values)


def format_range(low: float, high: float, unit: str = "") -> str:
    """'low..high unit', with numbers in their shortest form."""
    return f"{low:g}..{high:g}" + (f" {unit}" if unit else "")
