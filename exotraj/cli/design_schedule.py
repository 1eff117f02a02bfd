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
import json
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np

from exotraj.cli.common import EXIT_FAILED, EXIT_INVALID, EXIT_OK, say
from exotraj.errors import ExotrajError

__all__ = ["run_schedule"]

_say = partial(say, "design")



def _error(message: str) -> int:
    print(f"exotraj design: error: {message}", file=sys.stderr)
    return EXIT_INVALID


def run_schedule(args: argparse.Namespace) -> int:
    """``exotraj design --schedule-exercise`` (module docstring)."""
    from exotraj.cli.common import claim_output
    from exotraj.design.sagittal.coverage import measure_coverage
    from exotraj.design.sagittal.family import design_posture_schedule
    from exotraj.model import Exoskeleton, build_urdf, robot_from_xml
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
    exo = Exoskeleton()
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
    target = claim_output(args, args.out or Path("out") / f"schedule_{name}")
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
        )
        _say(f"{len(schedule.points)} designs in {schedule.total_time_s:.2f} s; coverage")
        plan = plan_protocol(protocol, patient, exo)
        coverage = measure_coverage(schedule, robot, plan.time_s, plan.angle_rad)
    except ExotrajError as err:
        return _error(str(err))
    problems = _problems(schedule, coverage)
    summary = _summary(name, schedule, coverage, problems, time.perf_counter() - t0)
    out = args.out or Path("out") / f"schedule_{name}"
    _write(out, schedule, summary, target)
    summary["total_time_s"] = time.perf_counter() - t0
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(
            f"schedule {name}: {len(schedule.points)} designs on {schedule.joint_name} "
            f"{np.degrees(schedule.node_rad).round(1).tolist()} deg, blend margin "
            f"{coverage.blend_margin_rad_s:.2f} rad/s, Floquet exponent "
            f"{coverage.exercise_floquet_exponent_per_s:.2f} 1/s (stable up to "
            f"{coverage.max_stable_speedup:g}x the exercise's speed), "
            f"{summary['total_time_s']:.2f} s -> {out}"
        )
    for line in problems:
        print(f"exotraj design: verification failed: {line}", file=sys.stderr)
    return EXIT_FAILED if problems else EXIT_OK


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


def _write(out: Path, schedule, summary: dict, target) -> None:
    from exotraj.cli.common import writing
    from exotraj.design.folder import summarize_design as design_summary
    from exotraj.design.folder import write_controller as _write_controller

    _say(f"writing {out}")
    with writing(target) as tmp:
        for i, p in enumerate(schedule.points):
            folder = tmp / f"posture_{i}"
            folder.mkdir()
            doc = design_summary(
                p.system, p.result, p.dc_admittance_rad_per_nm, list(p.problems), p.design_time_s
            )
            _write_controller(folder, p.system, p.result, doc)
            if schedule.inhibited:
                s = schedule.inhibited[i]
                stiff = design_summary(
                    s.system,
                    s.result,
                    s.dc_admittance_rad_per_nm,
                    list(s.problems),
                    s.design_time_s,
                ) | {
                    "inhibited": {
                        "stiffness_factor": float(s.stiffness_nm_rad[0] / p.stiffness_nm_rad[0]),
                        "nominal_stiffness_nm_rad": p.stiffness_nm_rad.tolist(),
                    }
                }
                _write_controller(folder, s.system, s.result, stiff, "controller_inhibited")
        (tmp / "schedule.json").write_text(json.dumps(summary, indent=1))
        (tmp / "report.md").write_text(_report(summary))


def _row(n: dict) -> str:
    held = ", ".join(
        f"{np.degrees(a):.1f}..{np.degrees(b):.1f}" for a, b in n["stable_scheduling_ranges_rad"]
    )
    ok = "ok" if not n["verification_problems"] else "FAILS"
    return (
        f"| {n['folder']} | {np.degrees(n['posture_rad']).round(1).tolist()} | "
        f"{n['hinf_norm']:.4f} | {n['design_time_s']:.2f} | {held or 'none'} | "
        f"{n['stable_fraction_of_exercise']:.0%} | {ok} |"
    )


def _report(s: dict) -> str:
    c = s["coverage"]
    rows = "\n".join(_row(n) for n in s["nodes"])
    floquet = ", ".join(
        f"{x:g}x: {e:+.2f}" for x, e in zip(c["speedups"], c["floquet_exponent_per_s"], strict=True)
    )
    status = (
        "passes"
        if not s["verification_problems"]
        else "FAILS: " + "; ".join(s["verification_problems"])
    )
    return f"""# exotraj design --schedule-exercise {s["exercise"]}

Verification: {status}.

Scheduling joint {s["scheduling_joint"]} (measured angle), piecewise-linear weights between
the design postures, weight slope at most {s["max_weight_slope_per_rad"]:.3f} 1/rad.

| design | posture [deg] | verified norm | design time [s] | {s["scheduling_joint"]} range held \
alone [deg] | share of the exercise | verification |
| --- | --- | --- | --- | --- | --- | --- |
{rows}

Coverage along the planned reference ({c["samples"]} frozen linearizations): union of the
designs covers the exercise: {c["union_covers"]}; the blend that runs is stable at every
posture: {c["blend_stable"]} (margin {c["blend_margin_rad_s"]:.3f} rad/s). Floquet exponent
of the blended loop [1/s] with the exercise run faster by: {floquet}; stable up to
{c["max_stable_speedup"]:g}x.

Times: {s["designs_time_s"]:.2f} s for the designs (max {s["design_time_per_design_s"]["max"]:.2f}
s per design), {s["schedule_time_s"]:.2f} s with the plan and the coverage.
"""
