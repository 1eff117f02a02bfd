"""Strict JSON: every JSON file exotraj writes holds no NaN or Infinity token.

Python's ``json`` writes ``NaN`` and ``Infinity`` by default, which no strict JSON parser
reads. ``to_jsonable`` turns NumPy arrays and scalars, tuples and dataclasses into plain
JSON values, a non-finite float into ``null``; ``dumps_strict`` is ``json.dumps`` of that with
``allow_nan=False``; ``loads_strict`` refuses the NaN/Infinity tokens on reading.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import asdict, is_dataclass
from pathlib import PurePath
from typing import Any

import numpy as np

__all__ = ["dumps_strict", "loads_strict", "to_jsonable"]


def to_jsonable(value: Any, default: Callable[[Any], Any] | None = None) -> Any:
    """``value`` as plain JSON values: arrays and tuples as lists, NumPy scalars as Python
    ones, dataclasses as dicts, paths as text, NaN and +-inf as None. Anything else goes
    through ``default`` (None: ``TypeError``, as ``json.dumps``)."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v, default) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v, default) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist(), default)
    if isinstance(value, np.generic):
        return to_jsonable(value.item(), default)
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if value is None or isinstance(value, (str, int, bool)):
        return value
    if isinstance(value, PurePath):
        return str(value)
    if is_dataclass(value) and not isinstance(value, type):
        return to_jsonable(asdict(value), default)
    if default is None:
        raise TypeError(f"{type(value).__name__} is not JSON serializable")
    return to_jsonable(default(value), default)


def dumps_strict(value: Any, default: Callable[[Any], Any] | None = None, **options: Any) -> str:
    """``json.dumps(to_jsonable(value), allow_nan=False, **options)``: strict JSON text."""
    return json.dumps(to_jsonable(value, default), allow_nan=False, **options)


def _refuse(token: str) -> float:
    raise ValueError(f"{token} is not a JSON number (strict JSON has no NaN or Infinity)")


def loads_strict(text: str) -> Any:
    """``json.loads`` that refuses the NaN, Infinity and -Infinity tokens (``ValueError``)."""
    return json.loads(text, parse_constant=_refuse)
