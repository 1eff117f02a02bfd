"""An OpenSim 4 model's kinematic tree, read from its ``.osim`` file: what a ``.mot`` must respect.

Read: every joint of the ``JointSet`` (``CustomJoint`` with its ``SpatialTransform``; ``PinJoint``
about the joint frames' z; ``UniversalJoint`` about x then y; ``WeldJoint``), the joint frames
(``PhysicalOffsetFrame``: translation [m] and body-fixed x-y-z orientation [rad] in the frame it
is attached to), the coordinates (default, range, locked) and the ``CoordinateCouplerConstraint``s
(Rajagopal's ``knee_angle_r_beta = knee_angle_r``). The stock models gait2392 and Rajagopal 2016
ship with exotraj (``exotraj/data/osim``, gzip-compressed, unchanged; credits in its README).
"""

from __future__ import annotations

import gzip
import hashlib
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from exotraj.errors import ExotrajError
from exotraj.export.opensim.functions import Function, read_function

__all__ = ["STOCK_MODELS", "Coordinate", "Coupler", "Joint", "OsimModel", "TransformAxis",
           "load_osim_model"]

#: The stock models by their command-line name -> the shipped file (exotraj/data/osim).
STOCK_MODELS = {"gait2392": "gait2392_thelen2003muscle.osim.gz",
                "rajagopal": "Rajagopal2016.osim.gz"}


@dataclass(frozen=True, slots=True)
class Coordinate:
    """A generalized coordinate: default and range in its unit ([rad] or [m]), locked?,
    rotational (it turns a body: [rad], written in degrees) or translational ([m])."""

    name: str
    joint: str
    default: float
    lower: float
    upper: float
    locked: bool
    rotational: bool


@dataclass(frozen=True, slots=True)
class TransformAxis:
    """One axis of a joint: a rotation about (or translation along) ``axis`` [unit vector] by
    ``function`` of ``coordinates`` ([rad] or [m])."""

    rotation: bool
    axis: np.ndarray
    coordinates: tuple[str, ...]
    function: Function


@dataclass(frozen=True, slots=True)
class Joint:
    """A joint from the parent body to the child body. ``parent_offset`` / ``child_offset``: the
    joint frames F and M as 4x4 transforms in their bodies; ``axes``: rotations (body-fixed
    sequence, each axis in the frame the earlier rotations left) then translations (in F)."""

    name: str
    kind: str
    parent: str
    child: str
    parent_offset: np.ndarray
    child_offset: np.ndarray
    axes: tuple[TransformAxis, ...]

    @property
    def child_inverse(self) -> np.ndarray:
        """The child body's pose in the joint frame M (4x4)."""
        return _inverse(self.child_offset)


@dataclass(frozen=True, slots=True)
class Coupler:
    """``dependent = function(independent)`` (a CoordinateCouplerConstraint)."""

    dependent: str
    independent: str
    function: Function


@dataclass(frozen=True, slots=True)
class OsimModel:
    """An OpenSim model's kinematics: ``joints`` by child body, in file order (parents first
    in every model OpenSim writes), ``coordinates`` by name, ``couplers``; ``source`` its file or
    stock name and ``sha256`` of its (uncompressed) text."""

    name: str
    source: str
    sha256: str
    joints: dict[str, Joint]
    coordinates: dict[str, Coordinate]
    couplers: tuple[Coupler, ...]

    def has(self, coordinate: str) -> bool:
        return coordinate in self.coordinates

    def free(self, coordinate: str) -> bool:
        """The model has ``coordinate`` and does not lock it."""
        c = self.coordinates.get(coordinate)
        return c is not None and not c.locked


