"""Ground reactions for OpenSim: ``grf.mot`` and the ``external_loads.xml`` that applies it.

Layout of OpenSim's example ``subject01_walk1_grf.mot`` (Gait2354): per foot a force
``*_vx, _vy, _vz`` [N], its point of application ``*_px, _py, _pz`` [m] and a torque
``*_torque_x, _y, _z`` [N m], all in ground (x forward, y up, z right); the right foot's columns
are ``ground_force_*`` / ``ground_torque_*``, the left's the same with the prefix ``1_``. The
point is the foot's centre of pressure on the floor (y = 0), where the horizontal moments
vanish; the torque is the free moment about the vertical. The values are what the footplates'
force sensors see: the whole patient + exoskeleton (``exo_motion``), so at rest the vertical
forces sum to its weight. Each centre of pressure keeps its offset from its own ankle in
exotraj, placed under the model's ankle (the model's feet are apart by their own width).
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from exotraj.export.opensim.exo_motion import SIDES, ExoMotion
from exotraj.export.opensim.motion import EXO_TO_OPENSIM, FittedMotion
from exotraj.export.opensim.table import write_opensim_table

__all__ = ["FORCE_PREFIX", "grf_columns", "write_external_loads", "write_grf"]

#: Per foot (right, left): the column prefix and the body the force is applied to.
FORCE_PREFIX = {"right": ("", "calcn_r"), "left": ("1_", "calcn_l")}


def grf_columns(motion: ExoMotion, fitted: FittedMotion) -> dict[str, np.ndarray]:
    """The grf.mot columns, name -> (n,), in OpenSim's ground frame: the forces and points of
    both feet, then their torques (the Gait2354 file's order)."""
    a = EXO_TO_OPENSIM
    n = len(motion.time_s)
    cols: dict[str, np.ndarray] = {}
    torques: dict[str, np.ndarray] = {}
    for i, side in enumerate(SIDES):
        prefix = FORCE_PREFIX[side][0]
        planted = motion.planted[:, i]
        first = int(np.argmax(planted)) if planted.any() else 0
        plate = motion.foot_m[first, i] * [1.0, 1.0, 0.0]
        force = motion.force_n[:, i] @ a.T
        point = fitted.ankles[i] + (motion.cop_m[:, i] - plate) @ a.T
        point[:, 1] = 0.0
        torque = np.zeros((n, 3))
        torque[:, 1] = motion.free_moment_nm[:, i]  # exotraj's +z is OpenSim's +y
        for k, axis in enumerate("xyz"):
            cols[f"{prefix}ground_force_v{axis}"] = force[:, k]
        for k, axis in enumerate("xyz"):
            cols[f"{prefix}ground_force_p{axis}"] = point[:, k]
        for k, axis in enumerate("xyz"):
            torques[f"{prefix}ground_torque_{axis}"] = torque[:, k]
    return cols | torques


def write_grf(path: Path, motion: ExoMotion, fitted: FittedMotion, comment: str) -> None:
    """Write grf.mot (OpenSim's table, forces in N, points in m)."""
    write_opensim_table(path, "ground reactions", motion.time_s, grf_columns(motion, fitted),
                        in_degrees=False, comments=(comment,))


def write_external_loads(path: Path, datafile: str) -> None:
    """Write external_loads.xml: one ExternalForce per foot, expressed in ground, read from
    ``datafile`` (grf.mot, beside it)."""
    forces = []
    for side in SIDES:
        prefix, body = FORCE_PREFIX[side]
        forces.append(f"""			<ExternalForce name="{side}_foot">
				<appliesForce>true</appliesForce>
				<applied_to_body>{body}</applied_to_body>
				<force_expressed_in_body>ground</force_expressed_in_body>
				<point_expressed_in_body>ground</point_expressed_in_body>
				<force_identifier>{prefix}ground_force_v</force_identifier>
				<point_identifier>{prefix}ground_force_p</point_identifier>
				<torque_identifier>{prefix}ground_torque_</torque_identifier>
				<data_source_name>{escape(datafile)}</data_source_name>
			</ExternalForce>""")
    text = f"""<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
	<ExternalLoads name="externalloads">
		<objects>
{chr(10).join(forces)}
		</objects>
		<groups />
		<datafile>{escape(datafile)}</datafile>
	</ExternalLoads>
</OpenSimDocument>
"""
    Path(path).write_text(text)
