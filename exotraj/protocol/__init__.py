"""exotraj.protocol: the therapists' exercise files -> a validated, frozen `Protocol`.

``load_protocol(path)`` reads one TOML exercise file (format: ``problems/README.md``), checks
all of it against the exoskeleton and reports every problem at once as a ProtocolError;
``list_exercises`` / ``find_exercise`` / ``load_exercise`` give the shipped catalogue.
"""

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
