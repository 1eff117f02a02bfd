"""``exotraj design``: the robust primary-loop controller of one patient, verified, as files.

``add_design_parser(subparsers)`` adds the command; the lead's ``exotraj/cli.py`` wires it.
Exit codes: 0 the design verifies; 1 it was computed but fails a verification (unstable over
the inertia spread, a pole too fast for 1 kHz, the discrete loop off by more than 5 %); 2 bad
input (the message names the option, the value and what is allowed). Progress goes to stderr.

Files, written atomically in ``--out`` (default ``out/design_<form>``): ``controller.npz`` and
``controller.json`` (continuous and 1 kHz discrete A, B, C, D; input and output names; the
plant and the requirements; gamma and the verified norms), Fig. 8-11 as PNG, ``report.md``;
beside them the inhibited design of [0117] (``controller_inhibited.npz`` / ``.json``: k_o x
``--inhibited-stiffness-factor`` (3), beta_o x its square root, designed and verified the same
way; a failed verification of it exits 1 too; ``--no-inhibited-design`` skips it).
``--schedule-exercise NAME`` designs a posture schedule instead (``schedule_command``).
Every design runs the balanced truncation of the full-order controller and the fixed-structure
NLP and keeps the verified one with the smaller norm; ``--no-nlp`` keeps the truncation only
(seconds, ~1.2 x gamma_opt). The files are written by ``exotraj.design.folder``, the report
text by ``exotraj.export.design_report``.
"""

from __future__ import annotations

import argparse
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np

from exotraj.cli.common import (
    EXIT_INVALID,
    ExotrajUsageError,
    per_joint,
    say,
    verification_exit,
)
from exotraj.cli.device_option import add_device_argument, load_device_option
from exotraj.errors import ExotrajError
from exotraj.jsonio import dumps_strict

__all__ = ["add_design_parser", "run_design"]

_say = partial(say, "design")

PLANES = ("sagittal", "frontal")
FORMS = ("admittance", "impedance")


