"""The .mot files played back on the stock OpenSim models by an independent forward kinematics.

``osim_fk`` reads the .osim file itself (no code shared with the exporter) and places every body
for each row of the written ``reference.mot``: each foot standing on its footplate (both feet in
double stance and in the sagittal exercises; the stance foot in single stance) must stay within
``FOOT_SHIFT_M`` and ``FOOT_TURN_DEG`` of where it first stood (issue 13). The default tier plays
every ``STEP``-th sample of the plan (the fit is the same per sample); the acceptance tier every
sample, on the files as ``exotraj plan`` writes them.
"""

from __future__ import annotations

import dataclasses
import gzip
import json
import os
import re
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from exotraj.export.opensim import read_opensim_table
from exotraj.export.opensim.exo_motion import ExoMotion
from exotraj.export.opensim.files import motion_of_plan, write_opensim_files
from exotraj.export.opensim.kinematics import body_poses
from exotraj.export.opensim.model import load_osim_model
from tests import cache
from tests.export.opensim import osim_fk

#: A planted foot may slide this far over the motion (issue 13) [m] ...
FOOT_SHIFT_M = 0.01
#: ... and turn this much [deg].
FOOT_TURN_DEG = 2.0
#: The default tier fits every STEP-th sample.
STEP = 5
EXERCISES = ("sit_to_stand", "weight_shift", "step_machine")
MODELS = ("gait2392", "rajagopal")
G = 9.81


def _every(motion: ExoMotion, step: int) -> ExoMotion:
    """The motion at every ``step``-th sample."""
    return dataclasses.replace(
        motion, time_s=motion.time_s[::step],
        rotation={k: v[::step] for k, v in motion.rotation.items()},
        foot_m=motion.foot_m[::step], planted=motion.planted[::step],
        force_n=motion.force_n[::step], cop_m=motion.cop_m[::step],
        free_moment_nm=motion.free_moment_nm[::step])


def _write(folder: Path, exercise: str, model: str, step: int) -> dict:
    """The OpenSim files of the plan of ``exercise`` for ``model`` into ``folder``, with which
    foot stands on its footplate at each written sample (planted.json)."""
    folder.mkdir(parents=True)
    motion = _every(motion_of_plan(cache.plan(exercise)), step)
    report = write_opensim_files(folder, "reference", motion, model)
    (folder / "planted.json").write_text(json.dumps(motion.planted.tolist()))
    return report


def _files(tmp_path: Path, exercise: str, model: str, step: int) -> tuple[Path, dict]:
    out = tmp_path / f"{exercise}_{model}"
    report = cache.cached_folder(_write, out, exercise, model, step)
    return out, report


def _played(folder: Path, model: str) -> tuple[list[np.ndarray], np.ndarray]:
    """calcn_r and calcn_l poses (n, 4, 4) of reference.mot on the model, and planted (n, 2)."""
    header, labels, data = read_opensim_table(folder / "reference.mot")
    fk = osim_fk.load(model)
    degrees = header["inDegrees"] == "yes"
    poses: list[list[np.ndarray]] = [[], []]
    for row in data:
        q = {k: c["default"] for k, c in fk.coordinates.items()}
        for label, value in zip(labels[1:], row[1:], strict=True):
            q[label] = np.radians(value) if degrees and fk.coordinates[label]["rotational"] \
                else value
        for i, body in enumerate(("calcn_r", "calcn_l")):
            poses[i].append(fk.pose(body, q))
    planted = np.array(json.loads((folder / "planted.json").read_text()), dtype=bool)
    return [np.array(p) for p in poses], planted


def _foot_motion(poses: np.ndarray, planted: np.ndarray) -> tuple[float, float]:
    """Largest shift [m] and turn [deg] of a foot from its first planted pose."""
    on = poses[planted]
    first = on[0]
    shift = np.linalg.norm(on[:, :3, 3] - first[:3, 3], axis=1).max()
    turn = Rotation.from_matrix(np.swapaxes(first[:3, :3], 0, 1) @ on[:, :3, :3]).magnitude()
    return float(shift), float(np.degrees(turn.max()))


def _check_feet(folder: Path, model: str) -> dict[str, tuple[float, float]]:
    (right, left), planted = _played(folder, model)
    out = {}
    for side, poses, on in (("right", right, planted[:, 0]), ("left", left, planted[:, 1])):
        shift, turn = _foot_motion(poses, on)
        out[side] = (shift, turn)
        assert shift <= FOOT_SHIFT_M, f"{side} foot slides {shift * 1000:.1f} mm on {model}"
        assert turn <= FOOT_TURN_DEG, f"{side} foot turns {turn:.2f} deg on {model}"
    return out


