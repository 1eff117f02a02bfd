"""The checks of a frontal run: equilibrium over the passive-ankle stance foot, joint ranges,
motor torques.

With a passive (or weak) stance ankle the ZMP cannot leave the foot, so the fall shows first in
the COG and the capture point ([0076]): the frontal simulator stops a run the moment the COG,
the capture point or the stance foot's centre of pressure leaves the stance footplate. The
equilibrium check's value is the smallest distance of the COG, the capture point or the stance
foot's centre of pressure to an edge of the stance footplate's width in single stance [m].
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from exotraj.checks.joint_limits import check_joint_limits
from exotraj.checks.report import ExerciseReport
from exotraj.checks.result import CheckResult
from exotraj.checks.torque_limits import check_torque_limits

if TYPE_CHECKING:
    from exotraj.simulation.frontal_simulator import FrontalResult

__all__ = ["check_frontal_equilibrium", "evaluate_frontal_run"]


def check_frontal_equilibrium(result: FrontalResult, half_width_m: float) -> CheckResult:
    """Equilibrium kept, with the capture point's margin to the stance foot's edges."""
    single = np.array([s != "double" for s in result.stance])
    if np.any(single):
        watched = (result.com_m[single, 1], result.capture_point_y_m[single],
                   result.stance_zmp_m[single, 1])
        offset = max(float(np.abs(y - result.stance_ankle_y_m).max()) for y in watched)
        margin = half_width_m - offset
    else:
        margin = float("nan")
    detail = (f"COG y {result.com_m[:, 1].min():+.4f}..{result.com_m[:, 1].max():+.4f} m, "
              f"capture point {result.capture_point_y_m.min():+.4f}.."
              f"{result.capture_point_y_m.max():+.4f} m, stance ankle at "
              f"{result.stance_ankle_y_m:+.3f} m; single-stance margin (COG, capture point, CoP) "
              f"{margin * 1000:.1f} mm")
    if not result.equilibrium_kept:
        detail += f"; equilibrium lost {result.lost_direction} at {result.lost_at_s:.3f} s"
    return CheckResult("frontal_equilibrium", result.equilibrium_kept, margin, 0.0, detail)


def evaluate_frontal_run(result: FrontalResult, lower_rad: np.ndarray, upper_rad: np.ndarray,
                         max_torque_nm: np.ndarray, half_width_m: float,
                         wall_time_s: float = 0.0) -> ExerciseReport:
    """The three checks of one frontal run (ranges [rad], motor limits [N m], foot [m])."""
    checks = (
        check_frontal_equilibrium(result, half_width_m),
        check_joint_limits(result, lower_rad, upper_rad),
        check_torque_limits(result, max_torque_nm),
    )
    summary = result.summary()
    summary["zmp_margin_m"] = checks[0].value
    return ExerciseReport(result.exercise, result.scenario, summary, checks, wall_time_s)
