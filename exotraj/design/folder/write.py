"""Writing design folders: one design's ``<stem>.npz`` + ``<stem>.json`` (both planes) and a
sagittal posture schedule (``schedule.json`` and one design folder per node).

``summarize_design`` is the JSON summary of a sagittal design (also the tail of its
controller.json, and ``exotraj design --json``); ``write_controller`` writes the continuous
and 1 kHz matrices with the plant (the frontal plant's foot Jacobian, gravity torque and held
joints as an extra), the requirements and the summary. Every JSON is strict (no NaN or
Infinity: ``exotraj.jsonio``); a non-finite matrix is a bug of the design and refused. The
functions write into the folder they are given (the caller owns it: atomic, locked) and never
print.
"""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from exotraj.design.folder.files import SCHEDULE_FILE
from exotraj.design.frontal.system import FrontalPlant
from exotraj.design.verify import result_summary
from exotraj.errors import DesignError
from exotraj.jsonio import dumps_strict

__all__ = [
    "controller_arrays",
    "requirements_dict",
    "result_summary",
    "summarize_design",
    "write_controller",
    "write_schedule",
]

_UNITS = {
    "sagittal": "SI: inputs y = [EMG torque [N m], theta - theta_ref [rad], theta' "
    "[rad/s]], outputs u = motor torque commands [N m]",
    "frontal": "SI: inputs y = [EMG hip torques [N m], theta - theta_ref [rad] (stance ankle, "
    "stance hip, free hip), theta' [rad/s]], outputs u = hip velocity commands [rad/s] "
    "of the local velocity loop, torque = K_v (u - hip velocity)",
}


def summarize_design(system, result, dc, problems, elapsed) -> dict:
    """The summary of a sagittal design: form, joints, norms, achieved and desired DC
    admittance [rad/(N m)], times [s] and the verification's problems."""
    req = system.requirements
    return {
        "form": system.form,
        "joint_names": list(system.plant.joint_names),
        **result_summary(result),
        "dc_admittance_rad_per_nm": dc.tolist(),
        "desired_dc_admittance_rad_per_nm": (1.0 / req.stiffness_nm_rad).tolist(),
        "solve_time_s": result.solve_time_s,
        "design_time_s": elapsed,
        "verification_problems": problems,
    }


def requirements_dict(req) -> dict:
    """The requirements dataclass ``req`` as JSON lists and numbers."""
    return {f.name: np.asarray(getattr(req, f.name)).tolist() for f in fields(req)}


def controller_arrays(plant, result) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """(controller, plant) matrices of controller.npz / .json for both planes: the continuous
    and 1 kHz controller, and the plant's linearization it was designed on (the frontal
    plant's foot Jacobian and gravity torque too)."""
    controller = {
        name: np.asarray(getattr(result, name))
        for name in ("A", "B", "C", "D", "A_d", "B_d", "C_d", "D_d")
    }
    plant_mats = {
        "plant_mass_matrix": plant.mass_matrix,
        "plant_damping": plant.damping,
        "plant_gravity_stiffness": plant.gravity_stiffness,
        "plant_posture_rad": plant.posture_rad,
    }
    if isinstance(plant, FrontalPlant):
        plant_mats |= {
            "plant_foot_jacobian_m_rad": plant.foot_jacobian_m_rad,
            "plant_gravity_torque_nm": plant.gravity_torque_nm,
        }
    for name, value in (controller | plant_mats).items():
        if not np.all(np.isfinite(np.asarray(value, dtype=float))):
            raise DesignError(f"{name} has non-finite entries: the design is not writable")
    return controller, plant_mats


def _plant_doc(plant, plant_mats: dict[str, np.ndarray]) -> dict[str, Any]:
    doc: dict[str, Any] = {"joint_names": list(plant.joint_names)}
    if isinstance(plant, FrontalPlant):
        doc |= {
            "actuated": list(plant.actuated),
            "held_joint_names": list(plant.held_joint_names),
            "held_posture_rad": plant.held_posture_rad.tolist(),
        }
    doc["motor_time_constant_s"] = plant.motor_time_constant_s
    return doc | {k: np.asarray(v).tolist() for k, v in plant_mats.items()}


def write_controller(
    folder: Path, system, result, summary: dict, stem: str = "controller"
) -> tuple[Path, Path]:
    """Write ``folder/<stem>.npz`` and ``folder/<stem>.json`` of the verified ``result`` of
    ``system`` (either plane) with ``summary`` as the json's tail; returns the two paths."""
    nz, nw = system.n_z, system.n_w
    names = {
        "input_names": list(system.output_names[nz:]),
        "output_names": list(system.input_names[nw:]),
    }
    plant = system.plant
    mats, plant_mats = controller_arrays(plant, result)
    npz, doc_path = Path(folder) / f"{stem}.npz", Path(folder) / f"{stem}.json"
    arrays = {
        "sample_time_s": np.asarray(result.sample_time_s),
        **mats,
        **plant_mats,
        "input_names": np.array(names["input_names"]),
        "output_names": np.array(names["output_names"]),
    }
    # numpy's stub types **kwds as able to reach allow_pickle: bool (a stub limitation).
    np.savez(npz, **arrays)  # type: ignore[arg-type]
    doc = {
        "units": _UNITS["frontal" if isinstance(plant, FrontalPlant) else "sagittal"],
        "sample_time_s": result.sample_time_s,
        "discretisation": "Tustin (bilinear)",
        **names,
        **{k: v.tolist() for k, v in mats.items()},
        "plant": _plant_doc(plant, plant_mats),
        "requirements": requirements_dict(system.requirements),
        **summary,
    }
    doc_path.write_text(dumps_strict(doc, indent=1))
    return npz, doc_path


def _inhibited_summary(point, nominal) -> dict:
    """The summary of a schedule node's inhibited design, flagged with its stiffness factor."""
    return summarize_design(
        point.system, point.result, point.dc_admittance_rad_per_nm, list(point.problems),
        point.design_time_s,
    ) | {
        "inhibited": {
            "stiffness_factor": float(point.stiffness_nm_rad[0] / nominal.stiffness_nm_rad[0]),
            "nominal_stiffness_nm_rad": nominal.stiffness_nm_rad.tolist(),
        }
    }


def write_schedule(folder: Path, schedule, summary: dict) -> Path:
    """Write the posture schedule ``schedule`` (``design_posture_schedule``) into ``folder``:
    ``posture_<i>/controller.*`` (and ``controller_inhibited.*``) per node and
    ``SCHEDULE_FILE`` holding ``summary``; returns the schedule file's path."""
    folder = Path(folder)
    for i, p in enumerate(schedule.points):
        node = folder / f"posture_{i}"
        node.mkdir()
        doc = summarize_design(
            p.system, p.result, p.dc_admittance_rad_per_nm, list(p.problems), p.design_time_s
        )
        write_controller(node, p.system, p.result, doc)
        if schedule.inhibited:
            s = schedule.inhibited[i]
            write_controller(node, s.system, s.result, _inhibited_summary(s, p),
                             "controller_inhibited")
    path = folder / SCHEDULE_FILE
    path.write_text(dumps_strict(summary, indent=1))
    return path
