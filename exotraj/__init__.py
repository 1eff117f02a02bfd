"""exotraj: control software toolkit for a lower-limb rehabilitation exoskeleton.

Data flow: model -> protocol -> reference -> design -> control -> simulation -> checks. The
face, one call shape for both planes::

    protocol = exotraj.load_exercise("quiet_standing")      # or load_protocol("my.toml")
    plan = exotraj.plan_protocol(protocol, exotraj.Patient(1.75, 75.0))
    design = exotraj.design_controller(plan, with_nlp=False)  # the plan's plane
    simulation = exotraj.simulate(plan, controller=design, scenario="nominal", seed=0)
    report = exotraj.check(simulation)                      # report.passed, report.margin_m

``controller=`` also takes any ``exotraj.Controller`` (``reset()``, ``step(Measurement,
Reference) -> motor torques``), in either plane. The names are imported on first use (PEP
562), so that ``import exotraj`` (and the command line's ``--help``) stays cheap.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

from exotraj._version import __version__

if TYPE_CHECKING:
    from exotraj.checks.run import CheckReport, check
    from exotraj.control.design_law import design_controller
    from exotraj.control.interface import Controller, Measurement, Reference
    from exotraj.control.sagittal.primary_design import PrimaryDesign
    from exotraj.design.folder import FrontalDesign
    from exotraj.model import Exoskeleton, Patient
    from exotraj.protocol import Protocol, load_exercise, load_protocol
    from exotraj.protocol import validate_protocol_file as validate_protocol
    from exotraj.reference.plan import Plan, plan_protocol
    from exotraj.simulation.run import Simulation, simulate

__all__ = [
    "CheckReport",
    "Controller",
    "Exoskeleton",
    "FrontalDesign",
    "Measurement",
    "Patient",
    "Plan",
    "PrimaryDesign",
    "Protocol",
    "Reference",
    "Simulation",
    "__version__",
    "check",
    "design_controller",
    "load_exercise",
    "load_protocol",
    "plan_protocol",
    "simulate",
    "validate_protocol",
]

#: Where each name of the face lives: (module, name there).
_LAZY = {
    "CheckReport": ("exotraj.checks.run", "CheckReport"),
    "Controller": ("exotraj.control.interface", "Controller"),
    "Exoskeleton": ("exotraj.model", "Exoskeleton"),
    "FrontalDesign": ("exotraj.design.folder", "FrontalDesign"),
    "Measurement": ("exotraj.control.interface", "Measurement"),
    "Patient": ("exotraj.model", "Patient"),
    "Plan": ("exotraj.reference.plan", "Plan"),
    "PrimaryDesign": ("exotraj.control.sagittal.primary_design", "PrimaryDesign"),
    "Protocol": ("exotraj.protocol", "Protocol"),
    "Reference": ("exotraj.control.interface", "Reference"),
    "Simulation": ("exotraj.simulation.run", "Simulation"),
    "check": ("exotraj.checks.run", "check"),
    "design_controller": ("exotraj.control.design_law", "design_controller"),
    "load_exercise": ("exotraj.protocol", "load_exercise"),
    "load_protocol": ("exotraj.protocol", "load_protocol"),
    "plan_protocol": ("exotraj.reference.plan", "plan_protocol"),
    "simulate": ("exotraj.simulation.run", "simulate"),
    "validate_protocol": ("exotraj.protocol", "validate_protocol_file"),
}


def __getattr__(name: str) -> Any:
    """The face's names, imported on first use (module docstring)."""
    try:
        module, attribute = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'exotraj' has no attribute {name!r}") from None
    value = getattr(import_module(module), attribute)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
