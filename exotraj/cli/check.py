"""The ``exotraj check`` command: every shipped exercise that has the scenario (or the named
ones), sagittal and frontal, each run with postural control and checked by the three checks of
``exotraj.checks`` (frontal: equilibrium over the stance foot by COG and capture point, joint
ranges, torques).

``add_check_parser(subparsers)`` adds it to an ``argparse`` sub-parser set with
``run=run_check``; ``run_check(args)`` prints one progress line per exercise on stderr and the
table (or one JSON object with ``--json``), optionally writes JUnit XML (``--junit``), and
returns the exit code of ``command_arguments``: 0 every exercise passed, 1 one failed, 2
invalid input. Besides the options of both commands (``command_arguments``; ``--controller``
and ``--ankle`` in ``controller_options``): ``--exercise`` (repeatable) and ``--junit``. With a
frontal ``--controller`` design only the frontal exercises run; with a sagittal one, naming a
frontal exercise is invalid input.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from exotraj.checks.report import ExerciseReport, format_table, write_junit
from exotraj.checks.run import simulate_and_check
from exotraj.cli.controller_options import (
    load_controller,
    load_frontal_design,
    note_compliance,
    reject_ankle,
    resolve_ankle,
)
from exotraj.cli.options import (
    EXIT_FAILED,
    EXIT_OK,
    SimulationInputError,
    add_common_arguments,
    list_scenarios_of,
    load_exercise_for,
    resolve_patient,
    resolve_scenario,
)
from exotraj.jsonio import dumps_strict
from exotraj.model import Exoskeleton
from exotraj.protocol import find_exercise, list_exercises, load_protocol
from exotraj.simulation.sagittal.scenarios import ScenarioOptions, scenario_applies
from exotraj.simulation.sagittal.simulator import SimulationSettings

__all__ = [
    "add_check_parser",
    "run_check",
]


def run_check(args: argparse.Namespace) -> int:
    """``exotraj check`` (module docstring)."""
    from exotraj.checks.run import check_frontal

    exo = Exoskeleton()
    scenario = resolve_scenario(args.scenario)
    if args.exercise:
        protocols = [load_exercise_for(name, scenario, exo) for name in args.exercise]
    else:  # every shipped exercise of a plane that has this scenario, where it applies
        protocols = [p for p in (load_protocol(find_exercise(n), exo) for n, _ in list_exercises())
                     if scenario in list_scenarios_of(p.plane)
                     and (p.plane == "frontal" or scenario_applies(scenario, p))]
    if args.exercise:
        reject_ankle(args, [p.name for p in protocols if p.plane != "frontal"])
    settings = SimulationSettings(posture_control=True, inhibitor=not args.no_inhibitor)
    frontal = [p.name for p in protocols if p.plane == "frontal"]
    sagittal = [p.name for p in protocols if p.plane != "frontal"]
    designed = load_frontal_design(args, frontal if args.exercise else [],
                                   sagittal if args.exercise else [])
    if designed is not None:  # a frontal design: the frontal exercises only
        protocols = [p for p in protocols if p.plane == "frontal"]
    loaded = None if designed is not None else load_controller(args)
    if loaded is not None and args.exercise and frontal:
        raise SimulationInputError(
            f"--controller {args.controller}: a designed sagittal controller cannot run "
            f"the frontal exercises {', '.join(frontal)}"
        )
    reports: list[ExerciseReport] = []
    for i, protocol in enumerate(protocols, 1):
        patient = resolve_patient(protocol, args)
        start = time.perf_counter()
        if protocol.plane == "frontal":
            _, report = check_frontal(protocol, patient, scenario,
                                      inhibitor=not args.no_inhibitor, exoskeleton=exo, seed=0,
                                      ankle="passive" if designed else resolve_ankle(args),
                                      designed=designed)
        else:
            if loaded is not None:
                note_compliance(loaded.design, protocol)
            _, _, report, _ = simulate_and_check(
                protocol,
                patient,
                scenario,
                None,
                settings,
                ScenarioOptions(),
                exo,
                None if loaded is None else loaded.runner,
                None if loaded is None else loaded.inhibited,
            )
        reports.append(report)
        margin = report.checks[0].value
        print(
            f"[{i}/{len(protocols)}] {protocol.name} / {scenario}: "
            f"{'PASS' if report.passed else 'FAIL'} (margin {margin * 1000:.1f} mm, "
            f"{time.perf_counter() - start:.1f} s)",
            file=sys.stderr,
            flush=True,
        )
    if args.junit:
        write_junit(reports, args.junit)
    passed = all(r.passed for r in reports)
    if args.json:
        print(dumps_strict({"passed": passed, "results": [r.to_json() for r in reports]}))
    else:
        print(format_table(reports))
    return EXIT_OK if passed else EXIT_FAILED


def add_check_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``check`` to ``subparsers`` (from ``ArgumentParser.add_subparsers``)."""
    parser = subparsers.add_parser(
        "check",
        help="simulate every shipped exercise (sagittal and frontal) in closed loop and check "
        "the equilibrium (ZMP region; frontal: COG and capture point), joint and torque limits",
    )
    parser.add_argument(
        "--exercise",
        action="extend",
        nargs="+",
        default=None,
        help="exercises to check (repeatable; default: every shipped exercise that has the "
        "scenario)",
    )
    add_common_arguments(parser)
    parser.add_argument("--junit", type=Path, default=None, help="write JUnit XML here")
    parser.set_defaults(run=run_check)
    return parser
