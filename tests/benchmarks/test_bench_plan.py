"""The plan benchmark runs (tiny) so it cannot rot; no timing is asserted."""

from __future__ import annotations

import importlib.util
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_plan.py"


def test_bench_plan_runs_small() -> None:
    spec = importlib.util.spec_from_file_location("bench_plan", BENCH)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    results = module.main(n_repeats=1, exercises=["sit_to_stand"])
    row = results["plans"]["sit_to_stand"]
    assert row["duration_s"] == 5.0 and row["first_s"] > 0 and row["zmp_margin_m"] > 0
    assert "a sagittal" in results["cog"]
