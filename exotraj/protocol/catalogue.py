"""The exercise catalogue: a folder of protocol files, one per exercise, named ``<name>.toml``.

The shipped catalogue is the repository's top-level ``problems/`` folder; an installed package
carries the same files as package data in ``exotraj/data/problems/``.
"""

from __future__ import annotations

import difflib
import importlib.resources
import os
import tomllib
from pathlib import Path

from exotraj.errors import ProtocolError
from exotraj.model.exoskeleton import Exoskeleton
from exotraj.protocol.load import load_protocol
from exotraj.protocol.protocol import Protocol
from exotraj.protocol.rules import name_stem_problem

__all__ = ["find_exercise", "list_exercises", "load_exercise", "shipped_problems_dir"]

_DEFAULT_EXOSKELETON = Exoskeleton()


def shipped_problems_dir() -> Path:
    """The folder of the shipped exercise files.

    The repository's ``problems/`` (next to ``exotraj/``) when running from a source tree, so
    edits there count at once; otherwise the installed package data ``exotraj/data/problems``.
    """
    root = Path(__file__).resolve().parents[2]
    in_repo = root / "problems"
    if in_repo.is_dir() and (root / "pyproject.toml").is_file():
        return in_repo
    installed = importlib.resources.files("exotraj").joinpath("data", "problems")
    if isinstance(installed, Path) and installed.is_dir():
        return installed
    raise ProtocolError([f"the shipped exercise files are missing: looked for {in_repo} and "
                         f"{installed}; reinstall exotraj"])


def _folder(problems_dir: str | os.PathLike[str] | None) -> Path:
    folder = shipped_problems_dir() if problems_dir is None else Path(problems_dir)
    if not folder.is_dir():
        raise ProtocolError([f"{folder}: is not a folder of exercise files (<name>.toml)"])
    return folder


def list_exercises(problems_dir: str | os.PathLike[str] | None = None) -> list[tuple[str, str]]:
    """(name, description) of every exercise in ``problems_dir`` (default: shipped), by name.

    Reads only the two keys; raises ProtocolError listing every file that cannot be listed
    (unreadable, no description, or a ``name`` other than its file stem).
    """
    entries: list[tuple[str, str]] = []
    problems: list[str] = []
    for path in sorted(_folder(problems_dir).glob("*.toml")):
        try:
            with open(path, "rb") as file:
                mapping = tomllib.load(file)
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
            problems.append(f"{path}: cannot be read: {err}")
            continue
        name, description = mapping.get("name"), mapping.get("description")
        if (text := name_stem_problem(name, path.stem)) is not None:
            problems.append(f"{path}: name {text}")
        if not isinstance(description, str):
            problems.append(f"{path}: description is missing: a one-line summary")
        if name == path.stem and isinstance(description, str):
            entries.append((path.stem, description))
    if problems:
        raise ProtocolError(problems)
    return entries


def find_exercise(name: str, problems_dir: str | os.PathLike[str] | None = None) -> Path:
    """The file of the exercise ``name`` in ``problems_dir`` (default: the shipped folder).

    Raises ProtocolError naming the known exercises (and the closest one) if there is none.
    """
    folder = _folder(problems_dir)
    path = folder / f"{name}.toml"
    if path.is_file():
        return path
    known = sorted(p.stem for p in folder.glob("*.toml"))
    close = difflib.get_close_matches(name, known, n=1, cutoff=0.6)
    hint = f' (did you mean "{close[0]}"?)' if close else ""
    raise ProtocolError([f'exercise "{name}" is not in {folder}{hint}; known exercises: '
                         f"{', '.join(known) or 'none'}"])


def load_exercise(name: str, exoskeleton: Exoskeleton = _DEFAULT_EXOSKELETON,
                  problems_dir: str | os.PathLike[str] | None = None) -> Protocol:
    """`load_protocol` of the exercise ``name`` found by `find_exercise`."""
    return load_protocol(find_exercise(name, problems_dir), exoskeleton)
