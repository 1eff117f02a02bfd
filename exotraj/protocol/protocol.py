"""The validated, frozen description of one exercise: `Protocol`, its `Phase`s, `Compliance`.

A protocol is a sequence of phases; each phase states what the reference reaches at its END
(a posture keyframe, a ZMP target, the free-foot lift) and how long it takes to get there.
Anything a phase does not state holds its previous value; the first phase may state the start
values (``start_posture_rad``, ``start_zmp_target_m`` / ``start_zmp_target_y_m``), which
otherwise are standing upright (every joint at 0) with the ZMP at the plane's origin.

Frames ([0024], Fig. 2-3): sagittal ZMP along x from the ankle axis, forward positive [m];
frontal ZMP along y from the midpoint between the two ankles, left positive [m] (the right
ankle is at -ankle_separation/2). Angles are URDF joint angles [rad], signed as in
`exotraj.model.exoskeleton` (knee flexion negative, hip flexion, ankle dorsiflexion positive).

These classes check what they can check alone (types, allowed sets, signs, which fields a plane
allows); the checks against a device (joint ranges, support region, motor speeds) need an
`Exoskeleton` and are made by `exotraj.protocol.validate`, which also names the file and key.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from exotraj.errors import ProtocolError
from exotraj.protocol.rules import (
    DEFAULT_RATE_HZ,
    FOOT_LIFT_RANGE_M,
    HEIGHT_RANGE_M,
    MASS_RANGE_KG,
    NAME_PATTERN,
    PLANES,
    RATE_RANGE_HZ,
    SEXES,
    STANCES,
    STIFFNESS_RANGE_NM_RAD,
    STRATEGIES,
    SUPPORTS,
    TABLES,
    VISCOSITY_RANGE_NMS_RAD,
    check_choice,
    check_number,
    check_one_line,
    duration_problem,
    frozen_array,
    plane_joint_names,
    posture_pairs,
)
from exotraj.protocol.seat import SAGITTAL_SUPPORTS, SeatSpec, seat_problems

__all__ = ["Compliance", "PatientOverrides", "Phase", "Protocol"]


@dataclass(frozen=True, slots=True)
class Compliance:
    """The visco-elastic reaction a patient feels at one joint ([0044]).

    beta_o theta_o' + k_o theta_o = C_o: ``stiffness_nm_rad`` k_o [N m/rad] and
    ``viscosity_nms_rad`` beta_o [N m s/rad] of the URDF joint ``joint``, inside the
    therapist's ranges ``STIFFNESS_RANGE_NM_RAD`` (1..1e5) and ``VISCOSITY_RANGE_NMS_RAD``
    (0.1..1e4). Set per joint ("vectorial" compliance, [0026], [0037]).
    """

    joint: str
    stiffness_nm_rad: float
    viscosity_nms_rad: float

    def __post_init__(self) -> None:
        problems: list[str] = []
        if not isinstance(self.joint, str) or not self.joint:
            problems.append(f"Compliance.joint = {self.joint!r} is invalid: expected a joint name")
        for name, (low, high), unit in (
                ("stiffness_nm_rad", STIFFNESS_RANGE_NM_RAD, "[N m/rad]"),
                ("viscosity_nms_rad", VISCOSITY_RANGE_NMS_RAD, "[N m s/rad]")):
            check_number(problems, f"Compliance.{name}", getattr(self, name), positive=True,
                         low=low, high=high, unit=unit)
        if problems:
            raise ProtocolError(problems)
        object.__setattr__(self, "stiffness_nm_rad", float(self.stiffness_nm_rad))
        object.__setattr__(self, "viscosity_nms_rad", float(self.viscosity_nms_rad))

    @property
    def time_constant_s(self) -> float:
        """beta_o / k_o [s]: how fast the joint returns to its reference when released."""
        return self.viscosity_nms_rad / self.stiffness_nm_rad


@dataclass(frozen=True, slots=True)
class PatientOverrides:
    """Patient parameters a protocol fixes; None leaves the caller's patient unchanged.

    height_m [m] in 1.0..2.3, mass_kg [kg] in 20..250, sex in SEXES, table (the
    anthropometric table) in TABLES: the ranges of `exotraj.model.patient.Patient`.
    """

    height_m: float | None = None
    mass_kg: float | None = None
    sex: str | None = None
    table: str | None = None

    def __post_init__(self) -> None:
        problems: list[str] = []
        if self.height_m is not None:
            check_number(problems, "PatientOverrides.height_m", self.height_m,
                         low=HEIGHT_RANGE_M[0], high=HEIGHT_RANGE_M[1], unit="m")
        if self.mass_kg is not None:
            check_number(problems, "PatientOverrides.mass_kg", self.mass_kg,
                         low=MASS_RANGE_KG[0], high=MASS_RANGE_KG[1], unit="kg")
        if self.sex is not None:
            check_choice(problems, "PatientOverrides.sex", self.sex, SEXES)
        if self.table is not None:
            check_choice(problems, "PatientOverrides.table", self.table, TABLES)
        if problems:
            raise ProtocolError(problems)
        for name in ("height_m", "mass_kg"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, float(getattr(self, name)))

    @property
    def is_empty(self) -> bool:
        """True if the protocol overrides nothing."""
        return all(getattr(self, name) is None for name in ("height_m", "mass_kg", "sex", "table"))


@dataclass(frozen=True, slots=True)
class Phase:
    """One phase: the reference moves, over ``duration_s`` [s], to the values stated here.

    posture_rad: (URDF joint name, angle [rad]) pairs reached at the END of the phase; a joint
    not named holds its previous angle. zmp_target_m: sagittal ZMP target along x from the
    ankle [m]; zmp_target_y_m: frontal ZMP target along y from the midpoint between the
    ankles, left positive [m]. support: frontal "double" or "single" (stance foot), sagittal
    "feet" (None) or "seat" (`protocol.seat`), the whole phase. foot_lift_m: frontal only, the
    free foot above its footplate at the end of the phase [m] (0 in double support). None holds
    the previous value. stop: the motion rests at the end of the phase (else its posture is a
    way-point, passed with velocity). ``start_*`` (first phase only): the values at t = 0.
    """

    duration_s: float
    label: str = ""
    posture_rad: tuple[tuple[str, float], ...] = ()
    zmp_target_m: float | None = None
    zmp_target_y_m: float | None = None
    support: str | None = None
    foot_lift_m: float | None = None
    stop: bool = False
    start_posture_rad: tuple[tuple[str, float], ...] = ()
    start_zmp_target_m: float | None = None
    start_zmp_target_y_m: float | None = None

    def __post_init__(self) -> None:
        problems: list[str] = []
        check_number(problems, "Phase.duration_s", self.duration_s, positive=True, unit="[s]")
        check_one_line(problems, "Phase.label", self.label, empty_ok=True)
        for name in ("posture_rad", "start_posture_rad"):
            object.__setattr__(self, name, posture_pairs(problems, f"Phase.{name}",
                                                          getattr(self, name)))
        for name in ("zmp_target_m", "zmp_target_y_m", "start_zmp_target_m",
                     "start_zmp_target_y_m"):
            if getattr(self, name) is not None:
                check_number(problems, f"Phase.{name}", getattr(self, name), unit="[m]")
        if self.support is not None:
            check_choice(problems, "Phase.support", self.support, SUPPORTS + SAGITTAL_SUPPORTS)
        if not isinstance(self.stop, bool):
            problems.append(f"Phase.stop = {self.stop!r} is invalid: expected True or False")
        if self.foot_lift_m is not None:
            check_number(problems, "Phase.foot_lift_m", self.foot_lift_m,
                         low=FOOT_LIFT_RANGE_M[0], high=FOOT_LIFT_RANGE_M[1], unit="m")
            if self.support == "double" and self.foot_lift_m != 0:
                problems.append(f"Phase.foot_lift_m = {self.foot_lift_m!r} is invalid with "
                                "support 'double': expected 0 (both feet on their plates)")
        if problems:
            raise ProtocolError(problems)
        for name in ("duration_s", "zmp_target_m", "zmp_target_y_m", "foot_lift_m",
                     "start_zmp_target_m", "start_zmp_target_y_m"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, float(getattr(self, name)))

    def posture_dict_rad(self) -> dict[str, float]:
        """The joints this phase sets, name -> angle at its end [rad] (a new dict)."""
        return dict(self.posture_rad)


def _ordered(pairs: tuple[tuple[str, float], ...], order: dict[str, int]
             ) -> tuple[tuple[str, float], ...]:
    return tuple(sorted(pairs, key=lambda pair: order[pair[0]]))


@dataclass(frozen=True, slots=True)
class Protocol:
    """One exercise, validated: what the reference stage plans and the simulation runs.

    name/description: identifier (== file stem) and one-line summary; plane: "sagittal" or
    "frontal"; strategy: "ankle" or "hip", the equilibrium strategy the COG-Jacobian
    redundancy enforces ([0110]); phases: at least one `Phase`; compliance: one `Compliance`
    per joint of `joint_names` (stored in that order); stance: frontal only, the foot ("right"
    or "left") the weight moves to; rate_hz: output sample rate [Hz]; patient: overrides;
    source: where it was read from, "" if built in code; seat: sagittal, the chair or None.
    """

    name: str
    description: str
    plane: str
    strategy: str
    phases: tuple[Phase, ...]
    compliance: tuple[Compliance, ...]
    stance: str | None = None
    rate_hz: float = DEFAULT_RATE_HZ
    patient: PatientOverrides = PatientOverrides()
    source: str = ""
    seat: SeatSpec | None = None

    def __post_init__(self) -> None:
        problems: list[str] = []
        if not isinstance(self.name, str) or not NAME_PATTERN.fullmatch(self.name):
            problems.append(f"Protocol.name = {self.name!r} is invalid: expected lowercase "
                            "letters, digits and underscores, starting with a letter")
        check_one_line(problems, "Protocol.description", self.description, empty_ok=False)
        check_choice(problems, "Protocol.plane", self.plane, PLANES)
        check_choice(problems, "Protocol.strategy", self.strategy, STRATEGIES)
        check_number(problems, "Protocol.rate_hz", self.rate_hz, low=RATE_RANGE_HZ[0],
                     high=RATE_RANGE_HZ[1], unit="Hz")
        if not isinstance(self.patient, PatientOverrides):
            problems.append(f"Protocol.patient = {self.patient!r} is invalid: expected a "
                            "PatientOverrides")
        if not isinstance(self.source, str):
            problems.append(f"Protocol.source = {self.source!r} is invalid: expected a string")
        frontal = self.plane == "frontal"
        if frontal and self.stance not in STANCES:
            problems.append(f"Protocol.stance = {self.stance!r} is invalid with plane 'frontal':"
                            f" expected one of {STANCES}")
        if self.plane == "sagittal" and self.stance is not None:
            problems.append(f"Protocol.stance = {self.stance!r} is invalid with plane "
                            "'sagittal': expected None")
        phases = tuple(self.phases) if isinstance(self.phases, Iterable) else ()
        if not phases or not all(isinstance(phase, Phase) for phase in phases):
            problems.append(f"Protocol.phases = {self.phases!r} is invalid: expected one or "
                            "more Phase")
            phases = ()
        problems += seat_problems(self.plane, [phase.support for phase in phases], self.seat)
        if problems:
            raise ProtocolError(problems)
        joints = plane_joint_names(self.plane, self.stance)
        compliance = self._ordered_compliance(problems, joints)
        phases = tuple(self._ordered_phase(problems, index, phase, joints)
                       for index, phase in enumerate(phases))
        if problems:
            raise ProtocolError(problems)
        if (text := duration_problem(sum(phase.duration_s for phase in phases))) is not None:
            problems.append(f"Protocol.phases {text}")
        lift = 0.0
        for index, phase in enumerate(phases):
            if phase.support == "double" and lift != 0:
                problems.append(f"Protocol.phases[{index}].support = 'double' is invalid with "
                                f"the free foot {lift:g} m up: lower it in a single phase first")
            lift = lift if phase.foot_lift_m is None else phase.foot_lift_m
        if problems:
            raise ProtocolError(problems)
        object.__setattr__(self, "phases", phases)
        object.__setattr__(self, "compliance", compliance)
        object.__setattr__(self, "rate_hz", float(self.rate_hz))

    def _ordered_compliance(self, problems: list[str],
                            joints: tuple[str, ...]) -> tuple[Compliance, ...]:
        items = tuple(self.compliance) if isinstance(self.compliance, Iterable) else ()
        by_joint = {c.joint: c for c in items if isinstance(c, Compliance)}
        if len(by_joint) != len(items) or sorted(by_joint) != sorted(joints):
            problems.append(f"Protocol.compliance = {self.compliance!r} is invalid: expected one "
                            f"Compliance for each of {joints}")
            return ()
        return tuple(by_joint[joint] for joint in joints)

    def _ordered_phase(self, problems: list[str], index: int, phase: Phase,
                       joints: tuple[str, ...]) -> Phase:
        key = f"Protocol.phases[{index}]"
        frontal = self.plane == "frontal"
        allowed = {"zmp_target_y_m", "foot_lift_m", "support"} if frontal else {"zmp_target_m",
                                                                               "support"}
        plane_only = {"zmp_target_m", "zmp_target_y_m", "support", "foot_lift_m"} - allowed
        for name in sorted(plane_only):
            stated = (getattr(phase, name), getattr(phase, f"start_{name}", None))
            if any(value is not None for value in stated):
                problems.append(f"{key}.{name} is invalid with plane {self.plane!r}: expected "
                                "None")
        if frontal and phase.support not in SUPPORTS:
            problems.append(f"{key}.support = {phase.support!r} is invalid with plane 'frontal':"
                            f" expected one of {SUPPORTS}")
        if index > 0 and (phase.start_posture_rad or phase.start_zmp_target_m is not None
                          or phase.start_zmp_target_y_m is not None):
            problems.append(f"{key}: start_* values are invalid after the first phase")
        for name in ("posture_rad", "start_posture_rad"):
            unknown = [joint for joint, _ in getattr(phase, name) if joint not in joints]
            if unknown:
                problems.append(f"{key}.{name} names {unknown}, not joints of the {self.plane} "
                                f"model: expected some of {joints}")
        if problems:
            return phase
        order = {joint: i for i, joint in enumerate(joints)}
        return dataclasses.replace(phase, posture_rad=_ordered(phase.posture_rad, order),
                                   start_posture_rad=_ordered(phase.start_posture_rad, order))

    # -- what the protocol moves ------------------------------------------------------------

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The URDF joints of this protocol's model, the column order of every array here."""
        return plane_joint_names(self.plane, self.stance)

    @property
    def free_side(self) -> str | None:
        """Frontal: the side of the free (lifted) foot; sagittal: None."""
        return None if self.stance is None else {"right": "left", "left": "right"}[self.stance]

    @property
    def zmp_axis(self) -> str:
        """The axis the ZMP targets are along: "x" (sagittal) or "y" (frontal)."""
        return "y" if self.plane == "frontal" else "x"

    def compliance_of(self, joint: str) -> Compliance:
        """The compliance of the URDF joint ``joint``."""
        for item in self.compliance:
            if item.joint == joint:
                return item
        raise ProtocolError([f"{self.name}: joint {joint!r} is not one of {self.joint_names}"])

    @property
    def stiffness_nm_rad(self) -> np.ndarray:
        """k_o per joint [N m/rad], shape (n_joints,), read-only."""
        return frozen_array([c.stiffness_nm_rad for c in self.compliance])

    @property
    def viscosity_nms_rad(self) -> np.ndarray:
        """beta_o per joint [N m s/rad], shape (n_joints,), read-only."""
        return frozen_array([c.viscosity_nms_rad for c in self.compliance])

    # -- timing -----------------------------------------------------------------------------

    @property
    def duration_s(self) -> float:
        """Total duration [s]."""
        return float(sum(phase.duration_s for phase in self.phases))

    @property
    def phase_start_times_s(self) -> np.ndarray:
        """Start time of each phase [s], shape (n_phases,), read-only; the first is 0."""
        return frozen_array(self.keyframe_times_s[:-1])

    @property
    def keyframe_times_s(self) -> np.ndarray:
        """Times of the keyframes [s], shape (n_phases + 1,): 0, then each phase's end."""
        return frozen_array(np.concatenate(([0.0], np.cumsum([p.duration_s for p in self.phases]))))

    # -- keyframes, resolved ----------------------------------------------------------------

    @property
    def start_posture_rad(self) -> np.ndarray:
        """The posture at t = 0 [rad], shape (n_joints,): standing (0) unless stated."""
        return frozen_array(self.keyframes_rad[0])

    @property
    def keyframes_rad(self) -> np.ndarray:
        """Postures at `keyframe_times_s` [rad], shape (n_phases + 1, n_joints), read-only.

        Row 0 is the start; row i + 1 the end of phase i, where joints the phase does not name
        hold their previous angle.
        """
        joints = self.joint_names
        current = dict.fromkeys(joints, 0.0)
        current.update(self.phases[0].start_posture_rad)
        rows = [[current[j] for j in joints]]
        for phase in self.phases:
            current.update(phase.posture_rad)
            rows.append([current[j] for j in joints])
        return frozen_array(rows)

    @property
    def zmp_targets_m(self) -> np.ndarray:
        """ZMP targets along `zmp_axis` at `keyframe_times_s` [m], shape (n_phases + 1,).

        Row 0 is the start (0: the ankle abscissa, or midway between the feet, unless stated);
        a phase that states no target holds the previous one.
        """
        name = "zmp_target_y_m" if self.plane == "frontal" else "zmp_target_m"
        start = getattr(self.phases[0], f"start_{name}")
        values = [0.0 if start is None else start]
        for phase in self.phases:
            target = getattr(phase, name)
            values.append(values[-1] if target is None else target)
        return frozen_array(values)

    @property
    def foot_lifts_m(self) -> np.ndarray:
        """Free-foot lift at `keyframe_times_s` [m], shape (n_phases + 1,); 0 at the start and
        throughout a sagittal protocol; a phase that states none holds the previous lift."""
        values = [0.0]
        for phase in self.phases:
            values.append(values[-1] if phase.foot_lift_m is None else phase.foot_lift_m)
        return frozen_array(values)
