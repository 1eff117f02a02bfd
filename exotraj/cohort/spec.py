"""What a cohort runs: its patients x exercises x scenarios, as ``Job``s.

``read_protocols`` takes shipped exercise names and the author's own files (each validated
before anything runs: an invalid one is a ``CohortInputError`` naming the file and every
problem); ``build_jobs`` crosses them with the patients, one job per patient x exercise
holding every scenario that exists in the exercise's plane and applies to it (the sagittal
``chair_posture`` needs a seated keyframe), as ``exotraj check`` chooses them; a scenario that
applies to none of the exercises is an input error. Faults (``--fault NAME[:SIZE]``) run on
the nominal scenario unless scenarios are named too, then on each of them (their cross
product); a frontal exercise runs the faults its loop models
(``exotraj.simulation.frontal.faults.FRONTAL_FAULTS``), and no job if none is.
"""

from __future__ import annotations

import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from exotraj.cohort.jobs import Job, library_versions
from exotraj.cohort.patients import CohortInputError, CohortPatient
from exotraj.errors import ExotrajError
from exotraj.model import Exoskeleton
from exotraj.protocol import Protocol, find_exercise, list_exercises, parse_protocol
from exotraj.simulation.names import FRONTAL_SCENARIOS, SAGITTAL_SCENARIOS

__all__ = ["CohortProtocol", "build_jobs", "read_protocols"]


@dataclass(frozen=True, slots=True)
class CohortProtocol:
    """An exercise of the cohort: its ``protocol``, the file's ``text`` and ``source``."""

    protocol: Protocol
    text: str
    source: str


def _read(path: Path, source: str, exoskeleton: Exoskeleton) -> CohortProtocol:
    try:
        text = path.read_text(encoding="utf-8")
        protocol = parse_protocol(tomllib.loads(text), source, exoskeleton, stem=path.stem)
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise CohortInputError([f"{source}: cannot be read as a TOML protocol ({err})"]) from err
    except ExotrajError as err:
        raise CohortInputError([f"{source}: {line}" if not line.startswith(source) else line
                                for line in str(err).splitlines()]) from err
    return CohortProtocol(protocol, text, source)


def read_protocols(exercises: Sequence[str] = (), files: Sequence[str] = (),
                   exoskeleton: Exoskeleton | None = None) -> tuple[CohortProtocol, ...]:
    """The named shipped exercises then the files (default: every shipped exercise), each
    checked against the device ``exoskeleton`` (default: the default device)."""
    exo = exoskeleton or Exoskeleton()
    names = list(exercises)
    if not names and not files:
        names = [name for name, _ in list_exercises()]
    read, problems = [], []
    for name in names:
        try:
            read.append(_read(find_exercise(name), str(find_exercise(name)), exo))
        except ExotrajError as err:
            problems.extend(str(err).splitlines())
    for file in files:
        try:
            read.append(_read(Path(file), str(file), exo))
        except CohortInputError as err:
            problems.extend(err.problems)
    if problems:
        raise CohortInputError(problems)
    return tuple(read)


def _applies(scenario: str, protocol: Protocol) -> bool:
    if protocol.plane == "frontal":
        return scenario in FRONTAL_SCENARIOS
    from exotraj.simulation.sagittal.scenarios import scenario_applies

    return scenario in SAGITTAL_SCENARIOS and scenario_applies(scenario, protocol)


def _faults_of(labels: Sequence[str], protocol: Protocol) -> tuple[str, ...]:
    """The fault labels that the loop of ``protocol``'s plane models."""
    if protocol.plane != "frontal":
        return tuple(labels)
    from exotraj.simulation.frontal.faults import FRONTAL_FAULTS

    return tuple(f for f in labels if f.split(":")[0] in FRONTAL_FAULTS)


def build_jobs(patients: Sequence[CohortPatient], protocols: Sequence[CohortProtocol],
               scenarios: Sequence[str] = ("nominal",), seed: int = 0,
               keep_files: bool = False, faults: Sequence[str] = (),
               supervisor: bool = True, device_text: str = "") -> tuple[Job, ...]:
    """One job per patient x exercise (module docstring), patients outermost; ``faults``
    as ``NAME[:SIZE]``; ``device_text``: the device file every job runs on ("": the default
    device; ``Job.device_text``)."""
    from exotraj.simulation.faults import parse_fault

    labels = []
    for text in faults:
        try:
            labels.append(parse_fault(text).label)
        except ExotrajError as err:
            raise CohortInputError([f"--fault {text}: {err}"]) from err
    known = set(SAGITTAL_SCENARIOS) | set(FRONTAL_SCENARIOS)
    problems = [f"--scenario {s}: expected one of {', '.join(sorted(known))}"
                for s in scenarios if s not in known]
    problems += [f"--scenario {s}: applies to none of the exercises "
                 f"({', '.join(p.protocol.name for p in protocols)})"
                 for s in scenarios if s in known
                 and not any(_applies(s, p.protocol) for p in protocols)]
    if problems:
        raise CohortInputError(problems)
    versions = library_versions()
    jobs = []
    for patient in patients:
        for entry in protocols:
            own = tuple(s for s in scenarios if _applies(s, entry.protocol))
            own_faults = _faults_of(labels, entry.protocol)
            if own and not (labels and not own_faults):
                jobs.append(Job(patient, entry.protocol.name, entry.text, own, seed,
                                versions, entry.source, keep_files, own_faults, supervisor,
                                device_text))
    return tuple(jobs)
