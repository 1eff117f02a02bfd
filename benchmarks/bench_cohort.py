"""The cohort runner's scaling: one cohort on 1 and on 2 local Dask workers, in one run.

    python benchmarks/bench_cohort.py [--sample N] [--exercise NAME ...] [--seed S]

Runs ``exotraj cohort`` twice into fresh folders (1 worker, then 2), each in its own process,
and prints both wall times, the speed-up (the goal: at least 1.7x on 2 cores, issue 14.5) and
the jobs per hour; then checks that both tables are equal but for the timings (the jobs are
pure). The default is 24 patients x quiet_standing (24 jobs of tens of seconds each). The two
runs are sequential, so background load on a shared machine biases the ratio: run it on a
quiet machine, or repeat it.
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_CLI = "import sys; from exotraj.cli import main; sys.exit(main())"
TIMING_COLUMNS = ("plan_time_s", "simulation_time_s")


def _run(out: Path, workers: int, cohort: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", _CLI, "cohort", *cohort, "--workers", str(workers),
                    "--out", str(out)], check=True, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def _table(out: Path) -> list[dict[str, str]]:
    with open(out / "results.csv", newline="") as f:
        return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS}
                for r in csv.DictReader(f)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sample", type=int, default=24)
    parser.add_argument("--exercise", nargs="+", default=["quiet_standing"])
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args()
    cohort = ["--sample", str(args.sample), "--seed", str(args.seed),
              "--exercise", *args.exercise]
    jobs = args.sample * len(args.exercise)
    with tempfile.TemporaryDirectory() as tmp:
        one = _run(Path(tmp) / "one", 1, cohort)
        two = _run(Path(tmp) / "two", 2, cohort)
        same = _table(Path(tmp) / "one") == _table(Path(tmp) / "two")
    print(f"{jobs} jobs ({', '.join(args.exercise)})")
    print(f"1 worker : {one:8.1f} s  {3600 * jobs / one:7.1f} jobs/h")
    print(f"2 workers: {two:8.1f} s  {3600 * jobs / two:7.1f} jobs/h")
    print(f"speed-up : {one / two:8.2f} x (goal >= 1.7 x on 2 cores)")
    print(f"tables equal but for the timings: {same}")


if __name__ == "__main__":
    main()
