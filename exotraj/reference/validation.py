"""One verdict on a protocol file: its rules, then the plan's static pre-checks for a patient.

``exotraj validate FILE`` runs `validate_protocol`: the protocol's own checks
(`exotraj.protocol.check_protocol_file`, the rules `load_protocol` applies for every command),
then, if those pass, the plan's pre-checks (`exotraj.reference.plan.precheck_plan`) on the
model of the patient `plan` would use. A file it finds valid passes every input check of
``plan`` / ``simulate`` / ``check`` / ``design`` up to the solvers; a file it rejects is
rejected by them with the same messages. `validation_data` gives the results as data.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from exotraj.errors import InfeasiblePlan
from exotraj.model import Exoskeleton, Patient
from exotraj.protocol import Protocol
from exotraj.protocol.load import check_protocol_file
from exotraj.protocol.problem import Problem
from exotraj.reference.layout import build_plan_robot
from exotraj.reference.plan import PlanSettings, patient_for, precheck_plan
from exotraj.reference.precheck import PrecheckProblem, seat_fit_problem

__all__ = ["ValidationReport", "validate_protocol", "validation_data"]


@dataclass(frozen=True, slots=True)
class ValidationReport:
    """The verdict on one protocol file.

    file: the path as given; protocol: the validated protocol, None if its rules fail;
    patient: the patient pre-checked for, None if not pre-checked; problems: the protocol's
    problems, else the pre-check's (each with a ``message`` and ``as_dict``).
    """

    file: str
    protocol: Protocol | None
    patient: Patient | None
    problems: tuple[Problem | PrecheckProblem, ...]

    @property
    def valid(self) -> bool:
        """True if there is no problem."""
        return not self.problems

    @property
    def messages(self) -> list[str]:
        """The problems, one line each."""
        return [problem.message for problem in self.problems]

    def as_dict(self) -> dict[str, Any]:
        """``{"file", "valid", "problems": [{"key", "value", "allowed", "message"}, ...]}``
        (JSON-serialisable; pre-check problems carry their phase, time and bound too)."""
        return {"file": self.file, "valid": self.valid,
                "problems": [problem.as_dict() for problem in self.problems]}


def validate_protocol(path: str | os.PathLike[str], patient: Patient | None = None, *,
                      height_m: float | None = None, mass_kg: float | None = None,
                      precheck: bool = True, exoskeleton: Exoskeleton | None = None,
                      settings: PlanSettings | None = None) -> ValidationReport:
    """Validate the protocol file ``path`` and, unless ``precheck`` is False, pre-check its plan.

    patient: the patient to pre-check for; None: the one ``exotraj plan`` would use,
    `patient_for(protocol, height_m, mass_kg)` (the protocol's [patient], else 1.75 m,
    75 kg). Raises PatientError for an invalid patient; every problem of the file is reported.
    """
    exo = exoskeleton or Exoskeleton()
    protocol, problems = check_protocol_file(path, exo)
    if protocol is None or not precheck:
        return ValidationReport(os.fspath(path), protocol, None, problems)
    who = patient or patient_for(protocol, height_m, mass_kg)
    try:
        layout, _, robot = build_plan_robot(protocol, who, exo)
    except InfeasiblePlan as err:  # a seated posture that cannot reach the seat's height
        return ValidationReport(os.fspath(path), protocol, who, (seat_fit_problem(protocol, err),))
    return ValidationReport(os.fspath(path), protocol, who,
                            precheck_plan(protocol, robot, layout, settings, who))


def validation_data(paths: Iterable[str | os.PathLike[str]], patient: Patient | None = None, *,
                    height_m: float | None = None, mass_kg: float | None = None,
                    precheck: bool = True, exoskeleton: Exoskeleton | None = None,
                    settings: PlanSettings | None = None) -> list[dict[str, Any]]:
    """`ValidationReport.as_dict` of each file of ``paths`` (the arguments: those of
    `validate_protocol`), for ``exotraj validate --json``."""
    return [validate_protocol(path, patient, height_m=height_m, mass_kg=mass_kg,
                              precheck=precheck, exoskeleton=exoskeleton,
                              settings=settings).as_dict() for path in paths]
