"""exotraj plan, measured side by side in one run.

    python benchmarks/bench_plan.py [--repeats N] [--exercise NAME ...]

1. The COG/ZMP generation: the bounded QP against the Kajita preview on the same ZMP
   references (a 10 s sagittal shift of 0.12 m and a frontal weight shift): time per solve,
   their ratio, and the max ZMP tracking error of each (``bench_cog.py`` does the measuring).
2. The end-to-end ``plan_protocol`` time of every shipped exercise as a fraction of the
   exercise's duration, first call and second call in the same process (the second reuses
   the patient's model and CasADi's caches; the NLP is rebuilt, its build is ~0.2 s).
"""

from __future__ import annotations

import argparse
import importlib.util
import time
from pathlib import Path

from exotraj.model import Patient
from exotraj.protocol import list_exercises, load_exercise
from exotraj.reference.plan import plan_protocol

_COG = Path(__file__).with_name("bench_cog.py")


def _bench_cog():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("bench_cog", _COG)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def measure_plans(exercises: list[str]) -> dict[str, dict[str, float]]:
    """Plan time [s] (first and second call) and duration [s] per exercise."""
    out: dict[str, dict[str, float]] = {}
    patient = Patient()
    for name in exercises:
        protocol = load_exercise(name)
        times = []
        for _ in range(2):
            start = time.perf_counter()
            plan = plan_protocol(protocol, patient)
            times.append(time.perf_counter() - start)
        out[name] = {"duration_s": protocol.duration_s, "first_s": times[0],
                     "second_s": times[1], "zmp_margin_m": plan.zmp_margin_m}
    return out


def main(n_repeats: int = 20, exercises: list[str] | None = None) -> dict[str, object]:
    print("== COG/ZMP reference: bounded QP vs Kajita preview (same run) ==")
    cog = _bench_cog().main(n_repeats=n_repeats)
    names = exercises or [name for name, _ in list_exercises()]
    plans = measure_plans(names)
    print("\n== end-to-end plan time as a fraction of the exercise's duration ==")
    print(f"{'exercise':<24}{'duration s':>11}{'first s':>9}{'x dur':>7}{'second s':>10}"
          f"{'x dur':>7}{'ZMP margin mm':>15}")
    for name, row in plans.items():
        d = row["duration_s"]
        print(f"{name:<24}{d:>11.1f}{row['first_s']:>9.2f}{row['first_s'] / d:>7.2f}"
              f"{row['second_s']:>10.2f}{row['second_s'] / d:>7.2f}"
              f"{row['zmp_margin_m'] * 1000:>15.1f}")
    return {"cog": cog, "plans": plans}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--exercise", action="append", default=None)
    args = parser.parse_args()
    main(args.repeats, args.exercise)
