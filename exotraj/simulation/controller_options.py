"""Resolving ``--controller DIR`` and ``--ankle`` of ``exotraj simulate`` and ``exotraj check``.

- ``--controller DIR``: the sagittal runs use the controller ``exotraj design`` wrote in DIR
  (``exotraj.control.inhibited_pair.load_designed_pair``: with the inhibited design beside it,
  both run in parallel and the inhibitor's level blends their outputs) instead of the default
  law, with the design's compliance (``note_compliance`` says when it replaces the protocol's);
  a folder with ``schedule.json`` (``exotraj design --schedule-exercise``) runs as the
  posture-scheduled controller (``exotraj.control.scheduled``); ``load_controller`` loads
  either. A folder of ``exotraj design --plane frontal`` runs the frontal exercises with that
  design in single stance and the passive stance ankle (``exotraj.control.frontal_designed``,
  ``load_frontal_design``); a design of the other plane than the exercise's is invalid input.
  A bad file is invalid input (exit 2).
- ``--ankle actuated|passive``: the stance ankle of the frontal exercises in single stance
  (``resolve_ankle``; default ``frontal_scenarios.DEFAULT_ANKLE``); invalid input for the
  sagittal exercises (``reject_ankle``) and, as ``actuated``, with a frontal design.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from exotraj.protocol import Protocol
from exotraj.simulation.command_arguments import SimulationInputError

__all__ = [
    "SAGITTAL_SCHEDULING_NAMES",
    "describe_designed_controller",
    "load_controller",
    "load_frontal_design",
    "note_compliance",
    "reject_ankle",
    "resolve_ankle",
]

#: The sagittal model's joints (the scheduling joint is one of them).
SAGITTAL_SCHEDULING_NAMES = ("ankle_pitch", "knee_pitch", "hip_pitch")


def load_controller(args: argparse.Namespace) -> tuple[Any, Any, Any] | None:
    """(the controller, what was read, the inhibited variant or None) of ``--controller``, or
    None without it: a posture schedule (``schedule.json`` in the folder) as a
    ``ScheduledController`` (what was read: itself), else the design with its inhibited
    design if the folder has one (``load_designed_pair``)."""
    path = getattr(args, "controller", None)
    if path is None:
        return None
    from exotraj.control.designed import read_design
    from exotraj.control.inhibited_pair import load_designed_pair
    from exotraj.control.scheduled import is_schedule_folder, load_scheduled_controller

    if is_schedule_folder(path):
        scheduled = load_scheduled_controller(path)
        return scheduled, scheduled, None
    nominal, inhibited = load_designed_pair(path)
    return nominal, read_design(path), inhibited


def _nominal_design(loaded: Any) -> Any:
    """The (first) design of what ``load_controller`` read: its compliance is the run's."""
    return loaded.designs[0] if hasattr(loaded, "designs") else loaded


def _inhibition_text(loaded: Any) -> str:
    if hasattr(loaded, "designs"):
        return (
            f"posture schedule of {len(loaded.designs)} designs from {loaded.source} "
            "(exotraj.control.scheduled: run in parallel, outputs blended by the measured "
            f"{SAGITTAL_SCHEDULING_NAMES[loaded.joint_index]} angle); the inhibitor "
            + ("blends each with its inhibited design" if loaded.inhibited
               else "ramps the EMG input (no inhibited designs)")
        )
    return ""


