"""The sagittal design of ``exotraj design`` as read back: ``DesignedController``.

``read_design`` reads ``controller.npz`` + ``controller.json`` (``SAGITTAL_FIELDS``) for a
model with the given joints and control period; ``read_inhibited_design`` reads the inhibited
design of [0117] beside it (``controller_inhibited.*``) and checks that it fits the nominal
one (flagged, same posture, stiffer at every joint).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from exotraj.arrays import read_only
from exotraj.design.folder.fields import SAGITTAL_FIELDS, Require, read_fields
from exotraj.design.folder.files import (
    INHIBITED_FILES,
    SAMPLE_TIME_S,
    ControllerFileError,
    design_folder,
    read_design_files,
    read_json,
)

__all__ = [
    "SAGITTAL_JOINT_NAMES",
    "DesignedController",
    "has_inhibited_design",
    "read_design",
    "read_inhibited_design",
]

#: The sagittal model's joints, in its order.
SAGITTAL_JOINT_NAMES = ("ankle_pitch", "knee_pitch", "hip_pitch")
_ARRAYS = (
    "A_d",
    "B_d",
    "C_d",
    "D_d",
    "stiffness_nm_rad",
    "viscosity_nms_rad",
    "gravity_stiffness_nm_rad",
    "posture_rad",
    "dc_admittance_rad_per_nm",
)


@dataclass(frozen=True, slots=True)
class DesignedController:
    """What ``read_design`` found in the files, validated.

    A_d, B_d, C_d, D_d: the discrete design u = K [y_o; theta - theta_ref; theta'];
    sample_time_s [s]; joint_names (URDF); stiffness_nm_rad k_o [N m/rad] and
    viscosity_nms_rad beta_o [N m s/rad] it was designed for; gravity_stiffness_nm_rad K
    [N m/rad] and posture_rad [rad] of its linearization; dc_admittance_rad_per_nm: the
    design's achieved C_o -> theta at DC [rad/(N m)]; form, hinf_norm: as in the json;
    source: the folder read.
    """

    A_d: np.ndarray
    B_d: np.ndarray
    C_d: np.ndarray
    D_d: np.ndarray
    sample_time_s: float
    joint_names: tuple[str, ...]
    stiffness_nm_rad: np.ndarray
    viscosity_nms_rad: np.ndarray
    gravity_stiffness_nm_rad: np.ndarray
    posture_rad: np.ndarray
    dc_admittance_rad_per_nm: np.ndarray
    form: str
    hinf_norm: float
    source: str

    def __post_init__(self) -> None:
        for name in _ARRAYS:
            object.__setattr__(self, name, read_only(getattr(self, name)))

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def n_states(self) -> int:
        return int(self.A_d.shape[0])


def _requirements(joint_names: tuple[str, ...], sample_time_s: float) -> dict[str, Require]:
    n = len(joint_names)
    inputs = [f"{g}_{i}" for g in ("y_o", "theta_error", "theta_dot_meas") for i in range(n)]
    outputs = [f"u_{i}" for i in range(n)]
    return {
        "plant.joint_names": Require(
            list(joint_names), f"the simulated model's joints {list(joint_names)}"
        ),
        "sample_time_s": Require(
            float(sample_time_s), f"{sample_time_s} s (the control period of the simulator)"
        ),
        "input_names": Require(inputs, f"{inputs}"),
        "output_names": Require(outputs, f"{outputs}"),
    }


def read_design(
    path: Path | str,
    joint_names: tuple[str, ...] = SAGITTAL_JOINT_NAMES,
    sample_time_s: float = SAMPLE_TIME_S,
    stem: str = "controller",
) -> DesignedController:
    """Read and validate the design in ``path`` (the ``--out`` folder of ``exotraj design`` or
    one of its design files) for a model with ``joint_names`` run every ``sample_time_s``
    [s]; ``stem="controller_inhibited"`` reads the inhibited design beside it. Every problem
    raises ``ControllerFileError`` naming the file, the field, the value and what was
    expected."""
    files = read_design_files(design_folder(path), stem)
    n = len(joint_names)
    got = read_fields(
        SAGITTAL_FIELDS, files, {"n": n, "m": 3 * n, "p": n}, _requirements(joint_names,
                                                                            sample_time_s)
    )
    return DesignedController(
        A_d=got["A_d"],
        B_d=got["B_d"],
        C_d=got["C_d"],
        D_d=got["D_d"],
        sample_time_s=got["sample_time_s"],
        joint_names=tuple(got["plant.joint_names"]),
        stiffness_nm_rad=got["requirements.stiffness_nm_rad"],
        viscosity_nms_rad=got["requirements.viscosity_nms_rad"],
        gravity_stiffness_nm_rad=got["plant_gravity_stiffness"],
        posture_rad=got["plant_posture_rad"],
        dc_admittance_rad_per_nm=got["dc_admittance_rad_per_nm"],
        form=str(files.doc.get("form", "admittance")),
        hinf_norm=got["hinf_norm"],
        source=str(files.folder),
    )


def has_inhibited_design(path: Path | str) -> bool:
    """Whether the design folder of ``path`` (folder or a design file in it) holds an
    inhibited design (``INHIBITED_FILES``)."""
    folder = design_folder(path)
    return any((folder / name).exists() for name in INHIBITED_FILES)


def read_inhibited_design(path: Path | str, nominal: DesignedController) -> DesignedController:
    """The inhibited design beside ``nominal`` in ``path``, checked to fit it: flagged
    ``inhibited`` in its json, the same joints, sample time and linearization posture, and a
    stiffer k_o at every joint."""
    stiff = read_design(path, nominal.joint_names, nominal.sample_time_s, "controller_inhibited")
    json_path = Path(stiff.source) / INHIBITED_FILES[1]
    flag = read_json(json_path).get("inhibited")
    if not isinstance(flag, dict) or "stiffness_factor" not in flag:
        raise ControllerFileError(
            json_path, "inhibited", flag, "{'stiffness_factor': ...} (written by exotraj design)"
        )
    if not np.allclose(stiff.posture_rad, nominal.posture_rad, atol=1e-9):
        raise ControllerFileError(
            json_path,
            "plant_posture_rad",
            stiff.posture_rad.tolist(),
            f"the nominal design's {nominal.posture_rad.tolist()}",
        )
    if np.any(stiff.stiffness_nm_rad <= nominal.stiffness_nm_rad):
        raise ControllerFileError(
            json_path,
            "requirements.stiffness_nm_rad",
            stiff.stiffness_nm_rad.tolist(),
            f"stiffer than the nominal design's {nominal.stiffness_nm_rad.tolist()} at every joint",
        )
    return stiff
