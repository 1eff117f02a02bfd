"""The cohort's result table: one row per patient x exercise x scenario, as CSV and Parquet.

Columns: the row's inputs and outcome (``CohortRow``'s fields, units in their names), then for
each check that any row has, whether it passed and its value in the check's unit:
``zmp_region_margin_m`` and ``frontal_equilibrium_margin_m`` (the smallest distance to the
support's edge [m]), ``joint_limits_margin_rad`` (the smallest distance to a joint range's end
[rad]), ``torque_limits_ratio`` (the largest |torque| / motor limit [1]). A row without that
check (a refused plan, the other plane's check) has it empty (CSV) or null (Parquet).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import fields
from typing import Any

from exotraj.cohort.jobs import CohortRow

__all__ = ["CHECK_COLUMNS", "table_columns", "to_csv", "to_parquet"]

#: A check's value column, by the check's name (module docstring).
CHECK_COLUMNS = {
    "zmp_region": "zmp_region_margin_m",
    "frontal_equilibrium": "frontal_equilibrium_margin_m",
    "joint_limits": "joint_limits_margin_rad",
    "torque_limits": "torque_limits_ratio",
}
_ROW_FIELDS = [f.name for f in fields(CohortRow) if f.name != "checks"]


def table_columns(rows: Sequence[CohortRow]) -> dict[str, list[Any]]:
    """The table as columns (module docstring): name -> one value per row (None: empty)."""
    names = list(dict.fromkeys(c.name for r in rows for c in r.checks))
    columns: dict[str, list[Any]] = {name: [getattr(r, name) for r in rows]
                                     for name in _ROW_FIELDS}
    for name in names:
        value_column = CHECK_COLUMNS.get(name, f"{name}_value")
        by_row = [{c.name: c for c in r.checks}.get(name) for r in rows]
        columns[f"{name}_passed"] = [None if c is None else c.passed for c in by_row]
        columns[value_column] = [None if c is None else c.value for c in by_row]
    for values in columns.values():
        for i, v in enumerate(values):
            if isinstance(v, float) and math.isnan(v):
                values[i] = None
    return columns


def to_csv(rows: Sequence[CohortRow]) -> bytes:
    """results.csv (floats with 17 significant digits: they read back exactly)."""
    columns = table_columns(rows)
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(columns)
    for i in range(len(rows)):
        writer.writerow("" if values[i] is None else
                        repr(values[i]) if isinstance(values[i], float) else values[i]
                        for values in columns.values())
    return out.getvalue().encode()


def to_parquet(rows: Sequence[CohortRow]) -> bytes:
    """results.parquet (pyarrow), the same columns typed."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table(table_columns(rows))
    sink = io.BytesIO()
    pq.write_table(table, sink)
    return sink.getvalue()