def test_the_exporter_kinematics_agree_with_the_independent_one() -> None:
    """Body poses at seeded random coordinates (inside the ranges): the exporter's batched
    forward kinematics and osim_fk agree to round-off on both stock models."""
    rng = np.random.default_rng(13)
    for name in MODELS:
        model, fk = load_osim_model(name), osim_fk.load(name)
        for _ in range(4):
            q = {c.name: rng.uniform(max(c.lower, -1.5), min(c.upper, 1.5))
                 for c in model.coordinates.values()}
            poses = body_poses(model, {k: np.array([v]) for k, v in q.items()},
                               ("calcn_r", "calcn_l", "tibia_r", "torso"))
            for body, pose in poses.items():
                np.testing.assert_allclose(pose[0], fk.pose(body, q), atol=1e-12)


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("exercise", EXERCISES)
@pytest.mark.acceptance
def test_stance_feet_stay_on_their_footplates(tmp_path: Path, exercise: str, model: str) -> None:
    """Replayed on the model, each planted foot moves <= 1 cm and turns <= 2 deg."""
    folder, report = _files(tmp_path, exercise, model, STEP)
    _check_feet(folder, model)
    moved = report["planted_foot_motion"]
    assert all(m["max_shift_m"] <= FOOT_SHIFT_M for m in moved.values())


@pytest.mark.acceptance
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("exercise", EXERCISES)
def test_every_sample_keeps_the_stance_feet_on_their_footplates(tmp_path: Path, exercise: str,
                                                                model: str) -> None:
    """The same on every sample of the plan, as ``exotraj plan`` writes it."""
    folder, _ = _files(tmp_path, exercise, model, 1)
    _check_feet(folder, model)


def _urdf_mass_kg(urdf: str) -> float:
    return sum(float(m) for m in re.findall(r'<mass value="([^"]+)"', urdf))


@pytest.mark.parametrize("exercise", EXERCISES)
@pytest.mark.acceptance
def test_grf_sums_to_the_weight_at_rest(tmp_path: Path, exercise: str) -> None:
    """At the first and last samples (at rest) the vertical forces of both feet sum to the
    patient + exoskeleton's weight (the URDF's masses times g), pointing up, each centre of
    pressure on the floor."""
    folder, _ = _files(tmp_path, exercise, "gait2392", STEP)
    _, labels, grf = read_opensim_table(folder / "grf.mot")
    weight = _urdf_mass_kg(cache.plan(exercise).urdf_xml) * G
    vertical = grf[:, labels.index("ground_force_vy")] + grf[:, labels.index("1_ground_force_vy")]
    assert vertical[0] == pytest.approx(weight, rel=1e-6)
    assert vertical[-1] == pytest.approx(weight, rel=1e-6)
    assert np.all(grf[:, labels.index("ground_force_py")] == 0.0)


def _column(folder: Path, name: str) -> np.ndarray:
    _, labels, data = read_opensim_table(folder / "reference.mot")
    return data[:, labels.index(name)]


def test_the_knee_sign_is_each_models_own(tmp_path: Path) -> None:
    """Seated (the start of sit_to_stand, knees flexed 100 deg in exotraj): gait2392's knee
    angle is negative, Rajagopal's positive; both ankles dorsiflexed (positive)."""
    g, _ = _files(tmp_path, "sit_to_stand", "gait2392", STEP)
    r, _ = _files(tmp_path, "sit_to_stand", "rajagopal", STEP)
    assert _column(g, "knee_angle_r")[0] < -60.0 and _column(g, "knee_angle_l")[0] < -60.0
    assert _column(r, "knee_angle_r")[0] > 30.0 and _column(r, "knee_angle_l")[0] > 30.0
    assert _column(g, "ankle_angle_r")[0] > 10.0 and _column(r, "ankle_angle_r")[0] > 10.0


@pytest.mark.acceptance
def test_the_weight_shift_adducts_the_right_hip(tmp_path: Path) -> None:
    """Shifting onto the right foot in double stance (legs tilted 8 deg to the right, pelvis
    level, at 3 s): the right hip adducts, the left abducts, in gait2392's convention."""
    folder, _ = _files(tmp_path, "weight_shift", "gait2392", STEP)
    _, labels, data = read_opensim_table(folder / "reference.mot")
    k = int(np.argmin(np.abs(data[:, 0] - 3.0)))
    assert data[k, labels.index("hip_adduction_r")] > 2.0
    assert data[k, labels.index("hip_adduction_l")] < -2.0
    # the pelvis moves to the right (OpenSim +z) over the right foot
    assert data[k, labels.index("pelvis_tz")] - data[0, labels.index("pelvis_tz")] > 0.05


