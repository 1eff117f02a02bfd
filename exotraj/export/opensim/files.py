"""The OpenSim files of a plan or a run: ``<stem>.mot``, ``grf.mot``, ``external_loads.xml``.

``reference.mot`` (``exotraj plan``) or ``simulation.mot`` (``exotraj simulate``) holds the
coordinates fitted onto the chosen model (``--osim-model``: gait2392, rajagopal or an .osim
file; ``motion.fit_motion``), angles in degrees, translations in metres; ``grf.mot`` the ground
reactions and ``external_loads.xml`` the ExternalLoads that applies them to the feet, so that
OpenSim's Inverse Dynamics tool runs on the pair. What the fit achieved (the largest motion of
a planted foot, the coordinates the model locks, the signs) is returned for metadata.json.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from exotraj._version import __version__
from exotraj.export.opensim.exo_motion import GRAVITY_M_S2, SIDES, ExoMotion, exo_motion
from exotraj.export.opensim.grf import write_external_loads, write_grf
from exotraj.export.opensim.model import OsimModel, load_osim_model
from exotraj.export.opensim.motion import fit_motion
from exotraj.export.opensim.table import write_opensim_table
from exotraj.reference.plan_result import Plan
from exotraj.simulation.frontal.result import FrontalResult
from exotraj.simulation.sagittal.result import SimulationResult

__all__ = ["DEFAULT_OSIM_MODEL", "motion_of_frontal_run", "motion_of_plan",
           "motion_of_sagittal_run", "write_opensim_files"]

DEFAULT_OSIM_MODEL = "gait2392"


def motion_of_plan(plan: Plan) -> ExoMotion:
    """A plan's motion and the ground reactions of its references."""
    frontal = plan.protocol.plane == "frontal"
    return exo_motion(f"plan of {plan.protocol.name}", plan.urdf_xml, plan.robot_name,
                      plan.time_s, plan.angle_rad, plan.velocity_rad_s, plan.acceleration_rad_s2,
                      plan.contact_force_n if frontal else None,
                      (plan.protocol.stance or "right") if frontal else None,
                      plan.double_stance if frontal else None)


def motion_of_sagittal_run(result: SimulationResult, urdf_xml: str) -> ExoMotion:
    """A sagittal run's motion on its URDF, with the run's own ground reaction (F_x, F_z at
    the ZMP, half on each foot)."""
    acceleration = np.gradient(result.velocity_rad_s, result.time_s, axis=0)
    motion = exo_motion(f"run of {result.exercise} / {result.scenario}", urdf_xml, "sagittal",
                        result.time_s, result.angle_rad, result.velocity_rad_s, acceleration)
    n = len(result.time_s)
    force = np.zeros((n, 2, 3))
    force[:, :, 0] = 0.5 * result.ground_force_n[:, :1]
    force[:, :, 2] = 0.5 * result.ground_force_n[:, 1:2]
    cop = np.zeros((n, 2, 3))
    cop[:, :, 0] = result.zmp_x_m[:, :1]
    return dataclasses.replace(motion, force_n=force, cop_m=cop,
                               free_moment_nm=np.zeros((n, 2)))


def motion_of_frontal_run(result: FrontalResult, urdf_xml: str, stance: str) -> ExoMotion:
    """A frontal run's motion on its URDF (``stance`` foot welded), the free foot's contact
    force the run's."""
    acceleration = np.gradient(result.velocity_rad_s, result.time_s, axis=0)
    double = np.array([s == "double" for s in result.stance])
    return exo_motion(f"run of {result.exercise} / {result.scenario}", urdf_xml,
                      f"frontal_{stance}", result.time_s, result.angle_rad,
                      result.velocity_rad_s, acceleration, result.contact_force_n, stance,
                      double)


def write_opensim_files(folder: Path, stem: str, motion: ExoMotion,
                        osim_model: str | Path | OsimModel = DEFAULT_OSIM_MODEL
                        ) -> dict[str, object]:
    """Write ``<stem>.mot``, ``grf.mot`` and ``external_loads.xml`` into ``folder`` (which the
    caller owns) for ``osim_model`` (a name, a file or a read model); returns the fit's report
    (JSON-ready)."""
    model = (osim_model if isinstance(osim_model, OsimModel)
             else load_osim_model(osim_model))
    fitted = fit_motion(motion, model)
    note = f"exotraj {__version__}: {motion.label} for the OpenSim model {model.name}"
    rotational = {c.name for c in model.coordinates.values() if c.rotational}
    columns = {c: np.degrees(v) if c in rotational else v for c, v in fitted.coordinates.items()}
    locked = (f"locked by the model, held at its default, not written: "
              f"{', '.join(fitted.locked)}",) if fitted.locked else ()
    write_opensim_table(folder / f"{stem}.mot", "Coordinates", motion.time_s, columns,
                        in_degrees=True, comments=(note, *locked))
    write_grf(folder / "grf.mot", motion, fitted, note)
    write_external_loads(folder / "external_loads.xml", "grf.mot")
    vertical = motion.force_n[:, :, 2].sum(axis=1)
    return fitted.report | {
        "files": [f"{stem}.mot", "grf.mot", "external_loads.xml"],
        "ground_reaction": {
            "weight_n": motion.total_mass_kg * GRAVITY_M_S2,
            "vertical_first_sample_n": float(vertical[0]),
            "vertical_last_sample_n": float(vertical[-1]),
            "feet": {s: FORCE_BODIES[s] for s in SIDES},
        },
    }


FORCE_BODIES = {"right": "calcn_r (ground_force_*)", "left": "calcn_l (1_ground_force_*)"}
