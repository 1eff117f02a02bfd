"""The joint angles stay inside the exoskeleton's joint ranges (the URDF limits).

The value is the smallest distance to a range edge over the run and all joints [rad]
(negative: a joint left its range); it passes when that is >= -``tolerance_rad``.
"""

from __future__ import annotations

import numpy as np

from exotraj.checks.result import CheckResult, RunArrays

__all__ = ["ANGLE_TOLERANCE_RAD", "check_joint_limits"]

#: The encoder resolution of the device, well below anything clinically relevant [rad]: a
#: joint driven to its end stop may overshoot the URDF limit by this much in simulation.
ANGLE_TOLERANCE_RAD = 1e-3


def check_joint_limits(
    result: RunArrays,
    lower_rad: np.ndarray,
    upper_rad: np.ndarray,
    tolerance_rad: float = ANGLE_TOLERANCE_RAD,
) -> CheckResult:
    """The joint-range check of one run; ``lower_rad``/``upper_rad`` per joint [rad]."""
    angle = result.angle_rad
    slack = np.minimum(angle - np.asarray(lower_rad), np.asarray(upper_rad) - angle)
    k, j = np.unravel_index(int(np.argmin(slack)), slack.shape)
    worst = float(slack[k, j])
    name = result.joint_names[j]
    detail = (
        f"closest to its range: {name} at {np.degrees(angle[k, j]):+.1f} deg, "
        f"{np.degrees(worst):.1f} deg inside [{np.degrees(lower_rad[j]):+.0f}, "
        f"{np.degrees(upper_rad[j]):+.0f}] deg at {result.time_s[k]:.3f} s"
    )
    return CheckResult("joint_limits", worst >= -tolerance_rad, worst, -tolerance_rad, detail)
