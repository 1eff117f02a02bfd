"""Patients from a full-body URDF the user already has (``exotraj urdf --from-urdf PATH``).

The segment parameters are read with Pinocchio at the URDF's neutral configuration: every body
is classified by its link name as a thigh, shank or foot of the left or right leg, or as part
of the HAT (all the rest: pelvis, trunk, head, arms, and the root link welded to the
universe). The legs' joint centres give the segment lengths; each leg segment is expressed in
exotraj's frame (x forward, z up, origin at its lower joint) and the two legs are averaged into
the per-leg segment of ``BodySegments`` (their asymmetry is reported). The HAT is expressed at
the mid-hip point.

The shipped example is example-robot-data's ``human_description`` (ISB axes: x forward, y up,
z right). A URDF carries no stature and no sole: the stature is estimated from the hip height
with the Drillis-Contini fractions (hip 0.530 H, ankle 0.039 H), the ankle height and heel
offset from the same landmark table. ``compare_with_table`` reports how far its segment masses
and standing COG height are from Winter's table for the same stature and mass.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from importlib import metadata, resources
from pathlib import Path

import numpy as np
import pinocchio as pin

from exotraj.errors import ModelError
from exotraj.model.patient import BodySegments, Patient, Segment

__all__ = [
    "HumanUrdfLayout",
    "TableComparison",
    "UrdfPatient",
    "compare_with_table",
    "human_description_urdf",
    "read_urdf_patient",
]


@dataclass(frozen=True, slots=True)
class HumanUrdfLayout:
    """How to read a full-body URDF: axes, and link-name keys of the leg segments.

    forward_axis / up_axis: the URDF's forward and up directions (unit vectors in its root
    frame); *_key: substrings of the link names of each leg segment; left_key/right_key:
    substrings telling the side. Defaults fit example-robot-data's ``human_description``.
    """

    forward_axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    up_axis: tuple[float, float, float] = (0.0, 1.0, 0.0)
    thigh_key: str = "upperleg"
    shank_key: str = "lowerleg"
    foot_key: str = "foot"
    left_key: str = "left"
    right_key: str = "right"

    def rotation(self) -> np.ndarray:
        """Rows: exotraj's x (forward), y (left), z (up) in the URDF's root frame."""
        fwd = np.array(self.forward_axis, dtype=float)
        up = np.array(self.up_axis, dtype=float)
        fwd, up = fwd / np.linalg.norm(fwd), up / np.linalg.norm(up)
        if abs(fwd @ up) > 1e-9:
            raise ModelError(f"forward_axis {self.forward_axis} and up_axis {self.up_axis} "
                             "must be orthogonal")
        return np.vstack([fwd, np.cross(up, fwd), up])


@dataclass(frozen=True, slots=True)
class UrdfPatient:
    """Segments read from a URDF, with what was estimated and the legs' asymmetry."""

    source: Path
    body: BodySegments
    mass_kg: float
    estimated_height_m: float
    leg_asymmetry_kg: dict[str, float]


def human_description_urdf() -> Path:
    """Path of example-robot-data's ``human_description`` URDF (shipped with the wheel)."""
    try:
        files = metadata.files("example-robot-data") or []
    except metadata.PackageNotFoundError as err:
        raise ModelError("example-robot-data is not installed: pip install example-robot-data"
                         ) from err
    for f in files:
        if str(f).endswith("human_description/robots/human.urdf"):
            return Path(f.locate()).resolve()
    raise ModelError("example-robot-data has no human_description/robots/human.urdf")


def _landmarks() -> dict[str, float]:
    text = resources.files("exotraj.data").joinpath("landmarks.csv").read_text()
    return {r["quantity"]: float(r["frac_height"]) for r in csv.DictReader(text.splitlines())}


def _classify(name: str, layout: HumanUrdfLayout) -> tuple[str, str]:
    side = "left" if layout.left_key in name else "right" if layout.right_key in name else ""
    for segment, key in (("thigh", layout.thigh_key), ("shank", layout.shank_key),
                         ("foot", layout.foot_key)):
        if key in name and side:
            return segment, side
    return "hat", ""


def _load_model(path: Path) -> tuple[pin.Model, pin.Data]:
    """The Pinocchio model of ``path`` and its data at the neutral configuration."""
    try:
        model = pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError) as err:
        raise ModelError(f"{path}: Pinocchio cannot load it: {err}") from err
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    return model, data


#: (segment, side) -> the summed inertia of its links, and -> its proximal joint centre [m].
_Groups = dict[tuple[str, str], pin.Inertia]
_Joints = dict[tuple[str, str], np.ndarray]


def _link_inertias(path: Path, model: pin.Model, data: pin.Data, layout: HumanUrdfLayout
                   ) -> tuple[_Groups, _Joints, pin.Inertia]:
    """(the inertia per side and leg segment, its proximal joint centre, the summed inertia of
    all other links) in exotraj axes, at the neutral configuration."""
    rot = layout.rotation()
    world = pin.SE3(rot, np.zeros(3))  # URDF root frame -> exotraj axes
    # Body inertia of each joint, named by its link (the first BODY frame on that joint).
    link_of = {}
    for frame in model.frames:
        parent = getattr(frame, "parentJoint", None)
        parent = frame.parent if parent is None else parent
        if frame.type == pin.FrameType.BODY and parent not in link_of:
            link_of[parent] = frame.name
    groups: _Groups = {}
    joints_of: _Joints = {}
    hat = world.act(model.inertias[0])  # the root link, welded to the universe
    for i in range(1, model.njoints):
        inertia = world.act(data.oMi[i].act(model.inertias[i]))
        segment, side = _classify(link_of.get(i, model.names[i]), layout)
        if segment == "hat":
            hat = hat + inertia
            continue
        key = (segment, side)
        groups[key] = groups.get(key, pin.Inertia.Zero()) + inertia
        if key not in joints_of:  # the proximal joint centre of the segment
            joints_of[key] = rot @ data.oMi[i].translation
    missing = [f"{side} {seg}" for seg in ("thigh", "shank", "foot") for side in ("left", "right")
               if (seg, side) not in groups]
    if missing:
        raise ModelError(f"{path}: no links found for {', '.join(missing)} (link names must "
                         f"contain {layout.thigh_key!r}/{layout.shank_key!r}/{layout.foot_key!r}"
                         f" and {layout.left_key!r}/{layout.right_key!r})")
    return groups, joints_of, hat


