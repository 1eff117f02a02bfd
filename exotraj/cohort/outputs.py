"""The cohort's summary files, written (again) at the end of every run: results.csv,
results.parquet, summary.json and report.html, beside the jobs' files in the cohort folder."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

from exotraj._version import __version__
from exotraj.cohort.jobs import CohortRow
from exotraj.cohort.page import cohort_page
from exotraj.cohort.store import CohortFolder
from exotraj.cohort.summary import CohortSummary, summarize
from exotraj.cohort.table import to_csv, to_parquet
from exotraj.jsonio import dumps_strict

__all__ = ["summary_json", "write_outputs"]


def summary_json(summary: CohortSummary, rows: Sequence[CohortRow]) -> dict[str, object]:
    """summary.json: the summary's numbers with their units named."""
    def trend(t):
        return None if t is None else dataclasses.asdict(t)

    return {
        "exotraj_version": __version__,
        "runs": summary.rows,
        "outcomes": summary.outcomes,
        "pass_rate": summary.pass_rate,
        "pass_rate_ci95": list(summary.pass_rate_ci95),
        "pass_rate_interval": "Wilson score, 95 %",
        "worst": {e: {"patient_id": pid, "zmp_margin_m": m}
                  for e, (pid, m) in summary.worst.items()},
        "refused": {e: list(ids) for e, ids in summary.refused.items()},
        "margin_trend_vs_height": {e: trend(t) for e, t in summary.trend_height.items()},
        "margin_trend_units": "slope [m per m of height] / [m per kg/m^2 of BMI], "
                              "intercept [m]",
        "margin_trend_vs_bmi": {e: trend(t) for e, t in summary.trend_bmi.items()},
        "patients": len({r.patient_id for r in rows}),
        "exercises": list(dict.fromkeys(r.exercise for r in rows)),
        "device_sha256": sorted({r.device_sha256 for r in rows if r.device_sha256}),
    }


def write_outputs(folder: CohortFolder, rows: Sequence[CohortRow]) -> CohortSummary:
    """Write the four files from ``rows``; returns the summary."""
    summary = summarize(rows)
    links = {}
    for row in rows:
        where = folder.runs_of(row)
        if where is not None:
            links[(row.patient_id, row.exercise, row.run_label)] = where
    folder.add_file("results.csv", to_csv(rows))
    folder.add_file("results.parquet", to_parquet(rows))
    folder.add_file("summary.json",
                    (dumps_strict(summary_json(summary, rows), indent=2) + "\n").encode())
    folder.add_file("report.html", cohort_page(rows, summary, links,
                                               f"exotraj cohort: {folder.path.name}").encode())
    return summary
