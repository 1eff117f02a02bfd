"""reference_trajectory.yaml and the ROS 2 bag read back equal to reference.csv: the ten device
joints in every point, both legs (a sagittal plan moves them alike, a frontal one sets the roll
joints and the swing leg), at the plan's rate, read with PyYAML (the reader ROS 2 uses) and
with rosbags."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from exotraj.export.plan_files import ROS2_BAG_DIR, write_plan_files
from exotraj.export.ros2 import BAG_TOPIC, TRAJECTORY_FILE, TRAJECTORY_MSGTYPE
from exotraj.model.device_urdf import DEVICE_JOINT_NAMES
from exotraj.reference.plan_result import Plan
from tests import cache

yaml = pytest.importorskip("yaml", reason="PyYAML is in the test extra")
pytest.importorskip("rosbags", reason="rosbags is in the test extra")

#: libyaml's loader where PyYAML has it (the same YAML 1.1 rules, 3x faster on a 1 MB file).
LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
#: time_from_start is the plan's time to the nanosecond; reference.csv writes nine digits.
TIME_TOL_S = 1e-9


@pytest.fixture(scope="module")
def sit_to_stand_plan() -> Plan:
    return cache.plan("sit_to_stand")


def _csv(folder: Path) -> dict[str, np.ndarray]:
    table = np.genfromtxt(folder / "reference.csv", delimiter=",", names=True)
    return {name: np.asarray(table[name]) for name in table.dtype.names or ()}


def _read_bag(bag: Path) -> object:
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    with Reader(bag) as reader:
        messages = [(c, t, raw) for c, t, raw in reader.messages()]
    assert len(messages) == 1
    connection, timestamp, raw = messages[0]
    assert (connection.topic, connection.msgtype, timestamp) == (BAG_TOPIC, TRAJECTORY_MSGTYPE, 0)
    return store.deserialize_cdr(raw, TRAJECTORY_MSGTYPE)


def _points(message: dict) -> dict[str, np.ndarray]:
    points = message["points"]
    for point in points:  # ros2 topic pub needs floats in float64[] fields, ints in Duration
        assert all(isinstance(v, float) for key in ("positions", "velocities", "accelerations")
                   for v in point[key])
        assert isinstance(point["time_from_start"]["sec"], int)
    return {
        "time_s": np.array([p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"]
                            for p in points]),
        "rad": np.array([p["positions"] for p in points]),
        "rad_s": np.array([p["velocities"] for p in points]),
        "rad_s2": np.array([p["accelerations"] for p in points]),
    }


def _expected(csv: dict[str, np.ndarray], suffix: str) -> np.ndarray:
    """The device's columns from reference.csv: a paired column drives both legs, a sided one
    its joint, a joint the plan does not move stays at 0."""
    out = np.zeros((csv["time_s"].shape[0], len(DEVICE_JOINT_NAMES)))
    for k, joint in enumerate(DEVICE_JOINT_NAMES):
        paired = joint.split("_", 1)[1]
        for column in (f"{joint}_{suffix}", f"{paired}_{suffix}"):
            if column in csv:
                out[:, k] = csv[column]
    return out


def _check_against_csv(folder: Path, moved: set[str]) -> np.ndarray:
    """Compare; the times read from the YAML [s]."""
    csv = _csv(folder)
    message = yaml.load((folder / TRAJECTORY_FILE).read_text(), Loader=LOADER)
    assert message["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    assert tuple(message["joint_names"]) == DEVICE_JOINT_NAMES
    read = _points(message)
    np.testing.assert_allclose(read["time_s"], csv["time_s"], rtol=0, atol=TIME_TOL_S)
    for suffix in ("rad", "rad_s", "rad_s2"):
        # The same nine digits as the CSV: equal, not close.
        np.testing.assert_array_equal(read[suffix], _expected(csv, suffix))
    still = [k for k, j in enumerate(DEVICE_JOINT_NAMES) if j not in moved]
    assert np.all(read["rad"][:, still] == 0.0)
    assert np.ptp(read["rad"][:, [DEVICE_JOINT_NAMES.index(j) for j in moved]], axis=0).min() > 0
    bag = _read_bag(folder / ROS2_BAG_DIR)
    assert tuple(bag.joint_names) == DEVICE_JOINT_NAMES  # type: ignore[attr-defined]
    for i, point in enumerate(bag.points):  # type: ignore[attr-defined]
        assert (point.time_from_start.sec, point.time_from_start.nanosec) == (
            message["points"][i]["time_from_start"]["sec"],
            message["points"][i]["time_from_start"]["nanosec"])
        np.testing.assert_array_equal(point.positions, read["rad"][i])
        np.testing.assert_array_equal(point.velocities, read["rad_s"][i])
        np.testing.assert_array_equal(point.accelerations, read["rad_s2"][i])
    return read["time_s"]


def test_sagittal_plan_moves_both_legs_alike(sit_to_stand_plan: Plan, tmp_path: Path) -> None:
    write_plan_files(sit_to_stand_plan, tmp_path, ros2_bag=True)
    moved = {f"{side}_{kind}" for side in ("left", "right")
             for kind in ("ankle_pitch", "knee_pitch", "hip_pitch")}
    times = _check_against_csv(tmp_path, moved)
    rate = sit_to_stand_plan.protocol.rate_hz
    np.testing.assert_allclose(np.diff(times), 1.0 / rate, rtol=0, atol=2 * TIME_TOL_S)


@pytest.mark.acceptance
def test_frontal_plan_sets_the_rolls_and_the_swing_leg(step_machine_plan: Plan,
                                                       tmp_path: Path) -> None:
    write_plan_files(step_machine_plan, tmp_path, ros2_bag=True)
    _check_against_csv(tmp_path, set(step_machine_plan.joint_names))