def _leg_segment(path: Path, groups: _Groups, joints_of: _Joints, name: str,
                 lower: str | None) -> tuple[Segment, float]:
    """The mean of the left and right ``name`` about its proximal joint, its length to the
    ``lower`` joint, and the left-right mass difference [kg]."""
    parts = []
    for side in ("left", "right"):
        origin = joints_of[(lower, side)] if lower else joints_of[(name, side)]
        if name == "foot":
            origin = joints_of[("foot", side)]
        parts.append(pin.SE3(np.eye(3), -origin).act(groups[(name, side)]))
    left, right = parts
    mean = pin.Inertia(0.5 * (left.mass + right.mass), 0.5 * (left.lever + right.lever),
                       0.5 * (left.inertia + right.inertia))
    top = joints_of[(name, "left")]
    bottom = joints_of[(lower, "left")] if lower else top
    length = float(np.linalg.norm(top - bottom))
    return (Segment.from_pinocchio(name, length, mean, f"{path.name}: {name} links"),
            abs(left.mass - right.mass))


def read_urdf_patient(urdf: str | Path, layout: HumanUrdfLayout = HumanUrdfLayout()
                      ) -> UrdfPatient:
    """Read the segments of a full-body URDF (see the module docstring)."""
    path = Path(urdf)
    model, data = _load_model(path)
    groups, joints_of, hat = _link_inertias(path, model, data, layout)
    # Lower joint of each segment: the knee for the thigh, the ankle for the shank and foot.
    thigh, d_thigh = _leg_segment(path, groups, joints_of, "thigh", "shank")
    shank, d_shank = _leg_segment(path, groups, joints_of, "shank", "foot")
    foot, d_foot = _leg_segment(path, groups, joints_of, "foot", None)
    lm = _landmarks()
    hip_height_above_ankle = thigh.length_m + shank.length_m
    height = hip_height_above_ankle / (0.530 - lm["ankle_height"])
    ankle_height = lm["ankle_height"] * height
    # A URDF has no heel or toe: the foot length is Drillis-Contini's 0.152 H.
    foot = Segment("foot", 0.152 * height, foot.mass_kg, foot.com_m, foot.inertia_kg_m2,
                   foot.source)
    hips = 0.5 * (joints_of[("thigh", "left")] + joints_of[("thigh", "right")])
    hat_local = pin.SE3(np.eye(3), -hips).act(hat)
    hat_seg = Segment.from_pinocchio("hat", 0.288 * height, hat_local,
                                     f"{path.name}: all other links")
    body = BodySegments(
        foot=foot, shank=shank, thigh=thigh, hat=hat_seg, ankle_height_m=ankle_height,
        heel_behind_ankle_m=lm["heel_behind_ankle"] * height,
        foot_width_m=lm["foot_width"] * height,
        hip_separation_m=float(np.linalg.norm(joints_of[("thigh", "left")]
                                              - joints_of[("thigh", "right")])),
    )
    total = float(sum(model.inertias[i].mass for i in range(model.njoints)))
    return UrdfPatient(path, body, total, height,
                       {"thigh": d_thigh, "shank": d_shank, "foot": d_foot})


@dataclass(frozen=True, slots=True)
class TableComparison:
    """Segment masses [kg] and standing COG height [m]: URDF vs a table, same H and M."""

    table: str
    height_m: float
    mass_kg: float
    rows: tuple[tuple[str, float, float], ...]  # (quantity, urdf value, table value)

    def format(self) -> str:
        lines = [f"{'quantity':<24}{'URDF':>10}{self.table:>10}{'diff':>10}"]
        for name, urdf_value, table_value in self.rows:
            lines.append(f"{name:<24}{urdf_value:>10.3f}{table_value:>10.3f}"
                         f"{urdf_value - table_value:>+10.3f}")
        return "\n".join(lines)


def standing_com_height_m(body: BodySegments) -> float:
    """Whole-body COG height of the patient alone, standing upright [m] (feet included)."""
    total = 0.0
    for seg, base, count in ((body.foot, body.ankle_height_m, 2),
                             (body.shank, body.ankle_height_m, 2),
                             (body.thigh, body.ankle_height_m + body.shank.length_m, 2),
                             (body.hat, body.hip_height_m, 1)):
        total += count * seg.mass_kg * (base + seg.com_m[2])
    return total / body.total_mass_kg


def compare_with_table(urdf_patient: UrdfPatient, table: str = "winter") -> TableComparison:
    """Compare a URDF's segments with a table dimensioned for its stature and mass."""
    patient = Patient(round(urdf_patient.estimated_height_m, 4),
                      round(urdf_patient.mass_kg, 4), table=table)
    ref = patient.segments()
    mine = urdf_patient.body
    rows = tuple(
        (f"{name}_mass_kg", getattr(mine, name).mass_kg, getattr(ref, name).mass_kg)
        for name in ("foot", "shank", "thigh", "hat")
    ) + (("standing_com_height_m", standing_com_height_m(mine), standing_com_height_m(ref)),)
    return TableComparison(table, patient.height_m, patient.mass_kg, rows)
