"""The model benchmark runs (at a tiny size) so it cannot rot; no timing is asserted."""

from __future__ import annotations

import importlib.util
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_model.py"


def test_bench_model_runs_small() -> None:
    spec = importlib.util.spec_from_file_location("bench_model", BENCH)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    results = module.main(calls=50)
    for routes in results.values():
        assert set(routes) == {"casadi f(numpy)", "casadi buffer(), copy q in",
                               "casadi buffer(), evaluate", "pinocchio jacobianCenterOfMass"}
        assert all(us > 0 for us in routes.values())
