"""The patient's ankle push (Fig. 26-29, [0126]-[0128]) swept over its size and its time, with
and without the postural loop: which pushes the exoskeleton keeps, which it loses.

    python benchmarks/bench_push.py [--sizes-nm 2,5,...] [--times-s 0.5,1.3,...] [--after-s S]

Each run is the ``ankle_push`` scenario of ``exotraj simulate`` on the sit-stand cycle with
keyframe references (as the patent ran Fig. 26-29 and as tests/simulation/sagittal runs
them): the therapist's soft ankle (``SOFT_ANKLE``, k_o = 150 N m/rad, beta_o = 15 N m s/rad,
instead of the exercise's 500 N m/rad), the hip strategy, a raised-cosine push of the
patient's ankle forward over 0.6 s starting at the given time, the inhibitor off in both
runs (so that only the postural loop differs, as the Fig. 20-29 tests). A run ends
``--after-s`` after the push starts (the ZMP has settled by then) or where the ZMP leaves the
footplate (-0.05..0.25 m). The table gives, per push, the ZMP's extreme and the outcome
without and with the postural loop; then, per push time, the smallest push lost without
the loop and the largest kept with it (within the sweep). ``compliance_table`` adds the
ZMP's sensitivity to a small push, soft against stiff ankle, without the loop. docs/
ankle_push.md states the numbers this prints.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from exotraj.model import Patient
from exotraj.protocol import load_exercise
from exotraj.simulation import SimulationSettings, build_problem, simulate
from exotraj.simulation.sagittal.patient_model import BellTorque
from exotraj.simulation.sagittal.scenarios import SOFT_ANKLE

#: Push peaks [N m]: none (the push-free margin), then from below the smallest push lost
#: without the postural loop to past the largest kept with it.
DEFAULT_SIZES_NM = (0.0, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0, 35.0, 50.0, 70.0, 100.0)
#: Push starts [s]: standing, the patent's (0.3 s into the forward lean, where
#: ``ankle_push`` puts it), late in the lean, seated, while rising.
DEFAULT_TIMES_S = (0.5, 1.3, 2.2, 4.3, 5.3)
#: How long a run lasts after the push starts [s].
AFTER_PUSH_S = 2.0
#: The push's duration [s] (the scenario's).
PUSH_DURATION_S = 0.6


@dataclass(frozen=True, slots=True)
class PushRun:
    """One run: push peak [N m] and start [s], postural loop on or off; ZMP extremes [m];
    kept: the ZMP stayed on the footplate; lost_at_s: where it left, else None."""

    size_nm: float
    time_s: float
    posture_control: bool
    zmp_min_m: float
    zmp_max_m: float
    kept: bool
    lost_at_s: float | None


@functools.cache
def _base_problem(scenario: str = "ankle_push"):  # type: ignore[no-untyped-def]
    return build_problem(load_exercise("sit_stand_cycle"), Patient(), scenario, "keyframe")


def run_push(size_nm: float, time_s: float, posture_control: bool,
             after_s: float = AFTER_PUSH_S, scenario: str = "ankle_push") -> PushRun:
    """One push of ``size_nm`` [N m] starting at ``time_s`` [s] (module docstring);
    ``scenario`` "nominal" keeps the exercise's own (stiff) ankle compliance."""
    base = _base_problem(scenario)
    push = (BellTorque("ankle_pitch", size_nm, time_s, PUSH_DURATION_S),) if size_nm else ()
    problem = dataclasses.replace(base, patient_pushes=push,
                                  reference=base.reference.truncated(time_s + after_s))
    result = simulate(problem, SimulationSettings(posture_control=posture_control,
                                                  inhibitor=False))
    zmp = result.zmp_x_m[:, 0]
    return PushRun(size_nm, time_s, posture_control, float(zmp.min()), float(zmp.max()),
                   result.equilibrium_kept, result.lost_at_s)


def sweep(sizes_nm: tuple[float, ...] = DEFAULT_SIZES_NM,
          times_s: tuple[float, ...] = DEFAULT_TIMES_S,
          after_s: float = AFTER_PUSH_S) -> list[PushRun]:
    """Every push size at every time, without then with the postural loop."""
    return [run_push(size, at, loop, after_s) for at in times_s for size in sizes_nm
            for loop in (False, True)]


def summary(runs: list[PushRun]) -> dict[float, tuple[float | None, float | None]]:
    """Per push time [s]: (smallest push lost without the postural loop, largest push kept
    with it) [N m], None where the sweep has none."""
    out: dict[float, tuple[float | None, float | None]] = {}
    for at in sorted({r.time_s for r in runs}):
        lost = [r.size_nm for r in runs if r.time_s == at and not r.posture_control
                and not r.kept and r.size_nm > 0]
        kept = [r.size_nm for r in runs if r.time_s == at and r.posture_control and r.kept
                and r.size_nm > 0]
        out[at] = (min(lost) if lost else None, max(kept) if kept else None)
    return out


