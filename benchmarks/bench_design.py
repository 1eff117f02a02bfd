"""NLP design vs the full-order H-infinity optimum on the same extended system, same run.

Prints gamma ratio (verified norm / full-order gamma_opt), controller order, fastest pole and
the time ratio, for the full-order central controller, its 12-state reduction, and the NLP.
``python benchmarks/bench_design.py`` runs the default sizes; ``main(small=True)`` the test size.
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


def prepare_system():
    """The sagittal admittance extended system of the default patient's Pinocchio plant, with
    the requirements derived from the patient and the device."""
    problem = prepare_sagittal()
    return build_extended_system(problem.plant, problem.requirements)


def main(small: bool = False, with_nlp: bool = False) -> list[dict[str, float]]:
    """Rows of (gamma ratio, order, fastest pole, time ratio, discrete ratio). The NLP is off by
    default: on the 2-core machine one round takes minutes and none has beaten the reduced
    warm start on this plant yet (``python benchmarks/bench_design.py --nlp`` runs it)."""
    system = prepare_system()
    t0 = time.perf_counter()
    full = synthesize_full_order(system)
    t_full = time.perf_counter() - t0
    rows = []
    full_v = verify_design(system, (full.A, full.B, full.C, full.D), full.gamma, full.gamma_opt,
                           t_full)
    rows.append(("hinfsyn (full order)", full_v))
    rows.append(("reduced (residualize + balred)", synthesize_reduced(system, order=12)))
    if with_nlp:
        opts = SynthesisOptions(grid_points=12 if small else 40, refine_rounds=0 if small else 3,
                                max_iter=5 if small else 100)
        rows.append(("NLP (CasADi/Ipopt)", synthesize_controller(system, opts)))
    out = []
    print(f"full-order gamma_opt {full.gamma_opt:.4f} (slycot sb10ad: {full.slycot_gamma:.4f}),"
          f" {t_full:.3f} s")
    for name, r in rows:
        row = {"gamma_ratio": r.hinf_norm / full.gamma_opt, "order": r.controller_order,
               "max_pole_rad_s": r.max_controller_pole_rad_s,
               "time_ratio": r.solve_time_s / max(t_full, 1e-9),
               "discrete_ratio": r.hinf_norm_discrete / r.hinf_norm}
        out.append(row)
        print(f"{name:32s} norm {r.hinf_norm:.4f} ratio {row['gamma_ratio']:.3f} order "
              f"{row['order']:2d} max pole {row['max_pole_rad_s']:8.1f} rad/s time x"
              f"{row['time_ratio']:.1f} discrete/continuous {row['discrete_ratio']:.4f}")
    return out


if __name__ == "__main__":
    import sys

    main(with_nlp="--nlp" in sys.argv[1:])
