"""The ``exotraj simulate`` and ``exotraj check`` commands (sagittal and frontal closed loops;
the frontal runs go through ``frontal_commands``).

``add_simulate_parser(subparsers)`` and ``add_check_parser(subparsers)`` add the two commands
to an ``argparse`` sub-parser set; each sets ``run=fn`` with ``fn(args) -> int``, the exit
code: 0 equilibrium kept and every check passed, 1 equilibrium lost or a check failed (the
files are still written, to look at), 2 invalid input. Invalid input raises an
``ExotrajError`` (the CLI prints it and exits 2), never an ``assert``.

- ``simulate``: one exercise + scenario in closed loop; writes simulation.csv/.npz,
  metadata.json and simulation.png atomically into ``--out`` (``out/<exercise>_<scenario>``).
- ``check``: every shipped exercise that has the scenario (or the named ones), with postural
  control, the three checks of ``exotraj.checks`` each (frontal: equilibrium over the stance
  foot by COG and capture point, joint ranges, torques); prints the table, optionally JSON and
  JUnit XML.
- ``--controller DIR`` (both): the sagittal runs use the controller ``exotraj design`` wrote in
  DIR (``exotraj.control.inhibited_pair.load_designed_pair``: with the inhibited design beside it,
  both run in parallel and the inhibitor's level blends their outputs) instead of the default
  law, with the design's compliance; a folder with ``schedule.json`` (``exotraj design
  --schedule-exercise``) runs as the posture-scheduled controller
  (``exotraj.control.scheduled``). A folder of ``exotraj design --plane frontal`` runs the
  frontal exercises with that design in single stance and the passive stance ankle
  (``exotraj.control.frontal_designed``); a design of the other plane than the exercise's is
  invalid input. A bad file is invalid input (exit 2).
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from exotraj.checks.report import ExerciseReport, evaluate_run, format_table, write_junit
from exotraj.control import DiscreteController
from exotraj.errors import ExotrajError
from exotraj.model import Exoskeleton, Patient
from exotraj.protocol import Protocol, find_exercise, list_exercises, load_protocol
from exotraj.simulation.references import REFERENCE_KINDS
from exotraj.simulation.result import SimulationResult
from exotraj.simulation.scenarios import SCENARIOS, ScenarioOptions, build_problem
from exotraj.simulation.simulator import (
    INHIBITED_STIFFNESS_FACTOR,
    SimulationProblem,
    SimulationSettings,
    simulate,
)

__all__ = [
    "EXIT_FAILED",
    "EXIT_INVALID",
    "EXIT_OK",
    "SimulationInputError",
    "add_check_parser",
    "add_simulate_parser",
    "load_exercise_for",
    "resolve_scenario",
    "run_check",
    "run_simulate",
    "sagittal_exercises",
    "simulate_and_check",
]

EXIT_OK, EXIT_FAILED, EXIT_INVALID = 0, 1, 2


class SimulationInputError(ExotrajError, ValueError):
    """An option of ``simulate`` / ``check`` is invalid (the message says what is allowed)."""


def _all_scenarios() -> list[str]:
    from exotraj.simulation.frontal_commands import FRONTAL_SCENARIOS

    return list(SCENARIOS) + [s for s in FRONTAL_SCENARIOS if s not in SCENARIOS]


def resolve_scenario(name: str) -> str:
    """``name`` if it is a scenario (of either plane), else SimulationInputError with a
    did-you-mean."""
    known = _all_scenarios()
    if name in known:
        return name
    close = difflib.get_close_matches(name, known, n=1, cutoff=0.5)
    hint = f' (did you mean "{close[0]}"?)' if close else ""
    raise SimulationInputError(
        f'--scenario "{name}" is unknown{hint}; sagittal scenarios: {", ".join(SCENARIOS)}; '
        f'frontal scenarios: {", ".join(_frontal_scenarios())}'
    )


def _frontal_scenarios() -> tuple[str, ...]:
    from exotraj.simulation.frontal_commands import FRONTAL_SCENARIOS

    return FRONTAL_SCENARIOS


def _scenarios_of(plane: str) -> tuple[str, ...]:
    return _frontal_scenarios() if plane == "frontal" else tuple(SCENARIOS)


def load_exercise_for(name: str, scenario: str, exoskeleton: Exoskeleton) -> Protocol:
    """The shipped exercise ``name``, checked to have ``scenario`` in its plane."""
    protocol = load_protocol(find_exercise(name), exoskeleton)
    allowed = _scenarios_of(protocol.plane)
    if scenario not in allowed:
        raise SimulationInputError(
            f'--scenario "{scenario}" is not a scenario of the {protocol.plane} exercise '
            f'"{name}"; its scenarios: {", ".join(allowed)}'
        )
    return protocol


def sagittal_exercises(exoskeleton: Exoskeleton) -> list[str]:
    """The names of the shipped sagittal exercises, sorted."""
    return [
        name
        for name, _ in list_exercises()
        if load_protocol(find_exercise(name), exoskeleton).plane == "sagittal"
    ]


def _patient(protocol: Protocol, args: argparse.Namespace) -> Patient:
    from exotraj.reference.plan import patient_for

    return patient_for(protocol, args.height_m, args.mass_kg)


def _options(args: argparse.Namespace) -> ScenarioOptions:
    return ScenarioOptions(
        push_nm=getattr(args, "push_nm", None),
        push_time_s=getattr(args, "push_time_s", None),
        push_joint=getattr(args, "push_joint", "ankle_pitch"),
        intention=getattr(args, "intention", "follow"),
    )


def simulate_and_check(
    protocol: Protocol,
    patient: Patient,
    scenario: str,
    references: str | None,
    settings: SimulationSettings,
    options: ScenarioOptions,
    exoskeleton: Exoskeleton,
    controller: DiscreteController | Any | None = None,
    inhibited_controller: DiscreteController | None = None,
) -> tuple[SimulationProblem, SimulationResult, ExerciseReport, dict[str, float]]:
    """Build, simulate and check one run: (problem, result, report, timings [s]).
    ``controller`` replaces the default primary law (e.g. ``load_designed_pair``'s nominal,
    with its ``inhibited_controller``, or a ``ScheduledController``)."""
    t0 = time.perf_counter()
    problem = build_problem(protocol, patient, scenario, references, options, exoskeleton)
    t1 = time.perf_counter()
    result = simulate(problem, settings, controller=controller,
                      inhibited_controller=inhibited_controller)
    t2 = time.perf_counter()
    robot = problem.robot
    report = evaluate_run(result, robot.lower_rad, robot.upper_rad, robot.max_torque_nm, t2 - t0)
    return problem, result, report, {"build_s": t1 - t0, "simulate_s": t2 - t1}


def _load_controller(args: argparse.Namespace) -> tuple[Any, Any, Any] | None:
    """(the controller, what was read, the inhibited variant or None) of ``--controller``, or
    None without it: a posture schedule (``schedule.json`` in the folder) as a
    ``ScheduledController`` (what was read: itself), else the design with its inhibited
    design if the folder has one (``load_designed_pair``)."""
    path = getattr(args, "controller", None)
    if path is None:
        return None
    from exotraj.control.designed import read_design
    from exotraj.control.inhibited_pair import load_designed_pair
    from exotraj.control.scheduled import is_schedule_folder, load_scheduled_controller

    if is_schedule_folder(path):
        scheduled = load_scheduled_controller(path)
        return scheduled, scheduled, None
    nominal, inhibited = load_designed_pair(path)
    return nominal, read_design(path), inhibited


def _nominal_design(loaded: Any) -> Any:
    """The (first) design of what ``_load_controller`` read: its compliance is the run's."""
    return loaded.designs[0] if hasattr(loaded, "designs") else loaded


