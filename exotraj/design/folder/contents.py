"""Which files a design is: what ``exotraj plan --controller PATH`` copies, and nothing else.

``design_files(path)`` lists, relative to the design's folder, the design's own two files,
its inhibited variant if present, and for a schedule the schedule file and every node's
design (sagittal ``posture_<i>/``, frontal ``hold/``): never the folder's other content (its
report and figures, or unrelated files a user left there).
"""

from __future__ import annotations

from pathlib import Path

from exotraj.design.folder.files import (
    CONTROLLER_FILES,
    INHIBITED_FILES,
    SCHEDULE_FILE,
    design_folder,
    read_design_files,
    read_json,
)
from exotraj.design.folder.schedule import is_schedule_folder, node_folders

__all__ = ["design_files"]


def _one_design(folder: Path, sub: str = "") -> list[str]:
    prefix = f"{sub}/" if sub else ""
    own = [f"{prefix}{name}" for name in CONTROLLER_FILES]
    return own + [f"{prefix}{n}" for n in INHIBITED_FILES if (folder / sub / n).is_file()]


def design_files(path: Path | str) -> tuple[Path, tuple[str, ...]]:
    """(folder, files): the design folder ``path`` means and its design's files, relative to
    it (module docstring). Missing or unreadable files raise ``ControllerFileError``."""
    folder = design_folder(path)
    if is_schedule_folder(path):
        subs = node_folders(read_json(folder / SCHEDULE_FILE), folder / SCHEDULE_FILE)
        files = [SCHEDULE_FILE]
    else:
        subs = [s for s in read_design_files(folder).doc.get("schedule", []) if isinstance(s, str)]
        files = _one_design(folder)
    for sub in subs:
        read_design_files(folder / sub)
        files += _one_design(folder, sub)
    return folder, tuple(files)
