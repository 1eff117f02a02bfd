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
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from exotraj.errors import ExotrajError

__all__ = ["EXIT_FAILED", "EXIT_INVALID", "EXIT_OK", "add_design_parser", "run_design"]

EXIT_OK, EXIT_FAILED, EXIT_INVALID = 0, 1, 2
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
    p.add_argument("--order", type=int, default=12, help="controller order (<= 12 for 1 kHz)")
    p.add_argument(
        "--nlp",
        action="store_true",
        help="also run the fixed-structure CasADi/Ipopt NLP from the reduced "
        "design (slow; kept only if it verifies better)",
    )
    p.add_argument(
        "--out", type=Path, default=None, help="output folder (default out/design_<form>)"
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(run=run_design)
    return p


def _per_joint(values: list[float], option: str, n: int) -> np.ndarray | None:
    if len(values) not in (1, n):
        print(
            f"exotraj design: error: {option} {' '.join(f'{v:g}' for v in values)}: got "
            f"{len(values)} values, expected 1 (all joints) or {n} (one per joint)",
            file=sys.stderr,
        )
        return None
    bad = [v for v in values if not (np.isfinite(v) and v > 0)]
    if bad:
        print(f"exotraj design: error: {option} {bad[0]:g}: expected values > 0", file=sys.stderr)
        return None
    return np.broadcast_to(np.array(values, dtype=float), (n,)).copy()


def _say(message: str) -> None:
    print(f"exotraj design: {message}", file=sys.stderr, flush=True)


def run_design(args: argparse.Namespace) -> int:
    """The ``design`` command; see the module docstring for the exit codes."""
    if args.plane == "frontal":
        from exotraj.design.frontal_commands import run_frontal_design

        return run_frontal_design(args)
    n = 3
    k = _per_joint(args.stiffness_nm_rad, "--stiffness-nm-rad", n)
    b = _per_joint(args.viscosity_nms_rad, "--viscosity-nms-rad", n)
    if k is None or b is None:
        return EXIT_INVALID
    factor = args.inhibited_stiffness_factor
    if not args.no_inhibited_design and not (np.isfinite(factor) and factor > 1):
        print(
            f"exotraj design: error: --inhibited-stiffness-factor {factor:g}: expected a "
            "factor > 1 (the inhibited admittance is stiffer), or --no-inhibited-design",
            file=sys.stderr,
        )
        return EXIT_INVALID
    if not 2 <= args.order <= 12 or args.order % 2:
        print(
            f"exotraj design: error: --order {args.order}: expected an even order 2..12 "
            "(2x2 blocks; at most 12 states run at 1 kHz)",
            file=sys.stderr,
        )
        return EXIT_INVALID
    if args.schedule_exercise is not None:
        from exotraj.design.schedule_command import run_schedule

        return run_schedule(args)
    from exotraj.design.pipeline import (
        build_system,
        check_design,
        design_controller,
        prepare_sagittal,
    )
    from exotraj.design.responses import dc_admittance
    from exotraj.design.synthesis import SynthesisOptions
    from exotraj.export.atomic import atomic_directory
    from exotraj.plots.design_plots import plot_design

    t0 = time.perf_counter()
    try:
        _say(f"linearizing the patient ({args.height_m} m, {args.mass_kg} kg) in the device")
        posture = None if args.posture_deg is None else np.radians(args.posture_deg)
        problem = prepare_sagittal(args.height_m, args.mass_kg, k, b, args.form, posture)
        system = build_system(problem, args.form)
        nlp = SynthesisOptions(order=args.order) if args.nlp else None
        result, tried = design_controller(system, args.order, nlp, _say)
        stiff = None
        if not args.no_inhibited_design:
            _say(f"the inhibited design ([0117]): k_o x {factor:g}, beta_o x {np.sqrt(factor):.4g}")
            t_stiff = time.perf_counter()
            s_problem = prepare_sagittal(
                args.height_m, args.mass_kg, k * factor, b * np.sqrt(factor), args.form, posture
            )
            s_system = build_system(s_problem, args.form)
            s_result, _ = design_controller(s_system, args.order, nlp, _say)
            stiff = (s_system, s_result, time.perf_counter() - t_stiff)
    except ExotrajError as err:
        print(f"exotraj design: error: {err}", file=sys.stderr)
        return EXIT_INVALID
    controller = (result.A, result.B, result.C, result.D)
    dc = dc_admittance(system, controller)
    problems = check_design(result)
    summary = _summary(system, result, dc, problems, time.perf_counter() - t0)
    stiff_summary = None
    if stiff is not None:
        s_system, s_result, s_time = stiff
        s_dc = dc_admittance(s_system, (s_result.A, s_result.B, s_result.C, s_result.D))
        s_problems = check_design(s_result)
        stiff_summary = _summary(s_system, s_result, s_dc, s_problems, s_time) | {
            "inhibited": {
                "stiffness_factor": factor,
                "viscosity_factor": float(np.sqrt(factor)),
                "nominal_stiffness_nm_rad": k.tolist(),
                "nominal_viscosity_nms_rad": b.tolist(),
            }
        }
        summary["inhibited_design"] = {
            key: stiff_summary[key]
            for key in (
                "hinf_norm",
                "hinf_norm_discrete",
                "reference_gamma",
                "dc_admittance_rad_per_nm",
                "desired_dc_admittance_rad_per_nm",
                "stable_over_inertia_spread",
                "design_time_s",
                "verification_problems",
            )
        } | {"stiffness_factor": factor, "files": list(_INHIBITED_FILES)}
        problems = problems + [f"inhibited design: {line}" for line in s_problems]
    out = args.out or Path("out") / f"design_{args.form}"
    _say(f"writing {out}")
    with atomic_directory(out) as tmp:
        _write_controller(tmp, system, result, summary)
        plot_design(system, controller, tmp)
        report = _report(system, result, dc, problems, tried, summary)
        if stiff is not None and stiff_summary is not None:
            _write_controller(tmp, stiff[0], stiff[1], stiff_summary, "controller_inhibited")
            report += _inhibited_report(stiff_summary)
        (tmp / "report.md").write_text(report)
    summary["total_time_s"] = time.perf_counter() - t0
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(
            f"design {args.form}: verified norm {result.hinf_norm:.4f} (full order "
            f"{result.reference_gamma:.4f}), {result.controller_order} states, fastest pole "
            f"{result.max_controller_pole_rad_s:.1f} rad/s, {summary['total_time_s']:.2f} s "
            f"-> {out}"
        )
    for line in problems:
        print(f"exotraj design: verification failed: {line}", file=sys.stderr)
    return EXIT_FAILED if problems else EXIT_OK


def _summary(system, result, dc, problems, elapsed) -> dict:
    req = system.requirements
    return {
        "form": system.form,
        "joint_names": list(system.plant.joint_names),
        "gamma": result.gamma,
        "hinf_norm": result.hinf_norm,
        "hinf_norm_sweep": result.hinf_norm_sweep,
        "hinf_norm_discrete": result.hinf_norm_discrete,
        "reference_gamma": result.reference_gamma,
        "controller_order": result.controller_order,
        "max_controller_pole_rad_s": result.max_controller_pole_rad_s,
        "closed_loop_stable": result.closed_loop_stable,
        "stable_over_inertia_spread": result.stable_over_inertia_spread,
        "discrete_stable": result.discrete_stable,
        "dc_admittance_rad_per_nm": dc.tolist(),
        "desired_dc_admittance_rad_per_nm": (1.0 / req.stiffness_nm_rad).tolist(),
        "solve_time_s": result.solve_time_s,
        "design_time_s": elapsed,
        "verification_problems": problems,
    }


def _requirements_dict(req) -> dict:
    from dataclasses import fields

    return {f.name: np.asarray(getattr(req, f.name)).tolist() for f in fields(req)}


def _inhibited_report(s: dict) -> str:
    f = s["inhibited"]["stiffness_factor"]
    rows = "\n".join(
        f"| {name} | {k:g} | {1 / k:.6f} | {a:.6f} | {20 * np.log10(a * k):+.2f} |"
        for name, k, a in zip(
            s["joint_names"],
            1.0 / np.array(s["desired_dc_admittance_rad_per_nm"]),
            s["dc_admittance_rad_per_nm"],
            strict=True,
        )
    )
    status = (
        "passes"
        if not s["verification_problems"]
        else "FAILS: " + "; ".join(s["verification_problems"])
    )
    return f"""
## Inhibited design ([0117]): controller_inhibited.npz / .json

The stiff admittance the inhibitor blends in near the equilibrium limits: k_o x {f:g},
beta_o x {np.sqrt(f):.4g}, designed and verified like the nominal one. Verification: {status}.
Verified norm {s["hinf_norm"]:.4f} (full order {s["reference_gamma"]:.4f}), 1 kHz
{s["hinf_norm_discrete"]:.4f}, design time {s["design_time_s"]:.2f} s.

| joint | k_o [N m/rad] | desired [rad/(N m)] | achieved [rad/(N m)] | error [dB] |
| --- | --- | --- | --- | --- |
{rows}
"""


_INHIBITED_FILES = ("controller_inhibited.npz", "controller_inhibited.json")


def _write_controller(tmp: Path, system, result, summary: dict, stem: str = "controller") -> None:
    nz, nw = system.n_z, system.n_w
    names = {
        "input_names": list(system.output_names[nz:]),
        "output_names": list(system.input_names[nw:]),
    }
    plant = system.plant
    mats = {
        name: np.asarray(getattr(result, name))
        for name in ("A", "B", "C", "D", "A_d", "B_d", "C_d", "D_d")
    }
    plant_mats = {
        "plant_mass_matrix": plant.mass_matrix,
        "plant_damping": plant.damping,
        "plant_gravity_stiffness": plant.gravity_stiffness,
        "plant_posture_rad": plant.posture_rad,
    }
    np.savez(
        tmp / f"{stem}.npz",
        sample_time_s=result.sample_time_s,
        **mats,
        **plant_mats,
        input_names=np.array(names["input_names"]),
        output_names=np.array(names["output_names"]),
    )
    doc = {
        "units": "SI: inputs y = [EMG torque [N m], theta - theta_ref [rad], theta' "
        "[rad/s]], outputs u = motor torque commands [N m]",
        "sample_time_s": result.sample_time_s,
        "discretisation": "Tustin (bilinear)",
        **names,
        **{k: v.tolist() for k, v in mats.items()},
        "plant": {
            "joint_names": list(plant.joint_names),
            "motor_time_constant_s": plant.motor_time_constant_s,
            **{k: np.asarray(v).tolist() for k, v in plant_mats.items()},
        },
        "requirements": _requirements_dict(system.requirements),
        **summary,
    }
    (tmp / f"{stem}.json").write_text(json.dumps(doc, indent=1))


def _report(system, result, dc, problems, tried, summary) -> str:
    req = system.requirements
    rows = "\n".join(
        f"| {name} | {req.stiffness_nm_rad[j]:g} | {req.viscosity_nms_rad[j]:g} | "
        f"{1 / req.stiffness_nm_rad[j]:.5f} | {dc[j]:.5f} | "
        f"{20 * np.log10(dc[j] * req.stiffness_nm_rad[j]):+.2f} |"
        for j, name in enumerate(system.plant.joint_names)
    )
    attempts = "\n".join(
        f"- {r.notes[0] if r.notes else 'design'}: verified norm "
        f"{r.hinf_norm:.4f}, order {r.controller_order}"
        for r in tried
    )
    status = "passes" if not problems else "FAILS: " + "; ".join(problems)
    return f"""# exotraj design ({system.form} form, sagittal)

Verification: {status}.

| quantity | value |
| --- | --- |
| full-order gamma_opt (reference) | {result.reference_gamma:.4f} |
| synthesis gamma | {result.gamma:.4f} |
| verified H-infinity norm (linfnorm) | {result.hinf_norm:.4f} |
| dense-sweep norm | {result.hinf_norm_sweep:.4f} at {result.peak_frequency_rad_s:.2f} rad/s |
| 1 kHz discrete norm (Tustin) | {result.hinf_norm_discrete:.4f} |
| ratio to the full order | {result.hinf_norm / result.reference_gamma:.3f} |
| controller order | {result.controller_order} |
| fastest controller pole | {result.max_controller_pole_rad_s:.1f} rad/s |
| stable over inertia x {result.inertia_scales[0]}..{result.inertia_scales[-1]} | \
{result.stable_over_inertia_spread} |
| solve time | {result.solve_time_s:.2f} s |
| design time (plant to verified controller) | {summary["design_time_s"]:.2f} s |

## DC admittance per joint

| joint | k_o [N m/rad] | beta_o [N m s/rad] | desired [rad/(N m)] | achieved [rad/(N m)] | \
error [dB] |
| --- | --- | --- | --- | --- | --- |
{rows}

## Scalings (from the patient and the device)

patient torque range {np.round(req.patient_torque_nm, 2).tolist()} N m, actuator budget
{np.round(req.actuator_budget_nm, 1).tolist()} N m (the motor limits), EMG noise
{np.round(req.emg_noise_nm, 2).tolist()} N m, torque disturbance
{np.round(req.torque_disturbance_nm, 2).tolist()} N m, uncertainty D-scale
{req.uncertainty_torque_nm:.1f} N m, lambda {req.weight_bandwidth_rad_s:g} rad/s, tolerance
{req.admittance_tolerance:g}.

## Designs tried

{attempts}
"""
