"""URDFs of the patient wearing the exoskeleton, for the models the patent uses.

- ``sagittal``: the triple inverted pendulum of Fig. 2 ([0023], [0024]), legs paired: the feet
  (with both footplates) welded to the ground, joints ``ankle_pitch``, ``knee_pitch``,
  ``hip_pitch`` about +y; links ``shanks``, ``thighs`` (both legs), ``trunk`` (HAT + pelvis
  frame) and a ``shoulder`` frame.
  With a chair (`exotraj.model.seat`): the frames ``seat`` (ground) and ``seat_contact``
  (thighs).
- ``frontal_right`` / ``frontal_left``: single stance on that foot (Fig. 3a, 3b; [0066]-[0076],
  [0087]-[0088]): the stance foot welded to the ground, ``<stance>_ankle_roll``, the stance
  leg as one link (knee straight in the frontal plane), ``<stance>_hip_roll`` to the pelvis
  (HAT + pelvis frame), then the free leg: ``<free>_hip_roll``, ``<free>_hip_pitch`` (thigh),
  ``<free>_knee_pitch`` (shank, with the free foot and its footplate rigid to it) and the
  free-foot frame ``<free>_foot`` at the sole under the free ankle. Double stance is this chain
  with the free foot bound to the ground (a constraint, not another URDF).

Frames: world x forward, y left, z up, origin on the floor under the (stance) ankle axis for
the sagittal model and midway between the ankles for the frontal ones. Every link carries the
patient's segment and the exoskeleton frame combined (Pinocchio's inertia algebra). The free
leg's small lateral slant (hip joint centres are closer than the ankles) puts the link COMs on
the slanted line; their inertia tensors stay aligned with the vertical (a ~1 degree tilt).
The hip housings (``Exoskeleton.hip_housing``, part of the pelvis frame) sit between the hip
roll and pitch joints: on the trunk in the sagittal model, on the stance leg and the
``<free>_hip`` link in the frontal ones. Every link carries the shapes of
``exotraj.model.urdf_geometry``; ``<limit effort velocity>`` are one motor's and every joint
has a ``<safety_controller>``. The device as built is ``exotraj.model.device_urdf``.
"""

from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from exotraj.errors import ModelError
from exotraj.model.exoskeleton import Exoskeleton, FrameSegment
from exotraj.model.patient import BodySegments, Patient, Segment
from exotraj.model.seat import SEAT_CONTACT_FRAME, SEAT_FRAME, Seat, seat_contact_offset_m
from exotraj.model.urdf_geometry import (
    MATERIALS,
    Shape,
    add_shapes,
    check_physical,
    cylinder_between,
    foot_shapes,
    hip_housing,
    paired_shapes,
    safety_controller,
    segment_radius_m,
    trunk_shapes,
)

__all__ = [
    "MODEL_NAMES",
    "UrdfModel",
    "build_frontal_urdf",
    "build_sagittal_urdf",
    "build_urdf",
    "write_urdfs",
]

MODEL_NAMES = ("sagittal", "frontal_right", "frontal_left")


@dataclass(frozen=True, slots=True)
class UrdfModel:
    """A generated URDF: its model name, XML text and the total mass it must have [kg]."""

    name: str
    xml: str
    total_mass_kg: float

    @property
    def file_name(self) -> str:
        return f"exotraj_{self.name}.urdf"


def _fmt(values: Iterable[float]) -> str:
    return " ".join(f"{v:.10g}" for v in values)


def _frame_inertia(frame: FrameSegment, length_m: float, axis: int = 2, thin: bool = True
                   ) -> pin.Inertia:
    """An exoskeleton frame as a rod along ``axis`` from the joint, [kg], [m], [kg m^2];
    ``thin=False``: as wide as long (the pelvis frame spans the hips and carries the housings
    beside them; its moment about the vertical enters neither planar model)."""
    com = np.zeros(3)
    com[axis] = frame.com_fraction * length_m
    r2 = (frame.radius_of_gyration_fraction * length_m) ** 2
    diag = np.full(3, frame.mass_kg * r2)
    if thin:
        diag[axis] = 0.1 * frame.mass_kg * r2  # thin along its axis
    return pin.Inertia(frame.mass_kg, com, np.diag(diag))


def _shifted(inertia: pin.Inertia, offset: ArrayLike) -> pin.Inertia:
    return pin.SE3(np.eye(3), np.asarray(offset, dtype=float)).act(inertia)


def _scaled(inertia: pin.Inertia, factor: float) -> pin.Inertia:
    return pin.Inertia(factor * inertia.mass, inertia.lever.copy(), factor * inertia.inertia)


