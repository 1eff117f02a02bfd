"""The checks an output folder passes before exotraj computes anything (see ``output_folder``).

Each check raises ``OutputFolderError`` with one line: the path, what is wrong, what to do.
They are cheap (no hashing except of an existing earlier output) and change nothing on disk
(the write probe is an unnamed temporary file), except ``make_parents`` which creates the
missing parents it is asked to and ``remove_created`` which takes them away again.
"""

from __future__ import annotations

import errno
import os
import shutil
import stat
import tempfile
from pathlib import Path

from exotraj.errors import OutputFolderError
from exotraj.export.output_manifest import find_foreign, read_manifest

__all__ = [
    "check_content",
    "check_kind",
    "check_parent",
    "make_parents",
    "remove_created",
    "resolve_target",
]

_MAX_NAME_BYTES = 200  # leaves room for the lock's and temporaries' prefixes in NAME_MAX = 255
_NEW_SUBFOLDER = "give a new sub-folder instead, e.g. --out results/plan"
_FOREIGN_HINT = (
    "exotraj only replaces its own unmodified outputs; move your files away or choose another --out"
)


def _refuse(path: Path | str, reason: str, hint: str) -> OutputFolderError:
    return OutputFolderError(str(path), reason, hint)


def resolve_target(raw: str | os.PathLike[str]) -> Path:
    """The absolute target: its parent with symbolic links resolved, its own name kept."""
    text = os.fspath(raw)
    if not isinstance(text, str) or text.strip() == "":
        raise _refuse(repr(text), "is an empty path", "give the folder to write, e.g. --out plan")
    given = Path(text)
    try:
        if given.name in ("", ".", ".."):
            return given.resolve()
        target = given.parent.resolve() / given.name
    except (OSError, RuntimeError) as err:  # RuntimeError: a loop of symbolic links
        raise _refuse(text, f"cannot be resolved ({err})", "give a plain folder path") from err
    if len(os.fsencode(target.name)) > _MAX_NAME_BYTES:
        raise _refuse(
            target, f"has a name longer than {_MAX_NAME_BYTES} bytes", "use a shorter name"
        )
    return target


def check_kind(target: Path) -> None:
    """Refuse a target that must never be replaced whatever it holds."""
    if target == Path(target.anchor):
        raise _refuse(target, "is the root folder", _NEW_SUBFOLDER)
    try:
        info = os.lstat(target)
    except (FileNotFoundError, NotADirectoryError):
        return
    if stat.S_ISLNK(info.st_mode):
        raise _refuse(
            target,
            f"is a symbolic link (to {os.readlink(target)}); exotraj does not write through links",
            "give the real folder or a new name",
        )
    if not stat.S_ISDIR(info.st_mode):
        kind = "a regular file" if stat.S_ISREG(info.st_mode) else "a special file"
        raise _refuse(
            target,
            f"is {kind}, not a folder",
            "choose another --out; exotraj never replaces a file",
        )
    cwd = _current_directory()
    if cwd == target:
        raise _refuse(target, "is the current directory", _NEW_SUBFOLDER)
    if cwd is not None and cwd.is_relative_to(target):
        raise _refuse(target, f"is an ancestor of the current directory {cwd}", _NEW_SUBFOLDER)
    if target == _home_directory():
        raise _refuse(target, "is your home directory", _NEW_SUBFOLDER)
    if os.path.ismount(target):
        raise _refuse(target, "is a mount point", _NEW_SUBFOLDER)


def _current_directory() -> Path | None:
    try:
        return Path.cwd().resolve()
    except OSError:
        return None


def _home_directory() -> Path | None:
    try:
        return Path.home().resolve()
    except (KeyError, OSError, RuntimeError):
        return None


def check_parent(target: Path, min_free_bytes: int) -> list[Path]:
    """The target's missing parents (outermost first), once the nearest existing is checked."""
    missing: list[Path] = []
    folder = target.parent
    while True:
        try:
            info = os.stat(folder)
        except (FileNotFoundError, NotADirectoryError):
            missing.append(folder)
            folder = folder.parent
            continue
        except OSError as err:
            raise _refuse(
                target,
                f"its parent {folder} cannot be read ({err.strerror})",
                "choose --out in a folder you can write to",
            ) from err
        break
    if not stat.S_ISDIR(info.st_mode):
        raise _refuse(target, f"its parent {folder} is not a folder", "choose --out in a folder")
    problem = _probe_writable(folder)
    if problem is not None:
        raise _refuse(
            target,
            f"its parent {folder} is not writable ({problem})",
            "choose --out in a folder you can write to",
        )
    free_bytes = shutil.disk_usage(folder).free
    if free_bytes < min_free_bytes:
        raise _refuse(
            target,
            f"only {free_bytes / 1e6:.1f} MB are free on {folder}, exotraj needs "
            f"{min_free_bytes / 1e6:.1f} MB",
            "free some space or choose --out on another disk",
        )
    return missing[::-1]


def _probe_writable(folder: Path) -> str | None:
    """Why ``folder`` is not writable, or ``None``; tried for real (root passes ``os.access``).

    The probe is an unnamed ``O_TMPFILE`` (it cannot outlive the process); on file systems
    without it, a hidden folder created and removed at once.
    """
    if not os.access(folder, os.W_OK | os.X_OK):
        return "permission denied"
    try:
        os.close(os.open(folder, os.O_TMPFILE | os.O_WRONLY | os.O_CLOEXEC, 0o600))
        return None
    except OSError as err:
        if err.errno not in (errno.EOPNOTSUPP, errno.EISDIR, errno.EINVAL):
            return err.strerror or type(err).__name__
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".exotraj-probe-", dir=folder))
    except OSError as err:
        return err.strerror or type(err).__name__
    return None


def make_parents(target: Path, missing: list[Path]) -> list[Path]:
    """Create the missing parents; return those this call created (to remove if unused)."""
    created: list[Path] = []
    for folder in missing:
        try:
            folder.mkdir()
        except FileExistsError:
            continue
        except OSError as err:
            remove_created(created)
            raise _refuse(
                target,
                f"cannot create its parent {folder} ({err.strerror})",
                "choose --out in a folder you can write to",
            ) from err
        created.append(folder)
    return created


def remove_created(created: list[Path]) -> None:
    """Remove the parents exotraj created, innermost first, while they are empty."""
    for folder in reversed(created):
        try:
            folder.rmdir()
        except OSError:
            return


def check_content(target: Path) -> None:
    """Refuse an existing folder unless it is empty or exotraj's own unmodified output."""
    if not os.path.isdir(target):
        return
    manifest = read_manifest(target)
    try:
        foreign = find_foreign(target, manifest)
    except OSError as err:
        raise _refuse(
            target, f"cannot be read ({err.strerror}: {err.filename})", _FOREIGN_HINT
        ) from err
    if foreign is not None:
        what = "is not an exotraj output" if manifest is None else "is a changed exotraj output"
        raise _refuse(target, f"{what}: {foreign.describe()}", _FOREIGN_HINT)