def _inhibition_text(loaded: Any) -> str:
    if hasattr(loaded, "designs"):
        return (
            f"posture schedule of {len(loaded.designs)} designs from {loaded.source} "
            "(exotraj.control.scheduled: run in parallel, outputs blended by the measured "
            f"{SAGITTAL_SCHEDULING_NAMES[loaded.joint_index]} angle); the inhibitor "
            + ("blends each with its inhibited design" if loaded.inhibited
               else "ramps the EMG input (no inhibited designs)")
        )
    return ""


#: The sagittal model's joints (the scheduling joint is one of them).
SAGITTAL_SCHEDULING_NAMES = ("ankle_pitch", "knee_pitch", "hip_pitch")


def _designed_metadata(loaded: Any, protocol: Protocol, inhibited: bool = False
                       ) -> dict[str, object]:
    design = _nominal_design(loaded)
    same = bool(
        np.allclose(design.stiffness_nm_rad, protocol.stiffness_nm_rad)
        and np.allclose(design.viscosity_nms_rad, protocol.viscosity_nms_rad)
    )
    inhibition = (
        "the inhibitor blends it with the inhibited design beside it (controller_inhibited, "
        "run in parallel)" if inhibited else "the inhibitor ramps its EMG input (no stiff variant)"
    )
    return {
        "primary": _inhibition_text(loaded) or f"designed H-infinity controller from "
        f"{design.source} (exotraj.control.designed: EMG + joint feedback, theta_o = y_o / "
        f"(k_o + beta_o s)) + inverse-dynamics feedforward; {inhibition}",
        "design": {
            "form": design.form,
            "hinf_norm": design.hinf_norm,
            "states": design.n_states,
            "stiffness_nm_rad": design.stiffness_nm_rad.tolist(),
            "viscosity_nms_rad": design.viscosity_nms_rad.tolist(),
            "dc_admittance_rad_per_nm": design.dc_admittance_rad_per_nm.tolist(),
            "protocol_compliance_replaced": not same,
        }
        | (
            {
                "schedule": {
                    "scheduling_joint": SAGITTAL_SCHEDULING_NAMES[loaded.joint_index],
                    "node_angles_rad": loaded.node_rad.tolist(),
                    "postures_rad": [d.posture_rad.tolist() for d in loaded.designs],
                    "inhibited_designs": bool(loaded.inhibited),
                }
            }
            if hasattr(loaded, "designs")
            else {"inhibited_design": inhibited}
        ),
    }