class _Builder:
    """Accumulates URDF links and joints."""

    def __init__(self, name: str) -> None:
        self.robot = ET.Element("robot", name=name)
        for material, rgba in MATERIALS.items():
            ET.SubElement(ET.SubElement(self.robot, "material", name=material), "color",
                          rgba=rgba)

    def link(self, name: str, inertia: pin.Inertia | None = None,
             shapes: Iterable[Shape] = ()) -> None:
        link = ET.SubElement(self.robot, "link", name=name)
        add_shapes(link, list(shapes))
        if inertia is None or inertia.mass <= 0.0:
            return
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz=_fmt(inertia.lever), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=f"{inertia.mass:.10g}")
        i = inertia.inertia
        ET.SubElement(inertial, "inertia", ixx=f"{i[0, 0]:.10g}", ixy=f"{i[0, 1]:.10g}",
                      ixz=f"{i[0, 2]:.10g}", iyy=f"{i[1, 1]:.10g}", iyz=f"{i[1, 2]:.10g}",
                      izz=f"{i[2, 2]:.10g}")

    def fixed(self, name: str, parent: str, child: str, xyz: Iterable[float]) -> None:
        joint = ET.SubElement(self.robot, "joint", name=name, type="fixed")
        ET.SubElement(joint, "origin", xyz=_fmt(xyz), rpy="0 0 0")
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)

    def revolute(self, name: str, parent: str, child: str, xyz: Iterable[float],
                 axis: Iterable[float], exo: Exoskeleton, paired: bool) -> None:
        # <limit effort velocity> is one motor's (a paired joint has two: exotraj.model.robot
        # reads a joint without a side prefix as two motors); the damping is the link's, both
        # legs' in the paired model.
        spec = exo.joint(name)
        factor = 2.0 if paired else 1.0
        joint = ET.SubElement(self.robot, "joint", name=name, type="revolute")
        ET.SubElement(joint, "origin", xyz=_fmt(xyz), rpy="0 0 0")
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)
        ET.SubElement(joint, "axis", xyz=_fmt(axis))
        ET.SubElement(joint, "limit", lower=f"{spec.lower_rad:.10g}",
                      upper=f"{spec.upper_rad:.10g}",
                      effort=f"{spec.max_torque_nm:.10g}",
                      velocity=f"{spec.max_speed_rad_s:.10g}")
        ET.SubElement(joint, "dynamics", damping=f"{factor * exo.joint_damping_nms_rad:.10g}",
                      friction="0")
        ET.SubElement(joint, "safety_controller", safety_controller(spec))

    def xml(self) -> str:
        ET.indent(self.robot)
        return '<?xml version="1.0"?>\n' + ET.tostring(self.robot, encoding="unicode") + "\n"


def _foot_inertia(body: BodySegments, exo: Exoskeleton) -> pin.Inertia:
    """One foot with its footplate, in a frame at the ankle axis [kg, m, kg m^2]."""
    plate = exo.footplate
    length = plate.heel_m + plate.toe_m
    inertia = body.foot.to_pinocchio()
    plate_inertia = _frame_inertia(exo.foot, length, axis=0)
    return inertia + _shifted(plate_inertia, [-plate.heel_m, 0.0, -body.ankle_height_m])


def _segment(segment: Segment, frame: FrameSegment) -> pin.Inertia:
    thin = segment.name != "hat"
    return segment.to_pinocchio() + _frame_inertia(frame, segment.length_m, thin=thin)


def _pelvis_less_housings(body: BodySegments, exo: Exoskeleton, mid_hip_m: ArrayLike,
                          housings_m: Iterable[ArrayLike]) -> pin.Inertia:
    """HAT + pelvis frame without the two hip housings (centred at ``housings_m``), in a frame
    where the mid-hip point is ``mid_hip_m`` [m]."""
    pelvis = _shifted(_segment(body.hat, exo.pelvis), mid_hip_m)
    for centre in housings_m:
        pelvis = pelvis - hip_housing(exo, centre)[0]
    return check_physical("pelvis", pelvis)


def _hanging_shapes(body: BodySegments, name: str, down: np.ndarray) -> list[Shape]:
    """A leg segment's cylinder hanging from its upper joint along the unit vector ``down``."""
    length = getattr(body, name).length_m
    return [cylinder_between([0, 0, 0], down * length, segment_radius_m(body, name))]


