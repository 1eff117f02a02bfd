"""The design benchmark runs at a small size (so it cannot rot)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

#: No controller of any order beats the full-order gamma_opt; its bisection stops at 1e-3.
BISECTION_RTOL = 1e-3


@pytest.mark.acceptance
def test_bench_design_runs_small():
    path = Path(__file__).parents[2] / "benchmarks" / "bench_design.py"
    spec = importlib.util.spec_from_file_location("bench_design", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    rows = module.main(small=True)
    full, reduced, nlp = rows
    assert full["order"] == 21 and reduced["order"] <= 12 and nlp["order"] <= 12
    assert nlp["iterations"] > 0
    assert all(r["gamma_ratio"] >= 1 - BISECTION_RTOL for r in rows)
