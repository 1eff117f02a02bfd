"""``exotraj design --schedule-exercise NAME``: the posture-scheduled controller of an exercise.

One design per distinct keyframe posture of the shipped sagittal exercise NAME, with the
exercise's compliance (k_o, beta_o per joint) and patient (``--height-m`` / ``--mass-kg``),
each verified like ``exotraj design`` (and its inhibited variant unless
``--no-inhibited-design``); then the coverage along the exercise's planned reference
(``exotraj.design.sagittal.coverage``): the scheduling-angle range each design holds alone,
whether the union covers the exercise, whether the blend that runs is frozen-stable everywhere, its
Floquet exponent at the exercise's speed and the largest speed-up that keeps it negative.

Files, written atomically in ``--out`` (default ``out/schedule_<exercise>``):
``posture_<i>/controller.npz`` + ``.json`` (and ``controller_inhibited.*``) per node, in the
order of the scheduling angle; ``schedule.json`` (nodes, scheduling joint, coverage, times);
``report.md``. Exit codes as ``exotraj design``: 1 if a design or the coverage fails.
"""

from __future__ import annotations

import argparse
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np

from exotraj.cli.common import EXIT_INVALID, say, verification_exit
from exotraj.errors import ExotrajError, InfeasiblePlan
from exotraj.jsonio import dumps_strict

__all__ = ["run_schedule"]

_say = partial(say, "design")


def _error(message: str) -> int:
    print(f"exotraj design: error: {message}", file=sys.stderr)
    return EXIT_INVALID


def run_schedule(args: argparse.Namespace) -> int:
    """``exotraj design --schedule-exercise`` (module docstring)."""
    from exotraj.cli.common import claim_output
    from exotraj.cli.device_option import load_device_option
    from exotraj.design.sagittal.coverage import measure_coverage
    from exotraj.design.sagittal.family import design_posture_schedule
    from exotraj.model import build_urdf, robot_from_xml
    from exotraj.protocol import find_exercise, load_protocol
    from exotraj.reference.plan import patient_for, plan_protocol

    if (args.schedule_exercise is None) == (args.schedule_protocol is None):
        return _error("give one of --schedule-exercise NAME or --schedule-protocol FILE")
    name = args.schedule_exercise or str(args.schedule_protocol)
    path = args.schedule_protocol if args.schedule_exercise is None else find_exercise(name)
    if args.posture_deg is not None:
        return _error(
            f"--posture-deg {' '.join(f'{v:g}' for v in args.posture_deg)} with "
            f"--schedule-exercise {name}: the schedule designs at the exercise's own keyframes; "
            "give one of the two"
        )
    exo = load_device_option(args)
    try:
        protocol = load_protocol(path, exo)
    except ExotrajError as err:
        return _error(f"--schedule-exercise {name}: {err}")
    name = protocol.name
    if protocol.plane != "sagittal":
        return _error(
            f"--schedule-exercise {name}: a {protocol.plane} exercise; expected a sagittal one "
            "(the posture schedule is of the sagittal design)"
        )
    factor = None if args.no_inhibited_design else args.inhibited_stiffness_factor
    out = args.out or Path("out") / f"schedule_{name}"
    target = claim_output(args, out)
    t0 = time.perf_counter()
    try:
        patient = patient_for(protocol, args.height_m, args.mass_kg)
        robot = robot_from_xml(build_urdf("sagittal", patient, exo).xml, "sagittal")
        k, beta = protocol.stiffness_nm_rad, protocol.viscosity_nms_rad
        _say(
            f"{name}: designs at its keyframe postures for {patient.height_m:g} m / "
            f"{patient.mass_kg:g} kg, k_o {np.asarray(k).tolist()} N m/rad, beta_o "
            f"{np.asarray(beta).tolist()} N m s/rad"
        )
        schedule = design_posture_schedule(
            robot,
            patient.mass_kg,
            protocol.keyframes_rad,
            k,
            beta,
            args.form,
            args.order,
            factor,
            not args.no_nlp,
            exo.motor_time_constant_s,
        )
        _say(f"{len(schedule.points)} designs in {schedule.total_time_s:.2f} s; coverage")
        plan = plan_protocol(protocol, patient, exo)
        coverage = measure_coverage(schedule, robot, plan.time_s, plan.angle_rad,
                                    motor_time_constant_s=exo.motor_time_constant_s)
    except InfeasiblePlan:
        raise  # the job ran and failed: main's exit 1, not invalid input
    except ExotrajError as err:
        return _error(str(err))
    problems = _problems(schedule, coverage)
    summary = _summary(name, schedule, coverage, problems, time.perf_counter() - t0)
    _write(target, out, schedule, summary, (args, exo))
    summary["total_time_s"] = time.perf_counter() - t0
    if args.json:
        print(dumps_strict(summary, indent=2))
    else:
        print(
            f"schedule {name}: {len(schedule.points)} designs on {schedule.joint_name} "
            f"{np.degrees(schedule.node_rad).round(1).tolist()} deg, blend margin "
            f"{coverage.blend_margin_rad_s:.2f} rad/s, Floquet exponent "
            f"{coverage.exercise_floquet_exponent_per_s:.2f} 1/s (stable up to "
            f"{coverage.max_stable_speedup:g}x the exercise's speed), "
            f"{summary['total_time_s']:.2f} s -> {out}"
        )
    return verification_exit(problems)


