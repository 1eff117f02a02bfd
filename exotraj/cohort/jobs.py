"""One cohort job: a patient and an exercise, planned once and run in each scenario.

A job is a pure function of its inputs (``Job``: the patient, the protocol's text and hash,
the scenarios, the faults (``exotraj.simulation.faults``; each fault's onset from the seed),
whether the supervisor watches, the device (its file's text, ``docs/device.md``; keyed by the
checksum of its canonical form), the noise seed, exotraj's version and the versions of its
numerical libraries):
``run_job`` gives the same rows (every column but the timings) wherever and whenever it runs,
provided the BLAS runs single-threaded (Dask's workers set ``OMP_NUM_THREADS``,
``OPENBLAS_NUM_THREADS`` and ``MKL_NUM_THREADS`` to 1 before they start). ``Job.key`` is the
SHA-256 of those inputs: the name of the job's file in the cohort folder, so that a rerun
skips what is done.

Outcomes of a row (the four of a run, ``exotraj.control.supervisor``, and ``error``):

- ``kept``: the run completed and every check passed;
- ``safe_stop``: the safety supervisor stopped the run safely (the reason and the time are
  recorded) and every check passed up to the end of the run;
- ``refused``: the plan refused the patient (an infeasible plan: the reason is its message),
  or the device's self-test refused the start (a weak motor that cannot carry the plan);
- ``lost``: the run lost its equilibrium or broke a limit (the failed checks are named);
- ``error``: exotraj refused an input for this patient (the message says which).

A row that is not kept carries its run's files (``JobResult.files``: the plan's and, where
it ran, the simulation's), for the cohort folder's ``runs/``.
"""

from __future__ import annotations

import hashlib
import json
import tempfile
import time
import tomllib
from dataclasses import dataclass, field, replace
from importlib import metadata
from pathlib import Path

from exotraj._version import __version__
from exotraj.cohort.patients import CohortPatient
from exotraj.errors import ExotrajError, InfeasiblePlan
from exotraj.model import Exoskeleton

__all__ = ["OUTCOMES", "CheckValue", "CohortRow", "Job", "JobResult", "library_versions",
           "run_job"]

#: The outcomes of a row (module docstring), in order of severity.
OUTCOMES = ("kept", "safe_stop", "refused", "lost", "error")
#: The libraries whose versions make a job's numbers what they are.
NUMERICAL_LIBRARIES = ("numpy", "scipy", "casadi", "pin", "osqp", "filterpy", "control")


def library_versions() -> tuple[tuple[str, str], ...]:
    """(name, version) of exotraj and of each numerical library installed here."""
    found = [("exotraj", __version__)]
    for name in NUMERICAL_LIBRARIES:
        try:
            found.append((name, metadata.version(name)))
        except metadata.PackageNotFoundError:
            found.append((name, "absent"))
    return tuple(found)


@dataclass(frozen=True, slots=True)
class Job:
    """One patient x one exercise and its scenarios (module docstring). ``protocol_text``:
    the protocol file's TOML; ``source``: where it came from (for messages only; not part of
    the key: the same text is the same job); ``seed``: the sensor and EMG noise of every
    scenario; ``faults``: ``name:size`` labels, each run in every scenario (none: the
    scenarios alone); ``supervisor``: the run-time safety supervisor on; ``versions``:
    ``library_versions()`` of the cohort's process; ``keep_files``: return the files of
    every row, not only of those not kept (not part of the key); ``device_text``: the device
    file (``docs/device.md``) the worker builds the exoskeleton from ("": the default
    device), in the key by its checksum ``device_sha256``."""

    patient: CohortPatient
    exercise: str
    protocol_text: str
    scenarios: tuple[str, ...]
    seed: int
    versions: tuple[tuple[str, str], ...]
    source: str = ""
    keep_files: bool = False
    faults: tuple[str, ...] = ()
    supervisor: bool = True
    device_text: str = ""

    @property
    def runs(self) -> tuple[tuple[str, str], ...]:
        """(scenario, fault label) of every run of the job ("" : no fault)."""
        return tuple((s, f) for s in self.scenarios for f in (self.faults or ("",)))

    @property
    def protocol_sha256(self) -> str:
        return hashlib.sha256(self.protocol_text.encode()).hexdigest()

    @property
    def device_sha256(self) -> str:
        """The SHA-256 of the device's file in its canonical form (``device_toml``; the
        default device's when ``device_text`` is empty): the ``device.toml`` checksum of the
        device's output folders."""
        return hashlib.sha256(self.exoskeleton_text().encode()).hexdigest()

    def exoskeleton_text(self) -> str:
        """The canonical device file of the job's exoskeleton."""
        from exotraj.protocol.device import device_toml

        return device_toml(self.exoskeleton())

    def exoskeleton(self) -> Exoskeleton:
        """The `Exoskeleton` of ``device_text`` (the default one if it is empty)."""
        from exotraj.protocol.device import parse_device

        if not self.device_text:
            return Exoskeleton()
        return parse_device(tomllib.loads(self.device_text), "the cohort's device")

    @property
    def key(self) -> str:
        """The SHA-256 of the job's inputs (module docstring)."""
        p = self.patient
        inputs = {"patient": [p.id, p.height_m, p.mass_kg, p.sex, p.table],
                  "exercise": self.exercise, "protocol_sha256": self.protocol_sha256,
                  "scenarios": list(self.scenarios), "faults": list(self.faults),
                  "supervisor": self.supervisor, "seed": self.seed,
                  "device_sha256": self.device_sha256,
                  "versions": [list(v) for v in self.versions]}
        return hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()