def _compliance_note(loaded: Any, protocol: Protocol) -> None:
    design = _nominal_design(loaded)
    if not (
        np.allclose(design.stiffness_nm_rad, protocol.stiffness_nm_rad)
        and np.allclose(design.viscosity_nms_rad, protocol.viscosity_nms_rad)
    ):
        print(
            f"note: {protocol.name}: the designed controller's compliance (k_o "
            f"{design.stiffness_nm_rad.tolist()} N m/rad, beta_o "
            f"{design.viscosity_nms_rad.tolist()} N m s/rad) replaces the protocol's (k_o "
            f"{np.asarray(protocol.stiffness_nm_rad).tolist()}, beta_o "
            f"{np.asarray(protocol.viscosity_nms_rad).tolist()}); "
            "re-run `exotraj design` with --stiffness-nm-rad/--viscosity-nms-rad to match",
            file=sys.stderr,
        )


def _controller_metadata(settings: SimulationSettings) -> dict[str, object]:
    return {
        "primary": "default admittance law (exotraj.control.design_admittance_controller): "
        "EMG admittance + EMG cancellation + MIMO PD + inverse-dynamics feedforward",
        "admittance_design": dataclasses.asdict(settings.admittance),
        "postural_loop": dataclasses.asdict(settings.posture) if settings.posture_control else None,
        "estimator": {
            "jerk_psd": settings.estimator.jerk_psd,
            "com_noise_m": settings.estimator.com_noise_m,
            "zmp_noise_m": settings.estimator.zmp_noise_m,
        },
        "inhibitor": (
            dataclasses.asdict(settings.inhibition)
            | {"stiffness_factor": INHIBITED_STIFFNESS_FACTOR}
        )
        if settings.inhibitor
        else None,
        "sensor_noise": {
            "angle_rad": settings.angle_noise_rad,
            "velocity_rad_s": settings.velocity_noise_rad_s,
            "zmp_m": settings.zmp_noise_m,
        },
    }


