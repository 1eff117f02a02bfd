"""The bodies the URDFs show and collide: shapes sized from the segment table, and the housings.

Every segment of the patient is a cylinder of its table length and of the radius that gives it
its table mass at ``BODY_DENSITY_KG_M3``; the cylinders stop ``JOINT_GAP_FRACTION`` of their
length short of each joint, so that no two bodies touch when standing (MuJoCo collides every
pair of bodies that are not parent and child). The feet are boxes (heel to toe, the foot width,
sole to ankle axis) on their footplates (boxes of the device's plate size, ``PLATE_THICKNESS_M``
thick, under the sole); the HAT ends in a head sphere (on the HAT's link); the hip
housings (``exotraj.model.exoskeleton.HipHousing``) are cylinders along the hip pitch axis and
the device's ankle yokes small spheres. Visual and collision geometry are the same shapes.

The hip housings and the ankle yokes are parts of the device that sit BETWEEN two joints (the
device URDF's ``<side>_hip`` and ``<side>_ankle`` links): their mass is taken from the frame
they belong to (pelvis, shank), so that the total mass is unchanged. Each is a rigid body with
a physical inertia (MuJoCo refuses massless moving links).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from exotraj.errors import ModelError
from exotraj.model.exoskeleton import Exoskeleton, JointSpec
from exotraj.model.patient import BodySegments, Segment

__all__ = [
    "ANKLE_YOKE_RADIUS_M",
    "ANKLE_YOKE_SHANK_FRACTION",
    "BODY_DENSITY_KG_M3",
    "HEAD_RADIUS_FRACTION",
    "JOINT_GAP_FRACTION",
    "LEG_RADIUS_CAP",
    "MATERIALS",
    "PLATE_THICKNESS_M",
    "SAFETY_RAMP_RAD",
    "Shape",
    "add_shapes",
    "ankle_yoke",
    "check_physical",
    "cylinder_between",
    "foot_shapes",
    "head_shape",
    "hip_housing",
    "leg_lateral_m",
    "paired_shapes",
    "safety_controller",
    "segment_radius_m",
    "trunk_shapes",
]

#: Mean density of the limbs and trunk [kg/m^3] (Dempster's segment densities, 1.04..1.11).
BODY_DENSITY_KG_M3 = 1050.0
#: Each segment cylinder leaves this fraction of its length free at both joints.
JOINT_GAP_FRACTION = 0.06
#: A leg cylinder's radius is at most this fraction of the hip separation, so that the thighs
#: do not touch standing (real ones may: de Leva's female thigh would be 0.088 m at 1.65 m).
LEG_RADIUS_CAP = 0.45
#: Footplate thickness under the sole [m].
PLATE_THICKNESS_M = 0.012
#: Head radius as a fraction of the stature (0.096 m at 1.75 m; a head circumference of 0.60 m).
HEAD_RADIUS_FRACTION = 0.055
#: The ankle's roll-pitch cross piece (device URDF): its share of the shank frame's mass, a
#: solid sphere of this radius [m] at the ankle centre (on both ankle axes).
ANKLE_YOKE_SHANK_FRACTION = 0.1
ANKLE_YOKE_RADIUS_M = 0.03
#: The safety controller lets a joint run at full speed until this far from its end stop [rad]
#: (k_position = max speed / ramp) and then slows it linearly to rest at the stop.
SAFETY_RAMP_RAD = 0.1
#: name -> RGBA of the URDF materials (colour-blind-safe Okabe-Ito: patient, device).
MATERIALS = {"patient": "0.90 0.62 0.0 1", "device": "0.0 0.45 0.70 1"}


def _fmt(values: Iterable[float]) -> str:
    return " ".join(f"{v:.10g}" for v in values)


@dataclass(frozen=True, slots=True)
class Shape:
    """One URDF geometry: ``kind`` box (size = x, y, z [m]), cylinder (radius, length [m],
    along its local z) or sphere (radius [m]), placed at ``xyz`` [m] turned by ``rpy`` [rad]
    in its link's frame; ``material`` is a key of ``MATERIALS``."""

    kind: str
    size: tuple[float, ...]
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    material: str = "patient"

    def __post_init__(self) -> None:
        count = {"box": 3, "cylinder": 2, "sphere": 1}.get(self.kind)
        if count is None or len(self.size) != count or min(self.size) <= 0.0:
            raise ModelError(f"Shape({self.kind!r}, {self.size}): expected a box (3 sizes), "
                             "cylinder (radius, length) or sphere (radius), all > 0 [m]")

    def element(self) -> ET.Element:
        geometry = ET.Element("geometry")
        if self.kind == "box":
            ET.SubElement(geometry, "box", size=_fmt(self.size))
        elif self.kind == "cylinder":
            ET.SubElement(geometry, "cylinder", radius=f"{self.size[0]:.10g}",
                          length=f"{self.size[1]:.10g}")
        else:
            ET.SubElement(geometry, "sphere", radius=f"{self.size[0]:.10g}")
        return geometry


