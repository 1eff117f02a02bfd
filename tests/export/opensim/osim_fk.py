"""An independent forward kinematics of an OpenSim 4 ``.osim`` model, for the tests only.

Written apart from ``exotraj.export.opensim`` (no code shared): its own XML walk, 4x4
homogeneous matrices, scipy's rotations, and the SimmSpline as the solution of a dense linear
system for the knots' second derivatives (Forsythe-Malcolm-Moler end conditions: the third
derivative at each end equals that of the cubic through the four end points), where the
exporter runs the FMM tridiagonal recursion. Semantics (OpenSim's CustomJoint /
Simbody's FunctionBased mobilizer): child in parent = X_PF * X_FM(q) * inverse(X_CM), X_FM's
rotation the product of the rotation axes' rotations in order (each about its axis in the frame
the earlier rotations left), its origin the sum of the translation axes (in F) times their
function values. A PinJoint turns about z of its frames, a WeldJoint is rigid.
"""

from __future__ import annotations

import gzip
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

REPO = Path(__file__).resolve().parents[3]
#: The stock models: the shipped copies (gzip) of ../shared/reference/osim.
STOCK = {"gait2392": REPO / "exotraj/data/osim/gait2392_thelen2003muscle.osim.gz",
         "rajagopal": REPO / "exotraj/data/osim/Rajagopal2016.osim.gz"}


def _numbers(text: str | None) -> np.ndarray:
    return np.array([float(t) for t in (text or "").split()])


def _homogeneous(translation: np.ndarray, xyz_angles: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = Rotation.from_euler("XYZ", xyz_angles).as_matrix()  # intrinsic x-y-z
    out[:3, 3] = translation
    return out


def _spline(x: np.ndarray, y: np.ndarray):
    """The FMM cubic spline through (x, y) as a callable (linear beyond the ends)."""
    n = len(x)
    h = np.diff(x)
    a = np.zeros((n, n))
    rhs = np.zeros(n)
    for i in range(1, n - 1):  # continuity of the first derivative at the inner knots
        a[i, i - 1], a[i, i], a[i, i + 1] = h[i - 1], 2 * (h[i - 1] + h[i]), h[i]
        rhs[i] = 6 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1])

    def third(ix: list[int]) -> float:
        """Third derivative of the cubic through the points ``ix`` (its 6 * leading coefficient)."""
        return 6.0 * np.polyfit(x[ix], y[ix], 3)[0]

    # end conditions on the second derivatives m: (m1 - m0) / h0 = third(0..3), likewise at n
    a[0, 0], a[0, 1], rhs[0] = -1.0 / h[0], 1.0 / h[0], third([0, 1, 2, 3])
    a[-1, -2], a[-1, -1], rhs[-1] = -1.0 / h[-1], 1.0 / h[-1], third([n - 4, n - 3, n - 2, n - 1])
    m = np.linalg.solve(a, rhs)

    def value(t: float) -> float:
        slope0 = (y[1] - y[0]) / h[0] - h[0] * (2 * m[0] + m[1]) / 6
        slope1 = (y[-1] - y[-2]) / h[-1] + h[-1] * (m[-2] + 2 * m[-1]) / 6
        if t < x[0]:
            return y[0] + (t - x[0]) * slope0
        if t > x[-1]:
            return y[-1] + (t - x[-1]) * slope1
        i = min(int(np.searchsorted(x, t, side="right")) - 1, n - 2)
        u, w = x[i + 1] - t, t - x[i]
        return (m[i] * u**3 + m[i + 1] * w**3) / (6 * h[i]) + (y[i] / h[i] - m[i] * h[i] / 6) * u \
            + (y[i + 1] / h[i] - m[i + 1] * h[i] / 6) * w

    return value


def _function(axis: ET.Element):
    for child in axis:
        if child.tag == "Constant":
            v = float(child.findtext("value"))
            return lambda t, v=v: v
        if child.tag == "LinearFunction":
            k, c = _numbers(child.findtext("coefficients"))
            return lambda t, k=k, c=c: k * t + c
        if child.tag == "SimmSpline":
            return _spline(_numbers(child.findtext("x")), _numbers(child.findtext("y")))
    raise ValueError(f"no function under {axis.get('name')}")


class OsimKinematics:
    """Body poses of an .osim model for a dict of coordinate values ([rad] or [m])."""

    def __init__(self, text: str) -> None:
        root = ET.fromstring(text)
        self.joints: dict[str, dict] = {}
        self.coordinates: dict[str, dict] = {}
        for joint in root.find("Model").find("JointSet").find("objects"):
            frames = {f.get("name"): f for f in joint.find("frames")}
            parent = self._frame(frames, joint.findtext("socket_parent_frame"))
            child = self._frame(frames, joint.findtext("socket_child_frame"))
            axes = []
            if joint.tag == "CustomJoint":
                for axis in joint.find("SpatialTransform"):
                    names = (axis.findtext("coordinates") or "").split()
                    axes.append((axis.get("name").startswith("rotation"),
                                 _numbers(axis.findtext("axis")), names[0] if names else None,
                                 _function(axis)))
            elif joint.tag == "PinJoint":
                name = joint.find("coordinates")[0].get("name")
                axes.append((True, np.array([0.0, 0.0, 1.0]), name, lambda t: t))
            elif joint.tag != "WeldJoint":
                continue  # the arms' UniversalJoints: not on the way to the feet
            self.joints[child[0]] = {"parent": parent[0], "X_PF": parent[1],
                                     "X_CM": child[1], "axes": axes}
            for c in joint.iter("Coordinate"):
                rotates = any(rot and name == c.get("name") for rot, _, name, _ in axes)
                used = any(name == c.get("name") for _, _, name, _ in axes)
                self.coordinates[c.get("name")] = {
                    "locked": c.findtext("locked").strip() == "true",
                    "default": float(c.findtext("default_value")),
                    "rotational": rotates or not used}

    @staticmethod
    def _frame(frames: dict, socket: str) -> tuple[str, np.ndarray]:
        """(body, pose of the socket frame in that body)."""
        pose = np.eye(4)
        while socket.split("/")[-1] in frames and not socket.startswith("/"):
            frame = frames[socket.split("/")[-1]]
            pose = _homogeneous(_numbers(frame.findtext("translation")),
                                _numbers(frame.findtext("orientation"))) @ pose
            socket = frame.findtext("socket_parent")
        return socket.split("/")[-1], pose

    def _joint(self, body: str, q: dict[str, float]) -> np.ndarray:
        j = self.joints[body]
        rotation, origin = np.eye(3), np.zeros(3)
        for rotates, axis, name, f in j["axes"]:
            value = f(q.get(name, 0.0)) if name else f(0.0)
            if rotates:
                unit = axis / np.linalg.norm(axis)
                rotation = rotation @ Rotation.from_rotvec(value * unit).as_matrix()
            else:
                origin = origin + value * axis / np.linalg.norm(axis)
        x_fm = np.eye(4)
        x_fm[:3, :3], x_fm[:3, 3] = rotation, origin
        return j["X_PF"] @ x_fm @ np.linalg.inv(j["X_CM"])

    def pose(self, body: str, q: dict[str, float]) -> np.ndarray:
        """4x4 pose of ``body`` in ground."""
        if body == "ground":
            return np.eye(4)
        return self.pose(self.joints[body]["parent"], q) @ self._joint(body, q)


def load(name_or_path: str | Path) -> OsimKinematics:
    path = STOCK.get(str(name_or_path), Path(name_or_path))
    raw = path.read_bytes()
    return OsimKinematics((gzip.decompress(raw) if path.suffix == ".gz" else raw).decode())
