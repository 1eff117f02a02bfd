"""A recorded input log of the compiled step: ``StepLog`` (per sample, the measurement m and
the reference r of ``exotraj.control.compiled.layout``) and its CSV form, the file the C
harness replays.

The CSV: one header line of column names (the measurement's then the reference's,
``StepLayout.measurement_names`` / ``reference_names``), then one line per sample: ``time_s``
first, then the 3 n + 2 measurement and the 3 + 6 n reference values, comma separated, each
printed with 17 significant digits (``%.17g``: a double read back is the same double).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["StepLog", "read_step_log", "write_step_log"]


@dataclass(frozen=True, slots=True, eq=False)
class StepLog:
    """time_s (N,) [s]; m (N, 3 n + 2); r (N, 3 + 6 n) (module docstring)."""

    time_s: np.ndarray
    m: np.ndarray
    r: np.ndarray

    def __post_init__(self) -> None:
        for name in ("time_s", "m", "r"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if not (self.m.shape[0] == self.r.shape[0] == self.time_s.shape[0]):
            raise ValueError("StepLog: time_s, m and r must have one row per sample")

    @property
    def n_samples(self) -> int:
        return int(self.time_s.shape[0])


def write_step_log(log: StepLog, path: Path, names: tuple[str, ...]) -> None:
    """Write ``log`` as the CSV of the module docstring; ``names``: the m and r columns."""
    table = np.column_stack([log.time_s, log.m, log.r])
    header = ",".join(("time_s",) + names)
    np.savetxt(path, table, fmt="%.17g", delimiter=",", header=header, comments="")


def read_step_log(path: Path, n_measurement: int) -> StepLog:
    """The ``StepLog`` of a CSV written by ``write_step_log`` (``n_measurement`` m columns)."""
    table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return StepLog(table[:, 0], table[:, 1:1 + n_measurement], table[:, 1 + n_measurement:])
