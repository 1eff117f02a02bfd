"""Checks of a closed-loop run, one per module: the ZMP inside the support region (with its
margin), the joint ranges, the motor torque limits; ``report`` builds the table and the JUnit
XML of ``exotraj check``."""

from exotraj.checks.joint_limits import ANGLE_TOLERANCE_RAD, check_joint_limits
from exotraj.checks.report import ExerciseReport, evaluate_run, format_table, write_junit
from exotraj.checks.result import CheckResult
from exotraj.checks.torque_limits import SATURATION_TOLERANCE, check_torque_limits
from exotraj.checks.zmp_region import check_zmp_region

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
