"""The ZMP stays inside the support region (the footplate, [0096]-[0099]), with a margin.

The value is the margin [m]: the smallest distance of the ZMP to an edge of the region over
the run (negative: it left the region, the footplate would tip). It passes when the margin is
at least ``min_margin_m`` (0 by default: inside is enough) and the run was not stopped by a
loss of equilibrium.
"""

from __future__ import annotations

from exotraj.checks.result import CheckResult
from exotraj.simulation.sagittal.result import SimulationResult

__all__ = ["check_zmp_region"]


def check_zmp_region(result: SimulationResult, min_margin_m: float = 0.0) -> CheckResult:
    """The ZMP check of one run (module docstring)."""
    lo, hi = result.support_m
    margin = result.zmp_margin_m
    passed = result.equilibrium_kept and margin >= min_margin_m
    detail = (
        f"ZMP {result.zmp_min_m:+.4f}..{result.zmp_max_m:+.4f} m in {lo:+.2f}..{hi:+.2f} m,"
        f" margin {margin * 1000:.1f} mm"
    )
    if not result.equilibrium_kept:
        detail += f"; equilibrium lost {result.lost_direction} at {result.lost_at_s:.3f} s"
    return CheckResult("zmp_region", passed, margin, min_margin_m, detail)
