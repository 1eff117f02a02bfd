"""A design folder as the run-time law: what ``--controller PATH`` of ``plan``, ``simulate`` and
``check`` runs.

- A sagittal design folder (``exotraj design``) runs as the designed controller, with its
  inhibited design beside it if the folder has one (``inhibited_pair.load_designed_pair``: both
  run in parallel and the inhibitor's level blends their outputs); a folder with
  ``schedule.json`` (``exotraj design --schedule-exercise``) runs as the posture-scheduled
  controller (``exotraj.control.sagittal.scheduled``). ``load_controller`` loads either.
- A folder of ``exotraj design --plane frontal`` runs the frontal exercises with that design in
  single stance and the passive stance ankle (``load_frontal_design``).
- A design of the other plane than the exercise's is invalid input (``SimulationInputError``),
  a bad file too (``ControllerFileError``). The design's compliance replaces the protocol's:
  ``compliance_note`` says so in words.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from exotraj.errors import SimulationInputError
from exotraj.protocol import Protocol

__all__ = [
    "SAGITTAL_SCHEDULING_NAMES",
    "LoadedController",
    "compliance_note",
    "describe_designed_controller",
    "load_controller",
    "load_frontal_design",
]

#: The sagittal model's joints (the scheduling joint is one of them).
SAGITTAL_SCHEDULING_NAMES = ("ankle_pitch", "knee_pitch", "hip_pitch")


@dataclass(frozen=True, slots=True)
class LoadedController:
    """A sagittal design folder loaded for a run: ``runner`` the controller the loop runs,
    ``design`` what was read (the design, or the ``ScheduledController`` itself), ``inhibited``
    the inhibited variant's runner or None."""

    runner: Any
    design: Any
    inhibited: Any = None


def load_controller(path: str | Path | None) -> LoadedController | None:
    """The sagittal controller of the design folder ``path`` (None: none): a posture schedule
    (``schedule.json`` in the folder) as a ``ScheduledController``, else the design with its
    inhibited design if the folder has one (``load_designed_pair``)."""
    if path is None:
        return None
    from exotraj.control.sagittal.inhibited_pair import load_designed_pair
    from exotraj.control.sagittal.scheduled import load_scheduled_controller
    from exotraj.design.folder import is_schedule_folder, read_design

    if is_schedule_folder(path):
        scheduled = load_scheduled_controller(path)
        return LoadedController(scheduled, scheduled, None)
    nominal, inhibited = load_designed_pair(path)
    return LoadedController(nominal, read_design(path), inhibited)


def _nominal_design(loaded: Any) -> Any:
    """The (first) design of what ``load_controller`` read: its compliance is the run's."""
    return loaded.designs[0] if hasattr(loaded, "designs") else loaded


def _inhibition_text(loaded: Any) -> str:
    if hasattr(loaded, "designs"):
        return (
            f"posture schedule of {len(loaded.designs)} designs from {loaded.source} "
            "(exotraj.control.sagittal.scheduled: run in parallel, outputs blended by the measured "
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
        f"{design.source} (exotraj.control.sagittal.designed: EMG + joint feedback, "
        f"theta_o = y_o / (k_o + beta_o s)) + inverse-dynamics feedforward; {inhibition}",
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


def compliance_note(loaded: Any, protocol: Protocol) -> str | None:
    """A note when the design's compliance replaces the protocol's, else None."""
    design = _nominal_design(loaded)
    if np.allclose(design.stiffness_nm_rad, protocol.stiffness_nm_rad) and np.allclose(
        design.viscosity_nms_rad, protocol.viscosity_nms_rad
    ):
        return None
    return (
        f"note: {protocol.name}: the designed controller's compliance (k_o "
        f"{design.stiffness_nm_rad.tolist()} N m/rad, beta_o "
        f"{design.viscosity_nms_rad.tolist()} N m s/rad) replaces the protocol's (k_o "
        f"{np.asarray(protocol.stiffness_nm_rad).tolist()}, beta_o "
        f"{np.asarray(protocol.viscosity_nms_rad).tolist()}); "
        "re-run `exotraj design` with --stiffness-nm-rad/--viscosity-nms-rad to match"
    )


def load_frontal_design(path: str | Path | None, frontal: Sequence[str],
                        sagittal: Sequence[str] = (), ankle: str | None = None) -> Any:
    """The frontal design of ``--controller`` (a ``FrontalDesign``), or None
    without it or for a sagittal design; invalid input: a sagittal design for the ``frontal``
    exercises, a frontal one for the ``sagittal`` exercises, or with ``--ankle actuated``."""
    if path is None:
        return None
    from exotraj.design.folder import design_plane, read_frontal_design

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
    if ankle == "actuated":
        raise SimulationInputError(
            f"--controller {path} --ankle actuated: the frontal design runs with the passive "
            "stance ankle (it has no ankle motor); drop --ankle or give --ankle passive"
        )
    return read_frontal_design(path)