def test_a_locked_coordinate_is_reported_not_written(tmp_path: Path) -> None:
    """Rajagopal locks subtalar and mtp: no column, named in the header and the report; its
    patella's coupled coordinate follows the knee."""
    folder, report = _files(tmp_path, "sit_to_stand", "rajagopal", STEP)
    _, labels, _ = read_opensim_table(folder / "reference.mot")
    assert not any(label.startswith(("subtalar", "mtp")) for label in labels)
    assert "subtalar_angle_r" in report["locked_not_written"]
    assert "subtalar_angle_r" in (folder / "reference.mot").read_text().split("endheader")[0]
    np.testing.assert_allclose(_column(folder, "knee_angle_r_beta"),
                               _column(folder, "knee_angle_r"))


def test_external_loads_apply_grf_to_the_feet(tmp_path: Path) -> None:
    """external_loads.xml: one ExternalForce per foot on the model's calcn bodies, reading
    grf.mot, whose columns carry each identifier's x, y, z."""
    folder, _ = _files(tmp_path, "sit_to_stand", "gait2392", STEP)
    root = ET.parse(folder / "external_loads.xml").getroot()
    loads = root.find("ExternalLoads")
    assert loads.findtext("datafile") == "grf.mot"
    _, labels, _ = read_opensim_table(folder / "grf.mot")
    fk = osim_fk.load("gait2392")
    bodies = []
    for force in loads.find("objects"):
        bodies.append(force.findtext("applied_to_body"))
        for tag in ("force_identifier", "point_identifier", "torque_identifier"):
            stem = force.findtext(tag)
            assert all(f"{stem}{axis}" in labels for axis in "xyz")
    assert sorted(bodies) == ["calcn_l", "calcn_r"] and all(b in fk.joints for b in bodies)


def _opensim_python() -> str | None:
    """An interpreter with OpenSim's ``opensim`` package: ``$EXOTRAJ_OPENSIM_PYTHON`` or the
    repository's ``.venv-opensim`` (which .ci/run installs)."""
    for candidate in (os.environ.get("EXOTRAJ_OPENSIM_PYTHON"),
                      str(osim_fk.REPO / ".venv-opensim/bin/python")):
        if candidate and Path(candidate).is_file():
            return candidate
    return None


def _model_mass_kg(osim_text: str) -> float:
    bodies = ET.fromstring(osim_text).find("Model").find("BodySet").find("objects")
    return sum(float(body.findtext("mass")) for body in bodies)


@pytest.mark.acceptance
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("exercise", EXERCISES)
def test_opensim_itself_keeps_the_feet_planted(tmp_path: Path, exercise: str, model: str) -> None:
    """OpenSim 4.6 (its own process) loads the stock model and reference.mot and places the
    feet: each planted foot within 1 cm and 2 deg; its Inverse Dynamics runs with
    external_loads.xml, and at rest (the last sample) its pelvis vertical residual force is
    the model's weight less grf.mot's (patient + exoskeleton) weight."""
    python = _opensim_python()
    if python is None:
        pytest.skip("no interpreter with OpenSim's opensim package: set EXOTRAJ_OPENSIM_PYTHON "
                    "or `python3 -m venv .venv-opensim && .venv-opensim/bin/pip install "
                    "opensim numpy`")
    folder, _ = _files(tmp_path, exercise, model, 1)
    text = gzip.decompress(osim_fk.STOCK[model].read_bytes()).decode()
    (tmp_path / "model.osim").write_text(text)
    out = tmp_path / "opensim.json"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "LD_LIBRARY_PATH")}
    subprocess.run([python, str(Path(__file__).with_name("opensim_playback.py")),
                    str(tmp_path / "model.osim"), str(folder / "reference.mot"),
                    str(folder / "external_loads.xml"), str(out)],
                   check=True, env=env, capture_output=True, timeout=900, cwd=tmp_path)
    played = json.loads(out.read_text())
    planted = np.array(json.loads((folder / "planted.json").read_text()), dtype=bool)
    for i, body in enumerate(("calcn_r", "calcn_l")):
        poses = np.array(played["poses"][body])
        full = np.zeros((len(poses), 4, 4))
        full[:, :3, :], full[:, 3, 3] = poses, 1.0
        shift, turn = _foot_motion(full, planted[:, i])
        assert shift <= FOOT_SHIFT_M and turn <= FOOT_TURN_DEG, (body, shift, turn)
    assert played["id_ran"]
    weight = _urdf_mass_kg(cache.plan(exercise).urdf_xml) * G
    residual = played["id"]["pelvis_ty_force"][-1]
    assert residual == pytest.approx(_model_mass_kg(text) * G - weight, abs=0.02 * weight)
