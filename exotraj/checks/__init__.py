"""Checks of a closed-loop run, one per module: the ZMP inside the support region (with its
margin), the joint ranges, the motor torque limits; ``report`` builds the table and the JUnit
XML of ``exotraj check``."""

from __future__ import annotations

from typing import TYPE_CHECKING

from exotraj._lazy import lazy_exports

if TYPE_CHECKING:
    from exotraj.checks.joint_limits import ANGLE_TOLERANCE_RAD, check_joint_limits
    from exotraj.checks.report import ExerciseReport, evaluate_run, format_table, write_junit
    from exotraj.checks.result import CheckResult
    from exotraj.checks.torque_limits import SATURATION_TOLERANCE, check_torque_limits
    from exotraj.checks.zmp_region import check_zmp_region

#: Each public name -> the module that defines it, imported on first use (PEP 562), so
#: that importing one light submodule does not import the whole stage.
_HOMES = {
    "ANGLE_TOLERANCE_RAD": "exotraj.checks.joint_limits",
    "check_joint_limits": "exotraj.checks.joint_limits",
    "ExerciseReport": "exotraj.checks.report",
    "evaluate_run": "exotraj.checks.report",
    "format_table": "exotraj.checks.report",
    "write_junit": "exotraj.checks.report",
    "CheckResult": "exotraj.checks.result",
    "SATURATION_TOLERANCE": "exotraj.checks.torque_limits",
    "check_torque_limits": "exotraj.checks.torque_limits",
    "check_zmp_region": "exotraj.checks.zmp_region",
}

__getattr__, __dir__ = lazy_exports(__name__, _HOMES)

__all__ = [
    "ANGLE_TOLERANCE_RAD",
    "SATURATION_TOLERANCE",
    "CheckResult",
    "ExerciseReport",
    "check_joint_limits",
    "check_torque_limits",
    "check_zmp_region",
    "evaluate_run",
    "format_table",
    "write_junit",
]
