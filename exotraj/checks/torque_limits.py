"""The motor torques stay within the actuators' limits.

The command is saturated at the limit, so the motor torque itself cannot exceed it; what the
check reports is the largest use of the limit, |C_m| / C_max over the run and the joints [-]:
the run passes below ``max_ratio`` (1 - ``SATURATION_TOLERANCE``), i.e. the actuators were
never driven into saturation, where the closed loop stops being the one designed.
"""

from __future__ import annotations

import numpy as np

from exotraj.checks.result import CheckResult, RunArrays

__all__ = ["SATURATION_TOLERANCE", "check_torque_limits"]

#: The motor torque follows the saturated command with a first-order lag, so it approaches
#: the limit without reaching it: 0.1 % below counts as saturated [-].
SATURATION_TOLERANCE = 1e-3


def check_torque_limits(
    result: RunArrays,
    max_torque_nm: np.ndarray,
    max_ratio: float = 1.0 - SATURATION_TOLERANCE,
) -> CheckResult:
    """The actuator check of one run; ``max_torque_nm`` per joint [N m]."""
    ratio = np.abs(result.motor_torque_nm) / np.asarray(max_torque_nm)
    k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    worst = float(ratio[k, j])
    name = result.joint_names[j]
    detail = (
        f"largest motor torque: {name} {result.motor_torque_nm[k, j]:+.1f} N m "
        f"({worst * 100:.0f} % of {max_torque_nm[j]:.0f} N m) at {result.time_s[k]:.3f} s"
    )
    return CheckResult("torque_limits", worst < max_ratio, worst, max_ratio, detail)
