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
from exotraj.protocol.load import (
    check_protocol_file,
    load_protocol,
    parse_protocol,
    validate_protocol_file,
)
from exotraj.protocol.problem import Problem
from exotraj.protocol.protocol import Compliance, PatientOverrides, Phase, Protocol
from exotraj.protocol.rules import (
    DEFAULT_RATE_HZ,
    MAX_DURATION_S,
    PLANES,
    RATE_RANGE_HZ,
    STANCES,
    STIFFNESS_RANGE_NM_RAD,
    STRATEGIES,
    SUPPORTS,
    VISCOSITY_RANGE_NMS_RAD,
    plane_joint_names,
    support_region_m,
)
from exotraj.protocol.seat import SAGITTAL_SUPPORTS, SeatSpec, seated_phases

__all__ = [
    "DEFAULT_RATE_HZ",
    "MAX_DURATION_S",
    "PLANES",
    "RATE_RANGE_HZ",
    "SAGITTAL_SUPPORTS",
    "STANCES",
    "STIFFNESS_RANGE_NM_RAD",
    "STRATEGIES",
    "SUPPORTS",
    "VISCOSITY_RANGE_NMS_RAD",
    "Compliance",
    "PatientOverrides",
    "Phase",
    "Problem",
    "Protocol",
    "SeatSpec",
    "check_protocol_file",
    "find_exercise",
    "list_exercises",
    "load_exercise",
    "load_protocol",
    "parse_protocol",
    "plane_joint_names",
    "seated_phases",
    "shipped_problems_dir",
    "support_region_m",
    "validate_protocol_file",
]
