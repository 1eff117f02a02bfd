"""The cohort on real Dask components (acceptance: each job plans and simulates, tens of
seconds): a local two-worker run and the same cohort on a localhost cluster started with
``dask scheduler`` and two ``dask worker`` processes give the same table; killing a worker
mid-run loses and duplicates nothing; an interrupted run resumes, keeping what finished."""

from __future__ import annotations

import csv
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from exotraj.cohort.patients import sample_patients
from exotraj.cohort.runner import run_cohort
from exotraj.cohort.spec import build_jobs, read_protocols
from exotraj.cohort.store import CohortFolder

pytestmark = pytest.mark.acceptance

#: The columns that are wall times: everything else must be equal, whatever ran the jobs.
TIMING_COLUMNS = ("plan_time_s", "simulation_time_s")
COHORT = ["--sample", "3", "--seed", "7", "--exercise", "quiet_standing"]
DASK = str(Path(sys.executable).with_name("dask"))


def _cli(*args: str) -> subprocess.Popen:
    # Ctrl-C's default handler in the child: a suite started in the background of a shell
    # without job control inherits SIGINT ignored, and the interrupt test would not interrupt.
    code = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
            "from exotraj.cli import main; sys.exit(main())")
    return subprocess.Popen([sys.executable, "-c", code, *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _table(folder: Path) -> list[dict[str, str]]:
    with open(folder / "results.csv", newline="") as f:
        return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS}
                for row in csv.DictReader(f)]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def local_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("local") / "cohort"
    proc = _cli("cohort", *COHORT, "--workers", "2", "--out", str(out))
    _, err = proc.communicate(timeout=1200)
    assert proc.returncode == 0, err
    return out


@pytest.fixture(scope="module")
def cluster():
    """A scheduler and two single-threaded workers on localhost: (address, worker processes)."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], stderr=subprocess.DEVNULL)]
    time.sleep(3)
    workers = [subprocess.Popen([DASK, "worker", address, "--nthreads", "1", "--nworkers", "1",
                                 "--no-dashboard", "--memory-limit", "4GiB"],
                                stderr=subprocess.DEVNULL) for _ in range(2)]
    procs += workers
    from distributed import Client

    with Client(address, timeout="60s") as client:
        client.wait_for_workers(2, timeout=120)
    yield address, workers
    for proc in procs:
        proc.terminate()
    for proc in procs:
        proc.wait(timeout=30)


def test_a_local_cohort_writes_its_table_and_every_row_is_kept(local_run):
    table = _table(local_run)
    assert [r["patient_id"] for r in table] == ["p1", "p2", "p3"]
    assert all(r["outcome"] == "kept" and float(r["zmp_margin_m"]) > 0 for r in table)
    assert len(list((local_run / "jobs").glob("*.json"))) == 3


def test_the_same_cohort_on_a_dask_cluster_gives_the_same_table(local_run, cluster, tmp_path):
    address, _ = cluster
    out = tmp_path / "cohort"
    proc = _cli("cohort", *COHORT, "--scheduler", address, "--out", str(out))
    _, err = proc.communicate(timeout=1200)
    assert proc.returncode == 0, err
    assert _table(out) == _table(local_run)


def test_killing_a_worker_loses_and_duplicates_nothing(local_run, cluster, tmp_path):
    """A worker process is killed (SIGKILL) while it runs a job: the scheduler runs that job
    again (its nanny restarts the worker); every job is written once and the table equals the
    local run's."""
    address, _ = cluster
    jobs = build_jobs(sample_patients(3, 7), read_protocols(["quiet_standing"]), seed=7)
    killed = threading.Event()

    def kill_soon() -> None:  # kill the worker process that is running a job, once one is
        from distributed import Client

        with Client(address, timeout="60s") as client:
            pids = client.run(os.getpid)  # worker address -> its process
            deadline = time.monotonic() + 300
            while time.monotonic() < deadline and not killed.is_set():
                busy = [w for w, keys in client.processing().items() if keys]
                if busy:
                    os.kill(pids[busy[0]], signal.SIGKILL)
                    killed.set()
                time.sleep(0.05)

    threading.Thread(target=kill_soon, daemon=True).start()
    with CohortFolder(tmp_path / "cohort") as folder:
        rows = run_cohort(jobs, folder, scheduler=address)
    assert killed.is_set()
    assert sorted(p.name for p in (tmp_path / "cohort" / "jobs").iterdir()) == sorted(
        f"{job.key}.json" for job in jobs)
    assert [r.patient_id for r in rows] == ["p1", "p2", "p3"]
    local = _table(local_run)
    assert [r.zmp_margin_m for r in rows] == [float(r["zmp_margin_m"]) for r in local]


def test_an_interrupted_cohort_resumes_and_keeps_what_finished(local_run, tmp_path):
    out = tmp_path / "cohort"
    proc = _cli("cohort", *COHORT, "--workers", "1", "--out", str(out))
    deadline = time.monotonic() + 900
    while time.monotonic() < deadline and not list((out / "jobs").glob("*.json")
                                                   if (out / "jobs").is_dir() else []):
        time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    first = {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in (out / "jobs").iterdir()}
    assert 1 <= len(first) < 3  # the interrupt came while the other jobs ran or waited
    start = time.monotonic()
    proc = _cli("cohort", *COHORT, "--workers", "2", "--out", str(out))
    _, err = proc.communicate(timeout=1200)
    assert proc.returncode == 0, err
    for name, (mtime, data) in first.items():  # not run again
        path = out / "jobs" / name
        assert path.stat().st_mtime_ns == mtime and path.read_bytes() == data
    assert _table(out) == _table(local_run)
    rerun = time.monotonic()
    proc = _cli("cohort", *COHORT, "--workers", "2", "--out", str(out))
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0 and "3/3 jobs done" in err
    assert time.monotonic() - rerun < (rerun - start)  # nothing left to run
