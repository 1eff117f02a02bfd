"""``--compiled controller`` of ``exotraj simulate`` (sagittal): the run's primary law built as
C with the system compiler (cached by hash, ``exotraj.control.compiled.build``), loaded with
``ctypes`` and stepped through the ``Controller`` seam in place of the Python law
(``exotraj.simulation.sagittal.compiled_law``); the run is then checked as any other.

Through the seam the law gets the estimator's, the inhibitor's and the postural loop's
outputs (``exotraj.control.interface``): its Python twin is ``DiscreteLaw`` through the same
seam, whose commands it equals to 1e-9 N m (tests/control/compiled/test_compiled_law.py). The
seam's feedforward is at theta_ref + delta without the compliant offset theta_o
(``DiscreteLaw``), so the run differs from the default (non-seam) Python run by that.
"""

from __future__ import annotations

import time
from typing import Any

from exotraj.checks.report import ExerciseReport, evaluate_run
from exotraj.model import Exoskeleton, Patient
from exotraj.protocol import Protocol
from exotraj.simulation.sagittal.result import SimulationResult
from exotraj.simulation.sagittal.scenarios import ScenarioOptions, build_problem
from exotraj.simulation.sagittal.simulator import SimulationSettings, simulate

__all__ = ["COMPILED_CHOICES", "run_sagittal", "simulate_compiled_and_check"]

#: What ``--compiled`` may compile: the primary law (the plant's right-hand side is not yet).
COMPILED_CHOICES = ("controller",)


def simulate_compiled_and_check(
    protocol: Protocol, patient: Patient, scenario: str, references: str | None,
    settings: SimulationSettings, options: ScenarioOptions, exoskeleton: Exoskeleton,
    controller: Any = None, inhibited_controller: Any = None,
) -> tuple[SimulationResult, ExerciseReport, dict[str, float], dict[str, object]]:
    """(result, report, timings [s], what ran) of one run with the compiled law (module
    docstring); the arguments as ``exotraj.checks.run.simulate_and_check``'s."""
    from exotraj.simulation.sagittal.compiled_law import compiled_law

    t0 = time.perf_counter()
    problem = build_problem(protocol, patient, scenario, references, options, exoskeleton)
    t1 = time.perf_counter()
    law = compiled_law(problem, settings, controller, inhibited_controller)
    t2 = time.perf_counter()
    result = simulate(problem, settings, controller=law)
    t3 = time.perf_counter()
    robot = problem.robot
    report = evaluate_run(result, robot.lower_rad, robot.upper_rad, robot.max_torque_nm, t3 - t0)
    compiled = {"library": str(law.library), "design_sha256": law.spec.design_hash,
                "plan_sha256": law.spec.plan_hash, "faults": len(law.faults)}
    return result, report, {"build_s": t1 - t0, "compile_s": t2 - t1,
                            "simulate_s": t3 - t2}, compiled


def run_sagittal(args: Any, protocol: Protocol, patient: Patient, scenario: str,
                 settings: SimulationSettings, options: ScenarioOptions,
                 exoskeleton: Exoskeleton, loaded: Any
                 ) -> tuple[SimulationResult, ExerciseReport, dict[str, float],
                            dict[str, object] | None]:
    """``exotraj simulate``'s sagittal run: ``simulate_and_check`` with the law of ``loaded``
    (a ``--controller`` folder, or None), or with ``--compiled`` the compiled twin above;
    (result, report, timings [s], what was compiled or None)."""
    from exotraj.checks.run import simulate_and_check

    runner = None if loaded is None else loaded.runner
    inhibited = None if loaded is None else loaded.inhibited
    if getattr(args, "compiled", None) is not None:
        return simulate_compiled_and_check(protocol, patient, scenario, args.references,
                                           settings, options, exoskeleton, runner, inhibited)
    _, result, report, timings = simulate_and_check(protocol, patient, scenario,
                                                    args.references, settings, options,
                                                    exoskeleton, runner, inhibited)
    return result, report, timings, None
