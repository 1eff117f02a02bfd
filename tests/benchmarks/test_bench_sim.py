"""The closed-loop benchmark runs (at a tiny size, both planes) so it cannot rot; no timing is
asserted."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from tests import cache

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_sim.py"


@pytest.mark.acceptance
def test_bench_sim_runs_small() -> None:
    spec = importlib.util.spec_from_file_location("bench_sim", BENCH)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = module.main(duration_s=0.2, repeats=1, plan=cache.plan("step_machine"))
    for plane in ("", "frontal_"):
        assert out[f"{plane}simulated_s"] > 0.19
        closed, bare = (out[f"{plane}{k}_real_time_factor"] for k in ("closed_loop", "bare_rk4"))
        assert closed > 0 and bare > 0
        assert out[f"{plane}ratio"] == closed / bare
