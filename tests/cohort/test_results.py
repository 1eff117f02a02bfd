"""The cohort's numbers and files: the Wilson interval against SciPy's, the margin's trend
recovered from rows on a known line, the table read back exactly (CSV and Parquet), and the
folder: a finished job is kept, a rerun reads it back, a foreign file is refused."""

from __future__ import annotations

import csv
import dataclasses
import io
import math

import pyarrow.parquet as pq
import pytest
from scipy.stats import binomtest

from exotraj.cohort.jobs import CheckValue, CohortRow, JobResult
from exotraj.cohort.outputs import write_outputs
from exotraj.cohort.store import CohortFolder
from exotraj.cohort.summary import summarize, wilson_interval
from exotraj.cohort.table import to_csv, to_parquet
from exotraj.errors import OutputFolderError


def _row(i: int, outcome: str = "kept", height: float = 1.7, bmi: float = 24.0,
         margin: float = 0.02, exercise: str = "quiet_standing") -> CohortRow:
    mass = bmi * height**2
    return CohortRow(
        job_key=f"k{i}", patient_id=f"p{i}", height_m=height, mass_kg=mass, bmi_kg_m2=bmi,
        sex="male", table="deleva", exercise=exercise, plane="sagittal", protocol_sha256="h",
        scenario="nominal", seed=0, outcome=outcome,
        zmp_margin_m=margin if outcome in ("kept", "lost") else math.nan,
        reason="" if outcome == "kept" else "why", plan_time_s=1.0, simulation_time_s=2.0,
        checks=() if outcome == "refused" else (
            CheckValue("zmp_region", outcome == "kept", margin, 0.0),
            CheckValue("torque_limits", True, 0.5 + i * 1e-3, 0.999)))


@pytest.mark.parametrize(("k", "n"), [(0, 1), (23, 24), (24, 24), (7, 20), (1, 3)])
def test_wilson_interval_equals_scipys(k, n):
    expected = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(expected.low, abs=1e-12)
    assert hi == pytest.approx(expected.high, abs=1e-12)


def test_summary_counts_worst_and_the_trend_of_a_known_line():
    """Margins on margin = 0.05 - 0.02 (height - 1.5) are recovered: slope -0.02 m/m, r^2 1."""
    heights = [1.5, 1.6, 1.7, 1.8, 1.9]
    rows = [_row(i, height=h, bmi=20 + i, margin=0.05 - 0.02 * (h - 1.5))
            for i, h in enumerate(heights)]
    rows += [_row(9, outcome="refused", height=2.0), _row(10, outcome="error")]
    s = summarize(rows)
    assert s.outcomes == {"kept": 5, "safe_stop": 0, "refused": 1, "lost": 0, "error": 1}
    assert s.pass_rate == pytest.approx(5 / 6)  # the error row is not a verdict
    assert s.pass_rate_ci95 == wilson_interval(5, 6)
    assert s.worst["quiet_standing"] == ("p4", pytest.approx(0.05 - 0.02 * 0.4))
    assert s.refused["quiet_standing"] == ("p9",)
    trend = s.trend_height["quiet_standing"]
    assert trend is not None and trend.n == 5
    assert trend.slope == pytest.approx(-0.02, abs=1e-12)
    assert trend.intercept == pytest.approx(0.05 + 0.02 * 1.5, abs=1e-12)
    assert trend.r_squared == pytest.approx(1.0, abs=1e-12)


def test_the_table_reads_back_exactly_from_csv_and_parquet():
    rows = [_row(0), _row(1, outcome="refused"), _row(2, outcome="lost", margin=-0.003)]
    back = list(csv.DictReader(io.StringIO(to_csv(rows).decode())))
    assert [r["outcome"] for r in back] == ["kept", "refused", "lost"]
    assert float(back[2]["zmp_margin_m"]) == rows[2].zmp_margin_m
    assert float(back[0]["torque_limits_ratio"]) == rows[0].checks[1].value
    assert back[1]["zmp_margin_m"] == "" and back[1]["zmp_region_passed"] == ""
    table = pq.read_table(io.BytesIO(to_parquet(rows))).to_pydict()
    assert table["zmp_region_margin_m"] == [0.02, None, -0.003]
    assert table["zmp_region_passed"] == [True, None, False]
    assert table["height_m"] == [r.height_m for r in rows]


def test_a_finished_job_is_kept_and_read_back_by_the_next_run(tmp_path):
    out = tmp_path / "cohort"
    lost = dataclasses.replace(_row(0, outcome="lost", margin=-0.01), scenario="push")
    rows = (_row(0), lost)  # one job: one patient, two scenarios
    with CohortFolder(out) as folder:
        folder.add_job(JobResult("abc", rows, {"push/plan/reference.csv": b"t\n0\n"}))
        assert folder.runs_of(rows[1]) == "runs/p0_quiet_standing/push"
        assert folder.runs_of(rows[0]) is None
    with CohortFolder(out) as folder:
        back = folder.finished()
        assert list(back) == ["abc"] and back["abc"][1].zmp_margin_m == -0.01
        assert back["abc"][0].checks == rows[0].checks
        write_outputs(folder, list(back["abc"]))
    page = (out / "report.html").read_text()
    assert "http://" not in page and "https://" not in page and "<script" not in page
    assert 'href="runs/p0_quiet_standing/push/"' in page  # the run not kept links its files
    assert (out / "runs/p0_quiet_standing/push/plan/reference.csv").read_bytes() == b"t\n0\n"
    for name in ("results.csv", "results.parquet", "summary.json", "jobs/abc.json"):
        assert (out / name).is_file()


def test_a_folder_with_a_foreign_file_is_refused(tmp_path):
    out = tmp_path / "cohort"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(OutputFolderError):
        CohortFolder(out)
    assert (out / "notes.txt").read_text() == "mine"