@dataclass(frozen=True, slots=True)
class CheckValue:
    """One check of a run: its name, whether it passed, the checked value and its limit in
    the check's unit (``exotraj.checks``: metres for the ZMP and equilibrium margins,
    radians for joint ranges, N m for torques)."""

    name: str
    passed: bool
    value: float
    limit: float


@dataclass(frozen=True, slots=True)
class CohortRow:
    """One patient x exercise x scenario (x fault): inputs, ``outcome`` (module docstring),
    the smallest ZMP / equilibrium margin [m] (NaN without a run), the checks, ``reason`` (why
    it is not kept; empty if it is), the plan's and the simulation's wall times [s];
    ``fault`` its label ("" none), ``stopped_at_s`` when the supervisor stopped it (NaN:
    it did not), ``device_sha256`` the checksum of the device it ran on (``Job``)."""

    job_key: str
    patient_id: str
    height_m: float
    mass_kg: float
    bmi_kg_m2: float
    sex: str
    table: str
    exercise: str
    plane: str
    protocol_sha256: str
    scenario: str
    seed: int
    outcome: str
    zmp_margin_m: float
    reason: str
    plan_time_s: float
    simulation_time_s: float
    checks: tuple[CheckValue, ...] = ()
    fault: str = ""
    stopped_at_s: float = float("nan")
    device_sha256: str = ""

    @property
    def run_label(self) -> str:
        """The run's name in the cohort folder and the report: the scenario, then the
        fault's name (``nominal_motor_weak``)."""
        return self.scenario if not self.fault else f"{self.scenario}_{self.fault.split(':')[0]}"


@dataclass(frozen=True, slots=True)
class JobResult:
    """What a job returns: its ``key``, one row per scenario, and the files of the rows that
    are not kept: {relative path: bytes} under ``<scenario>/plan/`` and
    ``<scenario>/simulation/``."""

    key: str
    rows: tuple[CohortRow, ...]
    files: dict[str, bytes] = field(default_factory=dict)


def _check_worker(job: Job) -> None:
    here = library_versions()
    if here != job.versions:
        differ = [f"{a[0]} {a[1]} here, {b[1]} in the cohort"
                  for a, b in zip(here, job.versions, strict=False) if a != b]
        raise ExotrajError(f"this worker cannot run the cohort's job: {'; '.join(differ)} "
                           "(install the same versions on every worker)")


