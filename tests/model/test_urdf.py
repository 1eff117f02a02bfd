"""Generated URDFs: load cleanly in yourdfpy and Pinocchio, carry the right masses."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import exotraj.model.robot as robot_module
from exotraj.errors import ModelError
from exotraj.model import (
    MODEL_NAMES,
    Exoskeleton,
    FrameSegment,
    Patient,
    build_urdf,
    check_urdf,
    load_robot,
    robot_from_xml,
    write_urdfs,
)
from exotraj.model.from_urdf import standing_com_height_m

REPO = Path(__file__).resolve().parents[2]
#: Masses and positions are written with 10 significant digits.
WRITE_TOL = 1e-8

PATIENTS = [Patient(), Patient(1.55, 50.0), Patient(1.95, 110.0),
            Patient(1.65, 60.0, sex="female", table="deleva")]


@pytest.mark.parametrize("patient", PATIENTS, ids=lambda p: f"{p.height_m}m{p.mass_kg}kg{p.table}")
def test_urdfs_load_without_warnings_with_patient_plus_device_mass(
        patient: Patient, exoskeleton: Exoskeleton, tmp_path: Path) -> None:
    paths = write_urdfs(patient, exoskeleton, tmp_path)
    assert sorted(paths) == sorted(MODEL_NAMES)
    for name, path in paths.items():
        check_urdf(path, expected_mass_kg=patient.mass_kg + exoskeleton.total_mass_kg)
        robot = load_robot(path)
        assert robot.total_mass_kg == pytest.approx(patient.mass_kg + exoskeleton.total_mass_kg,
                                                    abs=WRITE_TOL)
        expected = 3 if name == "sagittal" else 5
        assert robot.nq == expected


def test_sagittal_standing_cog_of_the_bare_patient_matches_the_segment_sum() -> None:
    """With a massless device the URDF's whole-body COG is the patient's (two routes)."""
    bare = Exoskeleton(foot=FrameSegment(0.0), shank=FrameSegment(0.0),
                       thigh=FrameSegment(0.0), pelvis=FrameSegment(0.0))
    patient = Patient()
    robot = robot_from_xml(build_urdf("sagittal", patient, bare).xml, "bare")
    com = robot.com(np.zeros(3))
    assert com[2] == pytest.approx(standing_com_height_m(patient.segments()), abs=WRITE_TOL)
    assert robot.fixed_mass_kg == pytest.approx(2 * patient.segments().foot.mass_kg)


def test_frontal_models_mirror_each_other(robots: dict) -> None:
    """Same joint angles on the left-stance model give the mirror image (y -> -y) of the right."""
    right, left = robots["frontal_right"], robots["frontal_left"]
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = right.random_configuration(rng)
        c_right, c_left = right.com(q), left.com(q)
        np.testing.assert_allclose(c_left, c_right * [1, -1, 1], atol=1e-12)


def test_sign_conventions_of_the_sagittal_joints(robots: dict) -> None:
    """ankle_pitch > 0 moves the COG forward; knee flexion is negative; hip flexion positive."""
    robot = robots["sagittal"]
    x0 = robot.com(np.zeros(3))[0]
    assert robot.com(np.array([0.1, 0.0, 0.0]))[0] > x0
    assert robot.com(np.array([0.0, 0.0, 0.3]))[0] > x0  # trunk leans forward
    # Squat: shank forward, knee flexed, trunk upright relative to the ground.
    squat = np.array([0.4, -0.8, 0.4])
    assert robot.com(squat)[2] < robot.com(np.zeros(3))[2]


def test_write_is_atomic(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                         exoskeleton: Exoskeleton) -> None:
    """A failing validation leaves no partial file and keeps an earlier good result."""
    good = write_urdfs(Patient(), exoskeleton, tmp_path)
    before = {p: p.read_text() for p in good.values()}
    calls = {"n": 0}
    real = robot_module.check_urdf

    def failing(path: Path, expected_mass_kg: float | None = None) -> None:
        calls["n"] += 1
        if calls["n"] == 2:
            raise ModelError(f"{path}: simulated failure")
        real(path, expected_mass_kg)

    monkeypatch.setattr(robot_module, "check_urdf", failing)
    with pytest.raises(ModelError, match="simulated failure"):
        write_urdfs(Patient(1.95, 110.0), exoskeleton, tmp_path)
    assert {p: p.read_text() for p in good.values()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in good.values())


def test_committed_default_urdfs_are_current(exoskeleton: Exoskeleton) -> None:
    """urdf/ holds the default patient's models exactly as the code generates them."""
    for name in MODEL_NAMES:
        model = build_urdf(name, Patient(), exoskeleton)
        committed = REPO / "urdf" / model.file_name
        assert committed.read_text() == model.xml, "regenerate: exotraj urdf --out urdf"


def test_check_urdf_rejects_a_wrong_mass(tmp_path: Path, exoskeleton: Exoskeleton) -> None:
    path = write_urdfs(Patient(), exoskeleton, tmp_path)["sagittal"]
    with pytest.raises(ModelError, match="total mass"):
        check_urdf(path, expected_mass_kg=80.0)


def test_check_urdf_reports_a_broken_file(tmp_path: Path) -> None:
    bad = tmp_path / "broken.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'>"
                   "<parent link='a'/><child link='missing'/></joint></robot>")
    with pytest.raises(ModelError, match="broken.urdf"):
        check_urdf(bad)


@pytest.mark.parametrize("stance, free", [("right", "left"), ("left", "right")])
def test_free_foot_stands_on_its_footplate_at_zero(stance: str, free: str, robots: dict,
                                                   symbolic: dict,
                                                   exoskeleton: Exoskeleton) -> None:
    """At q = 0 the free foot's sole is on the floor at the other ankle (double stance)."""
    sym = symbolic[f"frontal_{stance}"]
    position, _ = sym.frame_position(f"{free}_foot")
    half = 0.5 * exoskeleton.footplate.ankle_separation_m
    expected_y = half if free == "left" else -half
    np.testing.assert_allclose(np.array(position(np.zeros(5))).ravel(), [0.0, expected_y, 0.0],
                               atol=1e-12)
    # Symmetric standing: the whole-body COG is midway between the feet.
    assert abs(robots[f"frontal_{stance}"].com(np.zeros(5))[1]) < 1e-12
