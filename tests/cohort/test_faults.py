"""Faults in a cohort: ``--fault`` crosses the scenarios (a frontal exercise runs those its
loop models), a bad fault is exit 2, a job's key holds its faults and the supervisor; the rows
carry the four outcomes."""

from __future__ import annotations

import dataclasses

import pytest

from exotraj.cli import main
from exotraj.cohort.jobs import Job, library_versions, run_job
from exotraj.cohort.patients import CohortInputError, read_patients_csv, sample_patients
from exotraj.cohort.spec import build_jobs, read_protocols
from exotraj.cohort.table import table_columns


def test_an_unknown_or_bad_fault_exits_2(tmp_path, capsys):
    out = str(tmp_path / "out")
    assert main(["cohort", "--sample", "2", "--exercise", "quiet_standing", "--fault",
                 "earthquake", "--out", out]) == 2
    assert "--fault earthquake: fault 'earthquake' is unknown" in capsys.readouterr().err
    assert main(["cohort", "--sample", "2", "--exercise", "quiet_standing", "--fault",
                 "motor_weak:2", "--out", out]) == 2
    assert "fault motor_weak: size 2.0" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_faults_run_on_every_scenario_of_the_sagittal_exercises():
    patients = sample_patients(1, seed=1)
    protocols = read_protocols(["quiet_standing", "weight_shift"])
    jobs = build_jobs(patients, protocols, ["nominal"], faults=["latency", "motor_weak:0.6"])
    assert [j.exercise for j in jobs] == ["quiet_standing", "weight_shift"]
    assert jobs[0].runs == (("nominal", "latency:0.002"), ("nominal", "motor_weak:0.6"))
    frontal_only = build_jobs(patients, protocols, ["nominal"], faults=["force_bias"])
    assert [j.exercise for j in frontal_only] == ["quiet_standing"]  # not modelled frontal
    frontal_only = build_jobs(patients, protocols, ["nominal"], faults=["force_bias"])
    assert [j.exercise for j in frontal_only] == ["quiet_standing"]  # not modelled frontal
    both = build_jobs(patients, protocols[:1], ["nominal", "push"], faults=["latency"])
    assert both[0].runs == (("nominal", "latency:0.002"), ("push", "latency:0.002"))
    with pytest.raises(CohortInputError):
        build_jobs(patients, protocols, ["nominal"], faults=["latency:x"])


def test_the_key_holds_the_faults_and_the_supervisor():
    patient = sample_patients(1, seed=1)[0]
    job = Job(patient, "quiet_standing", "text", ("nominal",), 0, library_versions())
    keys = {job.key, dataclasses.replace(job, faults=("latency:0.002",)).key,
            dataclasses.replace(job, supervisor=False).key}
    assert len(keys) == 3


@pytest.mark.acceptance
def test_a_weak_motor_is_refused_and_a_dead_electrode_stops_safely(tmp_path):
    csv = tmp_path / "p.csv"
    csv.write_text("id,height_m,mass_kg\np1,1.75,75\n")
    protocol = read_protocols(["sit_to_stand"])
    job = build_jobs(read_patients_csv(csv), protocol, ["nominal"],
                     faults=["motor_weak:0.1", "emg_dropout"])[0]
    result = run_job(job)
    by_fault = {r.fault: r for r in result.rows}
    refused, stopped = by_fault["motor_weak:0.1"], by_fault["emg_dropout:0.5"]
    assert refused.outcome == "refused" and "self-test" in refused.reason
    assert stopped.outcome == "safe_stop" and "emg_flat" in stopped.reason
    assert stopped.stopped_at_s > 0.0
    columns = table_columns(result.rows)
    assert columns["fault"] == ["motor_weak:0.1", "emg_dropout:0.5"]
    assert columns["outcome"] == ["refused", "safe_stop"]
    assert any(name.startswith("nominal_emg_dropout/") for name in result.files)