def _problems(schedule, coverage) -> list[str]:
    problems = []
    for i, p in enumerate(schedule.points):
        problems += [f"posture_{i}: {line}" for line in p.problems]
    for i, p in enumerate(schedule.inhibited):
        problems += [f"posture_{i} inhibited: {line}" for line in p.problems]
    if not coverage.union_covers:
        problems.append("some postures of the exercise are held by no design alone")
    if not coverage.blend_stable:
        worst = float(np.max(coverage.blended_abscissa_rad_s))
        problems.append(f"the blend is unstable at some posture (abscissa {worst:+.3g} rad/s)")
    elif not coverage.slow_enough:
        problems.append(
            f"the blended loop's Floquet exponent {coverage.exercise_floquet_exponent_per_s:+.3g}"
            " 1/s at the exercise's speed is not negative (scheduled too fast)"
        )
    return problems


def _node(i: int, schedule, coverage) -> dict:
    p = schedule.points[i]
    entry = {
        "folder": f"posture_{i}",
        "posture_rad": p.posture_rad.tolist(),
        "scheduling_angle_rad": float(p.posture_rad[schedule.joint_index]),
        "hinf_norm": p.result.hinf_norm,
        "dc_admittance_rad_per_nm": p.dc_admittance_rad_per_nm.tolist(),
        "design_time_s": p.design_time_s,
        "verification_problems": list(p.problems),
        "stable_scheduling_ranges_rad": coverage.stable_ranges_rad(i),
        "stable_fraction_of_exercise": float(np.mean(coverage.stable_mask[i])),
    }
    if schedule.inhibited:
        s = schedule.inhibited[i]
        entry["inhibited"] = {
            "hinf_norm": s.result.hinf_norm,
            "dc_admittance_rad_per_nm": s.dc_admittance_rad_per_nm.tolist(),
            "design_time_s": s.design_time_s,
            "verification_problems": list(s.problems),
        }
    return entry


def _summary(name, schedule, coverage, problems, elapsed) -> dict:
    times = [p.design_time_s for p in schedule.points + schedule.inhibited]
    return {
        "kind": "posture_schedule",
        "exercise": name,
        "scheduling_joint": schedule.joint_name,
        "node_angles_rad": schedule.node_rad.tolist(),
        "max_weight_slope_per_rad": schedule.max_weight_slope_per_rad,
        "nodes": [_node(i, schedule, coverage) for i in range(len(schedule.points))],
        "coverage": {
            "samples": len(coverage.time_s),
            "union_covers": coverage.union_covers,
            "blend_stable": coverage.blend_stable,
            "blend_margin_rad_s": coverage.blend_margin_rad_s,
            "speedups": coverage.speedups.tolist(),
            "floquet_exponent_per_s": coverage.floquet_exponent_per_s.tolist(),
            "max_stable_speedup": coverage.max_stable_speedup,
        },
        "design_time_per_design_s": {"max": max(times), "mean": float(np.mean(times))},
        "designs_time_s": schedule.total_time_s,
        "schedule_time_s": elapsed,
        "verification_problems": problems,
    }


def _write(target, out: Path, schedule, summary: dict, device: tuple) -> None:
    """The schedule's folder, its report and the device it was designed for (``device.toml``
    of ``device``, (args, exoskeleton))."""
    from exotraj.cli.common import writing
    from exotraj.cli.device_option import record_device
    from exotraj.design.folder import write_schedule
    from exotraj.export.design_report import schedule_report

    _say(f"writing {out}")
    with writing(target) as tmp:
        summary["device"] = record_device(tmp, *device)
        write_schedule(tmp, schedule, summary)
        (tmp / "report.md").write_text(schedule_report(summary))
