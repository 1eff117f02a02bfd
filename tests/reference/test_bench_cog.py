"""The COG benchmark runs (at a tiny size) so it cannot rot; no timing is asserted."""

from __future__ import annotations

import importlib.util
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_cog.py"


def test_bench_cog_runs_small(capsys) -> None:
    """Both planners run on every scenario; the bounded QP tracks the smooth references better
    than the preview, and stays inside its shrunk region where the preview leaves it."""
    spec = importlib.util.spec_from_file_location("bench_cog", BENCH)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    results = module.main(n_repeats=1)
    assert set(results) == {
        "a sagittal",
        "b frontal",
        "a sagittal step",
        "b frontal step",
        "c toe edge step",
    }
    for name in ("a sagittal", "b frontal"):
        row = results[name]
        assert row["qp_time_s"] > 0 and row["preview_time_s"] > 0
        assert row["qp_max_error_m"] <= row["preview_max_error_m"]
        assert row["qp_excess_m"] <= 1e-6
    edge = results["c toe edge step"]
    assert edge["qp_excess_m"] <= 1e-6 < edge["preview_excess_m"]
    assert "QP/prev" in capsys.readouterr().out
