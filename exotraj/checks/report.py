"""The report of ``exotraj check``: every check of every exercise, as a table and as JUnit XML.

``evaluate_run`` runs the three checks on one simulation; a run that produced no checks is a
``RunProblem`` (an infeasible plan: a failure; an invalid input or another exotraj error: an
error). ``format_table`` prints one line per exercise (exercise, ZMP min, max, margin, result);
``write_junit`` writes one <testsuite> with one <testcase> per exercise and check (a <failure>
carrying the check's detail, which CI systems show next to the failed case) and one per
problem (<failure> or <error> with the reason), each named by exercise, patient and scenario.
The file is replaced atomically (a temporary in the same folder, then ``os.replace``);
``check_junit_path`` refuses a path that cannot be written, before anything is run.
"""

from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from exotraj.checks.joint_limits import check_joint_limits
from exotraj.checks.result import CheckResult
from exotraj.checks.torque_limits import check_torque_limits
from exotraj.checks.zmp_region import check_zmp_region
from exotraj.errors import OutputFolderError
from exotraj.simulation.sagittal.result import SimulationResult

__all__ = [
    "ExerciseReport",
    "RunProblem",
    "check_junit_path",
    "evaluate_run",
    "format_table",
    "write_junit",
]

#: Prefix of the temporary a JUnit file is written to before it replaces the file.
_TEMP_PREFIX = ".exotraj-tmp-"


@dataclass(frozen=True, slots=True)
class ExerciseReport:
    """One exercise's run and its checks; ``summary`` holds the run's JSON fields
    (``SimulationResult.summary``)."""

    exercise: str
    scenario: str
    summary: dict[str, object]
    checks: tuple[CheckResult, ...]
    wall_time_s: float = 0.0
    patient: str = ""

    @property
    def passed(self) -> bool:
        return all(check.passed for check in self.checks)

    @property
    def label(self) -> str:
        return _label(self.exercise, self.patient, self.scenario)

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


@dataclass(frozen=True, slots=True)
class RunProblem:
    """A run that produced no checks: ``kind`` is ``"failure"`` (the job ran and failed: an
    infeasible plan) or ``"error"`` (invalid input or another exotraj error); ``message`` says
    why; ``exercise`` is the exercise's name or the file given."""

    exercise: str
    scenario: str
    kind: str
    message: str
    wall_time_s: float = 0.0
    patient: str = ""

    def __post_init__(self) -> None:
        if self.kind not in ("failure", "error"):
            raise ValueError(f"kind = {self.kind!r}: expected 'failure' or 'error'")

    @property
    def passed(self) -> bool:
        return False

    @property
    def label(self) -> str:
        return _label(self.exercise, self.patient, self.scenario)

    def to_json(self) -> dict[str, object]:
        return {"exercise": self.exercise, "scenario": self.scenario, "patient": self.patient,
                "passed": False, "kind": self.kind, "message": self.message}


def _label(exercise: str, patient: str, scenario: str) -> str:
    return " / ".join(part for part in (exercise, patient, scenario) if part)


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
    summary = result.summary()
    if "outcome" in summary:  # a supervised or faulted run: its outcome, a broken limit lost
        summary["outcome"] = outcome_of(result.run_outcome, all(c.passed for c in checks))
    return ExerciseReport(result.exercise, result.scenario, summary, checks, wall_time_s)


def outcome_of(run_outcome: str, checks_passed: bool) -> str:
    """A run's outcome with its checks: "lost" when a check failed (equilibrium lost or a
    limit broken), else the run's own ("kept" or "safe_stop", ``SimulationResult.run_outcome``).
    """
    return run_outcome if checks_passed else "lost"


Outcome = ExerciseReport | RunProblem


def format_table(reports: Sequence[Outcome]) -> str:
    """One line per exercise: ZMP min and max [m], margin [mm], PASS / FAIL (+ failed checks);
    a problem's line says INFEASIBLE or ERROR and the first line of its reason."""
    width = max([len("exercise")] + [len(r.exercise) for r in reports])
    lines = [
        f"{'exercise':<{width}}  {'scenario':<16}{'ZMP min m':>10}{'ZMP max m':>10}"
        f"{'margin mm':>11}  result"
    ]
    for r in reports:
        if isinstance(r, RunProblem):
            verdict = "INFEASIBLE" if r.kind == "failure" else "ERROR"
            reason = r.message.splitlines()[0] if r.message else ""
            lines.append(f"{r.exercise:<{width}}  {r.scenario:<16}{'-':>10}{'-':>10}{'-':>11}"
                         f"  {verdict}: {reason}")
            continue
        zmp_min, zmp_max, margin = (
            _number(r.summary[key]) for key in ("zmp_min_m", "zmp_max_m", "zmp_margin_m")
        )
        failed = [c.name for c in r.checks if not c.passed]
        verdict = "PASS" if not failed else "FAIL (" + ", ".join(failed) + ")"
        if r.summary.get("outcome") == "safe_stop":
            verdict = f"SAFE STOP at {r.summary['stopped_at_s']:.3f} s ({r.summary['stop_reason']})"
        lines.append(
            f"{r.exercise:<{width}}  {r.scenario:<16}{zmp_min:>+10.4f}"
            f"{zmp_max:>+10.4f}{margin * 1000:>11.1f}  "
            f"{verdict}"
        )
    return "\n".join(lines)