def build_sagittal_urdf(body: BodySegments, exo: Exoskeleton, seat: Seat | None = None
                        ) -> UrdfModel:
    """The paired-leg triple inverted pendulum (see the module docstring); with a ``seat``,
    the massless frames ``seat`` (welded to the ground) and ``seat_contact`` (on the thighs,
    `exotraj.model.seat`)."""
    b = _Builder("exotraj_sagittal")
    shapes = paired_shapes(body, exo)
    b.link("ground")
    b.link("feet", _scaled(_foot_inertia(body, exo), 2.0), shapes["feet"])
    b.fixed("feet_to_ground", "ground", "feet", [0.0, 0.0, body.ankle_height_m])
    b.link("shanks", _scaled(_segment(body.shank, exo.shank), 2.0), shapes["shanks"])
    b.revolute("ankle_pitch", "feet", "shanks", [0, 0, 0], [0, 1, 0], exo, paired=True)
    b.link("thighs", _scaled(_segment(body.thigh, exo.thigh), 2.0), shapes["thighs"])
    b.revolute("knee_pitch", "shanks", "thighs", [0, 0, body.shank.length_m], [0, 1, 0], exo,
               paired=True)
    b.link("trunk", _segment(body.hat, exo.pelvis), shapes["trunk"])
    b.revolute("hip_pitch", "thighs", "trunk", [0, 0, body.thigh.length_m], [0, 1, 0], exo,
               paired=True)
    b.link("shoulder")
    b.fixed("shoulder_frame", "trunk", "shoulder", [0, 0, body.hat.length_m])
    if seat is not None:
        b.link(SEAT_FRAME)
        b.fixed("seat_to_ground", "ground", SEAT_FRAME, seat.position_m)
        b.link(SEAT_CONTACT_FRAME)
        b.fixed("seat_contact_frame", "thighs", SEAT_CONTACT_FRAME, seat_contact_offset_m(body))
    return UrdfModel("sagittal", b.xml(), body.total_mass_kg + exo.total_mass_kg)


def build_frontal_urdf(body: BodySegments, exo: Exoskeleton, stance: str = "right"
                       ) -> UrdfModel:
    """Single stance on ``stance`` ("right" or "left"), the other leg free (module docstring)."""
    if stance not in ("right", "left"):
        raise ModelError(f"stance = {stance!r}: expected 'right' or 'left'")
    free = "left" if stance == "right" else "right"
    # Mirroring the right-stance chain in the sagittal plane: y -> -y, roll axes x -> -x.
    s = -1.0 if stance == "right" else 1.0  # side of the stance ankle (y of the stance foot)
    roll_axis = [1.0, 0.0, 0.0] if stance == "right" else [-1.0, 0.0, 0.0]
    half_ankles = 0.5 * exo.footplate.ankle_separation_m
    half_hips = 0.5 * body.hip_separation_m
    leg_len = body.shank.length_m + body.thigh.length_m
    inward = -s * (half_ankles - half_hips)  # lateral step from an ankle up to its hip

    b = _Builder(f"exotraj_frontal_{stance}")
    b.link("ground")
    b.link(f"{stance}_foot", _foot_inertia(body, exo),
           foot_shapes(body, exo, [0.0, 0.0, -body.ankle_height_m]))
    b.fixed(f"{stance}_foot_to_ground", "ground", f"{stance}_foot",
            [0.0, s * half_ankles, body.ankle_height_m])

    # Stance leg: shank and thigh as one straight link from the ankle to the hip, with the
    # stance side's hip housing (it sits between the hip's roll and locked pitch joints).
    slant = np.array([0.0, inward, leg_len]) / leg_len
    shank = _segment(body.shank, exo.shank)
    shank = pin.Inertia(shank.mass, slant * shank.lever[2], shank.inertia)
    thigh = _segment(body.thigh, exo.thigh)
    thigh = pin.Inertia(thigh.mass, slant * (body.shank.length_m + thigh.lever[2]),
                        thigh.inertia)
    offset = exo.hip_housing.lateral_offset_m
    housing, housing_shape = hip_housing(exo, [0.0, inward + s * offset, leg_len])
    knee = slant * body.shank.length_m
    b.link(f"{stance}_leg", shank + thigh + housing,
           [cylinder_between([0, 0, 0], knee, segment_radius_m(body, "shank")),
            cylinder_between(knee, slant * leg_len, segment_radius_m(body, "thigh")),
            housing_shape])
    b.revolute(f"{stance}_ankle_roll", f"{stance}_foot", f"{stance}_leg", [0, 0, 0], roll_axis,
               exo, paired=False)

    # Pelvis + HAT, frame at the stance hip; the HAT sits midway between the hips. The hip
    # housings ride the legs' side of the hip roll joints.
    b.link("pelvis", _pelvis_less_housings(body, exo, [0.0, -s * half_hips, 0.0],
                                           [[0.0, s * offset, 0.0],
                                            [0.0, -s * (2.0 * half_hips + offset), 0.0]]),
           trunk_shapes(body, exo, [0.0, -s * half_hips, 0.0]))
    b.revolute(f"{stance}_hip_roll", f"{stance}_leg", "pelvis", [0.0, inward, leg_len],
               roll_axis, exo, paired=False)

    # Free leg, hanging from the other hip: roll, then (the housing) pitch, then knee.
    free_housing, free_housing_shape = hip_housing(exo, [0.0, -s * offset, 0.0])
    b.link(f"{free}_hip", free_housing, [free_housing_shape])
    b.revolute(f"{free}_hip_roll", "pelvis", f"{free}_hip", [0.0, -2.0 * s * half_hips, 0.0],
               roll_axis, exo, paired=False)
    # From the free hip down to its ankle: the same lateral step outward as the stance leg's
    # step inward from its ankle up to its hip (the two ankles are wider apart than the hips).
    down = np.array([0.0, inward, -leg_len]) / leg_len
    free_thigh = _segment(body.thigh, exo.thigh)
    # The thigh's COM measured from the knee upward; from the hip it is (L - c) down the line.
    free_thigh = pin.Inertia(free_thigh.mass,
                             down * (body.thigh.length_m - free_thigh.lever[2]),
                             free_thigh.inertia)
    b.link(f"{free}_thigh", free_thigh, _hanging_shapes(body, "thigh", down))
    pitch_axis = [0.0, -1.0, 0.0]  # hanging leg: flexion > 0 at the hip, < 0 at the knee
    b.revolute(f"{free}_hip_pitch", f"{free}_hip", f"{free}_thigh", [0, 0, 0], pitch_axis, exo,
               paired=False)
    free_shank = _segment(body.shank, exo.shank)
    free_shank = pin.Inertia(free_shank.mass,
                             down * (body.shank.length_m - free_shank.lever[2]),
                             free_shank.inertia)
    b.link(f"{free}_shank", free_shank, _hanging_shapes(body, "shank", down))
    b.revolute(f"{free}_knee_pitch", f"{free}_thigh", f"{free}_shank",
               down * body.thigh.length_m, pitch_axis, exo, paired=False)
    # The free foot, rigid with the shank, origin at the sole under the free ankle.
    foot = _shifted(_foot_inertia(body, exo), [0.0, 0.0, body.ankle_height_m])
    b.link(f"{free}_foot", foot, foot_shapes(body, exo, [0.0, 0.0, 0.0]))
    b.fixed(f"{free}_foot_frame", f"{free}_shank", f"{free}_foot",
            down * body.shank.length_m + np.array([0.0, 0.0, -body.ankle_height_m]))
    return UrdfModel(f"frontal_{stance}", b.xml(), body.total_mass_kg + exo.total_mass_kg)


