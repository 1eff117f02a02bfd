"""``exotraj design --plane frontal``: the Fig. 12 single-stance controller, verified, as files.

Called by ``commands.run_design``; the same exit codes (0 verified, 1 a verification fails,
2 bad input), the same files in ``--out`` (default ``out/design_frontal``): controller.npz and
controller.json (continuous and 1 kHz discrete A, B, C, D, the channel names, the plant, the
requirements, the norms), the frontal Fig. 8-11 as PNG, report.md; and the same ``--json``
keys, ``dc_admittance_rad_per_nm`` being the hips' (C_o -> hip angle at DC, desired 1 / k_o),
with the free foot's ``dc_foot_admittance_m_per_nm`` beside it.

Only the admittance form exists in the frontal plane ([0077]-[0082] describe no impedance
variant): ``--form impedance`` is refused (exit 2), so is ``--schedule-exercise`` with a
sagittal exercise. No inhibited ([0117]) frontal design is written: the frontal inhibitor of the
run-time loop freezes the compliance itself. ``--posture-deg`` gives the three roll angles
(stance ankle, stance hip, free hip) [deg] from which the balanced posture is sought.

``--schedule-exercise NAME`` with a frontal exercise writes a posture schedule of its single
stance: the design at the lift-off posture (controller.npz / .json, as above, its ``--json``
summary) and, in ``hold/``, the same design at the exercise's lifted hold
(``frontal_pipeline.lifted_hold_posture``; weight_shift: the hips 0.3 rad away, where the
lift-off design leaves the loop 0.14 damping); controller.json's ``schedule`` names the
subfolder and the run-time loop blends the two by the free hip roll
(``exotraj.control.frontal.designed``). It takes two designs' time (~45 s), so it is not the
default (one design, within the re-design budget of claim 20).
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
from exotraj.cli.device_option import load_device_option
from exotraj.design.folder import SCHEDULE_FOLDERS, write_controller
from exotraj.errors import ExotrajError
from exotraj.jsonio import dumps_strict

__all__ = ["run_frontal_design"]

_say = partial(say, "design")


def run_frontal_design(args: argparse.Namespace) -> int:
    """The frontal ``design`` command; see the module docstring."""
    if args.form != "admittance":
        print(
            f"exotraj design: error: --form {args.form} with --plane frontal: only the "
            "admittance form (Fig. 12) is implemented in the frontal plane; use --form "
            "admittance",
            file=sys.stderr,
        )
        return EXIT_INVALID
    schedule = getattr(args, "schedule_exercise", None)
    if schedule is not None and _plane_of(schedule) != "frontal":
        print(
            f"exotraj design: error: --schedule-exercise {schedule} with --plane frontal: "
            "a frontal posture schedule is designed over a frontal exercise's single stance "
            "(weight_shift, step_machine); drop --plane frontal for a sagittal schedule",
            file=sys.stderr,
        )
        return EXIT_INVALID
    if schedule is not None and args.posture_deg is not None:
        print(
            f"exotraj design: error: --posture-deg with --schedule-exercise {schedule}: the "
            "schedule designs at the exercise's own single-stance postures; give one of the two",
            file=sys.stderr,
        )
        return EXIT_INVALID
    try:  # called by main (which maps the usage error to exit 2) or by itself
        k = per_joint(args.stiffness_nm_rad, "--stiffness-nm-rad", 2)
        b = per_joint(args.viscosity_nms_rad, "--viscosity-nms-rad", 2)
    except ExotrajUsageError as err:
        print(f"exotraj design: error: {err}", file=sys.stderr)
        return EXIT_INVALID
    if not 2 <= args.order <= 12 or args.order % 2:
        print(
            f"exotraj design: error: --order {args.order}: expected an even order 2..12 "
            "(2x2 blocks; at most 12 states run at 1 kHz)",
            file=sys.stderr,
        )
        return EXIT_INVALID
    from exotraj.cli.common import claim_output

    out = args.out or Path("out") / "design_frontal"
    target = claim_output(args, out)
    t0 = time.perf_counter()
    try:
        exo = load_device_option(args)
        _say(f"single stance of the patient ({args.height_m} m, {args.mass_kg} kg), hips only")
        postures = [None if args.posture_deg is None else np.radians(args.posture_deg)]
        if schedule is not None:
            from exotraj.design.frontal.pipeline import lifted_hold_posture

            postures.append(lifted_hold_posture(args.height_m, args.mass_kg, schedule, exo))
        designs = [_design_at(args, posture, k, b, exo) for posture in postures]
    except ExotrajError as err:
        print(f"exotraj design: error: {err}", file=sys.stderr)
        return EXIT_INVALID

    problems = [line for *_, summary in designs for line in summary["verification_problems"]]
    summary = designs[0][-1]
    if schedule is not None:
        summary["schedule"] = [SCHEDULE_FOLDERS[i] for i in range(len(designs) - 1)]
        summary["schedule_exercise"] = schedule
        summary["schedule_posture_deg"] = [d[-1]["posture_deg"] for d in designs[1:]]
    summary["design_time_s"] = time.perf_counter() - t0
    _write_frontal_folder(target, out, designs, summary, (args, exo))
    summary["total_time_s"] = time.perf_counter() - t0
    if args.json:
        print(dumps_strict(summary, indent=2))
    else:
        for i, (_, _, result, _, doc) in enumerate(designs):
            where = out if i == 0 else Path(out) / SCHEDULE_FOLDERS[i - 1]
            print(
                f"design frontal: verified norm {result.hinf_norm:.4f} (full order "
                f"{result.reference_gamma:.4f}), {result.controller_order} states, fastest pole "
                f"{result.max_controller_pole_rad_s:.1f} rad/s, posture "
                f"{np.round(doc['posture_deg'][:3], 2).tolist()} deg, "
                f"{summary['total_time_s']:.2f} s -> {where}"
            )
    return verification_exit(problems)


def _write_frontal_folder(target, out: Path, designs: list[tuple], summary: dict,
                          device: tuple) -> None:
    """Each design's files and report.md (the first in ``out``, the scheduled ones in
    ``SCHEDULE_FOLDERS``), the first's figures, and the device they were designed for
    (``device.toml`` of ``device``, (args, exoskeleton)), atomically in ``out``."""
    from exotraj.cli.common import writing
    from exotraj.cli.device_option import record_device
    from exotraj.export.design_report import frontal_design_report
    from exotraj.plots.frontal.design import plot_frontal_design

    _say(f"writing {out}")
    with writing(target) as tmp:
        summary["device"] = record_device(tmp, *device)
        for i, (problem, system, result, tried, doc) in enumerate(designs):
            folder = tmp if i == 0 else tmp / SCHEDULE_FOLDERS[i - 1]
            folder.mkdir(exist_ok=True)
            write_controller(folder, system, result, summary if i == 0 else doc)
            if i == 0:
                plot_frontal_design(system, (result.A, result.B, result.C, result.D), folder)
            (folder / "report.md").write_text(frontal_design_report(problem, result, tried, doc))


def _plane_of(name: str) -> str | None:
    """The plane of the shipped exercise ``name`` (None if there is none)."""
    from exotraj.protocol import load_exercise

    try:
        return load_exercise(name).plane
    except ExotrajError:
        return None


def _design_at(args: argparse.Namespace, posture, k, b, exo=None) -> tuple:
    """(problem, system, result, tried, summary) of the design at ``posture`` [rad] (None:
    the default lift-off posture) for the device ``exo``."""
    from exotraj.design.frontal.complete import design_frontal_at

    run = design_frontal_at(args.height_m, args.mass_kg, k, b, posture, order=args.order,
                            progress=_say, exoskeleton=exo)
    return run.problem, run.system, run.result, run.tried, run.summary
