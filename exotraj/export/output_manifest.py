"""The marker that makes a folder exotraj's own output: ``.exotraj-output.json``.

The marker is strict JSON (no NaN, no Infinity, no duplicate keys)::

    {"exotraj_output": 1, "command": "plan", "created_utc": "2026-12-23T19:33:28Z",
     "files": {"joints.mot": "<sha256 hex>", "plots/zmp.png": "<sha256 hex>"}}

``files`` lists every regular file exotraj wrote, by its POSIX path relative to the folder, with
its SHA-256. A folder may be replaced or added to only when everything in it is accounted for:
each file listed with a matching hash, each sub-folder an ancestor of a listed file. A listed
file that is missing is tolerated (nothing of the user's would be lost by replacing the folder).
The marker is not ``metadata.json``: that file is a result, the marker is exotraj's bookkeeping.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path, PurePosixPath
from types import MappingProxyType
from typing import Any

from exotraj.errors import OutputFolderError

__all__ = [
    "MARKER_NAME",
    "ForeignEntry",
    "Manifest",
    "check_relative_path",
    "collect_files",
    "find_foreign",
    "hash_file",
    "now_utc",
    "read_manifest",
    "write_manifest",
]

MARKER_NAME = ".exotraj-output.json"
MARKER_VERSION = 1
_SHA256_HEX = re.compile(r"[0-9a-f]{64}")
_KEYS = frozenset({"exotraj_output", "command", "created_utc", "files"})
_CHUNK_BYTES = 1 << 20


@dataclass(frozen=True, slots=True)
class Manifest:
    """The content of a marker: the command that wrote the folder, when, and its files."""

    command: str
    created_utc: str
    files: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for relative in self.files:
            check_relative_path(relative)
        object.__setattr__(self, "files", MappingProxyType(dict(sorted(self.files.items()))))

    def with_file(self, relative: str, digest: str) -> Manifest:
        """This manifest with ``relative`` (added or replaced) hashed to ``digest``."""
        return Manifest(self.command, self.created_utc, {**self.files, relative: digest})

    def to_json(self) -> str:
        """The marker's text: strict, sorted, indented JSON ending in a newline."""
        data = {
            "exotraj_output": MARKER_VERSION,
            "command": self.command,
            "created_utc": self.created_utc,
            "files": dict(self.files),
        }
        return json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n"


@dataclass(frozen=True, slots=True)
class ForeignEntry:
    """The first thing in a folder that exotraj did not write (``relative`` to the folder)."""

    relative: str
    problem: str

    def describe(self) -> str:
        return f"{self.relative} {self.problem}"


def now_utc() -> str:
    """The current time as the marker's ``created_utc`` (ISO 8601, seconds, ``Z``)."""
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def check_relative_path(relative: str) -> str:
    """``relative`` if it is a clean POSIX path inside a folder, else ``ValueError``.

    Clean means: not empty, not absolute, no ``.``/``..``/empty component, no trailing slash,
    and not the marker itself.
    """
    parts = relative.split("/") if isinstance(relative, str) else [""]
    if any(part in ("", ".", "..") for part in parts) or "\0" in relative:
        raise ValueError(f"{relative!r} is not a relative path inside the output folder")
    if relative == MARKER_NAME:
        raise ValueError(f"{MARKER_NAME} is exotraj's marker, not a file a command may write")
    return relative


def hash_file(path: Path) -> str:
    """The SHA-256 of a file's bytes, as 64 lowercase hex digits."""
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        while chunk := stream.read(_CHUNK_BYTES):
            digest.update(chunk)
    return digest.hexdigest()


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not strict JSON")


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    data = dict(pairs)
    if len(data) != len(pairs):
        raise ValueError("duplicate key")
    return data


def _parse_manifest(text: str) -> Manifest:
    """The manifest in a marker's text; ``ValueError`` naming the first problem."""
    data = json.loads(text, parse_constant=_reject_constant, object_pairs_hook=_unique_keys)
    if not isinstance(data, dict) or set(data) != _KEYS:
        raise ValueError(f"expected exactly the keys {sorted(_KEYS)}")
    if type(data["exotraj_output"]) is not int or data["exotraj_output"] != MARKER_VERSION:
        raise ValueError(f"exotraj_output = {data['exotraj_output']!r}, expected {MARKER_VERSION}")
    command, created, files = data["command"], data["created_utc"], data["files"]
    if not isinstance(command, str) or not isinstance(created, str):
        raise ValueError("command and created_utc must be strings")
    datetime.fromisoformat(created)
    if not isinstance(files, dict):
        raise ValueError("files must be an object")
    for relative, digest in files.items():
        if not isinstance(digest, str) or not _SHA256_HEX.fullmatch(digest):
            raise ValueError(f"files[{relative!r}] is not a SHA-256 hex digest")
    return Manifest(command, created, files)