def _inverse(x: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = x[:3, :3].T
    out[:3, 3] = -x[:3, :3].T @ x[:3, 3]
    return out


def _vec(text: str | None, n: int, where: str) -> np.ndarray:
    try:
        values = np.array([float(v) for v in (text or "").split()])
    except ValueError:
        values = np.zeros(0)
    if values.shape != (n,):
        raise ExotrajError(f"{where}: expected {n} numbers, got {text!r}")
    return values


def rotation_xyz(angles: np.ndarray) -> np.ndarray:
    """Body-fixed x-y-z rotation (OpenSim's frame ``orientation``) [rad] -> 3x3."""
    out = np.eye(3)
    for k, a in enumerate(angles):
        c, s = np.cos(a), np.sin(a)
        i, j = (k + 1) % 3, (k + 2) % 3
        r = np.eye(3)
        r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
        out = out @ r
    return out


def _transform(element: ET.Element, where: str) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = rotation_xyz(_vec(element.findtext("orientation"), 3, f"{where} orientation"))
    out[:3, 3] = _vec(element.findtext("translation"), 3, f"{where} translation")
    return out


def _frame(frames: dict[str, ET.Element], socket: str, where: str) -> tuple[str, np.ndarray]:
    """(body, transform of the frame in that body) of a joint's socket (a local offset frame,
    possibly attached to another one, or a body path such as ``/bodyset/femur_r``)."""
    pose = np.eye(4)
    seen = 0
    while True:
        name = socket.rsplit("/", 1)[-1]
        if name in frames and not socket.startswith("/"):
            frame = frames[name]
            pose = _transform(frame, f"{where} frame {name}") @ pose
            socket = frame.findtext("socket_parent") or ""
            seen += 1
            if seen > len(frames):
                raise ExotrajError(f"{where}: its frames form a loop")
            continue
        return name, pose


def _axes(joint: ET.Element, kind: str, where: str) -> tuple[TransformAxis, ...]:
    names = tuple(c.get("name", "") for c in joint.iter("Coordinate"))
    if kind == "CustomJoint":
        out = []
        for axis in joint.iter("TransformAxis"):
            label = axis.get("name", "")
            coords = tuple((axis.findtext("coordinates") or "").split())
            function = read_function(axis, f"{where} {label}")
            out.append(TransformAxis(label.startswith("rotation"),
                                     _unit(_vec(axis.findtext("axis"), 3, f"{where} {label}"),
                                           f"{where} {label}"), coords, function))
        return tuple(out)
    identity = Function("linear", np.array([1.0, 0.0]), np.zeros(0))
    if kind == "PinJoint":
        return (TransformAxis(True, np.array([0.0, 0.0, 1.0]), names[:1], identity),)
    if kind == "UniversalJoint":
        return (TransformAxis(True, np.array([1.0, 0.0, 0.0]), names[:1], identity),
                TransformAxis(True, np.array([0.0, 1.0, 0.0]), names[1:2], identity))
    if kind == "WeldJoint":
        return ()
    raise ExotrajError(f"{where}: a {kind} is not supported (CustomJoint, PinJoint, "
                       "UniversalJoint and WeldJoint are)")


def _unit(v: np.ndarray, where: str) -> np.ndarray:
    n = float(np.linalg.norm(v))
    if n == 0.0:
        raise ExotrajError(f"{where}: a zero axis")
    return v / n


def _coordinate(c: ET.Element, joint: str, rotational: bool) -> Coordinate:
    name = c.get("name", "")
    lo, hi = _vec(c.findtext("range") or "-1e9 1e9", 2, f"coordinate {name} range")
    return Coordinate(name, joint, float(c.findtext("default_value") or 0.0), float(lo),
                      float(hi), (c.findtext("locked") or "false").strip() == "true", rotational)


def parse_osim(text: str, source: str) -> OsimModel:
    """The kinematics of an OpenSim 4 model (``Version >= 40000``) from its XML ``text``."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as err:
        raise ExotrajError(f"{source}: not an XML file: {err}") from err
    version = int(root.get("Version", "0") or 0)
    model = root.find("Model")
    if model is None or version < 40000:
        raise ExotrajError(f"{source}: not an OpenSim 4 model (Version={version}); open it in "
                           "OpenSim 4 and save it again")
    joints: dict[str, Joint] = {}
    coordinates: dict[str, Coordinate] = {}
    for j in model.findall("./JointSet/objects/*"):
        name, where = j.get("name", ""), f"{source}: joint {j.get('name')}"
        frames = {f.get("name", ""): f for f in j.findall("./frames/PhysicalOffsetFrame")}
        parent, f_pose = _frame(frames, j.findtext("socket_parent_frame") or "", where)
        child, m_pose = _frame(frames, j.findtext("socket_child_frame") or "", where)
        axes = _axes(j, j.tag, where)
        joints[child] = Joint(name, j.tag, parent, child, f_pose, m_pose, axes)
        for c in j.iter("Coordinate"):
            # rotational (in degrees in a .mot) unless it only translates (OpenSim converts
            # its Rotational and Coupled coordinates, such as knee_angle_r_beta, alike)
            cname = c.get("name", "")
            turns = any(a.rotation for a in axes if cname in a.coordinates)
            moves = any(cname in a.coordinates for a in axes)
            coordinates[cname] = _coordinate(c, name, turns or not moves)
    couplers = tuple(
        Coupler(c.findtext("dependent_coordinate_name", "").strip(),
                c.findtext("independent_coordinate_names", "").strip(),
                read_function(c.find("coupled_coordinates_function"), f"{source}: coupler"))
        for c in model.findall("./ConstraintSet/objects/CoordinateCouplerConstraint")
        if (c.findtext("isEnforced") or "true").strip() == "true")
    sha = hashlib.sha256(text.encode()).hexdigest()
    return OsimModel(model.get("name", source), source, sha, joints, coordinates, couplers)


def load_osim_model(model: str | Path) -> OsimModel:
    """A stock model by name (``gait2392``, ``rajagopal``) or an ``.osim`` (``.osim.gz``) file."""
    if str(model) in STOCK_MODELS:
        data = resources.files("exotraj").joinpath("data/osim", STOCK_MODELS[str(model)])
        return parse_osim(gzip.decompress(data.read_bytes()).decode(), str(model))
    path = Path(model)
    if not path.is_file():
        raise ExotrajError(f"{path}: no such OpenSim model (give gait2392, rajagopal or an "
                           ".osim file)")
    raw = path.read_bytes()
    return parse_osim((gzip.decompress(raw) if path.suffix == ".gz" else raw).decode(), str(path))
