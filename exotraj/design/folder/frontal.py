"""The frontal design of ``exotraj design --plane frontal`` (Fig. 12) as read back.

``read_frontal_design`` reads controller.npz + controller.json (``FRONTAL_FIELDS``: the 1 kHz
and continuous controllers, the single-stance plant, the hips' requirements) and the designs
its ``schedule`` names (``hold/`` of a frontal posture schedule); ``design_plane`` tells a
frontal folder from a sagittal one.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from exotraj.arrays import read_only
from exotraj.design.folder.fields import FRONTAL_FIELDS, Require, read_fields
from exotraj.design.folder.files import (
    SAMPLE_TIME_S,
    ControllerFileError,
    DesignFiles,
    design_folder,
    read_design_files,
)
from exotraj.design.folder.schedule import is_schedule_folder
from exotraj.design.frontal.system import FrontalPlant, balance_foot_map

__all__ = [
    "INPUT_NAMES",
    "MIN_NODE_GAP_RAD",
    "OUTPUT_NAMES",
    "SCHEDULE_JOINT",
    "FrontalDesign",
    "design_plane",
    "read_frontal_design",
]

#: The design joint whose angle schedules the designs of a folder: the free hip roll (it
#: sweeps ~0.3 rad from the lift-off to the lifted hold of weight_shift; the stance hip moves
#: with it, the ankle little).
SCHEDULE_JOINT = 2
#: The design's input channels (EMG of the two hips, three roll errors and rates) and outputs.
INPUT_NAMES = tuple(
    [f"y_o_{i}" for i in range(2)]
    + [f"theta_error_{i}" for i in range(3)]
    + [f"theta_dot_meas_{i}" for i in range(3)]
)
OUTPUT_NAMES = ("u_0", "u_1")
#: Scheduled designs closer than this in their free hip roll [rad] would blend as one.
MIN_NODE_GAP_RAD = 0.02
_ARRAYS = ("A_d", "B_d", "C_d", "D_d", "A", "B", "C", "D", "velocity_gain_nms_rad",
           "stiffness_nm_rad", "viscosity_nms_rad", "dc_foot_admittance_m_per_nm")


def design_plane(path: Path | str) -> str:
    """ "frontal" or "sagittal": the plane of the design in ``path`` (its controller.json's
    ``plane``; sagittal designs do not write one; a posture schedule's folder, with
    ``schedule.json``, is sagittal). Bad or missing files raise ``ControllerFileError``."""
    folder = design_folder(path)
    if is_schedule_folder(path):
        return "sagittal"
    return str(read_design_files(folder).doc.get("plane", "sagittal"))


@dataclass(frozen=True, slots=True)
class FrontalDesign:
    """A validated frontal design. A_d, B_d, C_d, D_d: the 1 kHz discrete controller
    u = K [y_o; theta - theta_ref; theta'] (u hip velocity commands [rad/s]); A, B, C, D the
    continuous one; plant: the design's single-stance model; velocity_gain_nms_rad K_v,
    stiffness_nm_rad k_o, viscosity_nms_rad beta_o per hip; muscle_time_constant_s [s];
    dc_foot_admittance_m_per_nm: the design's C_o -> foot y, z at DC [m/(N m)] (2, 2);
    scheduled: the designs at the other postures of the folder's schedule."""

    A_d: np.ndarray
    B_d: np.ndarray
    C_d: np.ndarray
    D_d: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    sample_time_s: float
    plant: FrontalPlant
    velocity_gain_nms_rad: np.ndarray
    stiffness_nm_rad: np.ndarray
    viscosity_nms_rad: np.ndarray
    muscle_time_constant_s: float
    dc_foot_admittance_m_per_nm: np.ndarray
    hinf_norm: float
    source: str
    scheduled: tuple[FrontalDesign, ...] = ()

    def __post_init__(self) -> None:
        for name in _ARRAYS:
            object.__setattr__(self, name, read_only(getattr(self, name)))
        object.__setattr__(self, "scheduled", tuple(self.scheduled))

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.plant.joint_names

    @property
    def schedule_angle_rad(self) -> float:
        """The design posture's free hip roll [rad]: its node in the schedule."""
        return float(self.plant.posture_rad[SCHEDULE_JOINT])

    @property
    def foot_map(self) -> np.ndarray:
        """J_bal (2, 2) [m/rad]: hip deflections -> foot y, z with the ankle balanced."""
        return balance_foot_map(self.plant)


def _requirements(joint_names, held_joint_names, sample_time_s: float) -> dict[str, Require]:
    require = {
        "plane": Require("frontal", '"frontal" (`exotraj design --plane frontal`)'),
        "plant.actuated": Require([1, 2], "[1, 2] (the two hips; the ankle passive)"),
        "sample_time_s": Require(
            float(sample_time_s), f"{sample_time_s} s (the control period of the simulator)"
        ),
        "input_names": Require(list(INPUT_NAMES), f"{list(INPUT_NAMES)}"),
        "output_names": Require(list(OUTPUT_NAMES), f"{list(OUTPUT_NAMES)}"),
    }
    if joint_names is not None:
        require["plant.joint_names"] = Require(
            list(joint_names),
            f"the simulated model's roll joints {list(joint_names)} (the same stance side)",
        )
    if held_joint_names is not None:
        require["plant.held_joint_names"] = Require(
            list(held_joint_names), f"the simulated model's other joints {list(held_joint_names)}"
        )
    return require


def _plant(got: dict) -> FrontalPlant:
    return FrontalPlant(
        joint_names=tuple(got["plant.joint_names"]),
        posture_rad=got["plant_posture_rad"],
        mass_matrix=got["plant_mass_matrix"],
        damping=got["plant_damping"],
        gravity_stiffness=got["plant_gravity_stiffness"],
        motor_time_constant_s=got["plant.motor_time_constant_s"],
        foot_jacobian_m_rad=got["plant_foot_jacobian_m_rad"],
        actuated=(1, 2),
        gravity_torque_nm=got["plant_gravity_torque_nm"],
        held_joint_names=tuple(got["plant.held_joint_names"]),
        held_posture_rad=got["plant.held_posture_rad"],
    )


def _scheduled(files: DesignFiles, plant: FrontalPlant, sample_time_s: float) -> tuple:
    """The designs ``files``' json ``schedule`` names (subfolders holding one design each),
    their nodes at least ``MIN_NODE_GAP_RAD`` apart with the design's own."""
    entries = files.doc.get("schedule", [])
    if not isinstance(entries, list):
        raise ControllerFileError(files.json, "schedule", entries, "a list of subfolder names")
    scheduled = []
    for k, sub in enumerate(entries):
        bad = not isinstance(sub, str) or Path(sub).name != sub or sub in ("", ".", "..")
        if bad or read_design_files(design_folder(files.folder / sub)).doc.get("schedule"):
            raise ControllerFileError(
                files.json, f"schedule[{k}]", sub, "a subfolder holding one design (no schedule)"
            )
        scheduled.append(read_frontal_design(
            files.folder / sub, plant.joint_names, plant.held_joint_names, sample_time_s))
    nodes = [float(plant.posture_rad[SCHEDULE_JOINT])] + [d.schedule_angle_rad for d in scheduled]
    if min(np.diff(np.sort(nodes)), default=1.0) < MIN_NODE_GAP_RAD:
        raise ControllerFileError(
            files.json,
            "schedule",
            entries,
            f"designs whose free hip roll postures differ by >= {MIN_NODE_GAP_RAD} rad",
        )
    return tuple(scheduled)


def read_frontal_design(
    path: Path | str,
    joint_names: tuple[str, ...] | None = None,
    held_joint_names: tuple[str, ...] | None = None,
    sample_time_s: float = SAMPLE_TIME_S,
) -> FrontalDesign:
    """Read and validate the frontal design in ``path`` (folder or one of its controller files)
    for a model whose roll joints are ``joint_names`` (stance ankle, stance hip, free hip) and
    whose held joints are ``held_joint_names`` (None: checked by ``DesignedFrontal.attach``
    against the simulated model), run every ``sample_time_s`` [s]. Every problem raises
    ``ControllerFileError`` (file, field, value, expected)."""
    files = read_design_files(design_folder(path))
    require = _requirements(joint_names, held_joint_names, sample_time_s)
    got = read_fields(FRONTAL_FIELDS, files, {"n": 3}, require)
    plant = _plant(got)
    return FrontalDesign(
        **{key: got[key] for key in ("A_d", "B_d", "C_d", "D_d", "A", "B", "C", "D")},
        sample_time_s=got["sample_time_s"],
        plant=plant,
        velocity_gain_nms_rad=got["requirements.velocity_gain_nms_rad"],
        stiffness_nm_rad=got["requirements.stiffness_nm_rad"],
        viscosity_nms_rad=got["requirements.viscosity_nms_rad"],
        muscle_time_constant_s=got["requirements.muscle_time_constant_s"],
        dc_foot_admittance_m_per_nm=got["dc_foot_admittance_m_per_nm"],
        hinf_norm=got["hinf_norm"],
        source=str(files.folder),
        scheduled=_scheduled(files, plant, sample_time_s),
    )
