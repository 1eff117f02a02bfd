"""The files of ``exotraj plan``: reference.csv/.npz/.mot, metadata.json, model.urdf, plan.png.

Columns of reference.csv (first row: names with units as suffixes): ``time_s``; per joint
``<joint>_rad``, ``<joint>_rad_s``, ``<joint>_rad_s2``, ``<joint>_nm`` (motor torque that realises
the reference); ``com_x_m``, ``com_z_m``, ``zmp_x_m`` (ZMP of the full model, Pinocchio),
``zmp_ref_x_m`` (the ZMP reference). reference.mot is the same motion for OpenSim in degrees,
with gait2392's coordinate names (see ``MOT_COORDINATES``).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from exotraj import __version__
from exotraj.export.atomic import atomic_directory
from exotraj.export.opensim import write_opensim_table
from exotraj.reference.plan import Plan

__all__ = ["MOT_COORDINATES", "plan_columns", "plan_summary", "write_plan"]

#: exotraj sagittal joint -> OpenSim (gait2392) coordinates, both legs paired; the signs agree
#: (ankle dorsiflexion +, knee flexion -, hip flexion +). pelvis_tilt = -(trunk attitude):
#: OpenSim turns about +Z (right), exotraj about +y (left). pelvis_tx/ty place the hip centre.
MOT_COORDINATES = {
    "ankle_pitch": ("ankle_angle_r", "ankle_angle_l"),
    "knee_pitch": ("knee_angle_r", "knee_angle_l"),
    "hip_pitch": ("hip_flexion_r", "hip_flexion_l"),
}


def plan_columns(plan: Plan) -> dict[str, np.ndarray]:
    """The reference.csv columns, name -> (n_samples,)."""
    cols: dict[str, np.ndarray] = {"time_s": plan.time_s}
    for j, name in enumerate(plan.joint_names):
        cols[f"{name}_rad"] = plan.angle_rad[:, j]
    for j, name in enumerate(plan.joint_names):
        cols[f"{name}_rad_s"] = plan.velocity_rad_s[:, j]
    for j, name in enumerate(plan.joint_names):
        cols[f"{name}_rad_s2"] = plan.acceleration_rad_s2[:, j]
    for j, name in enumerate(plan.joint_names):
        cols[f"{name}_nm"] = plan.torque_nm[:, j]
    cols["com_x_m"] = plan.com_m[:, 0]
    cols["com_z_m"] = plan.com_m[:, 2]
    cols["zmp_x_m"] = plan.zmp_m[:, 0]
    cols["zmp_ref_x_m"] = plan.cog.zmp_ref_m[:, 0]
    return cols


def plan_summary(plan: Plan) -> dict[str, object]:
    """The ``--json`` object of ``exotraj plan``."""
    total = sum(t for _, t in plan.timings_s)
    return {
        "exercise": plan.protocol.name,
        "duration_s": plan.duration_s,
        "n_samples": int(plan.time_s.shape[0]),
        "rate_hz": plan.protocol.rate_hz,
        "zmp_min_m": float(plan.zmp_m[:, 0].min()),
        "zmp_max_m": float(plan.zmp_m[:, 0].max()),
        "support_min_m": plan.support_m[0],
        "support_max_m": plan.support_m[1],
        "zmp_margin_m": plan.zmp_margin_m,
        "feasible": plan.feasible,
        "peak_torque_nm": {n: float(np.abs(plan.torque_nm[:, j]).max())
                           for j, n in enumerate(plan.joint_names)},
        "solve_time_s": total,
        "timings_s": dict(plan.timings_s),
    }


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _metadata(plan: Plan, columns: list[str]) -> dict[str, object]:
    protocol = plan.protocol
    source = Path(protocol.source) if protocol.source else None
    protocol_bytes = source.read_bytes() if source and source.is_file() else repr(protocol).encode()
    return {
        "exotraj_version": __version__,
        "protocol": {"name": protocol.name, "source": protocol.source,
                     "sha256": _sha256(protocol_bytes), "plane": protocol.plane,
                     "strategy": protocol.strategy},
        "patient": {"height_m": plan.patient.height_m, "mass_kg": plan.patient.mass_kg,
                    "sex": plan.patient.sex, "table": plan.patient.table},
        "urdf": {"file": "model.urdf", "model": plan.robot_name,
                 "sha256": _sha256(plan.urdf_xml.encode())},
        "rate_hz": protocol.rate_hz,
        "n_samples": int(plan.time_s.shape[0]),
        "columns": columns,
        "frames": "x forward, y left, z up; origin on the floor under the ankle axis",
        "sign_conventions": "ankle_pitch > 0 dorsiflexion, knee_pitch < 0 flexion, "
                            "hip_pitch > 0 flexion; all 0 = standing upright",
        "support_region_x_m": list(plan.support_m),
        "zmp_min_m": float(plan.zmp_m[:, 0].min()),
        "zmp_max_m": float(plan.zmp_m[:, 0].max()),
        "zmp_margin_m": plan.zmp_margin_m,
        "solver": {
            "cog_reference": {"method": plan.cog.method, "status": list(plan.cog.solver_status),
                              "solve_time_s": plan.cog.solve_time_s},
            "joint_nlp": {"solver": "ipopt", "status": plan.nodes.status,
                          "iterations": plan.nodes.iterations,
                          "interval_s": plan.nodes.interval_s,
                          "build_time_s": plan.nodes.build_time_s,
                          "solve_time_s": plan.nodes.solve_time_s},
        },
        "timings_s": dict(plan.timings_s),
    }


def _mot_columns(plan: Plan) -> dict[str, np.ndarray]:
    deg = np.degrees(plan.angle_rad)
    trunk_attitude = plan.angle_rad.sum(axis=1)
    cols: dict[str, np.ndarray] = {"pelvis_tilt": -np.degrees(trunk_attitude)}
    # Hip centre by forward kinematics of the planar chain, from the URDF's link lengths.
    cols.update({"pelvis_tx": plan.hip_position_m[:, 0], "pelvis_ty": plan.hip_position_m[:, 2]})
    for j, name in enumerate(plan.joint_names):
        for coordinate in MOT_COORDINATES[name]:
            cols[coordinate] = deg[:, j]
    cols["lumbar_extension"] = np.zeros_like(plan.time_s)
    return cols


def write_plan(plan: Plan, out_dir: str | Path) -> Path:
    """Write every output file of a plan into ``out_dir`` atomically; returns ``out_dir``."""
    from exotraj.plots.plan_plot import plot_plan

    cols = plan_columns(plan)
    names = list(cols)
    with atomic_directory(out_dir) as tmp:
        data = np.column_stack([cols[c] for c in names])
        np.savetxt(tmp / "reference.csv", data, delimiter=",", header=",".join(names),
                   comments="", fmt="%.9g")
        np.savez_compressed(tmp / "reference.npz", **{k: np.asarray(v) for k, v in cols.items()},
                            joint_names=np.array(plan.joint_names),
                            cog_com_ref_m=plan.cog.com_m, cog_zmp_m=plan.cog.zmp_m)
        write_opensim_table(tmp / "reference.mot", "Coordinates", plan.time_s,
                            _mot_columns(plan), in_degrees=True,
                            comments=(f"exotraj {__version__} plan of {plan.protocol.name}",))
        (tmp / "model.urdf").write_text(plan.urdf_xml)
        (tmp / "metadata.json").write_text(json.dumps(_metadata(plan, names), indent=2) + "\n")
        plot_plan(plan, tmp / "plan.png")
    return Path(out_dir)