def describe_designed_controller(loaded: Any, protocol: Protocol, inhibited: bool = False
                                 ) -> dict[str, object]:
    """The metadata.json ``controller`` entries of what ``load_controller`` read (``loaded``,
    the second item): the primary law, the design, and the schedule or inhibited design."""
    design = _nominal_design(loaded)
    same = bool(
        np.allclose(design.stiffness_nm_rad, protocol.stiffness_nm_rad)
        and np.allclose(design.viscosity_nms_rad, protocol.viscosity_nms_rad)
    )
    inhibition = (
        "the inhibitor blends it with the inhibited design beside it (controller_inhibited, "
        "run in parallel)" if inhibited else "the inhibitor ramps its EMG input (no stiff variant)"
    )
    return {
        "primary": _inhibition_text(loaded) or f"designed H-infinity controller from "
        f"{design.source} (exotraj.control.designed: EMG + joint feedback, theta_o = y_o / "
        f"(k_o + beta_o s)) + inverse-dynamics feedforward; {inhibition}",
        "design": {
            "form": design.form,
            "hinf_norm": design.hinf_norm,
            "states": design.n_states,
            "stiffness_nm_rad": design.stiffness_nm_rad.tolist(),
            "viscosity_nms_rad": design.viscosity_nms_rad.tolist(),
            "dc_admittance_rad_per_nm": design.dc_admittance_rad_per_nm.tolist(),
            "protocol_compliance_replaced": not same,
        }
        | (
            {
                "schedule": {
                    "scheduling_joint": SAGITTAL_SCHEDULING_NAMES[loaded.joint_index],
                    "node_angles_rad": loaded.node_rad.tolist(),
                    "postures_rad": [d.posture_rad.tolist() for d in loaded.designs],
                    "inhibited_designs": bool(loaded.inhibited),
                }
            }
            if hasattr(loaded, "designs")
            else {"inhibited_design": inhibited}
        ),
    }


def note_compliance(loaded: Any, protocol: Protocol) -> None:
    """Print a note on stderr when the design's compliance replaces the protocol's."""
    design = _nominal_design(loaded)
    if not (
        np.allclose(design.stiffness_nm_rad, protocol.stiffness_nm_rad)
        and np.allclose(design.viscosity_nms_rad, protocol.viscosity_nms_rad)
    ):
        print(
            f"note: {protocol.name}: the designed controller's compliance (k_o "
            f"{design.stiffness_nm_rad.tolist()} N m/rad, beta_o "
            f"{design.viscosity_nms_rad.tolist()} N m s/rad) replaces the protocol's (k_o "
            f"{np.asarray(protocol.stiffness_nm_rad).tolist()}, beta_o "
            f"{np.asarray(protocol.viscosity_nms_rad).tolist()}); "
            "re-run `exotraj design` with --stiffness-nm-rad/--viscosity-nms-rad to match",
            file=sys.stderr,
        )


def load_frontal_design(args: argparse.Namespace, frontal: Sequence[str],
                        sagittal: Sequence[str] = ()) -> Any:
    """The frontal design of ``--controller`` (``frontal_designed.DesignedFrontal``), or None
    without it or for a sagittal design; invalid input: a sagittal design for the ``frontal``
    exercises, a frontal one for the ``sagittal`` exercises, or with ``--ankle actuated``."""
    path = getattr(args, "controller", None)
    if path is None:
        return None
    from exotraj.control.frontal_designed import (
        DesignedFrontal,
        design_plane,
        read_frontal_design,
    )

    plane = design_plane(path)
    if plane != "frontal":
        if frontal:
            raise SimulationInputError(
                f"--controller {path}: a designed {plane} controller cannot run the frontal "
                f"exercise(s) {', '.join(frontal)}: give the --out folder of `exotraj design "
                "--plane frontal`"
            )
        return None
    if sagittal:
        raise SimulationInputError(
            f"--controller {path}: a designed frontal controller (`exotraj design --plane "
            f"frontal`) cannot run the sagittal exercise(s) {', '.join(sagittal)}"
        )
    if getattr(args, "ankle", None) == "actuated":
        raise SimulationInputError(
            f"--controller {path} --ankle actuated: the frontal design runs with the passive "
            "stance ankle (it has no ankle motor); drop --ankle or give --ankle passive"
        )
    return DesignedFrontal(read_frontal_design(path))


def resolve_ankle(args: argparse.Namespace) -> str:
    """The frontal stance ankle of ``--ankle`` (``frontal_scenarios.DEFAULT_ANKLE`` when not
    given)."""
    from exotraj.simulation.frontal_scenarios import DEFAULT_ANKLE

    return getattr(args, "ankle", None) or DEFAULT_ANKLE


def reject_ankle(args: argparse.Namespace, sagittal: Sequence[str]) -> None:
    """``--ankle`` names the frontal single stance's ankle: an error for sagittal exercises."""
    if getattr(args, "ankle", None) is not None and sagittal:
        raise SimulationInputError(
            f"--ankle {args.ankle}: the stance ankle option is for the frontal exercises "
            f"(weight_shift, step_machine), not the sagittal {', '.join(sagittal)}"
        )
