"""exotraj's motion fitted onto an OpenSim model: the coordinates a ``.mot`` for that model holds.

The model stands on two footplates: its neutral pose (every coordinate at its default, the
pelvis level, ``pelvis_ty`` the model's standing height) moved so that the ankles (the talus
origins) are midway about the origin, as exotraj's are; the floor is y = 0. Each sample is then
solved by the small inverse kinematics of ``solve``, on the model's own geometry (hip offset
from the pelvis, segment lengths, the knee's translation splines): the pelvis and the thighs,
shanks and free foot take exotraj's segment orientations (weights 10, 3, 1, 1: trunk and hips
first), a foot on its footplate is held there (``PLANTED_WEIGHT``), a lifted foot follows
exotraj's foot (its displacement from its footplate, weight 10), and the pelvis translation
follows from the feet. The model's signs come with its own joint axes: gait2392's knee angle
is negative in flexion, Rajagopal's positive. A coordinate the model locks (Rajagopal's
subtalar and mtp) stays at its default and is reported, not written; the lumbar joint stays at
its default (exotraj's trunk and pelvis are one body).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from exotraj.errors import ExotrajError
from exotraj.export.opensim.exo_motion import SIDES, ExoMotion
from exotraj.export.opensim.kinematics import body_poses
from exotraj.export.opensim.mapping import clinical_angles, clinical_signs, exo_link
from exotraj.export.opensim.model import OsimModel
from exotraj.export.opensim.solve import (
    PLANTED_WEIGHT,
    IkProblem,
    PoseTarget,
    rotation_vector,
    solve_ik,
)

__all__ = ["EXO_TO_OPENSIM", "FittedMotion", "fit_motion", "neutral_pose"]

#: exotraj's axes (x forward, y left, z up) -> OpenSim's (X forward, Y up, Z right).
EXO_TO_OPENSIM = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
_PELVIS_WEIGHT, _THIGH_WEIGHT, _SHANK_WEIGHT, _FOOT_WEIGHT, _LIFTED_WEIGHT = 10, 3, 1, 1, 10
_LEG = ("hip_flexion", "hip_adduction", "hip_rotation", "knee_angle", "ankle_angle",
        "subtalar_angle")
_REQUIRED = ("pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty",
             "pelvis_tz", "hip_flexion_r", "knee_angle_r", "ankle_angle_r", "hip_flexion_l",
             "knee_angle_l", "ankle_angle_l")
_MEANING = {"pelvis_tilt": "forward lean", "pelvis_list": "roll to the right",
            "hip_flexion": "flexion", "hip_adduction": "adduction", "knee_angle": "flexion",
            "ankle_angle": "dorsiflexion"}
_BODIES = ("pelvis", "femur_r", "tibia_r", "talus_r", "calcn_r", "femur_l", "tibia_l",
           "talus_l", "calcn_l")


@dataclass(frozen=True, slots=True)
class FittedMotion:
    """The coordinates (name -> (n,) [rad] or [m]) for ``model``, in the model's order;
    ``plates`` (2, 4, 4): each foot's (calcn) pose on its footplate (right, left); ``ankles``
    (2, 3): the floor point under each ankle [m]; ``locked``: coordinates held, not written;
    ``report``: what the fit achieved (JSON-ready)."""

    model: OsimModel
    time_s: np.ndarray
    coordinates: dict[str, np.ndarray]
    plates: np.ndarray
    ankles: np.ndarray
    locked: tuple[str, ...]
    report: dict[str, object]


def _stem(coordinate: str) -> str:
    return coordinate[:-2] if coordinate[-2:] in ("_r", "_l") else coordinate


def _side(s: str) -> str:
    return "_r" if s == "right" else "_l"


def neutral_pose(model: OsimModel) -> dict[str, float]:
    """Every coordinate at its default, the pelvis level and its ankles midway about x = z = 0."""
    missing = [c for c in _REQUIRED if not model.has(c)]
    if missing:
        raise ExotrajError(f"{model.source}: not a gait2392-like model: no coordinate "
                           f"{', '.join(missing)} (exotraj writes gait2392's names)")
    q = {c.name: c.default for c in model.coordinates.values()}
    q |= {"pelvis_tilt": 0.0, "pelvis_list": 0.0, "pelvis_rotation": 0.0, "pelvis_tx": 0.0,
          "pelvis_tz": 0.0}
    poses = body_poses(model, {k: np.array([v]) for k, v in q.items()}, ("talus_r", "talus_l"))
    middle = 0.5 * (poses["talus_r"][0, :3, 3] + poses["talus_l"][0, :3, 3])
    q["pelvis_tx"], q["pelvis_tz"] = -middle[0], -middle[2]
    return q


def _targets(motion: ExoMotion, neutral: dict[str, np.ndarray], plates: np.ndarray
             ) -> tuple[PoseTarget, ...]:
    n = len(motion.time_s)
    a = EXO_TO_OPENSIM

    def world(link: np.ndarray, body: str) -> np.ndarray:
        return a @ link @ a.T @ neutral[body][0, :3, :3]

    ones = np.ones(n)
    targets = [PoseTarget("pelvis", world(exo_link(motion, "pelvis", "trunk"), "pelvis"),
                          _PELVIS_WEIGHT * ones)]
    for i, s in enumerate(SIDES):
        x = _side(s)
        targets.append(PoseTarget(f"femur{x}", world(exo_link(motion, f"{s}_thigh", f"{s}_leg",
                                                           "thighs"), f"femur{x}"),
                                  _THIGH_WEIGHT * ones))
        targets.append(PoseTarget(f"tibia{x}", world(exo_link(motion, f"{s}_shank", f"{s}_leg",
                                                           "shanks"), f"tibia{x}"),
                                  _SHANK_WEIGHT * ones))
        planted = motion.planted[:, i]
        foot_rotation = world(exo_link(motion, f"{s}_foot", "feet"), f"calcn{x}")
        first = int(np.argmax(planted)) if planted.any() else 0
        lift = (motion.foot_m[:, i] - motion.foot_m[first, i]) @ a.T
        rotation = np.where(planted[:, None, None], plates[i, :3, :3], foot_rotation)
        position = plates[i, :3, 3] + np.where(planted[:, None], 0.0, lift)
        weight = np.where(planted, PLANTED_WEIGHT, _FOOT_WEIGHT)
        targets.append(PoseTarget(f"calcn{x}", rotation, weight, position,
                                  np.where(planted, PLANTED_WEIGHT, _LIFTED_WEIGHT)))
    return tuple(targets)


def _foot_motion(model: OsimModel, q: dict[str, np.ndarray], plates: np.ndarray,
                 planted: np.ndarray) -> dict[str, dict[str, float]]:
    """Largest distance [m] and turn [deg] of each planted foot from its footplate pose."""
    poses = body_poses(model, q, ("calcn_r", "calcn_l"))
    out = {}
    for i, s in enumerate(SIDES):
        pose, on = poses[f"calcn{_side(s)}"][planted[:, i]], plates[i]
        if not len(pose):
            continue
        dist = np.linalg.norm(pose[:, :3, 3] - on[:3, 3], axis=1)
        turn = np.linalg.norm(rotation_vector(np.swapaxes(on[:3, :3], 0, 1) @ pose[:, :3, :3]),
                              axis=1)
        out[s] = {"max_shift_m": float(dist.max()), "max_turn_deg": float(np.degrees(turn.max()))}
    return out


def fit_motion(motion: ExoMotion, model: OsimModel) -> FittedMotion:
    """Fit ``motion`` onto ``model`` (module docstring)."""
    base = neutral_pose(model)
    n = len(motion.time_s)
    neutral = body_poses(model, {k: np.array([v]) for k, v in base.items()}, _BODIES)
    plates = np.stack([neutral["calcn_r"][0], neutral["calcn_l"][0]])
    ankles = np.stack([neutral["talus_r"][0, :3, 3], neutral["talus_l"][0, :3, 3]])
    ankles[:, 1] = 0.0
    pelvis = ("pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty",
              "pelvis_tz")
    legs = tuple(f"{c}{x}" for x in ("_r", "_l") for c in _LEG)
    variables = tuple(c for c in pelvis + legs if model.free(c))
    fixed = {c: np.full(n, base[c]) for c in model.coordinates if c not in variables}
    signs = clinical_signs(model, base)
    angles = clinical_angles(motion)
    initial = np.column_stack([signs[c] * angles[c] if c in signs and c in angles
                               else np.full(n, base[c]) for c in variables])
    problem = IkProblem(model, variables, fixed, _targets(motion, neutral, plates), initial)
    solution = solve_ik(problem)
    q = dict(fixed) | {c: solution.values[:, i] for i, c in enumerate(variables)}
    for coupler in model.couplers:
        if coupler.independent in q:
            q[coupler.dependent] = coupler.function(q[coupler.independent])
    locked = tuple(c for c in pelvis + legs + ("mtp_angle_r", "mtp_angle_l")
                   if model.has(c) and not model.free(c))
    written = variables + tuple(c for c in model.coordinates
                                if c.startswith("lumbar_") and model.free(c))
    written += tuple(cp.dependent for cp in model.couplers if cp.independent in variables)
    columns = {c: np.asarray(q[c]) for c in model.coordinates if c in written}
    report = {
        "model": model.name, "source": model.source, "sha256": model.sha256,
        "method": "per-sample inverse kinematics on the model's joint definitions "
                  "(exotraj.export.opensim.solve): planted feet held, trunk and segment "
                  "orientations tracked",
        "planted_foot_motion": _foot_motion(model, q, plates, motion.planted),
        "max_ik_cost": float(solution.cost.max()),
        "locked_not_written": list(locked),
        "signs": {c: f"{'+' if s > 0 else '-'} = {_MEANING[_stem(c)]}"
                  for c, s in signs.items()},
    }
    return FittedMotion(model, motion.time_s, columns, plates, ankles, locked, report)
