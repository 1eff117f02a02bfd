"""The device URDF and the bodies of every URDF: geometry, rigid-body inertias, per-motor limits,
safety controllers; MuJoCo loads them with the masses and COG Pinocchio has; the exercise
models are reductions of the device (COG, gravity and mass matrix, through an independent
route: the device is rooted at the pelvis, the exercise models at a foot)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from itertools import product
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from exotraj.model import MODEL_NAMES, Exoskeleton, Patient, Robot, build_urdf, robot_from_xml
from exotraj.model.device_urdf import DEVICE_JOINT_NAMES, build_device_urdf
from exotraj.model.urdf import write_urdfs
from exotraj.model.urdf_geometry import ANKLE_YOKE_RADIUS_M, ANKLE_YOKE_SHANK_FRACTION

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is in the test extra: pip install mujoco")

REPO = Path(__file__).resolve().parents[2]
ALL_MODELS = (*MODEL_NAMES, "device")
#: Every number of a URDF is written with 10 significant digits: two readers of the same text
#: agree to round-off, two models built from the same segments to about 1e-10 relative.
WRITE_REL_TOL = 1e-8
GRAVITY_M_S2 = 9.81
PATIENTS = [Patient(), Patient(1.55, 50.0), Patient(1.95, 110.0),
            Patient(1.65, 60.0, sex="female", table="deleva")]


def _xml(name: str, patient: Patient, exo: Exoskeleton) -> str:
    if name == "device":
        return build_device_urdf(patient, exo).xml
    return build_urdf(name, patient, exo).xml


@pytest.fixture(scope="module")
def device(default_patient: Patient, exoskeleton: Exoskeleton) -> Robot:
    return robot_from_xml(build_device_urdf(default_patient, exoskeleton).xml, "device")


def test_device_has_the_ten_joints_of_the_device(device: Robot) -> None:
    assert device.joint_names == DEVICE_JOINT_NAMES
    assert len(set(DEVICE_JOINT_NAMES)) == 10
    for side in ("left", "right"):
        for kind in ("ankle_pitch", "ankle_roll", "knee_pitch", "hip_pitch", "hip_roll"):
            assert f"{side}_{kind}" in DEVICE_JOINT_NAMES


@pytest.mark.parametrize("name", ALL_MODELS)
def test_every_link_with_mass_has_geometry_and_every_moving_link_a_rigid_body(
        name: str, default_patient: Patient, exoskeleton: Exoskeleton) -> None:
    root = ET.fromstring(_xml(name, default_patient, exoskeleton))
    moving = {j.find("child").get("link") for j in root.iter("joint")  # type: ignore[union-attr]
              if j.get("type") == "revolute"}
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is not None:
            assert link.find("visual") is not None, link.get("name")
            assert link.find("collision") is not None, link.get("name")
        if link.get("name") not in moving:
            continue
        assert inertial is not None, f"{name}: moving link {link.get('name')} has no mass"
        mass = float(inertial.find("mass").get("value"))  # type: ignore[union-attr]
        i = inertial.find("inertia").attrib  # type: ignore[union-attr]
        tensor = np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]],
                           [i["ixz"], i["iyz"], i["izz"]]], dtype=float)
        moments = np.linalg.eigvalsh(tensor)
        assert mass > 0.0 and moments.min() > 0.0
        assert 2.0 * moments.max() <= moments.sum() * (1 + 1e-9), link.get("name")


@pytest.mark.parametrize("name", ALL_MODELS)
def test_limits_are_one_motors_and_every_joint_has_a_safety_controller(
        name: str, default_patient: Patient, exoskeleton: Exoskeleton) -> None:
    root = ET.fromstring(_xml(name, default_patient, exoskeleton))
    joints = [j for j in root.iter("joint") if j.get("type") == "revolute"]
    assert joints
    for joint in joints:
        spec = exoskeleton.joint(joint.get("name", ""))
        limit = joint.find("limit").attrib  # type: ignore[union-attr]
        assert float(limit["effort"]) == pytest.approx(spec.max_torque_nm, rel=1e-12)
        assert float(limit["velocity"]) == pytest.approx(spec.max_speed_rad_s, rel=1e-12)
        safety = joint.find("safety_controller").attrib  # type: ignore[union-attr]
        assert float(safety["soft_lower_limit"]) == pytest.approx(float(limit["lower"]))
        assert float(safety["soft_upper_limit"]) == pytest.approx(float(limit["upper"]))
        assert float(safety["k_position"]) > 0 and float(safety["k_velocity"]) > 0


def test_the_paired_joints_have_two_motors(robots: dict, exoskeleton: Exoskeleton) -> None:
    """The paired sagittal joint's torque capacity is both legs' motors; a sided joint one's."""
    for name in ("ankle_pitch", "knee_pitch", "hip_pitch"):
        j = robots["sagittal"].joint_names.index(name)
        assert robots["sagittal"].max_torque_nm[j] == 2 * exoskeleton.joint(name).max_torque_nm
    right = robots["frontal_right"]
    for j, name in enumerate(right.joint_names):
        assert right.max_torque_nm[j] == exoskeleton.joint(name).max_torque_nm


