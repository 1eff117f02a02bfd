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
import json
import resource
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

from exotraj.model import Patient
from exotraj.protocol import find_exercise, list_exercises, load_exercise, load_protocol
from exotraj.reference.plan import plan_protocol

_COG = Path(__file__).with_name("bench_cog.py")
#: The durations of the scaling part [s].
DURATIONS_S = (10.0, 60.0, 300.0, 3600.0)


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


def write_long_protocol(cycle: str, duration_s: float, folder: Path) -> Path:
    """A TOML file of ``cycle``'s phases repeated to ``duration_s`` [s]: as many whole cycles
    as fit, the last phase (a rest at the start posture in the shipped cycles) lengthened by
    the remainder."""
    with open(find_exercise(cycle), "rb") as handle:
        data = tomllib.load(handle)
    phases = data.pop("phases")
    cycle_s = sum(float(phase["duration_s"]) for phase in phases)
    n_cycles = max(1, int(duration_s // cycle_s + 1e-9))
    repeated = [dict(phase) for _ in range(n_cycles) for phase in phases]
    repeated[-1]["duration_s"] = round(float(repeated[-1]["duration_s"])
                                       + duration_s - n_cycles * cycle_s, 9)
    name = f"{cycle}_{int(duration_s)}s"
    data.update(name=name, description=f"{cycle} repeated for {duration_s:g} s")
    path = folder / f"{name}.toml"
    path.write_text(_toml(data, repeated))
    return path


def _toml(data: dict[str, object], phases: list[dict[str, object]]) -> str:
    """The few TOML shapes of an exercise file (strings, numbers, booleans, inline tables)."""
    def value(item: object) -> str:
        if isinstance(item, dict):
            return "{ " + ", ".join(f"{k} = {value(v)}" for k, v in item.items()) + " }"
        if isinstance(item, bool):
            return "true" if item else "false"
        return json.dumps(item) if isinstance(item, str) else repr(item)

    lines = [f"{key} = {value(item)}" for key, item in data.items() if not isinstance(item, dict)]
    for key, item in data.items():
        if isinstance(item, dict):
            lines += ["", f"[{key}]"] + [f"{k} = {value(v)}" for k, v in item.items()]
    for phase in phases:
        lines += ["", "[[phases]]"] + [f"{k} = {value(v)}" for k, v in phase.items()]
    return "\n".join(lines) + "\n"


def measure_one(path: Path) -> dict[str, float]:
    """Plan the protocol file ``path`` in this process: time [s], memory [MB] before planning
    and at the peak (ru_maxrss), the number of output samples and the ZMP margin [m]."""
    protocol = load_protocol(path)
    before = resource.getrusage(resource.RUSAGE_SELF)
    before_mb, cpu_before = before.ru_maxrss / 1024, before.ru_utime + before.ru_stime
    start = time.perf_counter()
    plan = plan_protocol(protocol, Patient())
    elapsed = time.perf_counter() - start
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return {"duration_s": protocol.duration_s, "plan_s": elapsed, "before_mb": before_mb,
            "cpu_s": usage.ru_utime + usage.ru_stime - cpu_before,
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "samples": float(len(plan.time_s)), "zmp_margin_m": plan.zmp_margin_m}


def measure_scaling(cycle: str, durations_s: tuple[float, ...]) -> dict[float, dict[str, float]]:
    """``measure_one`` of each duration's long protocol, each in a fresh subprocess (so that
    its peak memory is its own)."""
    out: dict[float, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for duration in durations_s:
            path = write_long_protocol(cycle, duration, Path(tmp))
            run = subprocess.run([sys.executable, __file__, "--one", str(path)],
                                 capture_output=True, text=True, check=False)
            if run.returncode != 0:
                print(f"{duration:g} s: failed\n{run.stderr[-2000:]}")
                continue
            out[duration] = json.loads(run.stdout.strip().splitlines()[-1])
    return out


def print_scaling(cycle: str, rows: dict[float, dict[str, float]]) -> None:
    print(f"\n== planning time and peak memory vs duration ({cycle} repeated; CPU s: user +"
          " system, the wall time on a shared machine is longer) ==")
    print(f"{'duration s':>11}{'samples':>10}{'plan s':>9}{'x dur':>7}{'CPU s':>8}{'x dur':>7}"
          f"{'before MB':>11}{'peak MB':>9}{'ZMP margin mm':>15}")
    for d, row in rows.items():
        print(f"{d:>11.0f}{row['samples']:>10.0f}{row['plan_s']:>9.1f}"
              f"{row['plan_s'] / d:>7.3f}{row['cpu_s']:>8.1f}{row['cpu_s'] / d:>7.3f}"
              f"{row['before_mb']:>11.0f}{row['peak_mb']:>9.0f}"
              f"{row['zmp_margin_m'] * 1000:>15.1f}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--exercise", action="append", default=None)
    parser.add_argument("--durations", type=float, nargs="*", default=list(DURATIONS_S),
                        help="the scaling part's durations [s] (none: skip it)")
    parser.add_argument("--cycle", default="sit_stand_cycle",
                        help="the shipped exercise repeated for the scaling part")
    parser.add_argument("--scaling-only", action="store_true")
    parser.add_argument("--one", type=Path, help=argparse.SUPPRESS)  # a scaling subprocess
    args = parser.parse_args()
    if args.one is not None:
        print(json.dumps(measure_one(args.one)))
        sys.exit(0)
    if not args.scaling_only:
        main(args.repeats, args.exercise)
    if args.durations:
        print_scaling(args.cycle, measure_scaling(args.cycle, tuple(args.durations)))