def add_design_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``design`` to ``subparsers`` (from ``ArgumentParser.add_subparsers``)."""
    p = subparsers.add_parser(
        "design", help="design and verify the robust primary-loop controller (H-infinity, 1 kHz)"
    )
    p.add_argument("--plane", choices=PLANES, default="sagittal")
    p.add_argument(
        "--form",
        choices=FORMS,
        default="admittance",
        help="Fig. 6 admittance or Fig. 7 impedance extended system",
    )
    p.add_argument(
        "--stiffness-nm-rad",
        type=float,
        nargs="+",
        default=[150.0],
        help="desired stiffness k_o [N m/rad]: one value or one per joint",
    )
    p.add_argument(
        "--viscosity-nms-rad",
        type=float,
        nargs="+",
        default=[30.0],
        help="desired viscosity beta_o [N m s/rad]: one value or one per joint",
    )
    p.add_argument("--height-m", type=float, default=1.75, help="patient height [m]")
    p.add_argument("--mass-kg", type=float, default=75.0, help="patient mass [kg]")
    p.add_argument(
        "--posture-deg",
        type=float,
        nargs=3,
        default=None,
        metavar=("ANKLE", "KNEE", "HIP"),
        help="design posture: ankle_pitch, knee_pitch, hip_pitch [deg] (default standing, 0 0 "
        "0; e.g. 25 -100 120, the seated squat, for the sit-stand exercises); --plane frontal: "
        "stance ankle roll, stance hip roll, free hip roll [deg], the start of the balanced "
        "single-stance posture (default weight_shift's, 8 -8 8)",
    )
    p.add_argument(
        "--inhibited-stiffness-factor",
        type=float,
        default=3.0,
        metavar="F",
        help="the inhibited design of [0117], written beside the nominal one as "
        "controller_inhibited.npz/.json: k_o x F, beta_o x sqrt(F) (F > 1; default 3)",
    )
    p.add_argument(
        "--no-inhibited-design",
        action="store_true",
        help="do not design the inhibited variant (the inhibitor then ramps the EMG input)",
    )
    p.add_argument(
        "--schedule-exercise",
        default=None,
        metavar="EXERCISE",
        help="design at every distinct keyframe posture of this shipped sagittal exercise, "
        "with its compliance and patient, measure the schedule's coverage along its planned "
        "reference, and write the posture-scheduled controller (schedule.json + one folder "
        "per posture) for `exotraj simulate|check --controller DIR`",
    )
    p.add_argument("--schedule-protocol", type=Path, default=None, metavar="FILE",
                   help="the same for a sagittal protocol TOML file (the author's own)")
    p.add_argument("--order", type=int, default=12, help="controller order (<= 12 for 1 kHz)")
    p.add_argument(
        "--no-nlp",
        action="store_true",
        help="skip the fixed-structure CasADi/Ipopt NLP: balanced truncation of the full-order "
        "controller only (fast, ~1.2 x gamma_opt; sagittal only). By default both run and the "
        "verified one with the smaller norm is kept",
    )
    p.add_argument(
        "--out", type=Path, default=None, help="output folder (default out/design_<form>)"
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_device_argument(p)
    p.set_defaults(run=run_design)
    return p


def _error(message: str) -> int:
    print(f"exotraj design: error: {message}", file=sys.stderr)
    return EXIT_INVALID


def _check_sagittal_args(args: argparse.Namespace) -> str | None:
    """The message of an invalid sagittal option, or None."""
    factor = args.inhibited_stiffness_factor
    if not args.no_inhibited_design and not (np.isfinite(factor) and factor > 1):
        return (
            f"--inhibited-stiffness-factor {factor:g}: expected a factor > 1 (the inhibited "
            "admittance is stiffer), or --no-inhibited-design"
        )
    if not 2 <= args.order <= 12 or args.order % 2:
        return (
            f"--order {args.order}: expected an even order 2..12 (2x2 blocks; at most 12 "
            "states run at 1 kHz)"
        )
    return None


def run_design(args: argparse.Namespace) -> int:
    """The ``design`` command; see the module docstring for the exit codes."""
    from exotraj.cli.common import check_exercise_name

    if args.schedule_exercise is not None:  # a name; a file is --schedule-protocol
        check_exercise_name(args.schedule_exercise, "--schedule-exercise", "--schedule-protocol")
    if args.plane == "frontal":
        if args.no_nlp:
            return _error(
                "--no-nlp with --plane frontal: the frontal design always runs the NLP; drop "
                "--no-nlp"
            )
        if args.schedule_protocol is not None:
            return _error(
                f"--schedule-protocol {args.schedule_protocol} with --plane frontal: the frontal "
                "schedule is of a shipped frontal exercise (--schedule-exercise weight_shift or "
                "step_machine)"
            )
        from exotraj.cli.design_frontal import run_frontal_design

        return run_frontal_design(args)
    try:  # called by main (which maps the usage error to exit 2) or by itself
        k = per_joint(args.stiffness_nm_rad, "--stiffness-nm-rad", 3)
        b = per_joint(args.viscosity_nms_rad, "--viscosity-nms-rad", 3)
    except ExotrajUsageError as err:
        return _error(str(err))
    problem = _check_sagittal_args(args)
    if problem is not None:
        return _error(problem)
    if args.schedule_exercise is not None or args.schedule_protocol is not None:
        from exotraj.cli.design_schedule import run_schedule

        return run_schedule(args)
    from exotraj.cli.common import claim_output

    out = args.out or Path("out") / f"design_{args.form}"
    target = claim_output(args, out)
    t0 = time.perf_counter()
    try:
        nominal, stiff = _design_pair(args, k, b)
    except ExotrajError as err:
        return _error(str(err))
    summary, stiff_summary, problems = _summaries(args, k, b, nominal, stiff, t0)
    _write_design_folder(target, out, nominal, stiff, (summary, stiff_summary), problems, args)
    summary["total_time_s"] = time.perf_counter() - t0
    result = nominal[1]
    if args.json:
        print(dumps_strict(summary, indent=2))
    else:
        print(
            f"design {args.form}: verified norm {result.hinf_norm:.4f} (full order "
            f"{result.reference_gamma:.4f}), {result.controller_order} states, fastest pole "
            f"{result.max_controller_pole_rad_s:.1f} rad/s, {summary['total_time_s']:.2f} s "
            f"-> {out}"
        )
    return verification_exit(problems)


def _design_pair(args: argparse.Namespace, k: np.ndarray, b: np.ndarray) -> tuple:
    """((system, result, tried), stiff): the nominal design and the inhibited one of [0117]
    ((system, result, design time [s]), or None with --no-inhibited-design)."""
    from exotraj.design.pipeline import build_system, design_controller, prepare_sagittal

    _say(f"linearizing the patient ({args.height_m} m, {args.mass_kg} kg) in the device")
    posture = None if args.posture_deg is None else np.radians(args.posture_deg)
    exo = load_device_option(args)
    problem = prepare_sagittal(args.height_m, args.mass_kg, k, b, args.form, posture, exo)
    system = build_system(problem, args.form)
    with_nlp = not args.no_nlp
    result, tried = design_controller(system, args.order, None, _say, with_nlp)
    if args.no_inhibited_design:
        return (system, result, tried), None
    factor = args.inhibited_stiffness_factor
    _say(f"the inhibited design ([0117]): k_o x {factor:g}, beta_o x {np.sqrt(factor):.4g}")
    t_stiff = time.perf_counter()
    s_problem = prepare_sagittal(
        args.height_m, args.mass_kg, k * factor, b * np.sqrt(factor), args.form, posture, exo
    )
    s_system = build_system(s_problem, args.form)
    s_result, _ = design_controller(s_system, args.order, None, _say, with_nlp)
    return (system, result, tried), (s_system, s_result, time.perf_counter() - t_stiff)


def _verified(system, result) -> tuple[np.ndarray, list[str]]:
    """(achieved DC admittance [rad/(N m)], verification problems) of a design."""
    from exotraj.design.pipeline import check_design
    from exotraj.design.sagittal.responses import dc_admittance

    return dc_admittance(system, (result.A, result.B, result.C, result.D)), check_design(result)


#: The inhibited design's keys repeated in the nominal summary's ``inhibited_design``.
_INHIBITED_KEYS = (
    "hinf_norm",
    "hinf_norm_discrete",
    "reference_gamma",
    "dc_admittance_rad_per_nm",
    "desired_dc_admittance_rad_per_nm",
    "stable_over_inertia_spread",
    "design_time_s",
    "verification_problems",
)


def _summaries(args, k, b, nominal, stiff, t0: float) -> tuple[dict, dict | None, list[str]]:
    """(summary, inhibited summary or None, every verification problem) of the pair."""
    from exotraj.design.folder import INHIBITED_FILES, summarize_design

    system, result, _ = nominal
    dc, problems = _verified(system, result)
    summary = summarize_design(system, result, dc, problems, time.perf_counter() - t0)
    if stiff is None:
        return summary, None, problems
    factor = args.inhibited_stiffness_factor
    s_system, s_result, s_time = stiff
    s_dc, s_problems = _verified(s_system, s_result)
    stiff_summary = summarize_design(s_system, s_result, s_dc, s_problems, s_time) | {
        "inhibited": {
            "stiffness_factor": factor,
            "viscosity_factor": float(np.sqrt(factor)),
            "nominal_stiffness_nm_rad": k.tolist(),
            "nominal_viscosity_nms_rad": b.tolist(),
        }
    }
    summary["inhibited_design"] = {key: stiff_summary[key] for key in _INHIBITED_KEYS} | {
        "stiffness_factor": factor,
        "files": list(INHIBITED_FILES),
    }
    return summary, stiff_summary, problems + [f"inhibited design: {x}" for x in s_problems]


def _write_design_folder(target, out: Path, nominal, stiff, summaries: tuple, problems,
                         args: argparse.Namespace) -> None:
    """The design's files, figures, report.md and the device it was designed for
    (``device.toml``), atomically in ``out`` (``target``: its ``OutputTarget``, claimed
    before the design)."""
    from exotraj.cli.common import writing
    from exotraj.cli.device_option import record_device
    from exotraj.design.folder import write_controller
    from exotraj.export.design_report import design_report, inhibited_report
    from exotraj.plots.sagittal.design import plot_design

    system, result, tried = nominal
    _say(f"writing {out}")
    summary, stiff_summary = summaries
    with writing(target) as tmp:
        summary["device"] = record_device(tmp, args, load_device_option(args))
        if stiff_summary is not None:
            stiff_summary["device"] = summary["device"]
        write_controller(tmp, system, result, summary)
        plot_design(system, (result.A, result.B, result.C, result.D), tmp)
        dc = np.array(summary["dc_admittance_rad_per_nm"])
        report = design_report(system, result, dc, problems, tried, summary)
        if stiff is not None and stiff_summary is not None:
            write_controller(tmp, stiff[0], stiff[1], stiff_summary, "controller_inhibited")
            report += inhibited_report(stiff_summary)
        (tmp / "report.md").write_text(report)
