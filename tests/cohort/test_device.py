"""``cohort --device FILE``: every job runs on the device of the file.

Through the in-process path (``run_job``, the cohort folder's outputs; no Dask): the device's
text is in each job and its checksum (of the canonical ``device_toml``) in the job's key, in
every row and in the summary. With 40 N m knee motors (80 N m in the paired model, of which a
plan may use 85 %) a 75 kg patient's forward lean of ``limits_of_equilibrium`` is refused at
plan time naming the knee and that 68 N m, while the default device (200 N m motors) keeps it.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import json

import pytest

from exotraj.cohort.jobs import run_job
from exotraj.cohort.outputs import write_outputs
from exotraj.cohort.patients import read_patients_csv
from exotraj.cohort.spec import build_jobs, read_protocols
from exotraj.cohort.store import CohortFolder
from exotraj.model import Exoskeleton
from exotraj.protocol.device import default_device_file, device_toml, load_device

KNEE_TORQUE_NM = 40.0
#: The plan's share of each motor's torque (docs/device.md).
PLAN_SHARE = 0.85


@pytest.fixture(scope="module")
def weak_knee(tmp_path_factory):
    """(device file, its Exoskeleton): the default device with 40 N m knee motors."""
    text = default_device_file().read_text(encoding="utf-8")
    old = "knee_pitch = { lower_deg = -120, upper_deg = 5, max_torque_nm = 200,"
    assert text.count(old) == 1
    path = tmp_path_factory.mktemp("device") / "weak_knee.toml"
    path.write_text(text.replace(old, old.replace("200", f"{KNEE_TORQUE_NM:g}")), "utf-8")
    return path, load_device(path)


def _jobs(tmp_path, exo=None, device_text=""):
    patients = tmp_path / "patients.csv"
    patients.write_text("id,height_m,mass_kg\np1,1.75,75\n")
    protocols = read_protocols(["limits_of_equilibrium"], (), exo)
    return build_jobs(read_patients_csv(patients), protocols, ["nominal"],
                      device_text=device_text)


def test_the_device_is_in_the_key(weak_knee, tmp_path):
    _, exo = weak_knee
    default, = _jobs(tmp_path)
    weak, = _jobs(tmp_path, exo, device_toml(exo))
    assert weak.exoskeleton() == exo and default.exoskeleton() == Exoskeleton()
    assert weak.key != default.key
    assert weak.device_sha256 == hashlib.sha256(device_toml(exo).encode()).hexdigest()
    # the default device written out is the same device, the same job
    same = dataclasses.replace(default, device_text=device_toml(Exoskeleton()))
    assert same.key == default.key


def test_a_weak_knee_device_refuses_the_lean_in_the_rows_and_summary(weak_knee, tmp_path):
    _, exo = weak_knee
    weak, = _jobs(tmp_path, exo, device_toml(exo))
    default, = _jobs(tmp_path)
    weak_rows, default_rows = run_job(weak).rows, run_job(default).rows
    limit_nm = PLAN_SHARE * 2 * KNEE_TORQUE_NM  # two motors per paired sagittal joint
    assert [r.outcome for r in weak_rows] == ["refused"]
    assert "knee_pitch" in weak_rows[0].reason and f"{limit_nm:.0f} N m" in weak_rows[0].reason
    assert [r.outcome for r in default_rows] == ["kept"]
    assert weak_rows[0].device_sha256 == weak.device_sha256
    assert default_rows[0].device_sha256 == hashlib.sha256(
        device_toml(Exoskeleton()).encode()).hexdigest()
    with CohortFolder(tmp_path / "cohort") as folder:
        write_outputs(folder, weak_rows + default_rows)
    table = list(csv.DictReader(io.StringIO((tmp_path / "cohort" / "results.csv").read_text())))
    assert [r["device_sha256"] for r in table] == [weak.device_sha256, default.device_sha256]
    summary = json.loads((tmp_path / "cohort" / "summary.json").read_text())
    assert summary["device_sha256"] == sorted({weak.device_sha256, default.device_sha256})


def test_an_invalid_device_exits_2_before_any_job(tmp_path, capsys):
    from exotraj.cli import main

    bad = tmp_path / "bad.toml"
    bad.write_text(default_device_file().read_text().replace(
        "motor_time_constant_s = 0.01", "motor_time_constant_s = 10"))
    out = tmp_path / "out"
    assert main(["cohort", "--sample", "2", "--exercise", "quiet_standing", "--device",
                 str(bad), "--out", str(out)]) == 2
    assert "motor_time_constant_s = 10" in capsys.readouterr().err
    assert not out.exists()
