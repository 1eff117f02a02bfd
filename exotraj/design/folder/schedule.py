"""The posture schedule of ``exotraj design --schedule-exercise NAME`` (sagittal) as read back.

The folder holds ``schedule.json`` (the scheduling joint, one node per design posture) and
one design folder per node (``posture_<i>/controller.*``, with ``controller_inhibited.*``
beside each or none). ``read_schedule`` reads it as a ``PostureSchedule``: the designs in the
order of their scheduling angle, strictly increasing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from exotraj.arrays import read_only
from exotraj.design.folder.files import (
    SAMPLE_TIME_S,
    SCHEDULE_FILE,
    ControllerFileError,
    design_folder,
    read_json,
)
from exotraj.design.folder.sagittal import (
    SAGITTAL_JOINT_NAMES,
    DesignedController,
    has_inhibited_design,
    read_design,
    read_inhibited_design,
)

__all__ = ["PostureSchedule", "is_schedule_folder", "node_folders", "read_schedule"]


@dataclass(frozen=True, slots=True)
class PostureSchedule:
    """A validated posture schedule: ``designs`` (one per node), ``inhibited`` their stiff
    variants in the same order or (), ``node_rad`` the designs' angles of the scheduling joint
    ``joint_name`` (index ``joint_index`` in the model) [rad], ``folders`` the node folders'
    names, ``source`` the schedule's folder."""

    designs: tuple[DesignedController, ...]
    inhibited: tuple[DesignedController, ...]
    node_rad: np.ndarray
    joint_name: str
    joint_index: int
    folders: tuple[str, ...]
    source: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "node_rad", read_only(self.node_rad))


def is_schedule_folder(path: Path | str) -> bool:
    """Whether ``path`` is a folder ``exotraj design --schedule-exercise`` wrote (or its
    ``schedule.json``)."""
    path = Path(path)
    return (path / SCHEDULE_FILE).is_file() or (path.name == SCHEDULE_FILE and path.is_file())


def node_folders(doc: dict, doc_path: Path) -> list[str]:
    """The node folders' names in the schedule file ``doc`` (read from ``doc_path``): two or
    more, each a plain name beside the schedule file."""
    nodes = doc.get("nodes")
    if not isinstance(nodes, list) or len(nodes) < 2:
        shown = f"{len(nodes)} node(s)" if isinstance(nodes, list) else nodes
        raise ControllerFileError(doc_path, "nodes", shown, "a list of 2 or more design nodes")
    folders = []
    for i, node in enumerate(nodes):
        sub = node.get("folder") if isinstance(node, dict) else None
        if not isinstance(sub, str) or Path(sub).name != sub or sub in ("", ".", ".."):
            raise ControllerFileError(
                doc_path,
                f"nodes[{i}].folder",
                sub,
                "the name of a design folder beside schedule.json",
            )
        folders.append(sub)
    return folders


def read_schedule(
    path: Path | str,
    joint_names: tuple[str, ...] = SAGITTAL_JOINT_NAMES,
    sample_time_s: float = SAMPLE_TIME_S,
) -> PostureSchedule:
    """The posture schedule in the folder ``path`` (``SCHEDULE_FILE`` and one design folder
    per node), validated for a model with ``joint_names`` at ``sample_time_s`` [s]."""
    folder = design_folder(path)
    doc_path = folder / SCHEDULE_FILE
    doc = read_json(doc_path)
    folders = node_folders(doc, doc_path)
    joint = doc.get("scheduling_joint")
    if joint not in joint_names:
        raise ControllerFileError(
            doc_path, "scheduling_joint", joint, f"one of the model's joints {list(joint_names)}"
        )
    j = joint_names.index(joint)
    designs, inhibited = [], []
    for sub in folders:
        design = read_design(folder / sub, joint_names, sample_time_s)
        designs.append(design)
        if has_inhibited_design(folder / sub):
            inhibited.append(read_inhibited_design(folder / sub, design))
    if inhibited and len(inhibited) != len(designs):
        raise ControllerFileError(
            doc_path,
            "nodes",
            f"{len(inhibited)} inhibited designs",
            f"one per node ({len(designs)}) or none",
        )
    angles = [float(d.posture_rad[j]) for d in designs]
    if np.any(np.diff(angles) <= 0):
        raise ControllerFileError(
            doc_path,
            f"nodes (the {joint} angle of each design)",
            angles,
            "strictly increasing angles [rad]",
        )
    return PostureSchedule(
        tuple(designs), tuple(inhibited), np.array(angles), joint, j, tuple(folders), str(folder)
    )
