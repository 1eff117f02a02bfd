"""The design-folder format: the one home of the files ``exotraj design`` writes and
``--controller PATH`` reads (this module is the only entry point).

Kinds of folder: a sagittal design (``controller.npz`` + ``controller.json``), with its
inhibited design of [0117] beside it (``controller_inhibited.*``); a sagittal posture schedule
(``schedule.json`` + ``posture_<i>/``); a frontal design (``plane: "frontal"``) and a frontal
schedule (its json ``schedule`` names ``hold/``). The fields of each design are one table per
plane (``fields``) read by one loop; the readers return frozen dataclasses
(``DesignedController``, ``FrontalDesign``, ``PostureSchedule``) that control adapts into its
run-time laws; ``write_controller`` / ``write_schedule`` write into a folder the caller owns.
Every problem on reading is a ``ControllerFileError`` (file, key, value, expected). The report
text (report.md) is ``exotraj.export.design_report``'s.
"""

from __future__ import annotations

from exotraj.design.folder.contents import design_files
from exotraj.design.folder.fields import FRONTAL_FIELDS, SAGITTAL_FIELDS, Field
from exotraj.design.folder.files import (
    CONTROLLER_FILES,
    INHIBITED_FILES,
    SAMPLE_TIME_S,
    SCHEDULE_FILE,
    SCHEDULE_FOLDERS,
    ControllerFileError,
    design_folder,
)
from exotraj.design.folder.frontal import (
    INPUT_NAMES,
    MIN_NODE_GAP_RAD,
    OUTPUT_NAMES,
    SCHEDULE_JOINT,
    FrontalDesign,
    design_plane,
    read_frontal_design,
)
from exotraj.design.folder.sagittal import (
    SAGITTAL_JOINT_NAMES,
    DesignedController,
    has_inhibited_design,
    read_design,
    read_inhibited_design,
)
from exotraj.design.folder.schedule import PostureSchedule, is_schedule_folder, read_schedule
from exotraj.design.folder.write import (
    controller_arrays,
    requirements_dict,
    result_summary,
    summarize_design,
    write_controller,
    write_schedule,
)

__all__ = [
    "CONTROLLER_FILES",
    "FRONTAL_FIELDS",
    "INHIBITED_FILES",
    "INPUT_NAMES",
    "MIN_NODE_GAP_RAD",
    "OUTPUT_NAMES",
    "SAGITTAL_FIELDS",
    "SAGITTAL_JOINT_NAMES",
    "SAMPLE_TIME_S",
    "SCHEDULE_FILE",
    "SCHEDULE_FOLDERS",
    "SCHEDULE_JOINT",
    "ControllerFileError",
    "DesignedController",
    "Field",
    "FrontalDesign",
    "PostureSchedule",
    "controller_arrays",
    "design_files",
    "design_folder",
    "design_plane",
    "has_inhibited_design",
    "is_schedule_folder",
    "read_design",
    "read_frontal_design",
    "read_inhibited_design",
    "read_schedule",
    "requirements_dict",
    "result_summary",
    "summarize_design",
    "write_controller",
    "write_schedule",
]