def add_shapes(link: ET.Element, shapes: Sequence[Shape]) -> None:
    """Append each shape to ``link`` as a ``<visual>`` and as a ``<collision>``."""
    for tag in ("visual", "collision"):
        for shape in shapes:
            element = ET.SubElement(link, tag)
            ET.SubElement(element, "origin", xyz=_fmt(shape.xyz), rpy=_fmt(shape.rpy))
            element.append(shape.element())
            if tag == "visual":
                ET.SubElement(element, "material", name=shape.material)


def segment_radius_m(body: BodySegments, name: str) -> float:
    """The radius of a cylinder of segment ``name``'s length and mass at the body density [m];
    a leg's at most ``LEG_RADIUS_CAP`` of the hip separation."""
    segment: Segment = getattr(body, name)
    radius = math.sqrt(segment.mass_kg / (BODY_DENSITY_KG_M3 * math.pi * segment.length_m))
    if name == "hat":
        return radius
    return min(radius, LEG_RADIUS_CAP * body.hip_separation_m)


def cylinder_between(start_m: ArrayLike, end_m: ArrayLike, radius_m: float,
                     material: str = "patient") -> Shape:
    """A cylinder on the segment from ``start_m`` to ``end_m`` [m], short of both ends by
    ``JOINT_GAP_FRACTION`` of its length."""
    a, b = np.asarray(start_m, dtype=float), np.asarray(end_m, dtype=float)
    axis = b - a
    length = float(np.linalg.norm(axis))
    centre = 0.5 * (a + b)
    # URDF's rpy turns z to (sin p cos r, -sin r, cos p cos r): solve for the unit axis.
    roll = math.asin(float(np.clip(-axis[1] / length, -1.0, 1.0)))
    pitch = math.atan2(float(axis[0]), float(axis[2]))
    return Shape("cylinder", (radius_m, (1.0 - 2.0 * JOINT_GAP_FRACTION) * length),
                 (float(centre[0]), float(centre[1]), float(centre[2])), (roll, pitch, 0.0),
                 material)


def foot_shapes(body: BodySegments, exo: Exoskeleton, sole_m: ArrayLike) -> list[Shape]:
    """The foot (heel to toe, sole to ankle axis) and its footplate under the sole; ``sole_m``
    is the point of the sole under the ankle axis in the link's frame [m]."""
    sole = np.asarray(sole_m, dtype=float)
    heel = body.heel_behind_ankle_m
    foot = Shape("box", (body.foot.length_m, body.foot_width_m, body.ankle_height_m),
                 tuple(sole + [0.5 * body.foot.length_m - heel, 0.0,  # type: ignore[arg-type]
                               0.5 * body.ankle_height_m]))
    plate = exo.footplate
    plate_shape = Shape("box", (plate.heel_m + plate.toe_m, plate.width_m, PLATE_THICKNESS_M),
                        tuple(sole + [0.5 * (plate.toe_m - plate.heel_m),  # type: ignore[arg-type]
                                      0.0, -0.5 * PLATE_THICKNESS_M]), material="device")
    return [foot, plate_shape]


def head_shape(body: BodySegments, shoulder_m: ArrayLike) -> Shape:
    """The head, a sphere resting on the shoulder point ``shoulder_m`` [m] (the stature from
    the hip height, Drillis-Contini's 0.53 of it)."""
    radius = HEAD_RADIUS_FRACTION * body.hip_height_m / 0.53
    centre = np.asarray(shoulder_m, dtype=float) + [0.0, 0.0, 1.2 * radius]
    return Shape("sphere", (radius,), (float(centre[0]), float(centre[1]), float(centre[2])))


def hip_housing(exo: Exoskeleton, centre_m: ArrayLike) -> tuple[pin.Inertia, Shape]:
    """One hip housing centred at ``centre_m`` [m]: a solid cylinder along y (its inertia
    [kg, m, kg m^2] and shape)."""
    h = exo.hip_housing
    mass, r, w = exo.hip_housing_mass_kg, h.radius_m, h.width_m
    side = mass * (3.0 * r**2 + w**2) / 12.0
    centre = np.asarray(centre_m, dtype=float)
    inertia = pin.Inertia(mass, centre, np.diag([side, 0.5 * mass * r**2, side]))
    shape = Shape("cylinder", (r, w), (float(centre[0]), float(centre[1]), float(centre[2])),
                  (0.5 * math.pi, 0.0, 0.0), "device")
    return inertia, shape


