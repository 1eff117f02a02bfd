"""NLP design vs the full-order H-infinity optimum on the same extended system, same run.

Prints gamma ratio (verified norm / full-order gamma_opt), controller order, fastest pole,
Ipopt iterations and the time ratio (design time / full-order bisection time), for the
full-order central controller, its 12-state balanced reduction, and the fixed-structure NLP
(copy structure + gain NLP, the default ``exotraj design``), on the sagittal admittance and
impedance forms of the default patient. ``python benchmarks/bench_design.py`` runs the default
sizes; ``main(small=True)`` the test size (admittance only, one short NLP round).
"""

from __future__ import annotations

import time

from exotraj.design import (
    SynthesisOptions,
    build_extended_system,
    synthesize_controller,
    synthesize_full_order,
    synthesize_reduced,
    verify_design,
)
from exotraj.design.pipeline import prepare_sagittal

#: The test size: one NLP round of a few iterations on a coarse grid.
SMALL_OPTIONS = SynthesisOptions(grid_points=12, refine_rounds=0, max_iter=5)


def prepare_system(form: str = "admittance"):
    """The sagittal extended system (``form``) of the default patient's Pinocchio plant, with
    the requirements derived from the patient and the device."""
    problem = prepare_sagittal(form=form)
    return build_extended_system(problem.plant, problem.requirements, form)


def main(small: bool = False) -> list[dict[str, float]]:
    """Rows of (form, design, gamma ratio, order, fastest pole, iterations, time ratio,
    discrete ratio)."""
    out = []
    for form in ("admittance",) if small else ("admittance", "impedance"):
        system = prepare_system(form)
        t0 = time.perf_counter()
        full = synthesize_full_order(system)
        t_full = time.perf_counter() - t0
        full_v = verify_design(
            system, (full.A, full.B, full.C, full.D), full.gamma, full.gamma_opt, t_full
        )
        nlp = synthesize_controller(system, SMALL_OPTIONS if small else None, full=full)
        rows = [
            ("hinfsyn (full order)", full_v),
            ("reduced (residualize + balred)", synthesize_reduced(system, order=12)),
            ("NLP (copies + gain, Ipopt)", nlp),
        ]
        print(
            f"{form}: full-order gamma_opt {full.gamma_opt:.4f} (slycot sb10ad: "
            f"{full.slycot_gamma:.4f}), {t_full:.3f} s"
        )
        for name, r in rows:
            row = {
                "form": form,
                "design": name,
                "gamma_ratio": r.hinf_norm / full.gamma_opt,
                "order": r.controller_order,
                "max_pole_rad_s": r.max_controller_pole_rad_s,
                "iterations": r.iterations,
                "time_s": r.solve_time_s,
                "time_ratio": r.solve_time_s / max(t_full, 1e-9),
                "discrete_ratio": r.hinf_norm_discrete / r.hinf_norm,
            }
            out.append(row)
            print(
                f"  {name:32s} norm {r.hinf_norm:.4f} ratio {row['gamma_ratio']:.3f} order "
                f"{row['order']:2d} max pole {row['max_pole_rad_s']:8.1f} rad/s, "
                f"{row['iterations']:3d} Ipopt iterations, {row['time_s']:.2f} s (x"
                f"{row['time_ratio']:.1f}), discrete/continuous {row['discrete_ratio']:.4f}"
            )
    return out


if __name__ == "__main__":
    main()
