"""``exotraj simulate`` / ``exotraj check`` for the frontal exercises (weight_shift,
step_machine): the frontal closed loop of ``frontal_scenarios`` behind the same options,
outputs and exit codes as the sagittal one."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from exotraj import __version__
from exotraj.checks.frontal import evaluate_frontal_run
from exotraj.checks.report import ExerciseReport
from exotraj.export.atomic import atomic_directory
from exotraj.model import Exoskeleton, Patient, build_urdf, robot_from_xml
from exotraj.protocol import Protocol
from exotraj.simulation.frontal_scenarios import ANKLE_MODES, DEFAULT_ANKLE, simulate_frontal
from exotraj.simulation.frontal_scenarios import SCENARIOS as FRONTAL_SCENARIOS
from exotraj.simulation.frontal_simulator import FrontalResult

__all__ = [
    "ANKLE_MODES",
    "DEFAULT_ANKLE",
    "FRONTAL_SCENARIOS",
    "check_frontal",
    "write_frontal_simulation",
]


def check_frontal(protocol: Protocol, patient: Patient, scenario: str, *, inhibitor: bool,
                  exoskeleton: Exoskeleton, seed: int | None = None,
                  ankle: str = DEFAULT_ANKLE, designed=None
                  ) -> tuple[FrontalResult, ExerciseReport]:
    """Simulate ``scenario`` of a frontal protocol and check it (``seed``: the patient's EMG
    noise; None: none; ``ankle``: the stance ankle in single stance, one of ``ANKLE_MODES``,
    recorded in the report's ``ankle`` field; ``designed``: the frontal H-infinity design of
    ``exotraj.control.frontal_designed`` in single stance, with the passive ankle)."""
    start = time.perf_counter()
    result = simulate_frontal(protocol.name, scenario, patient, inhibitor=inhibitor, seed=seed,
                              exo=exoskeleton, ankle=ankle, designed=designed)
    robot = robot_from_xml(build_urdf(f"frontal_{protocol.stance or 'right'}", patient,
                                      exoskeleton).xml, "frontal")
    report = evaluate_frontal_run(result, robot.lower_rad, robot.upper_rad, robot.max_torque_nm,
                                  exoskeleton.footplate.frontal_half_width_m,
                                  time.perf_counter() - start)
    report.summary["ankle"] = ankle
    return result, report


def write_frontal_simulation(result: FrontalResult, out_dir: str | Path,
                             metadata: dict[str, object]) -> None:
    """simulation.csv/.npz, metadata.json and simulation.png of a frontal run, atomically."""
    from exotraj.plots.frontal_plot import plot_frontal

    cols = result.columns()
    names = list(cols)
    with atomic_directory(out_dir) as tmp:
        np.savetxt(tmp / "simulation.csv", np.column_stack([cols[c] for c in names]),
                   delimiter=",", header=",".join(names), comments="", fmt="%.9g")
        np.savez_compressed(tmp / "simulation.npz", **cols)
        meta = {"exotraj_version": __version__, "columns": names,
                "stance_codes": "0 double, 1 right, 2 left"} | metadata
        (tmp / "metadata.json").write_text(json.dumps(meta, indent=2, default=str) + "\n")
        plot_frontal(result, tmp / "simulation.png")
