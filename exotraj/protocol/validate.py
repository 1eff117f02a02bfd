"""Checking one parsed protocol file against the key tables and a device.

`check_mapping` walks the parsed TOML once and collects one `Problem` per problem, naming the
file, the key path, the value and what is allowed; where a problem hides a value that later
checks need (e.g. an invalid stance hides the joint names), those checks are skipped rather
than guessed. What passes is returned as a `CheckedFile`: the file's own values, units as
written (degrees), ready for `exotraj.protocol.load` to build the `Protocol`. The rules
themselves (ranges, limits, the joints of a plane) are `exotraj.protocol.rules`'.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from exotraj.model.exoskeleton import Exoskeleton
from exotraj.protocol.checker import Checker, has_kind
from exotraj.protocol.problem import Problem
from exotraj.protocol.rules import (
    FOOT_LIFT_RANGE_M,
    MAX_DURATION_S,
    NAME_PATTERN,
    PLANES,
    SEXES,
    STANCES,
    STRATEGIES,
    SUPPORTS,
    TABLES,
    duration_problem,
    in_joint_range,
    name_stem_problem,
    plane_joint_names,
    support_region_m,
)
from exotraj.protocol.schema import (
    COMPLIANCE_KEYS,
    PATIENT_KEYS,
    PHASE_KEYS,
    SEAT_KEYS,
    TOP_LEVEL_KEYS,
    format_range,
    kind_of,
    show,
)
from exotraj.protocol.seat import SAGITTAL_SUPPORTS, SEAT_X_RANGE_M

__all__ = ["CheckedFile", "check_mapping"]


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


def check_mapping(mapping: Mapping[str, Any], source: str, exoskeleton: Exoskeleton,
                  stem: str | None = None) -> tuple[CheckedFile | None, list[Problem]]:
    """Check a parsed protocol file; return its values (None if unusable) and its problems.

    ``stem``: the file's stem, which the ``name`` must equal (None for a mapping without a
    file, e.g. from a therapist UI).
    """
    checker = _FileChecker(source, exoskeleton)
    checked = checker.check_protocol(mapping, stem)
    return checked, checker.problems


@dataclass(slots=True)
class _State:
    """What the reference holds at the start of a phase; None where a problem hides it."""

    posture_deg: dict[str, float | None]
    zmp_m: float | None = 0.0
    foot_lift_m: float | None = 0.0
    support: str | None = None


@dataclass(slots=True)
class _FileChecker(Checker):
    """Walks one parsed protocol file (`Checker` for the generic checks); seat_x_m: the
    [seat]'s x_m [m], if stated and valid."""

    seat_x_m: float | None = None

    # -- the file ---------------------------------------------------------------------------

    def check_protocol(self, mapping: Mapping[str, Any], stem: str | None) -> CheckedFile | None:
        if not isinstance(mapping, Mapping):
            self.add("", f"is not a TOML table of keys: got {kind_of(mapping)}", None,
                     "a TOML table of keys")
            return None
        plane = mapping.get("plane")
        self.plane = plane if plane in PLANES else None
        top = self.typed_table("", mapping, TOP_LEVEL_KEYS, "a protocol file"
                               + (f' with plane = "{self.plane}"' if self.plane else ""))
        self.check_name(top.get("name"), stem)
        if "description" in top:
            self.one_line("description", top["description"], empty_ok=False)
        if "plane" in top:
            self.choice("plane", top["plane"], PLANES)
        if "stance" in top:
            self.stance = self.choice("stance", top["stance"], STANCES)
        if "strategy" in top:
            self.choice("strategy", top["strategy"], STRATEGIES)
        self.check_bounds("", top, TOP_LEVEL_KEYS)  # rate_hz
        if self.plane == "sagittal" or (self.plane == "frontal" and self.stance is not None):
            self.joints = plane_joint_names(self.plane, self.stance)
        patient = self.check_patient(top.get("patient", {}))
        self.seat_x_m = self.check_seat(top.get("seat"))
        compliance = self.check_compliance(top.get("compliance"))
        phases = self.check_phases(top.get("phases"))
        return CheckedFile(top, compliance, patient, phases)

    def check_name(self, name: str | None, stem: str | None) -> None:
        """The name's form, and for a file, that it is the file's stem."""
        if name is None:
            return
        if not NAME_PATTERN.fullmatch(name):
            allowed = "lowercase letters, digits and underscores, starting with a letter"
            self.add("name", f"= {show(name)} is not allowed: expected {allowed} (the file "
                     "stem)", name, allowed)
        elif stem is not None and (text := name_stem_problem(name, stem)) is not None:
            self.add("name", text, name, f'"{stem}"')

    def check_patient(self, table: dict[str, Any]) -> dict[str, Any]:
        typed = self.checked_table("patient", table, PATIENT_KEYS, "the patient table")
        for name, allowed in (("sex", SEXES), ("table", TABLES)):
            if name in typed:
                self.choice(f"patient.{name}", typed[name], allowed)
        return typed

    def check_seat(self, table: dict[str, Any] | None) -> float | None:
        """The [seat] table's keys and ranges; its x_m [m] if stated and valid."""
        if table is None:
            return None
        return self.checked_table("seat", table, SEAT_KEYS, "the seat table").get("x_m")

    def check_compliance(self, table: dict[str, Any] | None) -> dict[str, dict[str, Any]]:
        if table is None:
            return {}
        checked: dict[str, dict[str, Any]] = {}
        for joint, entry in table.items():
            path = f"compliance.{joint}"
            if not self.known_joint(path, entry, joint):
                continue
            allowed = "a table { stiffness_nm_rad = ..., viscosity_nms_rad = ... }"
            if not isinstance(entry, dict):
                self.add(path, f"= {show(entry)} has the wrong type: expected {allowed}, got "
                         f"{kind_of(entry)}", entry, allowed)
                continue
            checked[joint] = self.checked_table(path, entry, COMPLIANCE_KEYS,
                                                "a compliance entry")
        for joint in self.joints or ():
            if joint not in table:
                self.add(f"compliance.{joint}", f"is missing: every joint of the "
                         f"{self.model_label()} needs {{ stiffness_nm_rad, viscosity_nms_rad }}",
                         None, "{ stiffness_nm_rad, viscosity_nms_rad }")
        return checked

    # -- phases -----------------------------------------------------------------------------

    def check_phases(self, phases: list[Any] | None) -> list[dict[str, Any]]:
        if phases is None:
            return []
        if not phases:
            self.add("phases", "= [] is empty: expected at least one [[phases]] table", phases,
                     "at least one [[phases]] table")
        state = _State(dict.fromkeys(self.joints or (), 0.0))
        checked = []
        for index, raw in enumerate(phases):
            if isinstance(raw, dict):
                checked.append(self.check_phase(index, raw, state))
                continue
            self.add(f"phases[{index}]", f"= {show(raw)} has the wrong type: expected a table "
                     f"([[phases]]), got {kind_of(raw)}", raw, "a table ([[phases]])")
            state.posture_deg = dict.fromkeys(state.posture_deg)
            state.zmp_m = state.foot_lift_m = None
        self.check_duration(checked)
        return checked

    def check_duration(self, phases: list[dict[str, Any]]) -> None:
        """The whole exercise within MAX_DURATION_S (the plan's memory grows with it)."""
        durations = [float(phase["duration_s"]) for phase in phases
                     if has_kind(phase.get("duration_s"), "number")]
        total = math.fsum(d for d in durations if math.isfinite(d) and d > 0)
        if (text := duration_problem(total)) is not None:
            self.add("phases", text, total, f"a total duration_s <= {MAX_DURATION_S:g} s")

    def check_phase(self, index: int, raw: dict[str, Any], state: _State) -> dict[str, Any]:
        path = f"phases[{index}]"
        what = f"a {self.plane} phase" if self.plane else "a phase"
        phase = self.checked_table(path, raw, PHASE_KEYS, what)  # duration_s
        duration = phase.get("duration_s")
        if "label" in phase:
            self.one_line(f"{path}.label", phase["label"], empty_ok=True)
        support = None
        if "support" in phase:
            support = self.choice(f"{path}.support", phase["support"],
                                  SAGITTAL_SUPPORTS if self.plane == "sagittal" else SUPPORTS)
        zmp_name = "zmp_target_y_m" if self.plane == "frontal" else "zmp_target_m"
        for name in ("start_posture_deg", f"start_{zmp_name}"):
            if index > 0 and name in phase:
                value = phase.pop(name)
                self.add(f"{path}.{name}", f"= {show(value)} is only allowed in phases[0] (it "
                         "states the start of the exercise)", value, "only in phases[0]")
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
            self.check_speeds(f"{path}.duration_s", raw["duration_s"], state.posture_deg,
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
            if not has_kind(angle, "number"):
                self.add(key_path, f"= {show(angle)} has the wrong type: expected a number "
                         f"[deg], got {kind_of(angle)}", angle, "a number [deg]")
                continue
            if self.number(key_path, angle, unit="deg") is None or self.joints is None:
                continue  # without the model's joints, the range is unknown
            if not in_joint_range(self.exoskeleton, joint, math.radians(angle)):
                spec = self.exoskeleton.joint(joint)
                allowed = format_range(math.degrees(spec.lower_rad),
                                       math.degrees(spec.upper_rad), "deg")
                self.add(key_path, f"= {show(angle)} is outside the joint's range {allowed} "
                         "(limits included)", angle, allowed)
                continue
            checked[joint] = float(angle)
        return checked

    def support_region(self, support: str | None) -> tuple[float, float, str] | None:
        """(low, high, meaning) of the ZMP [m] in the plane's frame, None if unknown."""
        if self.plane is None or (self.plane == "frontal" and None in (self.stance, support)):
            return None
        if self.plane == "sagittal" and support == "seat":  # the seat extends it backwards
            toe = support_region_m(self.exoskeleton.footplate, "sagittal")[1]
            back = SEAT_X_RANGE_M[0] if self.seat_x_m is None else self.seat_x_m
            return back, toe, "seated: from the seat's contact to the toe edge of the footplate"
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
                     '0 (both feet on their footplates; lift the free foot in a "single" phase)',
                     value, "0")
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
                allowed = format_range(region[0], region[1], "m")
                self.add(f"{path}.support", f'= "single" starts with the ZMP target at '
                         f"y = {state.zmp_m:g} m, outside the {self.stance} footplate "
                         f"{allowed}: shift the weight onto the {self.stance} foot in a "
                         "\"double\" phase first", support, f"a ZMP target in {allowed} first")
        if support == "double" and state.foot_lift_m:
            self.add(f"{path}.support", f'= "double" starts with the free foot '
                     f"{state.foot_lift_m:g} m up: lower it (foot_lift_m = 0) in a \"single\" "
                     "phase first", support, "the free foot down (foot_lift_m = 0) first")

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
                         f"duration_s >= {shortest:g}", duration_s, f">= {shortest:g} s")
