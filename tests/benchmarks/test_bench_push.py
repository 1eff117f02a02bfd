"""The push sweep runs (at a tiny size) so it cannot rot: the patent's push (35 N m at 1.3 s,
sit_stand_cycle) is lost without the postural loop and kept with it, as Fig. 26-29."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_push.py"


def test_bench_push_runs_small(capsys) -> None:  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("bench_push", BENCH)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks its module up there
    spec.loader.exec_module(module)
    out = module.main(sizes_nm=(35.0,), times_s=(1.3,), after_s=0.6, compliance=False)
    without, with_loop = out["runs"]
    assert not without.posture_control and not without.kept
    assert with_loop.posture_control and with_loop.kept
    assert out["summary"] == {1.3: (35.0, 35.0)}
    assert "lost 1.3" in capsys.readouterr().out