def run_simulate(args: argparse.Namespace) -> int:
    """``exotraj simulate`` (module docstring)."""
    from exotraj.simulation.output import write_simulation

    exo = Exoskeleton()
    scenario = resolve_scenario(args.scenario)
    protocol = load_exercise_for(args.exercise, scenario, exo)
    patient = _patient(protocol, args)
    if protocol.plane != "frontal":
        _reject_ankle(args, [protocol.name])
    if protocol.plane == "frontal":
        designed = _frontal_design(args, [protocol.name])
        return _run_simulate_frontal(args, protocol, patient, scenario, exo, designed)
    _frontal_design(args, [], [protocol.name])
    loaded = _load_controller(args)
    if loaded is not None:
        _compliance_note(loaded[1], protocol)
    settings = SimulationSettings(
        posture_control=not args.no_posture_control, inhibitor=not args.no_inhibitor, seed=args.seed
    )
    out = args.out or Path("out") / f"{protocol.name}_{scenario}"
    if not args.json:
        print(
            f"simulating {protocol.name} / {scenario} for {patient.height_m:g} m / "
            f"{patient.mass_kg:g} kg ...",
            file=sys.stderr,
        )
    _, result, report, timings = simulate_and_check(
        protocol,
        patient,
        scenario,
        args.references,
        settings,
        _options(args),
        exo,
        None if loaded is None else loaded[0],
        None if loaded is None else loaded[2],
    )
    t0 = time.perf_counter()
    metadata: dict[str, object] = {
        "exercise": protocol.name,
        "scenario": scenario,
        "seed": args.seed,
        "options": {
            "references": result.references,
            "posture_control": settings.posture_control,
            "inhibitor": settings.inhibitor,
        }
        | dataclasses.asdict(_options(args)),
        "patient": {
            "height_m": patient.height_m,
            "mass_kg": patient.mass_kg,
            "sex": patient.sex,
            "table": patient.table,
        },
        "controller": _controller_metadata(settings)
        | ({} if loaded is None
           else _designed_metadata(loaded[1], protocol, loaded[2] is not None)),
        "checks": report.to_json()["checks"],
        "timings_s": timings,
    }
    write_simulation(result, out, metadata)
    timings["write_s"] = time.perf_counter() - t0
    summary = report.to_json() | {"out": str(out), "timings_s": timings}
    if args.json:
        print(json.dumps(summary))
    else:
        kept = (
            "kept"
            if result.equilibrium_kept
            else f"LOST {result.lost_direction} at {result.lost_at_s:.3f} s"
        )
        print(
            f"{protocol.name} / {scenario} ({result.references} references): equilibrium "
            f"{kept}; ZMP {result.zmp_min_m:+.4f}..{result.zmp_max_m:+.4f} m (margin "
            f"{result.zmp_margin_m * 1000:.1f} mm), RMS ZMP tracking "
            f"{result.zmp_rms_tracking_error_m * 1000:.1f} mm; "
            f"{result.real_time_factor:.1f}x real time"
        )
        for check in report.checks:
            print(f"  {'ok  ' if check.passed else 'FAIL'} {check.name}: {check.detail}")
        print(f"wrote {out}/ (simulation.csv, simulation.npz, metadata.json, simulation.png)")
    return EXIT_OK if report.passed else EXIT_FAILED


def _run_simulate_frontal(args: argparse.Namespace, protocol: Protocol, patient: Patient,
                          scenario: str, exo: Exoskeleton, designed: Any = None) -> int:
    """``exotraj simulate`` of a frontal exercise (``designed``: ``_frontal_design``'s)."""
    from exotraj.simulation.frontal_commands import check_frontal, write_frontal_simulation

    if args.no_posture_control or args.references not in (None, "planned"):
        raise SimulationInputError(
            "--no-posture-control and --references keyframe are sagittal options: in the "
            "frontal plane postural control is the dynamics' own stability ([0076])")
    out = args.out or Path("out") / f"{protocol.name}_{scenario}"
    if not args.json:
        print(f"simulating {protocol.name} / {scenario} (frontal) for {patient.height_m:g} m / "
              f"{patient.mass_kg:g} kg ...", file=sys.stderr)
    ankle = "passive" if designed is not None else _ankle(args)
    result, report = check_frontal(protocol, patient, scenario, inhibitor=not args.no_inhibitor,
                                   exoskeleton=exo, seed=args.seed, ankle=ankle,
                                   designed=designed)
    metadata: dict[str, object] = {
        "exercise": protocol.name, "scenario": scenario, "seed": args.seed,
        "options": {"inhibitor": not args.no_inhibitor, "binding": result.binding,
                    "ankle": ankle},
        "patient": {"height_m": patient.height_m, "mass_kg": patient.mass_kg,
                    "sex": patient.sex, "table": patient.table},
        "controller": "frontal: closed-chain inverse dynamics in double stance, gain-scheduled "
                      "LQR in single stance (exotraj.control.frontal_control; stance ankle "
                      f"{ankle} in single stance)" + ("" if designed is None else
                      f"; single stance: the frontal H-infinity design from "
                      f"{designed.design.source} (exotraj.control.frontal_designed)"),
        "checks": report.to_json()["checks"],
    }
    write_frontal_simulation(result, out, metadata)
    summary = report.to_json() | {"out": str(out)}
    if args.json:
        print(json.dumps(summary, default=str))
    else:
        kept = ("kept" if result.equilibrium_kept
                else f"LOST {result.lost_direction} at {result.lost_at_s:.3f} s")
        print(f"{protocol.name} / {scenario}: equilibrium {kept}; ZMP y "
              f"{result.zmp_min_m:+.4f}..{result.zmp_max_m:+.4f} m; switches at "
              f"{', '.join(f'{t:.3f}' for t in result.switch_times_s)} s")
        for check in report.checks:
            print(f"  {'ok  ' if check.passed else 'FAIL'} {check.name}: {check.detail}")
        print(f"wrote {out}/ (simulation.csv, simulation.npz, metadata.json, simulation.png)")
    return EXIT_OK if report.passed else EXIT_FAILED


