"""Start-up time of the command line against ``python -c "import numpy"``, measured side by
side in one run, each command in a fresh interpreter.

    python benchmarks/bench_cli.py [--repeats N] [--source DIR] [--top N]

Prints the median wall time of each command over ``--repeats`` (5) runs, taken round-robin so
that background load spreads over all of them, and its ratio to ``import numpy``; then the
``python -X importtime`` top offenders (cumulative) of ``exotraj --help``. ``--source DIR`` runs
the ``exotraj`` package found in DIR (for example an older commit, ``git archive``d) instead of
this checkout's; the interpreters run in an empty folder, so ``python -c`` does not find the
package of the current folder first. The goal (issue 11.9): ``--help``, ``<command> --help``
and ``list`` import no heavy stage and take at most 3x ``import numpy``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: Runs the command line as the ``exotraj`` entry point does.
_CLI = "import sys; from exotraj.cli import main; sys.exit(main())"

#: label -> the arguments of ``python``.
COMMANDS: dict[str, list[str]] = {
    'python -c "import numpy"': ["-c", "import numpy"],
    "exotraj --help": ["-c", _CLI, "--help"],
    "exotraj list": ["-c", _CLI, "list"],
    "exotraj plan --help": ["-c", _CLI, "plan", "--help"],
    "exotraj simulate --help": ["-c", _CLI, "simulate", "--help"],
}


#: This checkout: the folder holding the ``exotraj`` package.
REPOSITORY = Path(__file__).resolve().parents[1]


def _environment(source: Path) -> dict[str, str]:
    return dict(os.environ) | {"PYTHONPATH": str(source.resolve())}


def _run(args: list[str], env: dict[str, str], **options) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory() as empty:
        return subprocess.run([sys.executable, *args], env=env, cwd=empty, check=True,
                              **options)


def _run_once(args: list[str], env: dict[str, str]) -> float:
    start = time.perf_counter()
    _run(args, env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def measure(repeats: int, env: dict[str, str]) -> dict[str, float]:
    """Median wall time [s] of each of ``COMMANDS`` over ``repeats`` round-robin runs."""
    times: dict[str, list[float]] = {label: [] for label in COMMANDS}
    for _ in range(repeats):
        for label, args in COMMANDS.items():
            times[label].append(_run_once(args, env))
    return {label: statistics.median(values) for label, values in times.items()}


def import_offenders(env: dict[str, str], top: int) -> list[tuple[int, int, str]]:
    """The ``top`` imports of ``exotraj --help`` by cumulative time: (self [us], cumulative
    [us], module as ``-X importtime`` indents it)."""
    run = _run(["-X", "importtime", "-c", _CLI, "--help"], env, capture_output=True, text=True)
    rows = []
    for line in run.stderr.splitlines():
        if not line.startswith("import time:") or "self [us]" in line:
            continue
        own, cumulative, name = line.removeprefix("import time:").split("|", 2)
        rows.append((int(own), int(cumulative), name.rstrip()))
    return sorted(rows, key=lambda row: -row[1])[:top]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--source", type=Path, default=REPOSITORY,
                        help="a folder holding the exotraj package to measure")
    parser.add_argument("--top", type=int, default=15)
    args = parser.parse_args(argv)
    env = _environment(args.source)
    medians = measure(args.repeats, env)
    numpy_s = medians['python -c "import numpy"']
    print(f"median of {args.repeats} fresh interpreters each (exotraj from {args.source})")
    print(f"{'command':<28}{'time s':>8}{'x numpy':>9}")
    for label, seconds in medians.items():
        print(f"{label:<28}{seconds:>8.3f}{seconds / numpy_s:>9.1f}")
    print(f"\npython -X importtime: exotraj --help, top {args.top} by cumulative time")
    print(f"{'self ms':>8}{'cumul. ms':>10}  module")
    for own, cumulative, name in import_offenders(env, args.top):
        print(f"{own / 1000:>8.1f}{cumulative / 1000:>10.1f}  {name}")


if __name__ == "__main__":
    main()
