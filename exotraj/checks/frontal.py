"""The checks of a frontal run: equilibrium over the passive-ankle stance foot, joint ranges,
motor torques.

With a passive (or weak) stance ankle the ZMP cannot leave the foot, so the fall shows first in
the COG and the capture point ([0076]): the frontal simulator stops a run the moment the COG,
the capture point or the stance foot's centre of pressure leaves the stance footplate. The
equilibrium check's value is the smallest distance of the COG, the capture point or the stance
foot's centre of pressure to an edge of the stance footplate's width in single stance [m]; in
double stance, of the COG, the capture point or the whole reaction's ZMP to the hull of both
footplates, where that is smaller or the run has no single stance (lost before the lift-off).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from exotraj.checks.joint_limits import check_joint_limits
from exotraj.checks.report import ExerciseReport, outcome_of
from exotraj.checks.result import CheckResult
from exotraj.checks.torque_limits import check_torque_limits

if TYPE_CHECKING:
    from exotraj.simulation.frontal.simulator import FrontalResult

__all__ = ["check_frontal_equilibrium", "evaluate_frontal_run"]


def _margins(result: FrontalResult, half_width_m: float) -> tuple[float, float]:
    """(single-stance, double-stance) margin [m]: the smallest distance of the COG, the capture
    point and the centre of pressure (single: the stance foot's; double: the whole reaction's)
    to an edge of the support (single: the stance footplate's width; double: the hull of both
    footplates, the free foot mirrored about the midline); NaN where the run has no sample."""
    single = result.single_stance
    ankle = result.stance_ankle_y_m
    out = []
    for mask, cop, lo, hi in (
        (single, result.stance_zmp_m[:, 1], ankle - half_width_m, ankle + half_width_m),
        (~single, result.zmp_m[:, 1], -abs(ankle) - half_width_m, abs(ankle) + half_width_m),
    ):
        if not mask.any():
            out.append(float("nan"))
            continue
        watched = np.concatenate(
            [result.com_m[mask, 1], result.capture_point_y_m[mask], cop[mask]]
        )
        out.append(float(min((watched - lo).min(), (hi - watched).min())))
    return out[0], out[1]


def check_frontal_equilibrium(result: FrontalResult, half_width_m: float) -> CheckResult:
    """Equilibrium kept; value: the single-stance margin of the COG, capture point and stance
    CoP to the stance foot's edges [m], or the double-stance one (to the feet's hull) when it is
    smaller or the run has no single stance (a run lost before the lift-off)."""
    single_m, double_m = _margins(result, half_width_m)
    margin = float(np.nanmin([single_m, double_m]))
    detail = (f"COG y {result.com_m[:, 1].min():+.4f}..{result.com_m[:, 1].max():+.4f} m, "
              f"capture point {result.capture_point_y_m.min():+.4f}.."
              f"{result.capture_point_y_m.max():+.4f} m, stance ankle at "
              f"{result.stance_ankle_y_m:+.3f} m; ")
    if np.isnan(single_m):
        detail += (f"no single-stance sample (the foot never lifted); double-stance margin "
                   f"(COG, capture point, ZMP to the feet's hull) {double_m * 1000:.1f} mm")
    else:
        detail += (f"single-stance margin (COG, capture point, CoP) {single_m * 1000:.1f} mm, "
                   f"double-stance {double_m * 1000:.1f} mm")
    if not result.equilibrium_kept:
        stance = "double" if result.stance[-1] == "double" else "single"
        detail += (f"; equilibrium lost {result.lost_direction} at {result.lost_at_s:.3f} s "
                   f"in {stance} stance")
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
    if "outcome" in summary:  # a faulted run: its outcome, a broken limit lost
        summary["outcome"] = outcome_of(result.run_outcome, all(c.passed for c in checks))
    return ExerciseReport(result.exercise, result.scenario, summary, checks, wall_time_s)
