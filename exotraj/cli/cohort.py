"""``exotraj cohort``: patients x exercises x scenarios on Dask, into one resumable folder.

Patients from ``--patients-csv FILE`` or ``--sample N`` (a seeded Latin hypercube over
``--height-m LOW:HIGH`` and ``--bmi LOW:HIGH``, both sexes); exercises ``--exercise NAME ...``
and/or ``--protocol FILE ...`` (default: every shipped exercise); ``--scenario NAME ...``
(default nominal; each exercise runs those of its plane that apply to it); ``--fault
NAME[:SIZE] ...`` (on the nominal scenario, or on each named scenario; sagittal exercises);
``--no-supervisor`` runs without the safety supervisor; ``--device FILE`` every job on that
device (``docs/device.md``: its text in each job, its checksum in the job's key and in the
results' ``device_sha256`` column). ``--workers N``
local worker processes (default: the cores), or ``--scheduler tcp://HOST:PORT`` for an
existing Dask cluster. The folder ``--out`` (default ``out/cohort``) holds one file per
finished job, so the same command again resumes where it stopped; at the end it holds
results.csv, results.parquet, summary.json and report.html, and ``runs/`` with the files of
the runs not kept (of every run with ``--keep-all``).

Exit codes: 0 every row kept, stopped safely by the supervisor, or refused (at plan time or
by the self-test: the device cannot carry that patient, with the reason); 1 a row lost its
equilibrium, broke a limit or hit an error; 2 invalid input
(the message names the file, row and column, or the option); 130 Ctrl-C and 143 SIGTERM (the
finished jobs are kept: rerun to resume).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from exotraj.cli.device_option import add_device_argument, load_device_option

__all__ = ["add_cohort_parser", "run_cohort_command"]


def _range(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(part) for part in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected LOW:HIGH, e.g. 1.5:2.0") from None
    return lo, hi


def add_cohort_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``cohort`` to ``subparsers`` (light: the runner is imported when it runs)."""
    parser = subparsers.add_parser("cohort", help="run patients x exercises x scenarios")
    who = parser.add_mutually_exclusive_group(required=True)
    who.add_argument("--patients-csv", type=Path,
                     help="CSV with columns id,height_m,mass_kg[,sex,table]")
    who.add_argument("--sample", type=int, metavar="N",
                     help="sample N patients (Latin hypercube over height and BMI)")
    parser.add_argument("--height-m", type=_range, default=(1.5, 2.0), metavar="LOW:HIGH",
                        help="--sample's height range [m] (default 1.5:2.0)")
    parser.add_argument("--bmi", type=_range, default=(18.5, 32.0), metavar="LOW:HIGH",
                        help="--sample's BMI range [kg/m^2] (default 18.5:32)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the sample and of every run's noise (default 0)")
    parser.add_argument("--exercise", nargs="+", default=[], metavar="NAME",
                        help="shipped exercises (default: all, unless --protocol)")
    parser.add_argument("--protocol", nargs="+", default=[], type=Path, metavar="FILE",
                        help="protocol TOML files (the author's own)")
    parser.add_argument("--scenario", nargs="+", default=["nominal"], metavar="NAME",
                        help="scenarios (default nominal)")
    parser.add_argument("--fault", nargs="+", default=[], metavar="NAME[:SIZE]",
                        help="faults, each run on every scenario (a frontal exercise runs "
                             "those its loop models)")
    parser.add_argument("--no-supervisor", action="store_true",
                        help="run without the run-time safety supervisor")
    parser.add_argument("--workers", type=int, default=None,
                        help="local Dask worker processes (default: the cores)")
    parser.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                        help="an existing Dask scheduler to run the jobs on")
    parser.add_argument("--out", type=Path, default=Path("out/cohort"),
                        help="the cohort's folder (default out/cohort); rerun to resume")
    parser.add_argument("--keep-all", action="store_true",
                        help="keep every run's files in runs/, not only those not kept")
    parser.add_argument("--json", action="store_true", help="print summary.json")
    add_device_argument(parser)
    parser.set_defaults(run=run_cohort_command)
    return parser


class _Progress:
    """A progress bar on a terminal (tqdm), one plain line per finished job otherwise."""

    def __init__(self) -> None:
        self.bar: Any = None
        self.last = -1

    def __call__(self, state) -> None:
        eta = "" if state.eta_s is None else f", ETA {state.eta_s:.0f} s"
        if sys.stderr.isatty():
            if self.bar is None:
                from tqdm import tqdm

                self.bar = tqdm(total=state.total, initial=state.done, unit="job",
                                file=sys.stderr)
            self.bar.update(state.done - self.bar.n)
            self.bar.set_postfix_str(f"failed {state.failed}")
        elif state.done != self.last:
            print(f"exotraj cohort: {state.done}/{state.total} jobs done, {state.failed} "
                  f"failed, {state.elapsed_s:.0f} s{eta}", file=sys.stderr, flush=True)
        self.last = state.done

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_cohort_command(args: argparse.Namespace) -> int:
    """``exotraj cohort`` (module docstring)."""
    from exotraj.cohort.outputs import summary_json, write_outputs
    from exotraj.cohort.patients import CohortInputError, read_patients_csv, sample_patients
    from exotraj.cohort.runner import run_cohort
    from exotraj.cohort.spec import build_jobs, read_protocols
    from exotraj.cohort.store import CohortFolder
    from exotraj.export.output_guard import terminate_as_exception
    from exotraj.jsonio import dumps_strict
    from exotraj.protocol.device import device_toml

    if args.workers is not None and args.workers < 1:
        raise CohortInputError([f"--workers {args.workers}: expected at least 1"])
    if args.workers is not None and args.scheduler is not None:
        raise CohortInputError(["--workers with --scheduler: the cluster has its own workers"])
    patients = (read_patients_csv(args.patients_csv) if args.patients_csv is not None
                else sample_patients(args.sample, args.seed, args.height_m, args.bmi))
    exo = load_device_option(args)  # every job runs on it; its file is in each job's key
    protocols = read_protocols(args.exercise, [str(p) for p in args.protocol], exo)
    device_text = "" if args.device is None else device_toml(exo)
    jobs = build_jobs(patients, protocols, args.scenario, args.seed, args.keep_all,
                      args.fault, not args.no_supervisor, device_text)
    progress = _Progress()
    print(f"exotraj cohort: {len(patients)} patients x {len(protocols)} exercises = "
          f"{len(jobs)} jobs -> {args.out}", file=sys.stderr, flush=True)
    with terminate_as_exception(), CohortFolder(args.out) as folder:
        try:
            rows = run_cohort(jobs, folder, workers=args.workers, scheduler=args.scheduler,
                              progress=progress)
        finally:
            progress.close()
        summary = write_outputs(folder, rows)
    if args.json:
        print(dumps_strict(summary_json(summary, rows), indent=2))
    else:
        lo, hi = summary.pass_rate_ci95
        rate = "n/a" if math.isnan(summary.pass_rate) else f"{100 * summary.pass_rate:.1f} %"
        counts = ", ".join(f"{n} {k}" for k, n in summary.outcomes.items() if n)
        print(f"cohort: {summary.rows} runs: {counts}; kept {rate} (95 % CI {100 * lo:.1f}-"
              f"{100 * hi:.1f} %) -> {args.out}")
        for exercise, (pid, margin) in summary.worst.items():
            print(f"  {exercise}: worst {pid}, margin {1000 * margin:.1f} mm")
    bad = summary.outcomes["lost"] + summary.outcomes["error"]
    return 0 if bad == 0 else 1