def _mujoco_moving(path: Path) -> tuple[float, np.ndarray, int]:
    """MuJoCo's mass [kg] and COG [m] of the bodies not welded to the world, standing
    (qpos = 0), and its number of contacts there."""
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    moving = np.array([model.body_weldid[b] != 0 for b in range(model.nbody)])
    mass = model.body_mass[moving]
    assert model.ngeom > 0 and model.njnt == model.nq
    return float(mass.sum()), mass @ data.xipos[moving] / mass.sum(), int(data.ncon)


@pytest.mark.parametrize("patient", PATIENTS, ids=lambda p: f"{p.height_m}m{p.table}")
def test_mujoco_loads_every_urdf_with_pinocchios_moving_mass_and_standing_cog(
        patient: Patient, exoskeleton: Exoskeleton, tmp_path: Path) -> None:
    """Same mass and COG of the moving bodies (1e-9 relative: the same 10-digit text read by
    two parsers), no body touching another when standing."""
    paths = write_urdfs(patient, exoskeleton, tmp_path,
                        extra=(build_device_urdf(patient, exoskeleton),))
    assert sorted(paths) == sorted(ALL_MODELS)
    for name, path in paths.items():
        robot = robot_from_xml(path.read_text(), name)
        q = np.zeros(robot.nq)
        pin_mass = robot.total_mass_kg - robot.fixed_mass_kg
        pin_com = pin.centerOfMass(robot.model, robot.model.createData(), q)
        mj_mass, mj_com, contacts = _mujoco_moving(path)
        assert mj_mass == pytest.approx(pin_mass, rel=1e-9), name
        np.testing.assert_allclose(mj_com, pin_com, rtol=0, atol=1e-9 * np.abs(pin_com).max())
        assert contacts == 0, f"{name}: {contacts} contacts standing"
        assert robot.total_mass_kg == pytest.approx(patient.mass_kg + exoskeleton.total_mass_kg,
                                                    abs=1e-6)


def test_committed_device_urdf_is_current(exoskeleton: Exoskeleton) -> None:
    committed = REPO / "urdf" / "exotraj_device.urdf"
    assert committed.read_text() == build_device_urdf(Patient(), exoskeleton).xml, \
        "regenerate: exotraj urdf --out urdf"


