"""The report of ``exotraj check``: every check of every exercise, as a table and as JUnit XML.

``evaluate_run`` runs the three checks on one simulation; ``format_table`` prints one line per
exercise (exercise, ZMP min, max, margin, result); ``write_junit`` writes one <testsuite>
with one <testcase> per exercise and check, a <failure> carrying the check's detail (CI
systems show it next to the failed case).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from exotraj.checks.joint_limits import check_joint_limits
from exotraj.checks.result import CheckResult
from exotraj.checks.torque_limits import check_torque_limits
from exotraj.checks.zmp_region import check_zmp_region
from exotraj.simulation.sagittal.result import SimulationResult

__all__ = ["ExerciseReport", "evaluate_run", "format_table", "write_junit"]


@dataclass(frozen=True, slots=True)
class ExerciseReport:
    """One exercise's run and its checks; ``summary`` holds the run's JSON fields
    (``SimulationResult.summary``)."""

    exercise: str
    scenario: str
    summary: dict[str, object]
    checks: tuple[CheckResult, ...]
    wall_time_s: float = 0.0

    @property
    def passed(self) -> bool:
        return all(check.passed for check in self.checks)

    def to_json(self) -> dict[str, object]:
        return self.summary | {
            "passed": self.passed,
            "checks": [
                {
                    "name": c.name,
                    "passed": c.passed,
                    "value": c.value,
                    "limit": c.limit,
                    "detail": c.detail,
                }
                for c in self.checks
            ],
        }


def evaluate_run(
    result: SimulationResult,
    lower_rad: np.ndarray,
    upper_rad: np.ndarray,
    max_torque_nm: np.ndarray,
    wall_time_s: float = 0.0,
) -> ExerciseReport:
    """The three checks of one run (ZMP region, joint ranges [rad], motor torques [N m])."""
    checks = (
        check_zmp_region(result),
        check_joint_limits(result, lower_rad, upper_rad),
        check_torque_limits(result, max_torque_nm),
    )
    return ExerciseReport(result.exercise, result.scenario, result.summary(), checks, wall_time_s)


def format_table(reports: list[ExerciseReport]) -> str:
    """One line per exercise: ZMP min and max [m], margin [mm], PASS / FAIL (+ failed checks)."""
    width = max([len("exercise")] + [len(r.exercise) for r in reports])
    lines = [
        f"{'exercise':<{width}}  {'scenario':<16}{'ZMP min m':>10}{'ZMP max m':>10}"
        f"{'margin mm':>11}  result"
    ]
    for r in reports:
        zmp_min, zmp_max, margin = (
            _number(r.summary[key]) for key in ("zmp_min_m", "zmp_max_m", "zmp_margin_m")
        )
        failed = [c.name for c in r.checks if not c.passed]
        verdict = "PASS" if not failed else "FAIL (" + ", ".join(failed) + ")"
        lines.append(
            f"{r.exercise:<{width}}  {r.scenario:<16}{zmp_min:>+10.4f}"
            f"{zmp_max:>+10.4f}{margin * 1000:>11.1f}  "
            f"{verdict}"
        )
    return "\n".join(lines)


def _number(value: object) -> float:
    return float(value) if isinstance(value, int | float) else float("nan")


def write_junit(
    reports: list[ExerciseReport], path: str | os.PathLike[str], suite: str = "exotraj check"
) -> Path:
    """JUnit XML of ``reports`` at ``path`` (module docstring); returns the path."""
    cases = [(r, c) for r in reports for c in r.checks]
    failures = sum(not c.passed for _, c in cases)
    total_time = sum(r.wall_time_s for r in reports)
    root = ET.Element(
        "testsuites",
        name=suite,
        tests=str(len(cases)),
        failures=str(failures),
        time=f"{total_time:.3f}",
    )
    element = ET.SubElement(
        root,
        "testsuite",
        name=suite,
        tests=str(len(cases)),
        failures=str(failures),
        errors="0",
        time=f"{total_time:.3f}",
    )
    for report, check in cases:
        case = ET.SubElement(
            element,
            "testcase",
            classname=f"{report.exercise}.{report.scenario}",
            name=check.name,
            time=f"{report.wall_time_s / max(len(report.checks), 1):.3f}",
        )
        if not check.passed:
            failure = ET.SubElement(case, "failure", message=check.detail, type=check.name)
            failure.text = (
                f"{check.name}: value {check.value:.6g}, limit {check.limit:.6g}: {check.detail}"
            )
        else:
            ET.SubElement(case, "system-out").text = check.detail
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(root).write(out, encoding="utf-8", xml_declaration=True)
    return out
