"""OpenSim motion (.mot) and storage (.sto) tables, as OpenSim 4's IK tool writes them.

Header: the table name, ``version=1``, ``nRows``, ``nColumns`` (time included),
``inDegrees=yes|no``, free-text lines, ``endheader``; then a TAB-separated label row starting
with ``time`` and one row of numbers per sample (see reference/formats.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from exotraj.errors import ExotrajError

__all__ = ["read_opensim_table", "write_opensim_table"]


def write_opensim_table(path: str | Path, table_name: str, time_s: np.ndarray,
                        columns: Mapping[str, np.ndarray], in_degrees: bool,
                        comments: tuple[str, ...] = ()) -> None:
    """Write ``columns`` (name -> (n_samples,)) against ``time_s`` [s]."""
    t = np.asarray(time_s, dtype=float)
    names = list(columns)
    data = np.column_stack([t] + [np.asarray(columns[c], dtype=float) for c in names])
    lines = [table_name, "version=1", f"nRows={data.shape[0]}", f"nColumns={data.shape[1]}",
             f"inDegrees={'yes' if in_degrees else 'no'}", "",
             "Units are S.I. units (second, meters, Newtons, ...)",
             "If the header above contains a line with 'inDegrees', this indicates whether "
             "rotational values are in degrees (yes) or radians (no).", *comments, "",
             "endheader", "\t".join(["time", *names])]
    lines += ["\t".join(f"{v:.8f}" for v in row) for row in data]
    Path(path).write_text("\n".join(lines) + "\n")


def read_opensim_table(path: str | Path) -> tuple[dict[str, str], list[str], np.ndarray]:
    """Header key=value pairs, column labels and data (n_rows, n_columns) of a .mot/.sto."""
    text = Path(path).read_text().replace("\r\n", "\n").split("\n")
    try:
        end = next(i for i, line in enumerate(text) if line.strip() == "endheader")
    except StopIteration:
        raise ExotrajError(f"{path}: no 'endheader' line: not an OpenSim table") from None
    header = dict(line.split("=", 1) for line in text[1:end] if "=" in line)
    labels = text[end + 1].split("\t")
    if labels[0] != "time":
        raise ExotrajError(f"{path}: the first column label is {labels[0]!r}, expected 'time'")
    rows = [list(map(float, line.split("\t"))) for line in text[end + 2:] if line.strip()]
    data = np.array(rows)
    if data.shape[1] != len(labels):
        raise ExotrajError(f"{path}: {data.shape[1]} values per row for {len(labels)} labels")
    return header, labels, data
