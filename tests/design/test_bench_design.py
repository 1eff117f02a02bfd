"""The design benchmark runs at a small size (so it cannot rot)."""

from __future__ import annotations

import importlib.util
from pathlib import Path


def test_bench_design_runs_small():
    path = Path(__file__).parents[2] / "benchmarks" / "bench_design.py"
    spec = importlib.util.spec_from_file_location("bench_design", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    rows = module.main(small=True, with_nlp=False)
    assert rows[0]["order"] == 21 and rows[1]["order"] <= 12
