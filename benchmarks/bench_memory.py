"""Peak memory of ``plan_protocol`` against the protocol's duration, measured side by side.

    python benchmarks/bench_memory.py [--durations-s 10 60 300 600]

Each duration is one protocol of quiet standing held that long (the shipped quiet_standing with
its single phase stretched), planned in a fresh subprocess; the peak resident set size of that
subprocess (``ru_maxrss`` of the child) is printed against the duration, with the slope per
second of exercise and the baseline of a subprocess that only imports the planning stage (a hold
longer than 30 s is planned in windows: ``exotraj.reference.windows``; ``bench_plan.py`` prints
the scaling of a repeated movement).
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_PLAN = """
import sys
from exotraj.model import Patient
from exotraj.protocol import load_protocol
from exotraj.reference.plan import plan_protocol
if len(sys.argv) > 1:
    plan_protocol(load_protocol(sys.argv[1]), Patient())
"""

_PROTOCOL = """name = "{name}"
description = "Quiet standing held for {duration:g} s (memory benchmark)"
plane = "sagittal"
strategy = "ankle"
rate_hz = 200

[compliance]
ankle_pitch = {{ stiffness_nm_rad = 150.0, viscosity_nms_rad = 15.0 }}
knee_pitch = {{ stiffness_nm_rad = 100.0, viscosity_nms_rad = 10.0 }}
hip_pitch = {{ stiffness_nm_rad = 100.0, viscosity_nms_rad = 10.0 }}

[[phases]]
label = "stand"
duration_s = {duration:g}
posture_deg = {{ ankle_pitch = 0.0, knee_pitch = 0.0, hip_pitch = 0.0 }}
zmp_target_m = 0.0
"""


def peak_rss_mb(args: list[str]) -> tuple[float, float]:
    """(peak RSS [MB], wall time [s]) of ``python -c _PLAN args`` in a fresh process."""
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", _PLAN, *args], capture_output=True, text=True,
                          check=False)
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"plan failed: {proc.stderr.strip().splitlines()[-1:]}")
    # wait4 gives this child's own peak (ru_maxrss of RUSAGE_CHILDREN is the max over children).
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_maxrss / 1024.0, elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--durations-s", type=float, nargs="+", default=[10.0, 60.0, 300.0, 600.0])
    args = parser.parse_args()
    base_mb, base_s = peak_rss_mb([])
    print(f"{'duration s':>10} {'peak MB':>9} {'above import MB':>16} {'MB per s':>9} "
          f"{'plan s':>8}")
    print(f"{'(import)':>10} {base_mb:>9.0f} {0:>16.0f} {'':>9} {base_s:>8.1f}")
    with tempfile.TemporaryDirectory() as folder:
        for duration in sorted(args.durations_s):
            name = f"hold_{int(duration)}"
            path = Path(folder) / f"{name}.toml"
            path.write_text(_PROTOCOL.format(name=name, duration=duration))
            # RUSAGE_CHILDREN keeps the largest child so far: durations run in increasing order.
            peak, elapsed = peak_rss_mb([str(path)])
            above = peak - base_mb
            print(f"{duration:>10.0f} {peak:>9.0f} {above:>16.0f} {above / duration:>9.2f} "
                  f"{elapsed:>8.1f}")


if __name__ == "__main__":
    main()