def _files_of(folder: Path, prefix: str) -> dict[str, bytes]:
    return {f"{prefix}/{p.relative_to(folder).as_posix()}": p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _run_files(plan, simulation, scenario: str) -> dict[str, bytes]:
    """The plan's (and the simulation's) data files of a row that is not kept."""
    from exotraj.export.plan_files import write_plan_files
    from exotraj.export.simulation_files import (
        write_frontal_simulation_files,
        write_simulation_files,
    )

    files: dict[str, bytes] = {}
    with tempfile.TemporaryDirectory(prefix="exotraj-cohort-") as tmp:
        plan_dir, sim_dir = Path(tmp) / "plan", Path(tmp) / "simulation"
        plan_dir.mkdir()
        write_plan_files(plan, plan_dir)
        files |= _files_of(plan_dir, f"{scenario}/plan")
        if simulation is not None:
            sim_dir.mkdir()
            meta = {"scenario": scenario, "seed": simulation.seed}
            if simulation.plane == "frontal":
                write_frontal_simulation_files(simulation.result, sim_dir, meta)
            else:
                write_simulation_files(simulation.result, sim_dir, meta)
            files |= _files_of(sim_dir, f"{scenario}/simulation")
    return files


def _template(job: Job, plane: str) -> CohortRow:
    """The job's row before its scenario ran: its inputs, no outcome yet."""
    p, nan = job.patient, float("nan")
    return CohortRow(job_key=job.key, patient_id=p.id, height_m=p.height_m, mass_kg=p.mass_kg,
                     bmi_kg_m2=p.bmi_kg_m2, sex=p.sex, table=p.table, exercise=job.exercise,
                     plane=plane, protocol_sha256=job.protocol_sha256, scenario="",
                     seed=job.seed, outcome="error", zmp_margin_m=nan, reason="",
                     plan_time_s=nan, simulation_time_s=nan,
                     device_sha256=job.device_sha256)


def _outcome(simulation, report) -> tuple[str, str, float]:
    """(outcome, reason, stopped at [s] or NaN) of a run and its checks (module docstring)."""
    result = simulation.result
    stopped = getattr(result, "stopped_at_s", None)
    failed = [c for c in report.checks if not c.passed]
    reason = "; ".join(f"{c.name}: {c.detail}" for c in failed)
    if not simulation.equilibrium_kept:
        reason = f"equilibrium lost at {simulation.lost_at_s:.3f} s" + (
            f"; {reason}" if reason else "")
    if failed or not simulation.equilibrium_kept:
        return "lost", reason, float("nan") if stopped is None else stopped
    if stopped is not None:
        return "safe_stop", f"safe stop at {stopped:.3f} s: {result.stop_reason}", stopped
    return "kept", "", float("nan")


def _run_row(job: Job, plan, template: CohortRow, scenario: str, fault: str
             ) -> tuple[CohortRow, dict[str, bytes]]:
    """One scenario (with one fault) of the job's plan: its row, and its files if kept not."""
    from exotraj.checks.run import check
    from exotraj.control.supervisor import SelfTestRefused
    from exotraj.simulation.faults import parse_fault
    from exotraj.simulation.run import simulate

    t0 = time.perf_counter()
    row = replace(template, scenario=scenario, fault=fault)
    try:
        simulation = simulate(plan, scenario=scenario, seed=job.seed,
                              fault=parse_fault(fault) if fault else None,
                              supervisor=job.supervisor)
        report = check(simulation)
    except SelfTestRefused as err:
        return replace(row, outcome="refused", reason=str(err),
                       simulation_time_s=time.perf_counter() - t0), {}
    except ExotrajError as err:
        return replace(row, reason=str(err), simulation_time_s=time.perf_counter() - t0), {}
    outcome, reason, stopped = _outcome(simulation, report)
    row = replace(row, outcome=outcome, zmp_margin_m=report.margin_m, reason=reason,
                  simulation_time_s=time.perf_counter() - t0, stopped_at_s=stopped,
                  checks=tuple(CheckValue(c.name, c.passed, c.value, c.limit)
                               for c in report.checks))
    if row.outcome == "kept" and not job.keep_files:
        return row, {}
    return row, _run_files(plan, simulation, row.run_label)


def run_job(job: Job) -> JobResult:
    """Plan the job's exercise for its patient and run every scenario (module docstring)."""
    from exotraj.protocol import parse_protocol
    from exotraj.reference.plan import plan_protocol

    _check_worker(job)
    start = time.perf_counter()
    exo = job.exoskeleton()
    protocol = parse_protocol(tomllib.loads(job.protocol_text), job.source or job.exercise, exo)
    template = _template(job, protocol.plane)
    try:
        plan = plan_protocol(protocol, job.patient.patient(), exo)
    except ExotrajError as err:  # InfeasiblePlan: refused; a patient exotraj refuses: error
        outcome = "refused" if isinstance(err, InfeasiblePlan) else "error"
        elapsed = time.perf_counter() - start
        return JobResult(job.key, tuple(
            replace(template, scenario=s, fault=f, outcome=outcome, reason=str(err),
                    plan_time_s=elapsed) for s, f in job.runs))
    template = replace(template, plan_time_s=time.perf_counter() - start)
    rows: list[CohortRow] = []
    files: dict[str, bytes] = {}
    for scenario, fault in job.runs:
        row, row_files = _run_row(job, plan, template, scenario, fault)
        rows.append(row)
        files |= row_files
    return JobResult(job.key, tuple(rows), files)
