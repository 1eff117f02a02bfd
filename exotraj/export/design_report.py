"""The text of a design folder's ``report.md`` (export: an output text nobody reads back).

``design_report`` (sagittal, with ``inhibited_report`` for the inhibited design's section),
``frontal_design_report`` (one frontal design at its posture) and ``schedule_report`` (a
posture schedule, from its ``schedule.json`` summary); ``verification_table``,
``compliance_rows`` and ``attempts_list`` are the parts both planes share. The cli writes the
text into the folder it opened; the files the controller is read from are
``exotraj.design.folder``'s.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "attempts_list",
    "compliance_rows",
    "design_report",
    "frontal_design_report",
    "inhibited_report",
    "schedule_report",
    "verification_table",
]


def verification_table(result) -> str:
    """The report's "| quantity | value |" rows of a verified ``DesignResult`` (both planes)."""
    return f"""| quantity | value |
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
| solve time | {result.solve_time_s:.2f} s |"""


def compliance_rows(req, dc, names) -> str:
    """Rows (name, k_o, beta_o, desired 1/k_o, achieved DC admittance, error dB) per joint."""
    return "\n".join(
        f"| {name} | {req.stiffness_nm_rad[j]:g} | {req.viscosity_nms_rad[j]:g} | "
        f"{1 / req.stiffness_nm_rad[j]:.5f} | {dc[j]:.5f} | "
        f"{20 * np.log10(abs(dc[j]) * req.stiffness_nm_rad[j]):+.2f} |"
        for j, name in enumerate(names)
    )


def attempts_list(tried) -> str:
    """The report's "Designs tried" list: each design's first note, norm and order."""
    return "\n".join(
        f"- {r.notes[0] if r.notes else 'design'}: verified norm "
        f"{r.hinf_norm:.4f}, order {r.controller_order}"
        for r in tried
    )


def design_report(system, result, dc, problems, tried, summary) -> str:
    """report.md of a sagittal design (``exotraj design``)."""
    req = system.requirements
    rows = compliance_rows(req, dc, system.plant.joint_names)
    attempts = attempts_list(tried)
    status = "passes" if not problems else "FAILS: " + "; ".join(problems)
    return f"""# exotraj design ({system.form} form, sagittal)

Verification: {status}.

{verification_table(result)}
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


def inhibited_report(s: dict) -> str:
    """The report.md section of the inhibited design, from its summary ``s``."""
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


def frontal_design_report(problem, result, tried, summary) -> str:
    """report.md of one frontal design (``exotraj design --plane frontal``) at its posture."""
    req, plant = problem.requirements, problem.plant
    hips = [plant.joint_names[i] for i in plant.actuated]
    dc, foot, desired = (
        summary["dc_admittance_rad_per_nm"],
        np.array(summary["dc_foot_admittance_m_per_nm"]),
        np.array(summary["desired_dc_foot_admittance_m_per_nm"]),
    )
    rows = compliance_rows(req, dc, hips)
    foot_rows = "\n".join(
        f"| {axis} | {hip} | {desired[i, j]:.5f} | {foot[i, j]:.5f} | "
        f"{20 * np.log10(abs(foot[i, j] / desired[i, j])):+.2f} |"
        for i, axis in enumerate(("y", "z"))
        for j, hip in enumerate(hips)
    )
    attempts = attempts_list(tried)
    problems = summary["verification_problems"]
    status = "passes" if not problems else "FAILS: " + "; ".join(problems)
    ctrb = problem.controllability
    return f"""# exotraj design (frontal, single stance, Fig. 12)

Verification: {status}.

Posture {np.round(summary["posture_deg"], 3).tolist()} deg
({", ".join(problem.robot_joint_names)}), balanced on the passive {plant.joint_names[0]}
(gravity torque {plant.gravity_torque_nm[0]:.2e} N m);
{", ".join(plant.held_joint_names)} held. Controllable by the hips alone: rank {ctrb.rank} of
{ctrb.n_states}, Gramian eigenvalues {ctrb.gramian_min_eig:.3g}..{ctrb.gramian_max_eig:.3g}
over {ctrb.horizon_s:g} s (inputs per unit budget).

{verification_table(result)}

## DC admittance of the hips

| hip | k_o [N m/rad] | beta_o [N m s/rad] | desired [rad/(N m)] | achieved [rad/(N m)] | \
error [dB] |
| --- | --- | --- | --- | --- | --- |
{rows}

## DC admittance of the free foot (C_o -> yz)

| foot | hip torque | desired [m/(N m)] | achieved [m/(N m)] | error [dB] |
| --- | --- | --- | --- | --- |
{foot_rows}

## Scalings (from the patient and the device)

hip torque range {np.round(req.patient_torque_nm, 2).tolist()} N m, actuator budget
{np.round(req.actuator_budget_nm, 1).tolist()} N m (limits minus the posture's gravity torque),
velocity gain K_v {np.round(req.velocity_gain_nms_rad, 1).tolist()} N m s/rad, torque
disturbance {np.round(req.torque_disturbance_nm, 2).tolist()} N m, D-scales tau_D
{req.uncertainty_torque_nm:.2f} N m, tau_G {req.gain_uncertainty_torque_nm:.2f} N m, lambda
{req.weight_bandwidth_rad_s:g} rad/s, tolerance {req.admittance_tolerance:g}.

## Designs tried

{attempts}
"""


def _schedule_row(n: dict) -> str:
    held = ", ".join(
        f"{np.degrees(a):.1f}..{np.degrees(b):.1f}" for a, b in n["stable_scheduling_ranges_rad"]
    )
    ok = "ok" if not n["verification_problems"] else "FAILS"
    return (
        f"| {n['folder']} | {np.degrees(n['posture_rad']).round(1).tolist()} | "
        f"{n['hinf_norm']:.4f} | {n['design_time_s']:.2f} | {held or 'none'} | "
        f"{n['stable_fraction_of_exercise']:.0%} | {ok} |"
    )


def schedule_report(s: dict) -> str:
    """report.md of a posture schedule from its ``schedule.json`` summary ``s``."""
    c = s["coverage"]
    rows = "\n".join(_schedule_row(n) for n in s["nodes"])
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
