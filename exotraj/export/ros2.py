"""A plan as a ROS 2 ``trajectory_msgs/msg/JointTrajectory``: ``reference_trajectory.yaml``.

The message names the ten joints of the device URDF (``exotraj_device.urdf``,
``exotraj.model.device_urdf.DEVICE_JOINT_NAMES``) in every point, unpaired: a sagittal plan
moves both legs alike (its ``knee_pitch`` is ``left_knee_pitch`` and ``right_knee_pitch``), a
frontal plan sets the roll joints and the swing leg and holds the others at 0 (the straight
stance leg, the free foot rigid with its shank). One point per sample of the plan (the
protocol's rate), with positions [rad], velocities [rad/s], accelerations [rad/s^2] and
``time_from_start`` {sec, nanosec} (the plan's time rounded to the nanosecond); ``effort`` is
left empty (a position/velocity trajectory: the joint-trajectory controller closes the loop).
``header.stamp`` is 0: a ``ros2_control`` joint-trajectory controller starts it on receipt.

The YAML is the message's own field layout, the form ``ros2 topic pub`` reads (inline, or with
``--yaml-file`` where ros2cli has it) and ``ros2 topic echo`` prints; numbers carry the nine
significant digits of ``reference.csv``. ``write_ros2_bag`` writes the same message as a
rosbag2 (``ros2 bag play``, any distribution), through the ``rosbags`` package, which needs no
ROS installation.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from exotraj.arrays import read_only
from exotraj.errors import ExotrajError
from exotraj.model.device_urdf import DEVICE_JOINT_NAMES, DEVICE_SIDES
from exotraj.reference.plan_result import Plan

__all__ = [
    "BAG_TOPIC",
    "TRAJECTORY_FILE",
    "TRAJECTORY_MSGTYPE",
    "DeviceTrajectory",
    "device_trajectory",
    "trajectory_yaml",
    "write_ros2_bag",
    "write_ros2_trajectory",
]

TRAJECTORY_FILE = "reference_trajectory.yaml"
TRAJECTORY_MSGTYPE = "trajectory_msgs/msg/JointTrajectory"
#: The topic of a ros2_control joint-trajectory controller named ``joint_trajectory_controller``
#: (remap it when playing the bag for another controller name).
BAG_TOPIC = "/joint_trajectory_controller/joint_trajectory"
_NS_PER_S = 1_000_000_000


@dataclass(frozen=True, slots=True)
class DeviceTrajectory:
    """A plan on the device's ten joints: time_s (n,) [s]; joint_names (10,);
    position_rad, velocity_rad_s, acceleration_rad_s2 (n, 10)."""

    time_s: np.ndarray
    joint_names: tuple[str, ...]
    position_rad: np.ndarray
    velocity_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray

    def __post_init__(self) -> None:
        n = np.shape(self.time_s)[0]
        for name in ("time_s", "position_rad", "velocity_rad_s", "acceleration_rad_s2"):
            array = read_only(getattr(self, name))
            expected = (n,) if name == "time_s" else (n, len(self.joint_names))
            if array.shape != expected:
                raise ExotrajError(f"DeviceTrajectory.{name}: shape {array.shape}, expected "
                                   f"{expected}")
            object.__setattr__(self, name, array)

    def time_from_start(self) -> list[tuple[int, int]]:
        """(sec, nanosec) of each point: the time rounded to the nanosecond."""
        return [divmod(int(round(t * _NS_PER_S)), _NS_PER_S) for t in self.time_s]


def _device_columns(plan_joint: str) -> list[str]:
    """The device joints a plan joint drives: a paired (unsided) joint both legs'."""
    if plan_joint.startswith(tuple(f"{side}_" for side in DEVICE_SIDES)):
        return [plan_joint]
    return [f"{side}_{plan_joint}" for side in DEVICE_SIDES]


