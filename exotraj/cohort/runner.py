"""Run a cohort's jobs on Dask and keep each result the moment it arrives.

``run_cohort`` plans the jobs (patients x exercises, each with its scenarios), skips those
whose file is already in the cohort folder, and sends the others to a Dask cluster: by
default a ``distributed.LocalCluster`` of ``workers`` processes, one thread each (the jobs are
CPU-bound Python; processes, not threads, run them in parallel), with ``memory_limit`` per
worker; or, with ``scheduler`` (``tcp://HOST:PORT``), an existing cluster started with
``dask scheduler`` / ``dask worker``, unchanged. Every job is submitted under its own key
(``exotraj-job-<Job.key>``), so it runs once per cohort run. When a worker dies its jobs in
flight are run again on another worker (the scheduler's ``allowed-failures``); nothing that
finished is lost, because each finished job is written to the folder as it completes
(``store.CohortFolder``); an interrupt (Ctrl-C, SIGTERM) loses only the jobs in flight.

The memory a worker needs is what one job needs: one plan and one simulation at a time
(about 0.3 GB for the shipped exercises, 2 GB for a 600 s protocol: ``benchmarks/
bench_memory.py``); the default ``memory_limit`` of 4 GiB per worker lets Dask restart a
worker that grows past it rather than the machine swapping.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from exotraj.cohort.jobs import CohortRow, Job, JobResult, run_job
from exotraj.cohort.store import CohortFolder

__all__ = ["CohortProgress", "DEFAULT_MEMORY_LIMIT", "run_cohort"]

#: Memory per local worker before Dask restarts it (module docstring).
DEFAULT_MEMORY_LIMIT = "4GiB"


@dataclass(frozen=True, slots=True)
class CohortProgress:
    """Where a cohort run stands: jobs done (this run and before), of which failed (a row
    not kept), total jobs, seconds since the start, and the estimated seconds left (None
    until a job of this run has finished)."""

    done: int
    failed: int
    total: int
    elapsed_s: float
    eta_s: float | None


def _failed(result: JobResult | tuple[CohortRow, ...]) -> bool:
    rows = result.rows if isinstance(result, JobResult) else result
    return any(r.outcome != "kept" for r in rows)


def run_cohort(
    jobs: Sequence[Job],
    folder: CohortFolder,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    memory_limit: str = DEFAULT_MEMORY_LIMIT,
    progress: Callable[[CohortProgress], None] | None = None,
) -> tuple[CohortRow, ...]:
    """Run ``jobs`` (module docstring) and return every row, in the order of ``jobs``."""
    start = time.perf_counter()
    finished = folder.finished()
    pending = [job for job in dict((job.key, job) for job in jobs).values()
               if job.key not in finished]
    total = len({job.key for job in jobs})
    done, failed = total - len(pending), sum(_failed(r) for r in finished.values())
    say = progress or (lambda state: None)
    say(CohortProgress(done, failed, total, 0.0, None))
    if pending:
        with _client(workers, scheduler, memory_limit) as client:
            from distributed import as_completed

            futures = [client.submit(run_job, job, key=f"exotraj-job-{job.key}", pure=False)
                       for job in pending]
            ran = 0
            for future in as_completed(futures):
                result = future.result()
                folder.add_job(result)
                finished[result.key] = result.rows
                ran, done = ran + 1, done + 1
                failed += _failed(result)
                elapsed = time.perf_counter() - start
                say(CohortProgress(done, failed, total, elapsed,
                                   elapsed / ran * (total - done)))
    return tuple(row for job in jobs for row in finished[job.key])


class _client:
    """A Dask client on a new ``LocalCluster`` or on ``scheduler``; closes both on exit."""

    def __init__(self, workers: int | None, scheduler: str | None, memory_limit: str) -> None:
        from distributed import Client, LocalCluster

        self.cluster = None
        if scheduler is None:
            self.cluster = LocalCluster(
                n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                processes=True, memory_limit=memory_limit, dashboard_address=None,
                silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
        else:
            self.client = Client(scheduler, timeout="30s")

    def __enter__(self):
        return self.client

    def __exit__(self, *exc: object) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()
