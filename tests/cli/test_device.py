"""``--device FILE``: one device file is the limits of every command and every exported file.

Each test changes one quantity of the shipped default device and follows it to where physics
puts it: a weaker knee motor refuses the plan with the knee's gravity torque (computed here
from the subtree's COG, not by the planner's inverse dynamics); a narrower footplate is the
checks' ZMP region and the URDFs' plate boxes; a changed knee range is every URDF's
``<limit>``, the planner's bounds and the protocol check's range.
"""

from __future__ import annotations

import json
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from exotraj.cli import EXIT_FAILED, EXIT_INVALID, EXIT_OK, main
from exotraj.model import Exoskeleton, Patient
from exotraj.protocol import find_exercise, load_protocol
from exotraj.protocol.device import default_device_file, load_device
from exotraj.reference.layout import build_plan_robot

DEFAULT_TEXT = default_device_file().read_text(encoding="utf-8")
GRAVITY_M_S2 = 9.81
#: The plan's messages round torques to whole N m.
MESSAGE_ROUNDING_NM = 0.5


def _device(tmp_path: Path, name: str, *replacements: tuple[str, str]) -> Path:
    text = DEFAULT_TEXT
    for old, new in replacements:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    path = tmp_path / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _knee(torque_nm: str = "200", lower_deg: str = "-120", upper_deg: str = "5") -> tuple:
    return ("knee_pitch = { lower_deg = -120, upper_deg = 5, max_torque_nm = 200,",
            f"knee_pitch = {{ lower_deg = {lower_deg}, upper_deg = {upper_deg}, "
            f"max_torque_nm = {torque_nm},")


def _knee_gravity_torque_nm(exo: Exoskeleton, posture_rad: dict[str, float]) -> float:
    """|knee gravity torque| [N m] of the paired sagittal model: the weight of everything above
    the knee times the horizontal distance of its COG from the knee axis (Pinocchio's subtree
    COGs, not the inverse dynamics the planner uses)."""
    protocol = load_protocol(find_exercise("limits_of_equilibrium"), exo)
    _, _, robot = build_plan_robot(protocol, Patient(1.75, 75.0), exo)
    q = np.array([posture_rad.get(name, 0.0) for name in robot.joint_names])
    data = robot.model.createData()
    pin.centerOfMass(robot.model, data, q, True)
    pin.forwardKinematics(robot.model, data, q)
    knee = robot.model.getJointId("knee_pitch")
    above_m = data.oMi[knee].act(data.com[knee])  # the subtree's COG, from its joint's frame
    lever_m = above_m[0] - data.oMi[knee].translation[0]
    return abs(data.mass[knee] * GRAVITY_M_S2 * lever_m)


