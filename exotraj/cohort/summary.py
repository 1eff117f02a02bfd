"""What a cohort says in numbers: the pass rate and its confidence, the worst patient of each
exercise, and how the margin trends with height and BMI.

- pass rate: the fraction of rows whose outcome is ``kept`` among the rows that ran or were
  refused (an ``error`` row is invalid input, not a verdict on the device), with the 95 %
  Wilson score interval (exact enough at small n, never outside 0..1, unlike the normal
  approximation);
- worst patient per exercise: the smallest ZMP / equilibrium margin [m] over its rows that
  ran (a refused patient is listed beside it);
- trend: per exercise, the least-squares line of the margin [m] against height [m] and
  against BMI [kg/m^2] over the rows that ran: slope, intercept and r^2.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from exotraj.cohort.jobs import OUTCOMES, CohortRow

__all__ = ["CohortSummary", "Trend", "summarize", "wilson_interval"]

#: The two-sided 95 % normal quantile.
Z_95 = 1.959963984540054


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (module docstring); (0, 1) at n=0."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True, slots=True)
class Trend:
    """margin [m] ~ slope x variable + intercept: slope [m per unit of the variable],
    intercept [m], r^2, n rows."""

    slope: float
    intercept: float
    r_squared: float
    n: int


def _trend(x: np.ndarray, y: np.ndarray) -> Trend | None:
    if len(x) < 3 or np.ptp(x) == 0.0:
        return None
    slope, intercept = np.polyfit(x, y, 1)
    residual = y - (slope * x + intercept)
    total = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(residual**2)) / total if total > 0 else 1.0
    return Trend(float(slope), float(intercept), r2, len(x))


@dataclass(frozen=True, slots=True)
class CohortSummary:
    """The cohort's numbers (module docstring): counts per outcome, the pass rate and its 95 %
    interval, per exercise the worst row that ran (patient id, margin [m]) and the refused
    patients, and the margin's trend against height and BMI (None with fewer than 3 runs)."""

    rows: int
    outcomes: dict[str, int]
    pass_rate: float
    pass_rate_ci95: tuple[float, float]
    worst: dict[str, tuple[str, float]]
    refused: dict[str, tuple[str, ...]]
    trend_height: dict[str, Trend | None]
    trend_bmi: dict[str, Trend | None]


def summarize(rows: Sequence[CohortRow]) -> CohortSummary:
    """The summary of ``rows`` (module docstring)."""
    outcomes = {name: sum(r.outcome == name for r in rows)
                for name in OUTCOMES}
    judged = [r for r in rows if r.outcome != "error"]
    kept = sum(r.outcome == "kept" for r in judged)
    worst, refused, by_height, by_bmi = {}, {}, {}, {}
    for exercise in dict.fromkeys(r.exercise for r in rows):
        ran = [r for r in rows if r.exercise == exercise
               and r.outcome in ("kept", "safe_stop", "lost") and math.isfinite(r.zmp_margin_m)]
        if ran:
            low = min(ran, key=lambda r: r.zmp_margin_m)
            worst[exercise] = (low.patient_id, low.zmp_margin_m)
        refused[exercise] = tuple(dict.fromkeys(
            r.patient_id for r in rows if r.exercise == exercise and r.outcome == "refused"))
        margin = np.array([r.zmp_margin_m for r in ran])
        by_height[exercise] = _trend(np.array([r.height_m for r in ran]), margin)
        by_bmi[exercise] = _trend(np.array([r.bmi_kg_m2 for r in ran]), margin)
    return CohortSummary(
        rows=len(rows), outcomes=outcomes,
        pass_rate=kept / len(judged) if judged else math.nan,
        pass_rate_ci95=wilson_interval(kept, len(judged)),
        worst=worst, refused=refused, trend_height=by_height, trend_bmi=by_bmi)
