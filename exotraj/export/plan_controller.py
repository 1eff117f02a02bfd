"""A designed controller bundled with a plan (``exotraj plan --controller DIR``).

The folder ``exotraj design`` wrote (a sagittal design with its inhibited variant, a posture
schedule of ``--schedule-exercise``, or a frontal design of ``--plane frontal``) is read and
validated exactly as ``exotraj simulate --controller`` reads it, before anything is planned:
a bad file or a design of the other plane is invalid input (exit 2) and nothing is written.
The plan folder then holds a copy of the design's files (``design.folder.design_files``: the
design, its inhibited variant, a schedule's node designs; never the folder's other content) as
``controller/`` (written in the same atomic step as the plan's other files) and
``metadata.json`` records what it is and whether its compliance is the protocol's, so that
the plan and the controller it is meant to run with travel together:
``exotraj simulate --exercise NAME --controller out/NAME/controller``. An ``--out`` inside the
design's folder is refused before planning (``PlanController.refuse_out_inside``): the plan
would be written into the design it copies.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from exotraj.design.folder import design_files
from exotraj.errors import OutputFolderError
from exotraj.protocol import Protocol

__all__ = ["PLAN_CONTROLLER_FOLDER", "PlanController", "read_plan_controller"]

#: The copy's folder inside the plan folder.
PLAN_CONTROLLER_FOLDER = "controller"


@dataclass(frozen=True, slots=True)
class PlanController:
    """A validated design folder for a plan: ``folder`` the design's folder, ``metadata`` the
    plan's ``metadata.json`` ``controller`` entry, ``note`` the compliance note or None,
    ``files`` the design's files relative to ``folder`` (what is copied)."""

    folder: Path
    metadata: dict[str, Any]
    note: str | None = None
    files: tuple[str, ...] = ()

    def copy_into(self, plan_dir: Path) -> Path:
        """Copy the design's files into ``plan_dir`` as ``PLAN_CONTROLLER_FOLDER`` (its
        subfolders kept)."""
        target = plan_dir / PLAN_CONTROLLER_FOLDER
        for name in self.files:
            (target / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(self.folder / name, target / name)
        return target

    def refuse_out_inside(self, out: Path) -> None:
        """``OutputFolderError`` (exit 2, nothing computed) if the plan folder ``out`` is the
        design's folder or lies inside it."""
        design, plan = self.folder.resolve(), Path(out).resolve()
        if plan == design or design in plan.parents:
            raise OutputFolderError(
                str(out),
                f"inside the design folder {self.folder} given with --controller (the plan "
                "would be written into the design it copies)",
                "choose an --out outside the design folder",
            )


def read_plan_controller(path: Path, protocol: Protocol) -> PlanController:
    """Read and validate the design in ``path`` for ``protocol`` (the checks of ``exotraj
    simulate --controller``: ``ControllerFileError`` for a bad file, ``SimulationInputError``
    for a design of the other plane); ``PlanController.note`` says when its compliance
    replaces the protocol's."""
    from exotraj.control.load import (
        compliance_note,
        describe_designed_controller,
        load_controller,
        load_frontal_design,
    )

    name = [protocol.name]
    frontal = protocol.plane == "frontal"
    design = load_frontal_design(path, name if frontal else [], [] if frontal else name)
    note = None
    folder, files = design_files(path)
    if design is not None:
        metadata: dict[str, Any] = {
            "plane": "frontal",
            "primary": "the frontal H-infinity design in single stance with the passive stance "
            "ankle (exotraj.control.frontal.designed)",
            "source": str(folder),
        }
    else:
        loaded = load_controller(path)
        assert loaded is not None  # path is set
        note = compliance_note(loaded.design, protocol)
        metadata = {"plane": "sagittal", "source": str(folder)} | describe_designed_controller(
            loaded.design, protocol, inhibited=loaded.inhibited is not None
        )
    metadata["folder"] = PLAN_CONTROLLER_FOLDER
    metadata["files"] = list(files)
    metadata["simulate"] = (
        f"exotraj simulate --exercise {protocol.name} --controller <plan folder>/"
        f"{PLAN_CONTROLLER_FOLDER}"
    )
    return PlanController(folder, metadata, note, files)