def run_check(args: argparse.Namespace) -> int:
    """``exotraj check`` (module docstring)."""
    from exotraj.simulation.frontal_commands import check_frontal

    exo = Exoskeleton()
    scenario = resolve_scenario(args.scenario)
    if args.exercise:
        protocols = [load_exercise_for(name, scenario, exo) for name in args.exercise]
    else:  # every shipped exercise of a plane that has this scenario
        protocols = [p for p in (load_protocol(find_exercise(n), exo) for n, _ in list_exercises())
                     if scenario in _scenarios_of(p.plane)]
    if args.exercise:
        _reject_ankle(args, [p.name for p in protocols if p.plane != "frontal"])
    settings = SimulationSettings(posture_control=True, inhibitor=not args.no_inhibitor)
    frontal = [p.name for p in protocols if p.plane == "frontal"]
    sagittal = [p.name for p in protocols if p.plane != "frontal"]
    designed = _frontal_design(args, frontal if args.exercise else [],
                               sagittal if args.exercise else [])
    if designed is not None:  # a frontal design: the frontal exercises only
        protocols = [p for p in protocols if p.plane == "frontal"]
    loaded = None if designed is not None else _load_controller(args)
    if loaded is not None and args.exercise and frontal:
        raise SimulationInputError(
            f"--controller {args.controller}: a designed sagittal controller cannot run "
            f"the frontal exercises {', '.join(frontal)}"
        )
    reports: list[ExerciseReport] = []
    for i, protocol in enumerate(protocols, 1):
        patient = _patient(protocol, args)
        start = time.perf_counter()
        if protocol.plane == "frontal":
            _, report = check_frontal(protocol, patient, scenario,
                                      inhibitor=not args.no_inhibitor, exoskeleton=exo, seed=0,
                                      ankle="passive" if designed else _ankle(args),
                                      designed=designed)
        else:
            if loaded is not None:
                _compliance_note(loaded[1], protocol)
            _, _, report, _ = simulate_and_check(
                protocol,
                patient,
                scenario,
                None,
                settings,
                ScenarioOptions(),
                exo,
                None if loaded is None else loaded[0],
                None if loaded is None else loaded[2],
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
        print(json.dumps({"passed": passed, "results": [r.to_json() for r in reports]}))
    else:
        print(format_table(reports))
    return EXIT_OK if passed else EXIT_FAILED


def _frontal_design(args: argparse.Namespace, frontal: list[str],
                    sagittal: list[str] = ()) -> Any:
    """The frontal design of ``--controller`` (``frontal_designed.DesignedFrontal``), or None
    without it or for a sagittal design; invalid input: a sagittal design for the ``frontal``
    exercises, a frontal one for the ``sagittal`` exercises, or with ``--ankle actuated``."""
    path = getattr(args, "controller", None)
    if path is None:
        return None
    from exotraj.control.frontal_designed import (
        DesignedFrontal,
        design_plane,
        read_frontal_design,
    )

    plane = design_plane(path)
    if plane != "frontal":
        if frontal:
            raise SimulationInputError(
                f"--controller {path}: a designed {plane} controller cannot run the frontal "
                f"exercise(s) {', '.join(frontal)}: give the --out folder of `exotraj design "
                "--plane frontal`"
            )
        return None
    if sagittal:
        raise SimulationInputError(
            f"--controller {path}: a designed frontal controller (`exotraj design --plane "
            f"frontal`) cannot run the sagittal exercise(s) {', '.join(sagittal)}"
        )
    if getattr(args, "ankle", None) == "actuated":
        raise SimulationInputError(
            f"--controller {path} --ankle actuated: the frontal design runs with the passive "
            "stance ankle (it has no ankle motor); drop --ankle or give --ankle passive"
        )
    return DesignedFrontal(read_frontal_design(path))


def _ankle(args: argparse.Namespace) -> str:
    """The frontal stance ankle of ``--ankle`` (its default when not given)."""
    from exotraj.simulation.frontal_commands import DEFAULT_ANKLE

    return getattr(args, "ankle", None) or DEFAULT_ANKLE


def _reject_ankle(args: argparse.Namespace, sagittal: list[str]) -> None:
    """``--ankle`` names the frontal single stance's ankle: an error for sagittal exercises."""
    if getattr(args, "ankle", None) is not None and sagittal:
        raise SimulationInputError(
            f"--ankle {args.ankle}: the stance ankle option is for the frontal exercises "
            f"(weight_shift, step_machine), not the sagittal {', '.join(sagittal)}"
        )


def _add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scenario", default="nominal", help=f"one of {', '.join(SCENARIOS)} (default nominal)"
    )
    parser.add_argument(
        "--no-inhibitor", action="store_true", help="run without the inhibitor of [0117]"
    )
    parser.add_argument(
        "--height-m",
        type=float,
        default=None,
        help="patient height [m] (default: the protocol's, else 1.75)",
    )
    parser.add_argument(
        "--mass-kg",
        type=float,
        default=None,
        help="patient mass [kg] (default: the protocol's, else 75)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--ankle",
        choices=("actuated", "passive"),
        default=None,
        help="frontal exercises: the stance ankle roll in single stance, passive ([0074]: "
        "only the hips act) or actuated (default: actuated)",
    )
    parser.add_argument(
        "--controller",
        type=Path,
        default=None,
        help="primary law: the folder (or controller.npz/.json) written by `exotraj design` "
        "(default: the built-in admittance law; sagittal exercises only)",
    )


