"""The cohort's inputs: the patients' CSV (every problem named by file, row and column, exit 2),
the Latin-hypercube sample, the scenarios, and the job's key (a hash of its inputs)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from exotraj.cli import main
from exotraj.cohort.jobs import Job, library_versions
from exotraj.cohort.patients import CohortInputError, read_patients_csv, sample_patients
from exotraj.cohort.spec import build_jobs, read_protocols


def _csv(tmp_path, text: str):
    path = tmp_path / "patients.csv"
    path.write_text(text)
    return path


@pytest.mark.parametrize(("text", "expected"), [
    ("id,height_m,mass_kg\np1,0,70\n",
     "row 2, column height_m: '0': expected a number in 1..2.3 m"),
    ("id,height_m\np1,1.7\n", "row 1: missing column 'mass_kg'"),
    ("id,height_m,mass_kg\np1,1.7,70\np1,1.8,80\n", "row 3, column id: 'p1': duplicate of row 2"),
    ("id,height_m,mass_kg,table\np1,1.7,70,dreyfuss\n", "row 2, column table: 'dreyfuss'"),
    ("id,height_m,mass_kg,sex\np1,1.7,70,x\n", "row 2, column sex: 'x'"),
    ("id,height_m,mass_kg,shoe\np1,1.7,70,42\n", "row 1: unknown column 'shoe'"),
    ("id,height_m,mass_kg\n", "no patients"),
])
def test_a_bad_patients_csv_names_file_row_and_column(tmp_path, capsys, text, expected):
    path = _csv(tmp_path, text)
    with pytest.raises(CohortInputError, match=expected):
        read_patients_csv(path)
    code = main(["cohort", "--patients-csv", str(path), "--exercise", "quiet_standing",
                 "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and str(path) in err and expected in err
    assert not (tmp_path / "out").exists()  # refused before anything was written


def test_every_problem_of_a_file_is_reported_at_once(tmp_path):
    path = _csv(tmp_path, "id,height_m,mass_kg\np1,0,70\np1,1.8,9999\n")
    with pytest.raises(CohortInputError) as err:
        read_patients_csv(path)
    assert len(err.value.problems) == 3  # height row 2, duplicate id row 3, mass row 3


def test_a_good_csv_reads_with_its_defaults(tmp_path):
    path = _csv(tmp_path, "id,height_m,mass_kg,sex\na,1.62,55.5,female\nb,1.9,95,\n")
    a, b = read_patients_csv(path)
    assert (a.id, a.height_m, a.mass_kg, a.sex, a.table) == ("a", 1.62, 55.5, "female", "winter")
    assert (b.sex, b.table) == ("male", "winter")
    assert a.bmi_kg_m2 == pytest.approx(55.5 / 1.62**2, rel=1e-15)


def test_the_sample_is_a_latin_hypercube_over_height_and_bmi():
    """Each of the n equal strata of either range holds exactly one patient; the sexes
    alternate; the same seed gives the same patients."""
    n = 24
    patients = sample_patients(n, seed=7, height_range_m=(1.5, 2.0), bmi_range_kg_m2=(18.5, 32))
    height = np.array([p.height_m for p in patients])
    bmi = np.array([p.bmi_kg_m2 for p in patients])
    for values, (lo, hi) in ((height, (1.5, 2.0)), (bmi, (18.5, 32.0))):
        strata = np.floor((values - lo) / (hi - lo) * n).astype(int)
        # (the rounding to 0.1 mm and 1 g moves a value by far less than a stratum's width)
        assert sorted(strata) == list(range(n))
        assert values.min() >= lo - 1e-3 and values.max() <= hi + 1e-3
    assert [p.sex for p in patients[:4]] == ["male", "female", "male", "female"]
    assert len({p.id for p in patients}) == n
    assert sample_patients(n, seed=7) == patients and sample_patients(n, seed=8) != patients


def test_bad_sample_or_scenario_options_exit_2(tmp_path, capsys):
    out = str(tmp_path / "out")
    assert main(["cohort", "--sample", "0", "--out", out]) == 2
    assert "--sample 0: expected at least 1" in capsys.readouterr().err
    assert main(["cohort", "--sample", "2", "--exercise", "quiet_standing", "--scenario",
                 "earthquake", "--out", out]) == 2
    assert "--scenario earthquake: expected one of" in capsys.readouterr().err
    assert main(["cohort", "--sample", "2", "--exercise", "weight_shift", "--scenario",
                 "ankle_push", "--out", out]) == 2
    assert "applies to none of the exercises (weight_shift)" in capsys.readouterr().err
    assert main(["cohort", "--sample", "2", "--exercise", "no_such", "--out", out]) == 2
    assert not (tmp_path / "out").exists()


def test_jobs_cross_patients_and_exercises_with_the_scenarios_of_their_plane():
    patients = sample_patients(2, seed=1)
    protocols = read_protocols(["quiet_standing", "weight_shift"])
    jobs = build_jobs(patients, protocols, ["nominal", "push", "lift_push"], seed=3)
    assert [(j.patient.id, j.exercise, j.scenarios) for j in jobs] == [
        ("p1", "quiet_standing", ("nominal", "push")),
        ("p1", "weight_shift", ("nominal", "lift_push")),
        ("p2", "quiet_standing", ("nominal", "push")),
        ("p2", "weight_shift", ("nominal", "lift_push"))]


def test_the_key_is_a_hash_of_every_input_but_the_source():
    patient = sample_patients(1, seed=1)[0]
    job = Job(patient, "quiet_standing", "text", ("nominal",), 0, library_versions(), "a.toml")
    assert dataclasses.replace(job, source="b.toml").key == job.key
    assert dataclasses.replace(job, keep_files=True).key == job.key
    changed = [dataclasses.replace(job, protocol_text="other"),
               dataclasses.replace(job, seed=1),
               dataclasses.replace(job, scenarios=("push",)),
               dataclasses.replace(job, patient=dataclasses.replace(patient, mass_kg=70.0)),
               dataclasses.replace(job, versions=(("exotraj", "0.0"),))]
    assert len({job.key} | {c.key for c in changed}) == 6