def ankle_yoke(exo: Exoskeleton) -> tuple[pin.Inertia, Shape]:
    """The ankle's cross piece at the ankle centre: a solid sphere (inertia and shape)."""
    mass, r = ANKLE_YOKE_SHANK_FRACTION * exo.shank.mass_kg, ANKLE_YOKE_RADIUS_M
    inertia = pin.Inertia(mass, np.zeros(3), np.eye(3) * 0.4 * mass * r**2)
    return inertia, Shape("sphere", (r,), (0.0, 0.0, 0.0), material="device")


def leg_lateral_m(body: BodySegments, exo: Exoskeleton, side: float) -> tuple[float, float,
                                                                               float]:
    """y of the ankle, knee and hip joint centres of the leg on ``side`` (+1 left, -1 right)
    [m], from the mid-ankle line: the straight leg slants from its ankle in to its hip."""
    ankle = side * 0.5 * exo.footplate.ankle_separation_m
    hip = side * 0.5 * body.hip_separation_m
    share = body.shank.length_m / (body.shank.length_m + body.thigh.length_m)
    return ankle, ankle + share * (hip - ankle), hip


def paired_shapes(body: BodySegments, exo: Exoskeleton) -> dict[str, list[Shape]]:
    """The shapes of the paired sagittal model's links (both legs drawn where they are)."""
    shapes: dict[str, list[Shape]] = {"feet": [], "shanks": [], "thighs": [],
                                      "trunk": trunk_shapes(body, exo)}
    r_shank, r_thigh = segment_radius_m(body, "shank"), segment_radius_m(body, "thigh")
    for side in (1.0, -1.0):
        ankle, knee, hip = leg_lateral_m(body, exo, side)
        shapes["feet"] += foot_shapes(body, exo, [0.0, ankle, -body.ankle_height_m])
        shapes["shanks"].append(cylinder_between([0, ankle, 0], [0, knee, body.shank.length_m],
                                                 r_shank))
        shapes["thighs"].append(cylinder_between([0, knee, 0], [0, hip, body.thigh.length_m],
                                                 r_thigh))
        shapes["trunk"].append(hip_housing(exo, [0.0, hip + side * exo.hip_housing
                                                 .lateral_offset_m, 0.0])[1])
    return shapes


def trunk_shapes(body: BodySegments, exo: Exoskeleton,
                 mid_hip_m: ArrayLike = (0.0, 0.0, 0.0)) -> list[Shape]:
    """The HAT, a cylinder from the mid-hip point ``mid_hip_m`` [m] up to the shoulder, its
    base above the hip housings (MuJoCo collides a root body with its children), and the head
    on it (on the HAT's link: MuJoCo would give a massless frame link the mass of its
    shapes)."""
    base = np.asarray(mid_hip_m, dtype=float)
    bottom = exo.hip_housing.radius_m + JOINT_GAP_FRACTION * body.hat.length_m
    length = body.hat.length_m - bottom - JOINT_GAP_FRACTION * body.hat.length_m
    centre = base + [0.0, 0.0, bottom + 0.5 * length]
    return [Shape("cylinder", (segment_radius_m(body, "hat"), length),
                  (float(centre[0]), float(centre[1]), float(centre[2]))),
            head_shape(body, base + [0.0, 0.0, body.hat.length_m])]


def check_physical(name: str, inertia: pin.Inertia) -> pin.Inertia:
    """``inertia`` if it is a rigid body's (mass > 0, principal moments > 0 that satisfy the
    triangle inequality), else a ``ModelError`` naming the link."""
    moments = np.linalg.eigvalsh(inertia.inertia)
    tol = 1e-12 * max(1.0, float(moments.max()))
    if inertia.mass <= 0.0 or moments.min() <= tol or \
            2.0 * moments.max() > moments.sum() + tol:
        raise ModelError(f"link {name!r}: mass {inertia.mass:.4g} kg and principal moments "
                         f"{np.array2string(moments, precision=4)} kg m^2 are not a rigid "
                         "body's (the housings taken from its frame are too heavy or too far "
                         "out: lower HipHousing.pelvis_mass_fraction or lateral_offset_m)")
    return inertia


def safety_controller(spec: JointSpec) -> dict[str, str]:
    """``<safety_controller>`` attributes: soft limits at the end stops (the planner's range is
    closed, a plan may reach a stop), k_position = max speed / ``SAFETY_RAMP_RAD`` [1/s],
    k_velocity = motor torque / max speed [N m s/rad] (a full-speed error saturates it)."""
    return {"soft_lower_limit": f"{spec.lower_rad:.10g}",
            "soft_upper_limit": f"{spec.upper_rad:.10g}",
            "k_position": f"{spec.max_speed_rad_s / SAFETY_RAMP_RAD:.10g}",
            "k_velocity": f"{spec.max_torque_nm / spec.max_speed_rad_s:.10g}"}
