"""The compiled 1 kHz control step against the Python step, per call, with the cycle budget.

    python benchmarks/bench_step.py [--duration-s T] [--calls N]

Both run the same step (``exotraj.control.compiled``: estimator, inhibitor, postural loop,
primary law, feedforward, saturation) on the same recorded input log of sit_to_stand (the
Python closed loop's, cut to ``--duration-s``), replayed cyclically from reset. The compiled
step is timed INSIDE the C harness (``main.c``: ``clock_gettime`` around each of N calls,
built with ``cc -std=c99 -Wall -Werror -O2``), the Python step (``PythonStep``: the loop's own
parts) with ``time.perf_counter_ns`` around each call. Median and max per call [us]; the
ratio of the medians; the 1000 us budget of a 1 kHz cycle for scale. The issue's targets: a
median <= 5 us and a ratio >= 20.
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from exotraj.control.compiled.build import c_compiler
from exotraj.control.compiled.c_package import LOG_FILE, c_sources, write_c_package
from exotraj.control.compiled.log import StepLog
from exotraj.control.compiled.python_step import PythonStep
from exotraj.control.compiled.spec import StepSpec
from exotraj.model import Patient
from exotraj.protocol import load_exercise
from exotraj.reference.plan import PlanSettings, plan_protocol
from exotraj.simulation.sagittal.scenarios import problem_from_plan
from exotraj.simulation.sagittal.simulator import SimulationSettings
from exotraj.simulation.sagittal.step_log import record_step_log, step_spec

#: The cycle budget of the 1 kHz control task [us].
BUDGET_US = 1000.0


def prepare(duration_s: float | None) -> tuple[StepSpec, StepLog]:
    """The spec and recorded log of sit_to_stand's Python closed loop (first ``duration_s``)."""
    plan = plan_protocol(load_exercise("sit_to_stand"), Patient(), None, PlanSettings())
    problem = problem_from_plan(plan)
    if duration_s is not None:
        ref = problem.reference
        m = min(ref.n_samples, int(round(duration_s / ref.dt_s)) + 1)
        cut = {f.name: getattr(ref, f.name)[:m] for f in dataclasses.fields(ref)
               if isinstance(getattr(ref, f.name), np.ndarray)
               and getattr(ref, f.name).shape[:1] == (ref.n_samples,)}
        problem = dataclasses.replace(problem, reference=dataclasses.replace(ref, **cut))
    settings = SimulationSettings()
    log, _ = record_step_log(problem, settings)
    return step_spec(problem, settings), log


def time_compiled(spec: StepSpec, log: StepLog, calls: int) -> tuple[float, float]:
    """(median, max) [us] of ``calls`` calls of the C step, timed inside the harness."""
    compiler = c_compiler()
    if compiler is None:
        raise SystemExit("bench_step: no C compiler (cc) on PATH")
    with tempfile.TemporaryDirectory() as folder:
        write_c_package(c_sources(spec, log), Path(folder))
        subprocess.run([compiler, "-std=c99", "-Wall", "-Werror", "-O2", "-o", "harness",
                        "main.c", "exotraj_step.c", "exotraj_step_casadi.c", "-lm"],
                       cwd=folder, check=True)
        done = subprocess.run(["./harness", LOG_FILE, str(calls)], cwd=folder, check=True,
                              capture_output=True, text=True)
    found = re.search(r"median ([0-9.]+) us, max ([0-9.]+) us", done.stderr)
    if found is None:
        raise SystemExit(f"bench_step: unexpected harness output {done.stderr!r}")
    return float(found.group(1)), float(found.group(2))


def time_python(spec: StepSpec, log: StepLog, calls: int) -> tuple[float, float]:
    """(median, max) [us] of ``calls`` calls of ``PythonStep.step`` on the log."""
    python = PythonStep(spec)
    com_x = float(spec.robot.com(np.array(log.r[0, 3:3 + spec.robot.nq]))[0])
    python.reset(com_x)
    elapsed = np.empty(calls)
    clock, step, k = time.perf_counter_ns, python.step, 0
    rows = [(log.m[i], log.r[i]) for i in range(log.n_samples)]
    for i in range(calls):
        m, r = rows[k]
        t0 = clock()
        step(m, r)
        elapsed[i] = clock() - t0
        k += 1
        if k == len(rows):
            k = 0
            python.reset(com_x)
    return float(np.median(elapsed)) * 1e-3, float(np.max(elapsed)) * 1e-3


def main(duration_s: float | None = None, calls: int = 100_000,
         python_calls: int = 20_000) -> dict[str, float]:
    spec, log = prepare(duration_s)
    c_median, c_max = time_compiled(spec, log, calls)
    py_median, py_max = time_python(spec, log, min(python_calls, calls))
    out = {"compiled_median_us": c_median, "compiled_max_us": c_max,
           "python_median_us": py_median, "python_max_us": py_max,
           "ratio": py_median / c_median if c_median > 0 else float("inf"),
           "budget_us": BUDGET_US, "calls": float(calls)}
    print(f"{'per call [us]':<16}{'median':>10}{'max':>12}{'budget':>10}")
    print(f"{'compiled (C)':<16}{c_median:>10.3f}{c_max:>12.3f}{BUDGET_US:>10.0f}")
    print(f"{'Python':<16}{py_median:>10.3f}{py_max:>12.3f}{BUDGET_US:>10.0f}")
    print(f"ratio of the medians (Python / C): {out['ratio']:.1f}x "
          f"({calls} C calls timed inside the harness, {min(python_calls, calls)} Python calls)")
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=None)
    parser.add_argument("--calls", type=int, default=100_000)
    args = parser.parse_args()
    main(args.duration_s, args.calls)
