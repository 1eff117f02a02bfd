"""The files of ``exotraj design`` (sagittal): the summary, ``controller.npz`` / ``.json`` and
``report.md`` of one verified design, and the section of its inhibited variant ([0117]).

``summarize_design`` is the JSON summary (also the tail of ``controller.json``);
``write_controller`` writes the continuous and 1 kHz matrices with the plant, the requirements
and the summary; ``design_report`` and ``inhibited_report`` are the Markdown report.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = [
    "INHIBITED_FILES",
    "design_report",
    "inhibited_report",
    "requirements_dict",
    "summarize_design",
    "write_controller",
]


def result_summary(result) -> dict:
    """The ``--json`` / controller.json keys of a verified ``DesignResult`` (both planes)."""
    return {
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
    }


def summarize_design(system, result, dc, problems, elapsed) -> dict:
    req = system.requirements
    return {
        "form": system.form,
        "joint_names": list(system.plant.joint_names),
        **result_summary(result),
        "dc_admittance_rad_per_nm": dc.tolist(),
        "desired_dc_admittance_rad_per_nm": (1.0 / req.stiffness_nm_rad).tolist(),
        "solve_time_s": result.solve_time_s,
        "design_time_s": elapsed,
        "verification_problems": problems,
    }


def requirements_dict(req) -> dict:
    from dataclasses import fields

    return {f.name: np.asarray(getattr(req, f.name)).tolist() for f in fields(req)}


def inhibited_report(s: dict) -> str:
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


#: The inhibited design's files, written beside the nominal ones.
INHIBITED_FILES = ("controller_inhibited.npz", "controller_inhibited.json")


def controller_arrays(plant, result) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """(controller, plant) matrices of controller.npz / .json for both planes: the continuous
    and 1 kHz controller, and the plant's linearization it was designed on."""
    controller = {
        name: np.asarray(getattr(result, name))
        for name in ("A", "B", "C", "D", "A_d", "B_d", "C_d", "D_d")
    }
    return controller, {
        "plant_mass_matrix": plant.mass_matrix,
        "plant_damping": plant.damping,
        "plant_gravity_stiffness": plant.gravity_stiffness,
        "plant_posture_rad": plant.posture_rad,
    }


def write_controller(tmp: Path, system, result, summary: dict, stem: str = "controller") -> None:
    nz, nw = system.n_z, system.n_w
    names = {
        "input_names": list(system.output_names[nz:]),
        "output_names": list(system.input_names[nw:]),
    }
    plant = system.plant
    mats, plant_mats = controller_arrays(plant, result)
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
        "requirements": requirements_dict(system.requirements),
        **summary,
    }
    (tmp / f"{stem}.json").write_text(json.dumps(doc, indent=1))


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
