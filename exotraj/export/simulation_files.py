"""The files of ``exotraj simulate``: simulation.csv/.npz, metadata.json, simulation.png.

Columns of simulation.csv (first row: names with units as suffixes, as reference.csv):
``time_s``; per joint ``<joint>_rad``, ``<joint>_rad_s`` (measured by the plant, no sensor
noise), ``<joint>_motor_nm`` (C_m), ``<joint>_patient_nm`` (C_o); ``com_x_m``, ``com_z_m``
(whole-body COG), ``zmp_x_m`` (ZMP from the dynamics), ``zmp_ref_x_m`` (the exercise's ZMP
reference: the same column as reference.csv's), ``zmp_plan_x_m`` (the plan's ZMP, which the
postural loop tracks), ``zmp_est_x_m`` (the Kalman filter's), ``feet_force_z_n`` (the floor's
vertical force on both feet [N]), ``inhibitor_on`` (0 / 1). The frontal run's columns are
``FrontalResult.columns``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from exotraj._version import __version__
from exotraj.export.columns import write_columns_csv
from exotraj.jsonio import dumps_strict
from exotraj.simulation.frontal.simulator import FrontalResult
from exotraj.simulation.sagittal.result import SimulationResult

__all__ = ["simulation_columns", "write_frontal_simulation_files", "write_simulation_files"]


def simulation_columns(result: SimulationResult) -> dict[str, np.ndarray]:
    """The simulation.csv columns, name -> (n_samples,)."""
    cols: dict[str, np.ndarray] = {"time_s": result.time_s}
    for suffix, values in (
        ("rad", result.angle_rad),
        ("rad_s", result.velocity_rad_s),
        ("motor_nm", result.motor_torque_nm),
        ("patient_nm", result.patient_torque_nm),
    ):
        for j, name in enumerate(result.joint_names):
            cols[f"{name}_{suffix}"] = values[:, j]
    cols["com_x_m"] = result.com_m[:, 0]
    cols["com_z_m"] = result.com_m[:, 1]
    cols["zmp_x_m"] = result.whole_zmp_x_m[:, 0]  # feet and seat, as the plan's
    cols["zmp_ref_x_m"] = result.zmp_ref_x_m[:, 0]
    cols["zmp_plan_x_m"] = result.zmp_plan_x_m[:, 0]
    if result.seat_contact is not None:  # with a chair: the footplate's and the seat's
        cols["feet_zmp_x_m"] = result.zmp_x_m[:, 0]
        cols["seat_force_x_n"] = result.seat_contact[:, 0]
        cols["seat_force_z_n"] = result.seat_contact[:, 1]
    cols["zmp_est_x_m"] = result.zmp_est_x_m[:, 0]
    cols["feet_force_z_n"] = result.ground_force_n[:, 1]
    cols["inhibitor_on"] = result.inhibitor_on.astype(float)
    return cols


def write_simulation_files(
    result: SimulationResult, folder: Path, metadata: dict[str, object]
) -> None:
    """Write a sagittal run's data files into ``folder`` (which the caller owns; the figure is
    ``exotraj.plots``'). ``metadata`` (options, patient, controller, timings...) is merged into
    metadata.json."""
    cols = simulation_columns(result)
    names = list(cols)
    arrays = {
        name: getattr(result, name)
        for name in (
            "time_s",
            "angle_rad",
            "velocity_rad_s",
            "motor_torque_nm",
            "patient_torque_nm",
            "emg_nm",
            "external_torque_nm",
            "reference_angle_rad",
            "delta_rad",
            "offset_rad",
            "com_m",
            "zmp_x_m",
            "zmp_est_x_m",
            "zmp_ref_x_m",
            "zmp_plan_x_m",
            "com_ref_x_m",
            "ground_force_n",
            "inhibitor_on",
        )
    }
    tmp = Path(folder)
    write_columns_csv(tmp / "simulation.csv", cols)
    np.savez_compressed(
        tmp / "simulation.npz", **arrays, joint_names=np.array(result.joint_names)
    )
    document = (
        {"exotraj_version": __version__}
        | metadata
        | {
            "columns": names,
            "frames": "x forward, z up; origin on the floor under the ankle axis",
            "support_region_m": {
                "axis": "x",
                "min": result.support_m[0],
                "max": result.support_m[1],
            },
            "result": result.summary(),
        }
    )
    (tmp / "metadata.json").write_text(dumps_strict(document, default=str, indent=2) + "\n")



def write_frontal_simulation_files(result: FrontalResult, folder: Path,
                                   metadata: dict[str, object]) -> None:
    """simulation.csv/.npz and metadata.json of a frontal run, into ``folder``."""
    cols = result.columns()
    names = list(cols)
    tmp = Path(folder)
    write_columns_csv(tmp / "simulation.csv", cols)
    # numpy's stub types **kwds as able to reach allow_pickle: bool (a stub limitation).
    np.savez_compressed(tmp / "simulation.npz", **cols)  # type: ignore[arg-type]
    meta = {"exotraj_version": __version__, "columns": names,
            "stance_codes": "0 double, 1 right, 2 left"} | metadata | {
        "result": result.summary()}
    (tmp / "metadata.json").write_text(dumps_strict(meta, default=str, indent=2) + "\n")
