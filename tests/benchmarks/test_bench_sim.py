"""The closed-loop benchmark runs (at a tiny size) so it cannot rot; no timing is asserted."""

from __future__ import annotations

import importlib.util
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_sim.py"


def test_bench_sim_runs_small() -> None:
    spec = importlib.util.spec_from_file_location("bench_sim", BENCH)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = module.main(duration_s=0.2, repeats=1)
    assert out["simulated_s"] > 0.19
    assert out["closed_loop_real_time_factor"] > 0 and out["bare_rk4_real_time_factor"] > 0
    assert out["ratio"] == out["closed_loop_real_time_factor"] / out["bare_rk4_real_time_factor"]
