"""Play a .mot on an .osim model with OpenSim's own Python package (run in its own process).

Usage: ``python opensim_playback.py MODEL.osim MOTION.mot EXTERNAL_LOADS.xml OUT.json``, with
the interpreter that has ``opensim`` (it ships its own casadi and changes the library path, so
it never runs inside exotraj's process). Writes, per row of the motion, the ground poses of
``calcn_r`` and ``calcn_l`` (OpenSim converts the degrees with the model's own coordinate
types), then runs the Inverse Dynamics tool on the motion with the external loads and records
the generalized forces it wrote.
"""

import json
import sys
from pathlib import Path

import opensim as osim


def _pose(model, state, body):
    t = model.getBodySet().get(body).getTransformInGround(state)
    p, r = t.p(), t.R()
    return [[r.get(i, j) for j in range(3)] + [p.get(i)] for i in range(3)]


def main(model_path, motion_path, loads_path, out_path):
    model = osim.Model(model_path)
    state = model.initSystem()
    motion = osim.Storage(motion_path)
    model.getSimbodyEngine().convertDegreesToRadians(motion)
    labels = motion.getColumnLabels()
    names = [labels.get(i) for i in range(1, labels.getSize())]
    coordinates = model.getCoordinateSet()
    poses = {"calcn_r": [], "calcn_l": []}
    for k in range(motion.getSize()):
        row = motion.getStateVector(k).getData()
        for i, name in enumerate(names):
            coordinates.get(name).setValue(state, row.get(i), False)
        model.realizePosition(state)
        for body in poses:
            poses[body].append(_pose(model, state, body))
    results = Path(out_path).parent / "id"
    tool = osim.InverseDynamicsTool()
    tool.setModel(model)
    tool.setCoordinatesFileName(motion_path)
    tool.setExternalLoadsFileName(loads_path)
    tool.setStartTime(motion.getFirstTime())
    tool.setEndTime(motion.getLastTime())
    tool.setResultsDir(str(results))
    tool.setOutputGenForceFileName("inverse_dynamics.sto")
    tool.setLowpassCutoffFrequency(-1)
    ran = bool(tool.run())
    table = osim.TimeSeriesTable(str(results / "inverse_dynamics.sto"))
    forces = {label: list(table.getDependentColumn(label).to_numpy())
              for label in table.getColumnLabels()}
    Path(out_path).write_text(json.dumps({"poses": poses, "id_ran": ran, "id": forces}))


if __name__ == "__main__":
    main(*sys.argv[1:5])
