"""Bounded whole-trajectory COG QP vs Kajita preview control, side by side in one run.

    python benchmarks/bench_cog.py [--repeats N]

Scenarios, 10 s at 200 Hz, z_c = 1.0 m:

- ``a sagittal``: ZMP x 0 -> 0.12 -> 0 m, 1 s minimum-jerk transitions at 2 s and 6 s, support
  region -0.05..0.25 m ([0099]);
- ``b frontal``: ZMP y 0 -> -0.10 m (the stance ankle), 1 s transition from 2 s; double stance
  over both feet (ankles at y = +-0.10 m, feet +-0.05 m wide: -0.15..0.15 m) until 3 s, single
  stance over the stance foot (-0.15..-0.05 m) after;
- ``a/b step``: the same with step transitions, for information. No finite-jerk plan follows
  a step exactly; the QP minimises the summed squared error (see the RMS column), not the max;
- ``c toe edge step``: ZMP x steps 0 -> 0.24 m (the edge of the region shrunk by the QP's 1 cm
  margin) at 2.5 s and back at 6.5 s, for information: the bound is active for the QP, and the
  preview, which does not know it, overshoots it.

Both planners are built once (``build_cog_qp``, ``compute_preview_gains``); a solve of the QP
only updates its vectors. Times are the best over the repeats of the wall-clock time per call
(so background load inflates nothing but the worst runs; the median is printed too), the QP
cycling through the scenarios (so each solve follows a different problem). Errors are of
the re-simulated ZMP; "excess" is the largest distance outside the QP's shrunk region
(negative: the margin left), for both planners.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from exotraj.reference import CartTable, build_cog_qp, compute_preview_gains, plan_preview

DT_S = 0.005
Z_C_M = 1.0
DURATION_S = 10.0


def _ramp(t: np.ndarray, t0: float, t1: float, start: float, end: float, step: bool) -> np.ndarray:
    if step:
        return np.where(t >= (t0 + t1) / 2, end, start)
    s = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    return start + (end - start) * s**3 * (10 - 15 * s + 6 * s**2)


def prepare_scenarios() -> dict[str, tuple[np.ndarray, ...]]:
    """(zmp_ref, lower, upper) per scenario, each (n_samples, 1) [m]."""
    t = np.arange(int(round(DURATION_S / DT_S)) + 1) * DT_S
    out = {}
    for step in (False, True):
        suffix = " step" if step else ""
        x = _ramp(t, 2.0, 3.0, 0.0, 0.12, step) + _ramp(t, 6.0, 7.0, 0.0, -0.12, step)
        out["a sagittal" + suffix] = (x, np.full(t.size, -0.05), np.full(t.size, 0.25))
        y = _ramp(t, 2.0, 3.0, 0.0, -0.10, step)
        upper = np.where(t < 3.0, 0.15, -0.05)
        out["b frontal" + suffix] = (y, np.full(t.size, -0.15), upper)
    edge = _ramp(t, 2.0, 3.0, 0.0, 0.24, True) + _ramp(t, 6.0, 7.0, 0.0, -0.24, True)
    out["c toe edge step"] = (edge, np.full(t.size, -0.05), np.full(t.size, 0.25))
    return {k: tuple(a[:, None] for a in v) for k, v in out.items()}


def measure(n_repeats: int = 20) -> dict[str, dict[str, float]]:
    """Per scenario: times [s], max and RMS tracking errors [m], bound excess [m], end speed."""
    scenarios = prepare_scenarios()
    n = next(iter(scenarios.values()))[0].shape[0]
    start = time.perf_counter()
    qp = build_cog_qp(n, DT_S, Z_C_M)
    qp_build_s = time.perf_counter() - start
    start = time.perf_counter()
    gains = compute_preview_gains(CartTable(Z_C_M, DT_S))
    gains_s = time.perf_counter() - start
    times: dict[str, dict[str, list[float]]] = {k: {"qp": [], "preview": []} for k in scenarios}
    plans = {}
    for _ in range(n_repeats):
        for name, (ref, lower, upper) in scenarios.items():
            start = time.perf_counter()
            bounded = qp.solve(ref, lower, upper)
            times[name]["qp"].append(time.perf_counter() - start)
            start = time.perf_counter()
            preview = plan_preview(
                ref, gains, zmp_lower_m=bounded.zmp_lower_m, zmp_upper_m=bounded.zmp_upper_m
            )
            times[name]["preview"].append(time.perf_counter() - start)
            plans[name] = (bounded, preview)
    results = {}
    for name, (bounded, preview) in plans.items():
        row = {"qp_build_s": qp_build_s, "preview_gains_s": gains_s}
        for label, plan in (("qp", bounded), ("preview", preview)):
            error = plan.tracking_error_m()
            row[f"{label}_time_s"] = float(np.min(times[name][label]))
            row[f"{label}_median_time_s"] = float(np.median(times[name][label]))
            row[f"{label}_max_error_m"] = float(np.max(np.abs(error)))
            row[f"{label}_rms_error_m"] = float(np.sqrt(np.mean(error**2)))
            row[f"{label}_excess_m"] = plan.max_bound_excess_m()
            row[f"{label}_end_speed_m_s"] = float(np.max(np.abs(plan.com_vel_m_s[-1])))
        results[name] = row
    return results


def main(n_repeats: int = 20) -> dict[str, dict[str, float]]:
    results = measure(n_repeats)
    first = next(iter(results.values()))
    print(
        f"{DURATION_S:g} s at {1 / DT_S:g} Hz, z_c = {Z_C_M} m, best of {n_repeats} solves; "
        f"built once: QP {first['qp_build_s'] * 1e3:.1f} ms, "
        f"preview gains {first['preview_gains_s'] * 1e3:.1f} ms"
    )
    head = (
        "scenario",
        "QP ms",
        "prev ms",
        "QP/prev",
        "QP med",
        "prev med",
        "QP max mm",
        "prev max",
        "QP rms mm",
        "prev rms",
        "QP exc mm",
        "prev exc",
        "QP v_end",
        "prev v_end",
    )
    print("".join(f"{h:>11}" if i else f"{h:<18}" for i, h in enumerate(head)))
    for name, r in results.items():
        ratio = r["qp_time_s"] / r["preview_time_s"]
        cells = [r["qp_time_s"] * 1e3, r["preview_time_s"] * 1e3, ratio]
        cells += [r["qp_median_time_s"] * 1e3, r["preview_median_time_s"] * 1e3]
        for key in ("max_error_m", "rms_error_m", "excess_m"):
            cells += [r[f"qp_{key}"] * 1e3, r[f"preview_{key}"] * 1e3]
        cells += [r["qp_end_speed_m_s"], r["preview_end_speed_m_s"]]
        fmt = ["{:>11.2f}"] * 5 + ["{:>11.3f}"] * 6 + ["{:>11.1e}"] * 2
        print(f"{name:<18}" + "".join(f.format(c) for f, c in zip(fmt, cells, strict=True)))
    print("target (a, b): QP time <= 5x preview (best) and QP max error <= preview's:")
    for name in ("a sagittal", "b frontal"):
        r = results[name]
        ratio = r["qp_time_s"] / r["preview_time_s"]
        ok = ratio <= 5.0 and r["qp_max_error_m"] <= r["preview_max_error_m"]
        print(
            f"  {name}: ratio {ratio:.2f}, max error {r['qp_max_error_m'] * 1e3:.3f} vs "
            f"{r['preview_max_error_m'] * 1e3:.3f} mm -> {'met' if ok else 'NOT met'}"
        )
    return results


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    main(parser.parse_args().repeats)