def compliance_table(size_nm: float = 2.0, time_s: float = 1.3,
                     after_s: float = AFTER_PUSH_S) -> dict[str, float]:
    """The ZMP's largest excursion from the push-free run [m] for a ``size_nm`` push without
    the postural loop, with the soft ankle (``ankle_push``) and the exercise's own ankle
    (``nominal``), and their ratio."""
    shift = {}
    for name, scenario in (("soft", "ankle_push"), ("stiff", "nominal")):
        base = _base_problem(scenario)
        ref = base.reference.truncated(time_s + after_s)
        runs = []
        for push in ((), (BellTorque("ankle_pitch", size_nm, time_s, PUSH_DURATION_S),)):
            problem = dataclasses.replace(base, patient_pushes=push, reference=ref)
            settings = SimulationSettings(posture_control=False, inhibitor=False,
                                          stop_on_loss=False)
            runs.append(simulate(problem, settings).zmp_x_m[:, 0])
        n = min(len(r) for r in runs)
        shift[name] = float(np.max(np.abs(runs[1][:n] - runs[0][:n])))
    return {"soft_zmp_shift_m": shift["soft"], "stiff_zmp_shift_m": shift["stiff"],
            "ratio": shift["soft"] / shift["stiff"], "size_nm": size_nm, "time_s": time_s}


def _zmp_range(run: PushRun) -> str:
    return f"{1e3 * run.zmp_min_m:+.1f}..{1e3 * run.zmp_max_m:+.1f}"


def _outcome(run: PushRun) -> str:
    return "kept" if run.kept else f"lost {run.lost_at_s:.2f} s"


def format_table(runs: list[PushRun]) -> str:
    """One line per push: time, size, ZMP range and outcome without / with the loop."""
    lines = [f"{'start s':>7} {'push N m':>8}  {'without: ZMP mm':>17} {'outcome':>12}  "
             f"{'with: ZMP mm':>17} {'outcome':>12}"]
    by_key = {(r.time_s, r.size_nm, r.posture_control): r for r in runs}
    for at, size in sorted({(r.time_s, r.size_nm) for r in runs}):
        off, on = by_key[(at, size, False)], by_key[(at, size, True)]
        lines.append(f"{at:7.2f} {size:8.1f}  {_zmp_range(off):>17} {_outcome(off):>12}  "
                     f"{_zmp_range(on):>17} {_outcome(on):>12}")
    return "\n".join(lines)


def main(sizes_nm: tuple[float, ...] = DEFAULT_SIZES_NM,
         times_s: tuple[float, ...] = DEFAULT_TIMES_S, after_s: float = AFTER_PUSH_S,
         compliance: bool = True) -> dict[str, object]:
    """Run the sweep, print the tables; returns the runs, the summary and the compliance."""
    runs = sweep(sizes_nm, times_s, after_s)
    print(f"ankle push on sit_stand_cycle (keyframe references), soft ankle k_o = "
          f"{SOFT_ANKLE[0]:g} N m/rad, beta_o = {SOFT_ANKLE[1]:g} N m s/rad, "
          f"{PUSH_DURATION_S:g} s bell, inhibitor off; footplate -50..+250 mm")
    print(format_table(runs))
    table = summary(runs)
    print(f"\n{'start s':>7} {'smallest lost without loop':>27} {'largest kept with loop':>23}")
    for at, (lost, kept) in table.items():
        print(f"{at:7.2f} {'none' if lost is None else f'{lost:g} N m':>27} "
              f"{'none' if kept is None else f'{kept:g} N m':>23}")
    out: dict[str, object] = {"runs": runs, "summary": table}
    if compliance:
        c = compliance_table(after_s=after_s)
        print(f"\nwithout the loop, a {c['size_nm']:g} N m push at {c['time_s']:g} s moves the "
              f"ZMP {1e3 * c['soft_zmp_shift_m']:.1f} mm with the soft ankle, "
              f"{1e3 * c['stiff_zmp_shift_m']:.1f} mm with the exercise's "
              f"(ratio {c['ratio']:.1f})")
        out["compliance"] = c
    return out


def _floats(text: str) -> tuple[float, ...]:
    return tuple(float(x) for x in text.split(","))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes-nm", type=_floats, default=DEFAULT_SIZES_NM)
    parser.add_argument("--times-s", type=_floats, default=DEFAULT_TIMES_S)
    parser.add_argument("--after-s", type=float, default=AFTER_PUSH_S)
    parsed = parser.parse_args()
    main(parsed.sizes_nm, parsed.times_s, parsed.after_s)