def build_urdf(name: str, body: BodySegments | Patient, exo: Exoskeleton,
               seat: Seat | None = None) -> UrdfModel:
    """One of ``MODEL_NAMES``, for a patient (dimensioned by its table) or given segments;
    a ``seat`` only in the sagittal model."""
    if isinstance(body, Patient):
        body = body.segments()
    if name == "sagittal":
        return build_sagittal_urdf(body, exo, seat)
    if seat is not None:
        raise ModelError(f"model {name!r}: a seat is only modelled in the sagittal model")
    if name in ("frontal_right", "frontal_left"):
        return build_frontal_urdf(body, exo, stance=name.removeprefix("frontal_"))
    raise ModelError(f"model name {name!r}: expected one of {', '.join(MODEL_NAMES)}")


def write_urdfs(body: BodySegments | Patient, exo: Exoskeleton, out_dir: str | Path,
                extra: Iterable[UrdfModel] = ()) -> dict[str, Path]:
    """Write every model's URDF into ``out_dir``; atomic (a failed run leaves no partial file).

    ``extra``: more models to write with them (``exotraj urdf`` adds the device,
    ``exotraj.model.device_urdf``). Each file is validated (yourdfpy and Pinocchio, total mass)
    before it replaces anything. Returns the path of each model by name.
    """
    from exotraj.model.robot import check_urdf  # local: robot imports this module

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if isinstance(body, Patient):
        body = body.segments()
    models = [build_urdf(name, body, exo) for name in MODEL_NAMES] + list(extra)
    staged: list[tuple[Path, Path]] = []
    try:
        for model in models:
            fd, tmp_name = tempfile.mkstemp(dir=out, prefix=f".{model.file_name}.",
                                            suffix=".tmp")
            with os.fdopen(fd, "w") as fh:
                fh.write(model.xml)
            check_urdf(Path(tmp_name), expected_mass_kg=model.total_mass_kg)
            staged.append((Path(tmp_name), out / model.file_name))
    except BaseException:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)
        for leftover in out.glob(".exotraj_*.tmp"):
            leftover.unlink(missing_ok=True)
        raise
    for tmp, final in staged:
        tmp.chmod(0o644)
        os.replace(tmp, final)
    return {m.name: out / m.file_name for m in models}
