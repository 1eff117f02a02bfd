"""exotraj.protocol: the therapists' exercise files -> a validated, frozen `Protocol`.

``load_protocol(path)`` reads one TOML exercise file (format: ``problems/README.md``), checks
all of it against the exoskeleton and reports every problem at once as a ProtocolError;
``list_exercises`` / ``find_exercise`` / ``load_exercise`` give the shipped catalogue.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from exotraj._lazy import lazy_exports

if TYPE_CHECKING:
    from exotraj.protocol.catalogue import (
        find_exercise,
        list_exercises,
        load_exercise,
        shipped_problems_dir,
    )
    from exotraj.protocol.load import load_protocol, parse_protocol, validate_protocol_file
    from exotraj.protocol.protocol import Compliance, PatientOverrides, Phase, Protocol
    from exotraj.protocol.rules import (
        DEFAULT_RATE_HZ,
        PLANES,
        RATE_RANGE_HZ,
        STANCES,
        STRATEGIES,
        SUPPORTS,
        plane_joint_names,
        support_region_m,
    )

#: Each public name -> the module that defines it, imported on first use (PEP 562), so
#: that importing one light submodule does not import the whole stage.
_HOMES = {
    "find_exercise": "exotraj.protocol.catalogue",
    "list_exercises": "exotraj.protocol.catalogue",
    "load_exercise": "exotraj.protocol.catalogue",
    "shipped_problems_dir": "exotraj.protocol.catalogue",
    "load_protocol": "exotraj.protocol.load",
    "parse_protocol": "exotraj.protocol.load",
    "validate_protocol_file": "exotraj.protocol.load",
    "Compliance": "exotraj.protocol.protocol",
    "PatientOverrides": "exotraj.protocol.protocol",
    "Phase": "exotraj.protocol.protocol",
    "Protocol": "exotraj.protocol.protocol",
    "DEFAULT_RATE_HZ": "exotraj.protocol.rules",
    "PLANES": "exotraj.protocol.rules",
    "RATE_RANGE_HZ": "exotraj.protocol.rules",
    "STANCES": "exotraj.protocol.rules",
    "STRATEGIES": "exotraj.protocol.rules",
    "SUPPORTS": "exotraj.protocol.rules",
    "plane_joint_names": "exotraj.protocol.rules",
    "support_region_m": "exotraj.protocol.rules",
}

__getattr__, __dir__ = lazy_exports(__name__, _HOMES)

__all__ = [
    "DEFAULT_RATE_HZ",
    "PLANES",
    "RATE_RANGE_HZ",
    "STANCES",
    "STRATEGIES",
    "SUPPORTS",
    "Compliance",
    "PatientOverrides",
    "Phase",
    "Protocol",
    "find_exercise",
    "list_exercises",
    "load_exercise",
    "load_protocol",
    "parse_protocol",
    "plane_joint_names",
    "shipped_problems_dir",
    "support_region_m",
    "validate_protocol_file",
]