def add_simulate_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``simulate`` to ``subparsers`` (from ``ArgumentParser.add_subparsers``)."""
    parser = subparsers.add_parser("simulate", help="simulate one exercise in closed loop")
    parser.add_argument("--exercise", required=True, help="a shipped exercise (see `exotraj list`)")
    _add_common(parser)
    parser.add_argument(
        "--references",
        choices=REFERENCE_KINDS,
        default=None,
        help="joint references the primary loop follows (default planned; "
        "keyframe for chair_posture and wrong_references)",
    )
    parser.add_argument(
        "--no-posture-control",
        action="store_true",
        help="run without the postural-equilibrium loop",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of every noise generator")
    parser.add_argument(
        "--push-nm",
        type=float,
        default=None,
        help="bell amplitude of the push / ankle_push scenarios [N m]",
    )
    parser.add_argument(
        "--push-time-s",
        type=float,
        default=None,
        help="start of that bell [s] (default: 0.3 s into the first motion)",
    )
    parser.add_argument(
        "--push-joint", default="ankle_pitch", help="joint of the push scenario's external torque"
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="output folder (default out/<exercise>_<scenario>)"
    )
    parser.set_defaults(run=run_simulate)
    return parser


def add_check_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``check`` to ``subparsers`` (from ``ArgumentParser.add_subparsers``)."""
    parser = subparsers.add_parser(
        "check",
        help="simulate every sagittal exercise with "
        "postural control and check ZMP, joint and torque limits",
    )
    parser.add_argument(
        "--exercise",
        action="extend",
        nargs="+",
        default=None,
        help="exercises to check (repeatable; default: every shipped exercise that has the "
        "scenario)",
    )
    _add_common(parser)
    parser.add_argument("--junit", type=Path, default=None, help="write JUnit XML here")
    parser.set_defaults(run=run_check)
    return parser
