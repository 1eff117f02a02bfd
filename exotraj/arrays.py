"""Small array helpers shared by the stages' frozen dataclasses."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

__all__ = ["read_only"]


def read_only(values: np.ndarray | Iterable[float] | Iterable[Iterable[float]]) -> np.ndarray:
    """A new read-only float array of ``values`` (a copy: the caller's array stays writable)."""
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array
