"""exotraj's joint angles in clinical terms; each OpenSim coordinate's sign, read from the model.

exotraj's links give, per sample, the clinical angles of each leg (hip flexion and adduction,
knee flexion, ankle dorsiflexion) and the pelvis's forward lean and roll, from their world
orientations (pitch: the link's long axis leaning forward; roll: leaning to the right, exotraj's
+x rotation). A model's coordinate turns its body one way or the other: the sign that makes
it clinical (flexion, adduction, dorsiflexion positive) is read from the model's own joint axes
at its neutral pose by finite differences of its forward kinematics: gait2392's knee angle is
negative in flexion, Rajagopal's positive. The mapped angles start the inverse kinematics.
"""

from __future__ import annotations

import numpy as np

from exotraj.errors import ExotrajError
from exotraj.export.opensim.exo_motion import ExoMotion
from exotraj.export.opensim.kinematics import body_poses
from exotraj.export.opensim.model import OsimModel

__all__ = ["clinical_angles", "clinical_signs", "exo_link"]

_DQ = 1e-4  # finite-difference step [rad]


def _pitch(r: np.ndarray) -> np.ndarray:
    return np.arctan2(r[:, 0, 2], r[:, 2, 2])


def _roll(r: np.ndarray) -> np.ndarray:
    """Lean of the link's long axis to the right (exotraj's rotation about +x) [rad]."""
    return np.arctan2(-r[:, 1, 2], r[:, 2, 2])


def exo_link(motion: ExoMotion, *names: str) -> np.ndarray:
    """The world rotations (n, 3, 3) of the first of exotraj's links ``names`` the model has
    (sagittal models pair the legs: ``thighs``; frontal ones name them: ``left_thigh``)."""
    for name in names:
        if name in motion.rotation:
            return motion.rotation[name]
    raise ExotrajError(f"exotraj's model has none of the links {names}")


def clinical_angles(motion: ExoMotion) -> dict[str, np.ndarray]:
    """Clinical angles (n,) [rad] by the gait2392 coordinate names they correspond to (the
    pelvis: ``pelvis_tilt`` is the forward lean, ``pelvis_list`` the roll to the right)."""
    pelvis = exo_link(motion, "pelvis", "trunk")
    out = {"pelvis_tilt": _pitch(pelvis), "pelvis_list": _roll(pelvis)}
    for side, x, lateral in (("right", "_r", 1.0), ("left", "_l", -1.0)):
        thigh = exo_link(motion, f"{side}_thigh", f"{side}_leg", "thighs")
        shank = exo_link(motion, f"{side}_shank", f"{side}_leg", "shanks")
        foot = exo_link(motion, f"{side}_foot", "feet")
        out[f"hip_flexion{x}"] = _pitch(pelvis) - _pitch(thigh)
        out[f"hip_adduction{x}"] = lateral * (_roll(thigh) - _roll(pelvis))
        out[f"knee_angle{x}"] = _pitch(shank) - _pitch(thigh)
        out[f"ankle_angle{x}"] = _pitch(shank) - _pitch(foot)
    return out


#: coordinate stem -> (body it turns, the body axis watched (0 x, 1 y), the ground direction
#: that axis moves toward for a positive clinical angle; "lateral" flips with the side: in
#: adduction the knee goes medially, so the femur's long axis leans laterally).
_WATCH = {
    "pelvis_tilt": ("pelvis", 1, (1.0, 0.0, 0.0)),
    "pelvis_list": ("pelvis", 1, (0.0, 0.0, 1.0)),
    "hip_flexion": ("femur", 1, (-1.0, 0.0, 0.0)),
    "hip_adduction": ("femur", 1, "lateral"),
    "knee_angle": ("tibia", 1, (1.0, 0.0, 0.0)),
    "ankle_angle": ("calcn", 0, (0.0, 1.0, 0.0)),
}


def clinical_signs(model: OsimModel, neutral: dict[str, float]) -> dict[str, float]:
    """+1 or -1 per coordinate of ``_WATCH`` (both sides): the sign that makes the model's
    coordinate clinical (flexion, adduction, dorsiflexion, forward lean, roll to the right)."""
    signs = {}
    for stem, (body, column, toward) in _WATCH.items():
        for x in (("",) if stem.startswith("pelvis") else ("_r", "_l")):
            name, target = f"{stem}{x}", f"{body}{x}" if body != "pelvis" else body
            if not model.has(name):
                continue
            q = {k: np.array([v, v]) for k, v in neutral.items()}
            q[name] = np.array([neutral[name], neutral[name] + _DQ])
            axis = body_poses(model, q, (target,))[target][:, :3, column]
            direction = (np.array([0.0, 0.0, 1.0 if x == "_r" else -1.0]) if toward == "lateral"
                         else np.asarray(toward))
            signs[name] = 1.0 if float((axis[1] - axis[0]) @ direction) > 0 else -1.0
    return signs