# --- the exercise models as reductions of the device -------------------------------------


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def _seen_from_sole(device: Robot, q: np.ndarray, side: str, ankle_height_m: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The device's whole-body COG in the frame of the ``side`` sole (under its ankle), its
    Jacobian [m/rad] and the mass matrix of the device with that foot held still [kg m^2]."""
    model, data = device.model, device.model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    foot = device.frame_id(f"{side}_foot")
    placement = data.oMf[foot]
    rotation = placement.rotation
    sole = placement.act(np.array([0.0, 0.0, -ankle_height_m]))
    jac_foot = pin.getFrameJacobian(model, data, foot, pin.LOCAL_WORLD_ALIGNED)
    jac_sole = jac_foot[:3] - _skew(sole - placement.translation) @ jac_foot[3:]
    com = device.com(q)
    offset = com - sole
    com_jac = rotation.T @ (device.com_jacobian(q) - jac_sole + _skew(offset) @ jac_foot[3:])
    # Kinetic energy relative to the held foot: spatial velocities at the root's origin.
    foot_joint = model.frames[foot].parentJoint
    held = pin.getJointJacobian(model, data, foot_joint, pin.WORLD)
    mass_matrix = np.zeros((model.nv, model.nv))
    for i in range(model.njoints):
        rel = (pin.getJointJacobian(model, data, i, pin.WORLD) if i else 0.0) - held
        inertia = data.oMi[i].act(model.inertias[i]).matrix()
        mass_matrix += rel.T @ inertia @ rel
    return rotation.T @ offset, com_jac, mass_matrix


def _embed(device: Robot, reduced: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The device posture of a reduced model's ``q`` and the map P (device = P @ reduced)."""
    projection = np.zeros((device.nq, reduced.nq))
    for j, name in enumerate(reduced.joint_names):
        sides = ("left", "right") if not name.startswith(("left_", "right_")) else ("",)
        for side in sides:
            projection[device.joint_names.index(f"{side}_{name}" if side else name), j] = 1.0
    return projection @ q, projection


def _gravity_from(com_jac: np.ndarray, total_mass_kg: float) -> np.ndarray:
    return total_mass_kg * GRAVITY_M_S2 * com_jac[2]


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_exercise_models_are_reductions_of_the_device(name: str, robots: dict, device: Robot,
                                                      default_patient: Patient,
                                                      exoskeleton: Exoskeleton) -> None:
    """Sagittal: both legs alike, rolls 0; frontal: the stance leg's pitch joints and the free
    ankle at 0. The COG seen from the stance sole, the gravity torques (the derivative of the
    potential energy) and the mass matrix (the foot held) equal the reduced model's; the
    sagittal mass matrix differs by the ankle yokes' own moment (the sagittal model turns them
    with the shanks, the device with the feet)."""
    reduced: Robot = robots[name]
    body = default_patient.segments()
    stance = "right" if name == "frontal_right" else "left"
    half_ankles = 0.5 * exoskeleton.footplate.ankle_separation_m
    # The reduced model's origin, seen from the stance sole: mid-ankles (frontal) or the
    # paired ankle line (sagittal), both on the floor.
    origin = np.array([0.0, -half_ankles if stance == "left" else half_ankles, 0.0])
    yoke_moment = 0.4 * ANKLE_YOKE_SHANK_FRACTION * exoskeleton.shank.mass_kg \
        * ANKLE_YOKE_RADIUS_M**2
    rng = np.random.default_rng(13)
    for _ in range(8):
        q = reduced.random_configuration(rng)
        q_device, projection = _embed(device, reduced, q)
        com, com_jac, mass_matrix = _seen_from_sole(device, q_device, stance,
                                                    body.ankle_height_m)
        scale = body.hip_height_m
        np.testing.assert_allclose(com - origin, reduced.com(q), rtol=0,
                                   atol=WRITE_REL_TOL * scale)
        gravity = pin.computeGeneralizedGravity(reduced.model, reduced.model.createData(), q)
        np.testing.assert_allclose(_gravity_from(com_jac, device.total_mass_kg) @ projection,
                                   gravity, rtol=0, atol=WRITE_REL_TOL * np.abs(gravity).max())
        expected = pin.crba(reduced.model, reduced.model.createData(), q)
        expected = np.triu(expected) + np.triu(expected, 1).T
        if name == "sagittal":
            expected[0, 0] -= 2.0 * yoke_moment
        np.testing.assert_allclose(projection.T @ mass_matrix @ projection, expected, rtol=0,
                                   atol=WRITE_REL_TOL * np.abs(expected).max())


def test_hip_housings_change_the_frontal_gravity_by_their_moment_about_the_hip_rolls(
        default_patient: Patient, exoskeleton: Exoskeleton) -> None:
    """Standing, the housings (mass m, d outward of the hip centres: the default d = 0 and
    0.10 m) moved from the pelvis to
    the legs' side of the hip rolls change the gravity torque at each hip roll by m g d and
    nowhere else (about every other joint axis a housing has the same lever on either link);
    the COG does not move."""
    from dataclasses import replace

    from exotraj.model.exoskeleton import HipHousing

    without = replace(exoskeleton, hip_housing=HipHousing(pelvis_mass_fraction=0.0))
    beside = replace(exoskeleton, hip_housing=HipHousing(lateral_offset_m=0.10))
    for name, exo in product(("frontal_right", "frontal_left"), (exoskeleton, beside)):
        before = robot_from_xml(build_urdf(name, default_patient, without).xml, name)
        after = robot_from_xml(build_urdf(name, default_patient, exo).xml, name)
        q = np.zeros(after.nq)
        change = pin.computeGeneralizedGravity(after.model, after.model.createData(), q) \
            - pin.computeGeneralizedGravity(before.model, before.model.createData(), q)
        moment = exo.hip_housing_mass_kg * GRAVITY_M_S2 * exo.hip_housing.lateral_offset_m
        expected = np.array([moment if "hip_roll" in j else 0.0 for j in after.joint_names])
        np.testing.assert_allclose(np.abs(change), expected, rtol=0, atol=1e-8)
        np.testing.assert_allclose(after.com(q), before.com(q), rtol=0, atol=1e-9)