def test_a_weaker_knee_motor_refuses_the_plan_with_its_torque(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """40 N m per knee motor (two in the paired model: 80 N m) cannot hold the 10 deg forward
    lean of limits_of_equilibrium (78 N m at the knee); the default 2 x 200 N m can."""
    weak = _device(tmp_path, "weak_knee", _knee(torque_nm="40"))
    code = main(["plan", "--exercise", "limits_of_equilibrium", "--device", str(weak),
                 "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == EXIT_FAILED, err
    found = re.search(r"'lean forward' .*needs (\d+) N m \([\d.]+ N m/kg\) at knee_pitch, above "
                      r"the (\d+) N m .*\((\d+) % of (\d+) N m", err)
    assert found, err
    need, available, percent, limit = map(int, found.groups())
    assert limit == 2 * 40  # the device file's motor, paired
    assert abs(available - percent / 100 * limit) <= MESSAGE_ROUNDING_NM
    lean = _knee_gravity_torque_nm(load_device(weak), {"ankle_pitch": math.radians(10.0)})
    assert abs(need - lean) <= MESSAGE_ROUNDING_NM
    assert percent / 100 * 2 * 200 > lean  # the default device holds it:
    assert main(["validate", str(find_exercise("limits_of_equilibrium"))]) == EXIT_OK
    assert not (tmp_path / "out").exists()


def test_a_bad_device_file_exits_2_naming_the_key(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    bad = _device(tmp_path, "bad", _knee(torque_nm="-80"), ("width_m = 0.10 ", "width = 0.1 "))
    sit = str(find_exercise("sit_to_stand"))
    assert main(["validate", "--device", str(bad), sit]) == EXIT_INVALID
    err = capsys.readouterr().err
    assert f"{bad}: joints.knee_pitch.max_torque_nm = -80 is not allowed: expected a number > 0" \
        in err
    assert f'{bad}: footplate.width = 0.1 is not a key of the footplate table (did you mean ' \
        '"width_m"?)' in err
    assert "1 protocol file(s) not checked" in err
    assert main(["validate", "--device", str(bad), "--json"]) == EXIT_INVALID
    (entry,) = json.loads(capsys.readouterr().out)
    assert entry["kind"] == "device" and not entry["valid"]
    assert [p["key"] for p in entry["problems"]] == ["footplate.width", "footplate.width_m",
                                                     "joints.knee_pitch.max_torque_nm"]
    for command in (["plan", "--exercise", "sit_to_stand"], ["urdf"],
                    ["simulate", "--exercise", "sit_to_stand"], ["check"]):
        assert main([*command, "--device", str(bad), "--out" if command[0] != "check"
                     else "--junit", str(tmp_path / "x")]) == EXIT_INVALID, command
        assert "joints.knee_pitch.max_torque_nm = -80" in capsys.readouterr().err
    assert main(["validate", "--device", str(default_device_file()), sit]) == EXIT_OK
    assert main(["validate"]) == EXIT_INVALID


def _boxes(urdf: Path) -> list[tuple[float, ...]]:
    return [tuple(float(v) for v in box.get("size", "").split())
            for box in ET.parse(urdf).getroot().iter("box")]


@pytest.mark.acceptance
def test_a_narrower_footplate_is_the_checks_zmp_region_and_the_urdf_plates(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """toe 0.25 -> 0.18 m, width 0.10 -> 0.08 m: the sagittal ZMP check's region is
    -heel..+toe = -0.05..+0.18 m, and each URDF plate box is (heel + toe) x width."""
    narrow = _device(tmp_path, "narrow", ("toe_m = 0.25 ", "toe_m = 0.18 "),
                     ("width_m = 0.10 ", "width_m = 0.08 "))
    assert main(["urdf", "--device", str(narrow), "--out", str(tmp_path / "urdf")]) == EXIT_OK
    capsys.readouterr()
    for urdf in sorted((tmp_path / "urdf").glob("*.urdf")):
        plates = [box for box in _boxes(urdf) if math.isclose(box[0], 0.05 + 0.18)]
        assert plates and all(math.isclose(box[1], 0.08) for box in plates), urdf.name
    assert main(["check", "--exercise", "quiet_standing", "--device", str(narrow),
                 "--json"]) == EXIT_OK
    (result,) = json.loads(capsys.readouterr().out)["results"]
    zmp = next(c for c in result["checks"] if c["name"] == "zmp_region")
    assert "in -0.05..+0.18 m" in zmp["detail"]
    edge_m = min(result["zmp_min_m"] + 0.05, 0.18 - result["zmp_max_m"])
    assert math.isclose(zmp["value"], edge_m, abs_tol=1e-9)


def _limits(urdf: Path, joint: str) -> tuple[float, float, float]:
    root = ET.parse(urdf).getroot()
    found = next(j for j in root.iter("joint") if j.get("name") == joint).find("limit")
    assert found is not None
    return float(found.get("lower", "nan")), float(found.get("upper", "nan")), \
        float(found.get("effort", "nan"))


def test_a_changed_knee_range_is_every_urdf_limit_and_the_plans_bounds(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Knee -120..5 deg -> -90..3 deg: the device URDF's knees and the sagittal model's knee
    have that <limit>, the planner's model those bounds, and sit_to_stand (which starts at
    knee -100 deg) no longer validates, naming the posture and the device's range."""
    device = _device(tmp_path, "stiff_knee", _knee(lower_deg="-90", upper_deg="3"))
    exo = load_device(device)
    assert main(["urdf", "--device", str(device), "--out", str(tmp_path / "urdf")]) == EXIT_OK
    capsys.readouterr()
    expected = (math.radians(-90.0), math.radians(3.0))
    for urdf, joint in (("exotraj_device.urdf", "left_knee_pitch"),
                        ("exotraj_device.urdf", "right_knee_pitch"),
                        ("exotraj_sagittal.urdf", "knee_pitch")):
        lower, upper, _ = _limits(tmp_path / "urdf" / urdf, joint)
        assert np.allclose((lower, upper), expected, atol=1e-9), (urdf, joint)
    protocol = load_protocol(find_exercise("quiet_standing"), exo)
    _, _, robot = build_plan_robot(protocol, Patient(1.75, 75.0), exo)
    knee = robot.joint_names.index("knee_pitch")
    assert np.allclose((robot.lower_rad[knee], robot.upper_rad[knee]), expected, atol=1e-9)
    sit = str(find_exercise("sit_to_stand"))
    assert main(["validate", "--device", str(device), sit]) == EXIT_INVALID
    err = capsys.readouterr().err
    assert re.search(r"phases\[0\]\.start_posture_deg\.knee_pitch = -100(\.0)? is outside .*"
                     r"-90\.\.3", err), err


@pytest.mark.acceptance  # a whole plan: about 16 s of CPU
def test_the_plan_folder_holds_its_device(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    """A plan on a device (knee 190 N m, -110..3 deg) writes model.urdf with that knee, a
    device.toml that reads back equal to the device, metadata naming the file, and a page
    that names it."""
    device = _device(tmp_path, "own", _knee(torque_nm="190", lower_deg="-110", upper_deg="3"))
    out = tmp_path / "plan"
    assert main(["plan", "--exercise", "sit_to_stand", "--device", str(device), "--out",
                 str(out)]) == EXIT_OK
    capsys.readouterr()
    lower, upper, effort = _limits(out / "model.urdf", "knee_pitch")
    assert np.allclose((lower, upper), (math.radians(-110.0), math.radians(3.0)), atol=1e-9)
    assert effort == 190.0  # one motor's (the paired joint has two)
    assert load_device(out / "device.toml") == load_device(device)
    meta = json.loads((out / "metadata.json").read_text())["device"]
    assert meta["source"] == str(device) and meta["default"] is False
    assert str(device) in (out / "report.html").read_text(encoding="utf-8")


@pytest.mark.acceptance
def test_the_design_is_made_for_the_devices_motors(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """A slower motor (lag 0.02 s) and a weaker knee (150 N m per leg): the designed plant has
    that lag and the knee's actuator budget is both legs' motors, 2 x 150 N m (the ankle's and
    hip's stay 2 x 150 and 2 x 200 N m). Whether that design verifies is the design's verdict
    (exit 0 or 1), not an input error."""
    device = _device(tmp_path, "slow", _knee(torque_nm="150"),
                     ("motor_time_constant_s = 0.01", "motor_time_constant_s = 0.02"))
    out = tmp_path / "design"
    code = main(["design", "--no-nlp", "--no-inhibited-design", "--device", str(device),
                 "--out", str(out)])
    capsys.readouterr()
    assert code in (EXIT_OK, EXIT_FAILED)
    written = json.loads((out / "controller.json").read_text())
    assert written["plant"]["motor_time_constant_s"] == 0.02
    assert written["requirements"]["actuator_budget_nm"] == [2 * 150.0, 2 * 150.0, 2 * 200.0]