def _number(value: object) -> float:
    return float(value) if isinstance(value, int | float) else float("nan")


def check_junit_path(path: str | os.PathLike[str]) -> Path:
    """``path`` as a JUnit file to (re)write: an existing regular file or a new name in an
    existing folder exotraj can write to; ``OutputFolderError`` (exit 2) otherwise. Cheap:
    called before anything runs."""
    text = os.fspath(path)
    hint = "give a file in a folder you can write to, e.g. --junit reports/junit.xml"
    if text.strip() == "":
        raise OutputFolderError(repr(text), "is an empty path", hint)
    target = Path(text).absolute()
    if os.path.lexists(target):
        if target.is_symlink():
            raise OutputFolderError(str(target), "is a symbolic link", "give the file itself")
        if target.is_dir():
            raise OutputFolderError(str(target), "is a folder, not a file",
                                    "name the file inside it, e.g. --junit "
                                    f"{Path(text) / 'junit.xml'}")
        if not target.is_file():
            raise OutputFolderError(str(target), "is not a regular file", hint)
    parent = target.parent
    if not parent.is_dir():
        raise OutputFolderError(str(target), f"its folder {parent} does not exist",
                                "create it first or " + hint[0].lower() + hint[1:])
    try:  # an unnamed temporary (O_TMPFILE): nothing to remove whatever happens
        with tempfile.TemporaryFile(dir=parent):
            pass
    except OSError as err:
        raise OutputFolderError(str(target), f"its folder {parent} is not writable "
                                f"({err.strerror or err})", hint) from err
    return target


def _testcase(parent: ET.Element, name: str, classname: str, time_s: float) -> ET.Element:
    return ET.SubElement(parent, "testcase", classname=classname, name=name,
                         time=f"{time_s:.3f}")


def _add_cases(element: ET.Element, report: Outcome) -> None:
    classname = f"{report.exercise}.{report.scenario}"
    if isinstance(report, RunProblem):
        case = _testcase(element, f"{report.label}: run", classname, report.wall_time_s)
        reason = report.message.splitlines()[0] if report.message else report.kind
        problem = ET.SubElement(case, report.kind, message=reason,
                                type="infeasible" if report.kind == "failure" else "error")
        problem.text = report.message
        return
    for check in report.checks:
        case = _testcase(element, f"{report.label}: {check.name}", classname,
                         report.wall_time_s / max(len(report.checks), 1))
        if not check.passed:
            failure = ET.SubElement(case, "failure", message=check.detail, type=check.name)
            failure.text = (
                f"{check.name}: value {check.value:.6g}, limit {check.limit:.6g}: {check.detail}"
            )
        else:
            ET.SubElement(case, "system-out").text = check.detail


def write_junit(
    reports: Sequence[Outcome], path: str | os.PathLike[str], suite: str = "exotraj check"
) -> Path:
    """JUnit XML of ``reports`` at ``path``, replaced atomically (module docstring); returns
    the path. The folder must exist (``check_junit_path``)."""
    tests = sum(1 if isinstance(r, RunProblem) else len(r.checks) for r in reports)
    failures = sum(
        (r.kind == "failure") if isinstance(r, RunProblem) else sum(not c.passed for c in r.checks)
        for r in reports
    )
    errors = sum(isinstance(r, RunProblem) and r.kind == "error" for r in reports)
    total = f"{sum(r.wall_time_s for r in reports):.3f}"
    attributes = {"name": suite, "tests": str(tests), "failures": str(failures),
                  "errors": str(errors), "time": total}
    root = ET.Element("testsuites", attributes)
    element = ET.SubElement(root, "testsuite", attributes)
    for report in reports:
        _add_cases(element, report)
    out = Path(path)
    fd, temporary = tempfile.mkstemp(prefix=f"{_TEMP_PREFIX}{out.name[:64]}-", dir=out.parent)
    try:
        with os.fdopen(fd, "wb") as file:
            ET.ElementTree(root).write(file, encoding="utf-8", xml_declaration=True)
            file.flush()
            os.fsync(file.fileno())
        os.chmod(temporary, 0o644)
        os.replace(temporary, out)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return out
