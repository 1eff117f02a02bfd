"""A table of named columns as the CSV every exotraj output carries: the first row names the
columns (units as suffixes), then one row per sample, nine significant digits."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

__all__ = ["write_columns_csv"]


def write_columns_csv(path: Path, columns: Mapping[str, np.ndarray]) -> None:
    """Write ``columns`` (name -> (n_samples,) array, all the same length) to ``path``."""
    names = list(columns)
    np.savetxt(path, np.column_stack([columns[c] for c in names]), delimiter=",",
               header=",".join(names), comments="", fmt="%.9g")
