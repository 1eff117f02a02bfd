"""``--controller PATH`` and ``--ankle`` of ``exotraj plan``, ``simulate`` and ``check``.

``--controller``: the folder of ``exotraj design`` that runs as the primary law
(``exotraj.control.load`` reads it; here it is taken from argv, refused if it was designed for
another device than ``--device``, and its notes printed).
``--ankle actuated|passive``: the stance ankle of the frontal exercises in single stance
(``resolve_ankle``; default ``simulation.frontal.scenarios.DEFAULT_ANKLE``); invalid input for
the sagittal exercises (``reject_ankle``) and, as ``actuated``, with a frontal design.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from exotraj.errors import SimulationInputError

if TYPE_CHECKING:
    from exotraj.control.load import LoadedController
    from exotraj.protocol import Protocol

__all__ = [
    "load_controller",
    "load_frontal_design",
    "note_compliance",
    "reject_ankle",
    "resolve_ankle",
]


def load_controller(args: argparse.Namespace) -> LoadedController | None:
    """The sagittal design of ``--controller`` (``control.load.load_controller``)."""
    from exotraj.cli.device_option import check_controller_device
    from exotraj.control.load import load_controller as load

    check_controller_device(args)
    return load(getattr(args, "controller", None))


def load_frontal_design(args: argparse.Namespace, frontal: Sequence[str],
                        sagittal: Sequence[str] = ()) -> Any:
    """The frontal design of ``--controller`` wrapped for a run (``DesignedFrontal``), or None
    without it or for a sagittal design (``control.load.load_frontal_design``)."""
    from exotraj.cli.device_option import check_controller_device
    from exotraj.control.load import load_frontal_design as load
    from exotraj.simulation.frontal.designed import DesignedFrontal

    check_controller_device(args)
    design = load(getattr(args, "controller", None), frontal, sagittal,
                  getattr(args, "ankle", None))
    return None if design is None else DesignedFrontal(design)


def note_compliance(loaded: Any, protocol: Protocol) -> None:
    """Print on stderr when the design's compliance replaces the protocol's."""
    from exotraj.control.load import compliance_note

    note = compliance_note(loaded, protocol)
    if note is not None:
        print(note, file=sys.stderr)


def resolve_ankle(args: argparse.Namespace) -> str:
    """The frontal stance ankle of ``--ankle`` (``frontal_scenarios.DEFAULT_ANKLE`` when not
    given)."""
    from exotraj.simulation.names import DEFAULT_ANKLE

    return getattr(args, "ankle", None) or DEFAULT_ANKLE


def reject_ankle(args: argparse.Namespace, sagittal: Sequence[str]) -> None:
    """``--ankle`` names the frontal single stance's ankle: an error for sagittal exercises."""
    if getattr(args, "ankle", None) is not None and sagittal:
        raise SimulationInputError(
            f"--ankle {args.ankle}: the stance ankle option is for the frontal exercises "
            f"(weight_shift, step_machine), not the sagittal {', '.join(sagittal)}"
        )