def device_trajectory(plan: Plan) -> DeviceTrajectory:
    """The plan on the ten device joints (see the module docstring)."""
    n = plan.time_s.shape[0]
    arrays = [np.zeros((n, len(DEVICE_JOINT_NAMES))) for _ in range(3)]
    for j, name in enumerate(plan.joint_names):
        for device_joint in _device_columns(name):
            if device_joint not in DEVICE_JOINT_NAMES:
                raise ExotrajError(f"plan joint {name!r} is not a joint of the device "
                                   f"({', '.join(DEVICE_JOINT_NAMES)})")
            k = DEVICE_JOINT_NAMES.index(device_joint)
            for target, source in zip(arrays, (plan.angle_rad, plan.velocity_rad_s,
                                               plan.acceleration_rad_s2), strict=True):
                target[:, k] = source[:, j]
    return DeviceTrajectory(plan.time_s, DEVICE_JOINT_NAMES, *arrays)


def _yaml_float(value: float) -> str:
    """``value`` with nine significant digits, always a float to YAML 1.1 (PyYAML, which ROS 2
    reads with, needs a point in the mantissa: ``0`` would be an int, ``1e-05`` a string)."""
    text = f"{value:.9g}"
    mantissa, e, exponent = text.partition("e")
    if "." not in mantissa and mantissa.lstrip("-").isdigit():
        mantissa += ".0"
    return mantissa + e + exponent


def _flow(values: Iterable[float]) -> str:
    return "[" + ", ".join(_yaml_float(v) for v in values) + "]"


def trajectory_yaml(trajectory: DeviceTrajectory, comments: Sequence[str] = ()) -> str:
    """The ``JointTrajectory`` message as YAML text (``comments`` as ``#`` lines first)."""
    lines = [f"# {c}" for c in comments]
    lines += ["header:", "  stamp:", "    sec: 0", "    nanosec: 0", "  frame_id: ''",
              "joint_names: [" + ", ".join(trajectory.joint_names) + "]", "points:"]
    for i, (sec, nanosec) in enumerate(trajectory.time_from_start()):
        lines += [f"- positions: {_flow(trajectory.position_rad[i])}",
                  f"  velocities: {_flow(trajectory.velocity_rad_s[i])}",
                  f"  accelerations: {_flow(trajectory.acceleration_rad_s2[i])}",
                  "  effort: []",
                  "  time_from_start:", f"    sec: {sec}", f"    nanosec: {nanosec}"]
    return "\n".join(lines) + "\n"


def write_ros2_trajectory(trajectory: DeviceTrajectory, folder: Path,
                          comments: Sequence[str] = ()) -> Path:
    """Write ``reference_trajectory.yaml`` into ``folder``; its path."""
    path = Path(folder) / TRAJECTORY_FILE
    path.write_text(trajectory_yaml(trajectory, comments))
    return path


def write_ros2_bag(trajectory: DeviceTrajectory, bag_dir: Path, topic: str = BAG_TOPIC
                   ) -> Path:
    """Write the message as a rosbag2 (sqlite3, ROS 2 Humble's message definitions) in the new
    directory ``bag_dir``, one message at time 0 on ``topic``; needs ``rosbags``."""
    try:
        from rosbags.rosbag2 import Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError as err:
        raise ExotrajError("a ROS 2 bag needs the rosbags package: pip install rosbags "
                           "(or pip install 'exotraj[ros2]')") from err
    store = get_typestore(Stores.ROS2_HUMBLE)
    types = store.types
    header = types["std_msgs/msg/Header"](types["builtin_interfaces/msg/Time"](0, 0), "")
    # The values the YAML holds (nine digits), so that both files read back alike.
    rounded = [np.array([[float(f"{v:.9g}") for v in row] for row in array])
               for array in (trajectory.position_rad, trajectory.velocity_rad_s,
                             trajectory.acceleration_rad_s2)]
    points = [types["trajectory_msgs/msg/JointTrajectoryPoint"](
        rounded[0][i], rounded[1][i], rounded[2][i], np.zeros(0),
        types["builtin_interfaces/msg/Duration"](sec, nanosec))
        for i, (sec, nanosec) in enumerate(trajectory.time_from_start())]
    message = types[TRAJECTORY_MSGTYPE](header, list(trajectory.joint_names), points)
    with Writer(Path(bag_dir), version=8) as writer:
        connection = writer.add_connection(topic, TRAJECTORY_MSGTYPE, typestore=store)
        writer.write(connection, 0, store.serialize_cdr(message, TRAJECTORY_MSGTYPE))
    return Path(bag_dir)