def read_manifest(folder: Path) -> Manifest | None:
    """The manifest of ``folder``'s marker, ``None`` if it has none.

    A marker that is not a regular file or not a valid manifest raises ``OutputFolderError``:
    such a folder is not provably exotraj's, so it is never replaced.
    """
    marker = folder / MARKER_NAME
    if not os.path.lexists(marker):
        return None
    try:
        if not marker.is_file() or marker.is_symlink():
            raise ValueError("it is not a regular file")
        return _parse_manifest(marker.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise OutputFolderError(
            str(folder),
            f"has an invalid exotraj marker {MARKER_NAME} ({err})",
            "move the folder's content away or choose another --out",
        ) from err


def write_manifest(folder: Path, manifest: Manifest, staging: Path | None = None) -> None:
    """Write ``folder``'s marker; with ``staging`` (same file system), atomically by rename."""
    text = manifest.to_json()
    if staging is None:
        (folder / MARKER_NAME).write_text(text, encoding="utf-8")
        return
    pending = staging / MARKER_NAME
    pending.write_text(text, encoding="utf-8")
    os.replace(pending, folder / MARKER_NAME)


def _ancestors(files: Mapping[str, str]) -> frozenset[str]:
    """Every folder (relative path) that holds a listed file, at any depth."""
    return frozenset(
        str(parent) for relative in files for parent in PurePosixPath(relative).parents
    )


def find_foreign(folder: Path, manifest: Manifest | None) -> ForeignEntry | None:
    """The first entry (sorted, depth first) of ``folder`` that exotraj did not write, or None.

    Without a manifest only an empty folder has no foreign entry. A listed file whose hash
    differs is foreign (the user modified it); symbolic links and special files always are.
    """
    files = manifest.files if manifest is not None else {}
    return _first_foreign(folder, folder, files, _ancestors(files), manifest is not None)


def _first_foreign(
    folder: Path, current: Path, files: Mapping[str, str], ours: frozenset[str], marked: bool
) -> ForeignEntry | None:
    with os.scandir(current) as scan:
        entries = sorted(scan, key=lambda entry: entry.name)
    for entry in entries:
        relative = Path(entry.path).relative_to(folder).as_posix()
        if marked and relative == MARKER_NAME:
            continue
        if entry.is_symlink():
            return ForeignEntry(relative, "is a symbolic link exotraj did not write")
        if entry.is_dir(follow_symlinks=False):
            if relative not in ours:
                return ForeignEntry(relative + "/", "is a folder exotraj did not write")
            found = _first_foreign(folder, Path(entry.path), files, ours, marked)
            if found is not None:
                return found
        elif not entry.is_file(follow_symlinks=False):
            return ForeignEntry(relative, "is a special file exotraj did not write")
        elif relative not in files:
            return ForeignEntry(relative, "was not written by exotraj")
        elif hash_file(Path(entry.path)) != files[relative]:
            return ForeignEntry(relative, "was modified since exotraj wrote it")
    return None


def collect_files(folder: Path) -> dict[str, str]:
    """The hashes of every file a command wrote into ``folder``; empty sub-folders are removed.

    Output folders hold regular files only: a symbolic link or special file, or a file named
    like the marker, is a bug of the command and raises ``ValueError``.
    """
    files: dict[str, str] = {}
    for root, dirs, names in os.walk(folder, topdown=False):
        here = Path(root)
        for name in names:
            path = here / name
            relative = path.relative_to(folder).as_posix()
            if path.is_symlink() or not path.is_file():
                raise ValueError(f"{relative}: exotraj output folders hold regular files only")
            files[check_relative_path(relative)] = hash_file(path)
        for name in dirs:
            path = here / name
            if path.is_symlink():
                raise ValueError(f"{path.relative_to(folder)}: symbolic links are not outputs")
            if not any(path.iterdir()):
                path.rmdir()
    return files
