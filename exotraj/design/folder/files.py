"""The files of a design folder: their names, which of them a path means, and reading them.

``design_folder`` says which folder a ``--controller PATH`` means (the folder, or the folder
of one of its design files: never the parent's other content); ``read_design_files`` reads
one design's ``<stem>.npz`` and ``<stem>.json``. Every problem (a missing file, a truncated,
empty or garbage archive, a text that is not strict JSON) is a ``ControllerFileError`` naming
the file, the field and what was expected: never a zipfile or JSON traceback.
"""

from __future__ import annotations

import json
import math
import pickle
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from exotraj.design.verify import SAMPLE_TIME_S
from exotraj.errors import DesignError

__all__ = [
    "CONTROLLER_FILES",
    "INHIBITED_FILES",
    "SAMPLE_TIME_S",
    "SCHEDULE_FILE",
    "SCHEDULE_FOLDERS",
    "ControllerFileError",
    "DesignFiles",
    "design_folder",
    "read_design_files",
    "read_json",
]

#: The two files of one design (``exotraj design``).
CONTROLLER_FILES = ("controller.npz", "controller.json")
#: The inhibited ([0117], stiff admittance) design written beside them.
INHIBITED_FILES = ("controller_inhibited.npz", "controller_inhibited.json")
#: The file that makes a folder a sagittal posture schedule (one design folder per node).
SCHEDULE_FILE = "schedule.json"
#: The subfolders of a frontal schedule's designs, after the lift-off one in the folder itself.
SCHEDULE_FOLDERS = ("hold",)
#: A design whose field is missing: what the message asks for.
_REWRITE = "a field written by `exotraj design` (re-run it)"


class ControllerFileError(DesignError, ValueError):
    """A controller file of ``exotraj design`` is missing, malformed or does not fit."""

    def __init__(self, path: Path | str, field: str, value: object, expected: str) -> None:
        self.path, self.field, self.value, self.expected = str(path), field, value, expected
        shown = value if len(repr(value)) < 200 else f"{repr(value)[:200]}..."
        super().__init__(f"{path}: {field} = {shown!r}: expected {expected}")


@dataclass(frozen=True, slots=True)
class DesignFiles:
    """One design's two files as read: ``npz``/``json`` their paths, ``data`` the archive's
    arrays, ``doc`` the JSON object."""

    npz: Path
    json: Path
    data: dict[str, np.ndarray]
    doc: dict[str, Any]

    @property
    def folder(self) -> Path:
        return self.npz.parent


def design_folder(path: Path | str) -> Path:
    """The design folder ``path`` means: ``path`` itself, or the folder of the design file
    ``path`` names (``CONTROLLER_FILES``, ``INHIBITED_FILES`` or ``SCHEDULE_FILE``)."""
    path = Path(path)
    if not path.exists():
        raise ControllerFileError(
            path, "path", "missing", "the --out folder of `exotraj design` (or a file in it)"
        )
    if path.is_dir():
        return path
    if path.name not in CONTROLLER_FILES + INHIBITED_FILES + (SCHEDULE_FILE,):
        raise ControllerFileError(
            path, "file name", path.name, f"a design folder or one of {', '.join(CONTROLLER_FILES)}"
        )
    return path.parent


def _non_finite_key(value: Any, prefix: str = "") -> str | None:
    """The key (``a.b[2]``) of the first NaN or +-inf number in a parsed JSON value, or None."""
    if isinstance(value, float) and not math.isfinite(value):
        return prefix or "(document)"
    if isinstance(value, dict):
        children = [(f"{prefix}.{k}" if prefix else str(k), v) for k, v in value.items()]
    elif isinstance(value, list):
        children = [(f"{prefix}[{i}]", v) for i, v in enumerate(value)]
    else:
        return None
    for where, item in children:
        found = _non_finite_key(item, where)
        if found is not None:
            return found
    return None


def read_json(path: Path) -> dict[str, Any]:
    """The JSON object in ``path``: strict JSON (a NaN or Infinity anywhere is refused, naming
    its key), else ``ControllerFileError``."""
    try:
        doc = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise ControllerFileError(path, "file", "unreadable", "a JSON object") from err
    if not isinstance(doc, dict):
        raise ControllerFileError(path, "file", type(doc).__name__, "a JSON object")
    key = _non_finite_key(doc)
    if key is not None:
        raise ControllerFileError(path, key, "non-finite number", "a finite number (strict JSON)")
    return doc


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    """The arrays of the archive ``path``; empty, truncated or garbage bytes (numpy raises
    EOFError, BadZipFile, zlib or pickle errors for them) are a ``ControllerFileError``."""
    try:
        loaded = np.load(path, allow_pickle=False)
        if not isinstance(loaded, np.lib.npyio.NpzFile):
            raise ValueError(f"a single {type(loaded).__name__}, not an archive")
        with loaded as archive:
            return {key: archive[key] for key in archive.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error,
            pickle.UnpicklingError) as err:
        raise ControllerFileError(path, "file", "unreadable", "a NumPy .npz archive") from err


def read_design_files(folder: Path, stem: str = "controller") -> DesignFiles:
    """``folder/<stem>.npz`` and ``folder/<stem>.json``, read (``ControllerFileError`` naming
    the file for each problem)."""
    npz, doc = folder / f"{stem}.npz", folder / f"{stem}.json"
    for file in (npz, doc):
        if not file.is_file():
            raise ControllerFileError(
                file,
                "file",
                "missing",
                f"the {stem}.npz and {stem}.json that `exotraj design --out DIR` writes",
            )
    return DesignFiles(npz, doc, _read_npz(npz), read_json(doc))


def get(source: Any, key: str, where: Path) -> Any:
    """``source[a][b]`` for the dotted ``key`` "a.b" (``ControllerFileError`` if missing)."""
    value = source
    for part in key.split("."):
        if not isinstance(value, dict) or part not in value:
            raise ControllerFileError(where, key, "missing", _REWRITE)
        value = value[part]
    return value
