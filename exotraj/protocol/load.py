"""Protocol files -> `Protocol`: read the TOML, check all of it against a device, build it.

A file is validated whole: every problem is reported at once, one line each, naming the file,
the key path, the value and what is allowed, e.g.

    problems/limits_of_equilibrium.toml: phases[2].zmp_target_m = 0.31 is outside the support
    region -0.05..0.25 m (the footplate along x, ankle at 0)

(one line in the message). Checks that need the device (joint ranges, support region, motor
speeds) use the `Exoskeleton` given. Phases are numbered from 0 in key paths, as in the TOML
array ``phases``. Angles are degrees in the file and radians in the `Protocol`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from exotraj.errors import ProtocolError
from exotraj.model.exoskeleton import Exoskeleton
from exotraj.protocol.problem import Problem
from exotraj.protocol.protocol import Compliance, PatientOverrides, Phase, Protocol
from exotraj.protocol.rules import DEFAULT_RATE_HZ
from exotraj.protocol.seat import SeatSpec
from exotraj.protocol.toml_file import read_toml
from exotraj.protocol.validate import CheckedFile, check_mapping

__all__ = ["check_protocol_file", "load_protocol", "parse_protocol", "validate_protocol_file"]

#: The device a protocol is checked against when the caller names none (frozen, so shared).
_DEFAULT_EXOSKELETON = Exoskeleton()


def load_protocol(path: str | os.PathLike[str],
                  exoskeleton: Exoskeleton = _DEFAULT_EXOSKELETON) -> Protocol:
    """Read, validate and build the protocol in the TOML file ``path``.

    Raises ProtocolError listing every problem, each line starting with ``path`` as given (its
    ``details``: the same as `Problem`s). The ``name`` must be the file's stem.
    """
    return parse_protocol(read_toml(path), os.fspath(path), exoskeleton, stem=Path(path).stem)


def check_protocol_file(path: str | os.PathLike[str],
                        exoskeleton: Exoskeleton = _DEFAULT_EXOSKELETON
                        ) -> tuple[Protocol | None, tuple[Problem, ...]]:
    """The protocol of the file ``path`` and its problems: (protocol, ()) if it is valid, else
    (None, every problem as a `Problem`)."""
    try:
        return load_protocol(path, exoskeleton), ()
    except ProtocolError as err:
        details = tuple(d for d in err.details if isinstance(d, Problem))
        if len(details) != len(err.problems):  # a raiser without details: the lines alone
            details = tuple(Problem(os.fspath(path), "", None, "", line) for line in err.problems)
        return None, details


def validate_protocol_file(path: str | os.PathLike[str],
                           exoskeleton: Exoskeleton = _DEFAULT_EXOSKELETON) -> list[str]:
    """Every problem of the protocol file ``path``, one line each; empty if it is valid."""
    return [problem.message for problem in check_protocol_file(path, exoskeleton)[1]]


def parse_protocol(mapping: Mapping[str, Any], source: str,
                   exoskeleton: Exoskeleton = _DEFAULT_EXOSKELETON, *,
                   stem: str | None = None) -> Protocol:
    """Validate the parsed TOML ``mapping`` of one exercise and build its `Protocol`.

    ``source`` names it in messages (a file path, or e.g. "<test>"); ``stem``, for a mapping
    read from a file, is the file's stem, which the ``name`` must equal (None: no file, no
    stem to match). Raises ProtocolError listing every problem.
    """
    checked, problems = check_mapping(mapping, source, exoskeleton, stem)
    if problems or checked is None:
        raise ProtocolError([problem.message for problem in problems], problems)
    try:
        return _build(checked, source)
    except ProtocolError as err:  # the mapping passed every check: a gap between the two
        gaps = [Problem(source, "", None, "", line) for line in err.problems]
        raise ProtocolError([gap.message for gap in gaps], gaps) from err


def _radians(posture_deg: Mapping[str, float]) -> tuple[tuple[str, float], ...]:
    return tuple((joint, math.radians(angle)) for joint, angle in posture_deg.items())


def _build(checked: CheckedFile, source: str) -> Protocol:
    """The `Protocol` of a file that passed `check_mapping` (degrees -> radians)."""
    phases = tuple(
        Phase(
            duration_s=raw["duration_s"],
            label=raw.get("label", ""),
            posture_rad=_radians(raw.get("posture_deg", {})),
            zmp_target_m=raw.get("zmp_target_m"),
            zmp_target_y_m=raw.get("zmp_target_y_m"),
            support=raw.get("support"),
            foot_lift_m=raw.get("foot_lift_m"),
            stop=raw.get("stop", False),
            start_posture_rad=_radians(raw.get("start_posture_deg", {})),
            start_zmp_target_m=raw.get("start_zmp_target_m"),
            start_zmp_target_y_m=raw.get("start_zmp_target_y_m"),
        )
        for raw in checked.phases
    )
    compliance = tuple(Compliance(joint, entry["stiffness_nm_rad"], entry["viscosity_nms_rad"])
                       for joint, entry in checked.compliance.items())
    top = checked.top
    return Protocol(
        name=top["name"],
        description=top["description"],
        plane=top["plane"],
        strategy=top["strategy"],
        phases=phases,
        compliance=compliance,
        stance=top.get("stance"),
        rate_hz=top.get("rate_hz", DEFAULT_RATE_HZ),
        patient=PatientOverrides(**checked.patient),
        source=source,
        seat=SeatSpec(**top["seat"]) if "seat" in top else None,
    )
