"""Checking one parsed protocol file against the key tables and a device.

`check_mapping` walks the parsed TOML once and collects one line per problem, naming the file,
the key path, the value and what is allowed; where a problem hides a value that later checks
need (e.g. an invalid stance hides the joint names), those checks are skipped rather than
guessed. What passes is returned as a `CheckedFile`: the file's own values, units as written
(degrees), ready for `exotraj.protocol.load` to build the `Protocol`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from exotraj.model.exoskeleton import Exoskeleton
from exotraj.protocol.rules import (
    FOOT_LIFT_RANGE_M,
    HEIGHT_RANGE_M,
    MASS_RANGE_KG,
    NAME_PATTERN,
    PLANES,
    RATE_RANGE_HZ,
    SEXES,
    STANCES,
    STRATEGIES,
    SUPPORTS,
    TABLES,
    plane_joint_names,
    support_region_m,
)
from exotraj.protocol.schema import (
    COMPLIANCE_KEYS,
    KINDS,
    PATIENT_KEYS,
    PHASE_KEYS,
    TOP_LEVEL_KEYS,
    Key,
    closest,
    did_you_mean,
    format_choices,
    format_range,
    kind_of,
    show,
)

__all__ = ["CheckedFile", "check_mapping"]

#: Slack on joint-range bounds [rad]: a keyframe written exactly at a limit in degrees must pass
#: after the degree -> radian conversion of both.
_RANGE_SLACK_RAD = 1e-9


@dataclass(frozen=True, slots=True)
class CheckedFile:
    """The checked values of one file, as written (angles in degrees); only built if valid.

    top: the top-level keys; compliance: joint -> {stiffness_nm_rad, viscosity_nms_rad};
    patient: the [patient] keys; phases: each phase's keys.
    """

    top: dict[str, Any]
    compliance: dict[str, dict[str, Any]]
    patient: dict[str, Any]
    phases: list[dict[str, Any]]


def check_mapping(mapping: Mapping[str, Any], source: str,
                  exoskeleton: Exoskeleton) -> tuple[CheckedFile | None, list[str]]:
    """Check a parsed protocol file; return its values (None if unusable) and its problems."""
    checker = _Checker(source, exoskeleton)
    checked = checker.check_protocol(mapping)
    return checked, checker.problems


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _has_kind(value: Any, kind: str) -> bool:
    if kind == "string":
        return isinstance(value, str)
    if kind == "number":
        return isinstance(value, int | float) and not isinstance(value, bool)
    if kind == "table":
        return isinstance(value, dict)
    return isinstance(value, list)  # "array of tables": the items are checked by the caller


@dataclass(slots=True)
class _State:
    """What the reference holds at the start of a phase; None where a problem hides it."""

    posture_deg: dict[str, float | None]
    zmp_m: float | None = 0.0
    foot_lift_m: float | None = 0.0
    support: str | None = None


@dataclass(slots=True)
class _Checker:
    """Walks one parsed file, collecting one line per problem."""

    source: str
    exoskeleton: Exoskeleton
    problems: list[str] = field(default_factory=list)
    plane: str | None = None
    stance: str | None = None
    joints: tuple[str, ...] | None = None

    def add(self, key_path: str, text: str) -> None:
        self.problems.append(f"{self.source}: {key_path} {text}" if key_path
                             else f"{self.source}: {text}")

    # -- generic ----------------------------------------------------------------------------

    def typed_table(self, path: str, table: Mapping[str, Any], keys: tuple[Key, ...],
                    what: str) -> dict[str, Any]:
        """The entries of ``table`` that are known keys of the right type; report the rest."""
        by_name = {key.name: key for key in keys}
        accepted = [key.name for key in keys if self.plane is None or self.plane in key.planes]
        typed: dict[str, Any] = {}
        for name, value in table.items():
            key = by_name.get(name)
            if key is None or name not in accepted:
                match = closest(name, accepted)
                hints = ([f'it is for plane = "{key.planes[0]}"'] if key is not None else []) + (
                    [f'did you mean "{match}"?'] if match else [])
                hint = f" ({'; '.join(hints)})" if hints else ""
                self.add(_join(path, name), f"= {show(value)} is not a key of {what}{hint}; "
                         f"allowed: {', '.join(accepted)}")
            elif not _has_kind(value, key.kind):
                self.add(_join(path, name), f"= {show(value)} has the wrong type: expected "
                         f"{KINDS[key.kind]}, got {kind_of(value)}")
            else:
                typed[name] = value
        for key in keys:
            required = (self.plane in key.required_in if self.plane is not None
                        else set(key.required_in) == set(PLANES))
            if required and key.name not in table:
                where = "" if set(key.required_in) == set(PLANES) else \
                    f' (required with plane = "{self.plane}")'
                self.add(_join(path, key.name), f"is missing{where}: {key.meaning}")
        return typed

    def number(self, key_path: str, value: float, *, positive: bool = False,
               low: float | None = None, high: float | None = None, unit: str = "",
               what: str = "the allowed range", detail: str = "") -> float | None:
        """``value`` if finite (> 0 if ``positive``, in low..high if given), else report.

        what names the range in the message, detail explains it (appended in brackets).
        """
        if not math.isfinite(value):
            self.add(key_path, f"= {show(value)} is not allowed: expected a finite number"
                     + (f" [{unit}]" if unit else ""))
        elif positive and value <= 0:
            self.add(key_path, f"= {show(value)} is not allowed: expected a number > 0"
                     + (f" [{unit}]" if unit else ""))
        elif low is not None and high is not None and not low <= value <= high:
            self.add(key_path, f"= {show(value)} is outside {what} {format_range(low, high, unit)}"
                     + (f" ({detail})" if detail else ""))
        else:
            return float(value)
        return None

    def choice(self, key_path: str, value: str, allowed: tuple[str, ...]) -> str | None:
        if value in allowed:
            return value
        self.add(key_path, f"= {show(value)} is not allowed: expected one of "
                 f"{format_choices(allowed)}{did_you_mean(value, allowed)}")
        return None

    def one_line(self, key_path: str, value: str, *, empty_ok: bool) -> None:
        if "\n" in value or (not empty_ok and not value.strip()):
            self.add(key_path, f"= {show(value)} is not allowed: expected one line of text"
                     + ("" if empty_ok else ", not empty"))

    def model_label(self) -> str:
        if self.plane == "frontal":
            return f'frontal model with stance = "{self.stance}"'
        return "sagittal model"

    def known_joint(self, key_path: str, value: object, joint: str) -> bool:
        if self.joints is None or joint in self.joints:
            return True
        self.add(key_path, f"= {show(value)} is not a joint of the {self.model_label()}"
                 f"{did_you_mean(joint, self.joints)}; allowed: {', '.join(self.joints)}")
        return False

    # -- the file ---------------------------------------------------------------------------

    def check_protocol(self, mapping: Mapping[str, Any]) -> CheckedFile | None:
        if not isinstance(mapping, Mapping):
            self.add("", f"is not a TOML table of keys: got {kind_of(mapping)}")
            return None
        plane = mapping.get("plane")
        self.plane = plane if plane in PLANES else None
        top = self.typed_table("", mapping, TOP_LEVEL_KEYS, "a protocol file"
                               + (f' with plane = "{self.plane}"' if self.plane else ""))
        if "name" in top and not NAME_PATTERN.fullmatch(top["name"]):
            self.add("name", f"= {show(top['name'])} is not allowed: expected lowercase letters, "
                     "digits and underscores, starting with a letter (the file stem)")
        if "description" in top:
            self.one_line("description", top["description"], empty_ok=False)
        if "plane" in top:
            self.choice("plane", top["plane"], PLANES)
        if "stance" in top:
            self.stance = self.choice("stance", top["stance"], STANCES)
        if "strategy" in top:
            self.choice("strategy", top["strategy"], STRATEGIES)
        if "rate_hz" in top:
            self.number("rate_hz", top["rate_hz"], low=RATE_RANGE_HZ[0],
                        high=RATE_RANGE_HZ[1], unit="Hz")
        if self.plane == "sagittal" or (self.plane == "frontal" and self.stance is not None):
            self.joints = plane_joint_names(self.plane, self.stance)
        patient = self.check_patient(top.get("patient", {}))
        compliance = self.check_compliance(top.get("compliance"))
        phases = self.check_phases(top.get("phases"))
        return CheckedFile(top, compliance, patient, phases)

    def check_patient(self, table: dict[str, Any]) -> dict[str, Any]:
        typed = self.typed_table("patient", table, PATIENT_KEYS, "the patient table")
        for name, (low, high), unit in (("height_m", HEIGHT_RANGE_M, "m"),
                                        ("mass_kg", MASS_RANGE_KG, "kg")):
            if name in typed:
                self.number(f"patient.{name}", typed[name], low=low, high=high,
                            unit=unit)
        for name, allowed in (("sex", SEXES), ("table", TABLES)):
            if name in typed:
                self.choice(f"patient.{name}", typed[name], allowed)
        return typed

    def check_compliance(self, table: dict[str, Any] | None) -> dict[str, dict[str, Any]]:
        if table is None:
            return {}
        checked: dict[str, dict[str, Any]] = {}
        for joint, entry in table.items():
            path = f"compliance.{joint}"
            if not self.known_joint(path, entry, joint):
                continue
            if not isinstance(entry, dict):
                self.add(path, f"= {show(entry)} has the wrong type: expected a table "
                         f"{{ stiffness_nm_rad = ..., viscosity_nms_rad = ... }}, got "
                         f"{kind_of(entry)}")
                continue
            typed = self.typed_table(path, entry, COMPLIANCE_KEYS, "a compliance entry")
            for name, unit in (("stiffness_nm_rad", "N m/rad"), ("viscosity_nms_rad", "N m s/rad")):
                if name in typed:
                    self.number(f"{path}.{name}", typed[name], positive=True, unit=unit)
            checked[joint] = typed
        for joint in self.joints or ():
            if joint not in table:
                self.add(f"compliance.{joint}", f"is missing: every joint of the "
                         f"{self.model_label()} needs {{ stiffness_nm_rad, viscosity_nms_rad }}")
        return checked

    # -- phases -----------------------------------------------------------------------------

    def check_phases(self, phases: list[Any] | None) -> list[dict[str, Any]]:
        if phases is None:
            return []
        if not phases:
            self.add("phases", "= [] is empty: expected at least one [[phases]] table")
        state = _State(dict.fromkeys(self.joints or (), 0.0))
        checked = []
        for index, raw in enumerate(phases):
            if isinstance(raw, dict):
                checked.append(self.check_phase(index, raw, state))
                continue
            self.add(f"phases[{index}]", f"= {show(raw)} has the wrong type: expected a table "
                     f"([[phases]]), got {kind_of(raw)}")
            state.posture_deg = dict.fromkeys(state.posture_deg)
            state.zmp_m = state.foot_lift_m = None
        return checked

    def check_phase(self, index: int, raw: dict[str, Any], state: _State) -> dict[str, Any]:
        path = f"phases[{index}]"
        what = f"a {self.plane} phase" if self.plane else "a phase"
        phase = self.typed_table(path, raw, PHASE_KEYS, what)
        duration = None
        if "duration_s" in phase:
            duration = self.number(f"{path}.duration_s", phase["duration_s"], positive=True,
                                   unit="s")
        if "label" in phase:
            self.one_line(f"{path}.label", phase["label"], empty_ok=True)
        support = None
        if "support" in phase:
            support = self.choice(f"{path}.support", phase["support"], SUPPORTS)
        zmp_name = "zmp_target_y_m" if self.plane == "frontal" else "zmp_target_m"
        for name in ("start_posture_deg", f"start_{zmp_name}"):
            if index > 0 and name in phase:
                self.add(f"{path}.{name}", f"= {show(phase.pop(name))} is only allowed in "
                         "phases[0] (it states the start of the exercise)")
        if "start_posture_deg" in phase:
            state.posture_deg.update(self.check_posture(f"{path}.start_posture_deg",
                                                        phase["start_posture_deg"]))
        if f"start_{zmp_name}" in phase:
            state.zmp_m = self.check_zmp(f"{path}.start_{zmp_name}", phase[f"start_{zmp_name}"],
                                         support)
        end_posture = dict(state.posture_deg)
        if "posture_deg" in phase:
            end_posture.update(self.check_posture(f"{path}.posture_deg", phase["posture_deg"]))
        end_zmp = state.zmp_m
        if zmp_name in phase:
            end_zmp = self.check_zmp(f"{path}.{zmp_name}", phase[zmp_name], support)
        end_lift = state.foot_lift_m
        if "foot_lift_m" in phase:
            end_lift = self.check_foot_lift(f"{path}.foot_lift_m", phase["foot_lift_m"], support)
        self.check_transition(path, support, state)
        if duration is not None:
            self.check_speeds(f"{path}.duration_s", phase["duration_s"], state.posture_deg,
                              end_posture)
        state.posture_deg, state.zmp_m, state.foot_lift_m = end_posture, end_zmp, end_lift
        state.support = support
        return phase

    def check_posture(self, path: str, posture: dict[str, Any]) -> dict[str, float | None]:
        """The joint angles of ``posture`` [deg], None for those with a problem."""
        checked: dict[str, float | None] = {}
        for joint, angle in posture.items():
            key_path = f"{path}.{joint}"
            if not self.known_joint(key_path, angle, joint):
                continue
            checked[joint] = None
            if not _has_kind(angle, "number"):
                self.add(key_path, f"= {show(angle)} has the wrong type: expected a number "
                         f"[deg], got {kind_of(angle)}")
                continue
            if self.number(key_path, angle, unit="deg") is None or self.joints is None:
                continue  # without the model's joints, the range is unknown
            spec = self.exoskeleton.joint(joint)
            if not (spec.lower_rad - _RANGE_SLACK_RAD <= math.radians(angle)
                    <= spec.upper_rad + _RANGE_SLACK_RAD):
                low, high = math.degrees(spec.lower_rad), math.degrees(spec.upper_rad)
                self.add(key_path, f"= {show(angle)} is outside the joint's range "
                         f"{format_range(low, high, 'deg')}")
                continue
            checked[joint] = float(angle)
        return checked

    def support_region(self, support: str | None) -> tuple[float, float, str] | None:
        """(low, high, meaning) of the ZMP [m] in the plane's frame, None if unknown."""
        if self.plane is None or (self.plane == "frontal" and None in (self.stance, support)):
            return None
        return support_region_m(self.exoskeleton.footplate, self.plane, self.stance, support)

    def check_zmp(self, key_path: str, value: float, support: str | None) -> float | None:
        region = self.support_region(support)
        if region is None:
            return self.number(key_path, value, unit="m")
        low, high, meaning = region
        return self.number(key_path, value, low=low, high=high, unit="m",
                           what="the support region", detail=meaning)

    def check_foot_lift(self, key_path: str, value: float, support: str | None) -> float | None:
        low, high = FOOT_LIFT_RANGE_M
        checked = self.number(key_path, value, low=low, high=high, unit="m")
        if checked is not None and support == "double" and checked != 0:
            self.add(key_path, f'= {show(value)} is not allowed with support = "double": expected '
                     '0 (both feet on their footplates; lift the free foot in a "single" phase)')
            return None
        return checked

    def check_transition(self, path: str, support: str | None, state: _State) -> None:
        """Single support starts with the ZMP over the stance foot; double support, foot down.

        Checked where the support changes (and at the first phase): within a run of single
        phases the ZMP stays in the stance region, as each target is checked against it.
        """
        if support == state.support:
            return
        if support == "single" and state.zmp_m is not None:
            region = self.support_region("single")
            if region is not None and not region[0] <= state.zmp_m <= region[1]:
                self.add(f"{path}.support", f'= "single" starts with the ZMP target at '
                         f"y = {state.zmp_m:g} m, outside the {self.stance} footplate "
                         f"{format_range(region[0], region[1], 'm')}: shift the weight onto "
                         f"the {self.stance} foot in a \"double\" phase first")
        if support == "double" and state.foot_lift_m:
            self.add(f"{path}.support", f'= "double" starts with the free foot '
                     f"{state.foot_lift_m:g} m up: lower it (foot_lift_m = 0) in a \"single\" "
                     "phase first")

    def check_speeds(self, key_path: str, duration_s: float, start: dict[str, float | None],
                     end: dict[str, float | None]) -> None:
        """No joint may need more than its motor's speed on average over the phase.

        The average speed is a lower bound on the peak speed of any profile the reference
        stage may use between the two keyframes, so this check never rejects a feasible phase.
        """
        for joint, end_deg in end.items():
            start_deg = start.get(joint)
            if start_deg is None or end_deg is None:
                continue
            move_rad = abs(math.radians(end_deg - start_deg))
            max_speed = self.exoskeleton.joint(joint).max_speed_rad_s
            if move_rad / duration_s > max_speed:
                shortest = math.ceil(100.0 * move_rad / max_speed) / 100.0
                self.add(key_path, f"= {show(duration_s)} is too short: {joint} moves "
                         f"{abs(end_deg - start_deg):g} deg, {move_rad / duration_s:.3g} rad/s on "
                         f"average, above the motor's {max_speed:g} rad/s; allowed: "
                         f"duration_s >= {shortest:g}")
