"""The cohort's own folder: one file per finished job, written the moment it finishes.

The folder is an exotraj output folder (``exotraj.export.output_folder.open_growing_folder``,
command ``cohort``): exotraj adds its files atomically and records each in the folder's
marker, refuses a folder holding anything it did not write, and never loses a file already
written. A finished job is ``jobs/<key>.json`` (its rows, strict JSON; ``Job.key`` is the hash
of its inputs), the files of its runs that were not kept go to
``runs/<patient>_<exercise>/<scenario>/``. A rerun with the same folder reads the finished
jobs back and runs only the others; a job in flight when the run was interrupted has no file
and runs again.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, fields
from typing import Any

from exotraj.cohort.jobs import CheckValue, CohortRow, JobResult
from exotraj.cohort.patients import CohortInputError
from exotraj.export.output_folder import GrowingFolder, open_growing_folder
from exotraj.jsonio import dumps_strict, loads_strict

__all__ = ["COMMAND", "CohortFolder", "row_from_json", "row_to_json"]

#: The command recorded in the folder's marker.
COMMAND = "cohort"
_FLOATS = {f.name for f in fields(CohortRow) if f.type in ("float", float)}


def row_to_json(row: CohortRow) -> dict[str, Any]:
    """A row as JSON-ready data (NaN becomes null in strict JSON)."""
    return asdict(row)


def row_from_json(data: dict[str, Any], source: str) -> CohortRow:
    """A row read back (null -> NaN); ``source`` names the file in an error."""
    try:
        values: dict[str, Any] = {k: (math.nan if k in _FLOATS and v is None else v)
                                  for k, v in data.items()}
        values["checks"] = tuple(
            CheckValue(c["name"], bool(c["passed"]),
                       math.nan if c["value"] is None else float(c["value"]),
                       math.nan if c["limit"] is None else float(c["limit"]))
            for c in data.get("checks", ()))
        return CohortRow(**values)
    except (KeyError, TypeError) as err:
        raise CohortInputError([f"{source}: not a cohort job file exotraj can read ({err}): "
                                "expected the rows of one job"]) from err


class CohortFolder:
    """The folder of one cohort (module docstring); a context manager (closes the folder)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self._folder: GrowingFolder = open_growing_folder(path, command=COMMAND)

    def __enter__(self) -> CohortFolder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._folder.close()

    @property
    def path(self):
        return self._folder.path

    def finished(self) -> dict[str, tuple[CohortRow, ...]]:
        """The finished jobs already in the folder: key -> rows."""
        done = {}
        for relative in self._folder.files:
            if relative.startswith("jobs/") and relative.endswith(".json"):
                path = self.path / relative
                doc = loads_strict(path.read_text(encoding="utf-8"))
                done[doc["key"]] = tuple(row_from_json(r, str(path)) for r in doc["rows"])
        return done

    def add_job(self, result: JobResult) -> None:
        """Write a finished job: its runs' files first, then its rows (the rows' file is what
        makes the job finished, so an interruption between the two only repeats it)."""
        if result.rows:
            first = result.rows[0]
            where = f"runs/{_safe(first.patient_id)}_{_safe(first.exercise)}"
            for relative, data in sorted(result.files.items()):
                self._folder.add_file(f"{where}/{relative}", data)
        doc = {"key": result.key, "rows": [row_to_json(r) for r in result.rows]}
        self._folder.add_file(f"jobs/{result.key}.json",
                              (dumps_strict(doc, indent=1) + "\n").encode())

    def add_file(self, relative: str, data: bytes) -> None:
        """Write (or replace, if exotraj wrote it) one of the cohort's own files."""
        self._folder.add_file(relative, data)

    def runs_of(self, row: CohortRow) -> str | None:
        """The folder (relative) holding the files of ``row``'s run, if it has one."""
        where = f"runs/{_safe(row.patient_id)}_{_safe(row.exercise)}/{row.run_label}"
        return where if any(f.startswith(where + "/") for f in self._folder.files) else None


def _safe(name: str) -> str:
    """``name`` as one path component (letters, digits, ``-``, ``_``, ``.``)."""
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name).strip(".") or "_"
