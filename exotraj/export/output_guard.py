"""The machinery behind output folders: signals, the lock, owned temporaries, atomic renames.

- Signals: while exotraj writes, SIGTERM and SIGHUP raise ``Terminated`` (a ``BaseException``,
  like ``KeyboardInterrupt``), so every ``finally`` runs and removes what exotraj created. The
  few steps that must not be cut in half (the swap, the cleanup) defer signals to their end.
- The lock: ``.<name>.exotraj-lock`` beside the target, held with ``flock`` for the whole run and
  holding the owner's PID, so a second run on the same target is refused with ``OutputInUse``.
- Owned temporaries: hidden folders ``.exotraj-tmp-<name>-<pid>-<random>`` beside the target,
  each with a small owner marker inside. A later run removes one only if it provably belongs to
  a dead exotraj process: the exact name pattern, the owner marker (or an empty folder), and a
  PID that no longer exists.
- Renames: ``renameat2(RENAME_EXCHANGE)`` swaps the new folder and the old in one step; where
  the kernel or file system lacks it, a two-step rename that puts the old folder back on failure.
"""

from __future__ import annotations

import ctypes
import errno
import fcntl
import json
import os
import re
import shutil
import signal
import tempfile
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import cache
from pathlib import Path
from types import FrameType
from typing import Any

from exotraj.errors import OutputFolderError, OutputInUse, Terminated

__all__ = [
    "OWNER_NAME",
    "TEMP_PREFIX",
    "FolderLock",
    "deferred_signals",
    "lock_path_for",
    "make_owned_temp",
    "remove_stale_temps",
    "remove_tree",
    "swap_into_place",
    "terminate_as_exception",
]

TEMP_PREFIX = ".exotraj-tmp-"
OWNER_NAME = ".exotraj-temporary.json"
_NAME_IN_TEMP_CHARS = 64
_TERMINATING = (signal.SIGTERM, signal.SIGHUP)
_AT_FDCWD = -100
_RENAME_NOREPLACE = 1
_RENAME_EXCHANGE = 2
_Handler = Callable[[int, FrameType | None], Any] | int | None


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    raise Terminated(signum)


@contextmanager
def terminate_as_exception() -> Iterator[None]:
    """For its duration, SIGTERM and SIGHUP raise ``Terminated`` instead of killing silently.

    A signal the process ignores (``SIG_IGN``, e.g. SIGHUP under ``nohup``) stays ignored. The
    previous handlers are restored on exit. Outside the main thread (where Python cannot set
    handlers) it does nothing.
    """
    if not _in_main_thread():
        yield
        return
    previous: dict[signal.Signals, _Handler] = {}
    try:
        for signum in _TERMINATING:
            if signal.getsignal(signum) != signal.SIG_IGN:
                previous[signum] = signal.signal(signum, _raise_terminated)
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, signal.SIG_DFL if handler is None else handler)


@contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP until the block ends, then deliver them.

    Used around steps that must not stop half way (a swap, the removal of a temporary). A
    signal received meanwhile is raised again, once, after the previous handlers are back.
    """
    if not _in_main_thread():
        yield
        return
    received: list[int] = []

    def record(signum: int, frame: FrameType | None) -> None:
        received.append(signum)

    previous: dict[signal.Signals, _Handler] = {}
    try:
        for signum in (signal.SIGINT, *_TERMINATING):
            previous[signum] = signal.signal(signum, record)
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, signal.SIG_DFL if handler is None else handler)
        for delayed in dict.fromkeys(received):
            signal.raise_signal(delayed)


def lock_path_for(target: Path) -> Path:
    """The lock file of ``target``: ``.<name>.exotraj-lock`` in its parent."""
    return target.parent / f".{target.name}.exotraj-lock"


def _read_pid(fd: int) -> int | None:
    text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
    return int(text) if text.isdigit() else None


class FolderLock:
    """An exclusive ``flock`` on a target's lock file, holding this process's PID."""

    def __init__(self, path: Path, fd: int) -> None:
        self.path = path
        self._fd: int | None = fd

    @classmethod
    def acquire(cls, target: Path) -> FolderLock:
        """Take the lock of ``target`` or raise ``OutputInUse`` naming the holder's PID."""
        path = lock_path_for(target)
        for _ in range(8):
            try:
                fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC | os.O_NOFOLLOW, 0o644)
            except OSError as err:
                raise OutputFolderError(
                    str(target),
                    f"cannot create its lock file {path} ({err.strerror})",
                    "choose --out in a folder you can write to",
                ) from err
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                pid = _read_pid(fd)
                os.close(fd)
                raise OutputInUse(str(target), pid, str(path)) from None
            if _same_file(fd, path):
                os.ftruncate(fd, 0)
                os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
                return cls(path, fd)
            os.close(fd)  # the previous holder removed the file between our open and flock
        raise OutputInUse(str(target), None, str(path))

    def release(self) -> None:
        """Remove the lock file (if it is still ours) and drop the lock; idempotent."""
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        try:
            if _same_file(fd, self.path):
                os.unlink(self.path)
        except OSError:
            pass
        finally:
            os.close(fd)


def _same_file(fd: int, path: Path) -> bool:
    try:
        on_disk = os.stat(path, follow_symlinks=False)
    except FileNotFoundError:
        return False
    held = os.fstat(fd)
    return (on_disk.st_dev, on_disk.st_ino) == (held.st_dev, held.st_ino)


def make_owned_temp(parent: Path, name: str) -> Path:
    """A new hidden folder beside ``parent / name``, marked as this process's temporary."""
    pid = os.getpid()
    prefix = f"{TEMP_PREFIX}{name[:_NAME_IN_TEMP_CHARS]}-{pid}-"
    temp = Path(tempfile.mkdtemp(prefix=prefix, dir=parent))
    owner = {"exotraj_temporary": 1, "pid": pid, "target": name}
    try:
        (temp / OWNER_NAME).write_text(json.dumps(owner) + "\n", encoding="utf-8")
    except BaseException:
        remove_tree(temp)
        raise
    return temp


def remove_tree(path: Path) -> None:
    """Remove a folder exotraj owns, making its sub-folders writable if it has to."""
    try:
        shutil.rmtree(path)
    except FileNotFoundError:
        return
    except OSError:
        _make_writable(path)
        shutil.rmtree(path, ignore_errors=True)


def _make_writable(folder: Path) -> None:
    try:
        os.chmod(folder, 0o700)
        with os.scandir(folder) as scan:
            subfolders = [Path(e.path) for e in scan if e.is_dir(follow_symlinks=False)]
    except OSError:
        return
    for subfolder in subfolders:
        _make_writable(subfolder)


def _pid_is_dead(pid: int) -> bool:
    """True only if no process ``pid`` exists (a process we may not signal is alive)."""
    if pid <= 0 or pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except OSError:
        return False
    return False


def _owner_is(temp: Path, pid: int, name: str) -> bool:
    """True if ``temp`` holds the owner marker of ``pid`` for target ``name``, or is empty."""
    owner = temp / OWNER_NAME
    try:
        if not any(temp.iterdir()):
            return True
        if owner.is_symlink() or not owner.is_file():
            return False
        data = json.loads(owner.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return False
    expected = {"exotraj_temporary": 1, "pid": pid, "target": name}
    return isinstance(data, dict) and data == expected


def remove_stale_temps(parent: Path, name: str) -> list[Path]:
    """Remove the temporaries of ``parent / name`` left by dead exotraj processes; return them.

    Anything that is not provably such a temporary (another name, a symbolic link, no owner
    marker, an owner marker for another PID or target, a PID still alive) is left alone.
    """
    pattern = re.compile(
        re.escape(f"{TEMP_PREFIX}{name[:_NAME_IN_TEMP_CHARS]}-") + r"(?P<pid>[0-9]+)-[a-z0-9_]{8}"
    )
    removed: list[Path] = []
    with os.scandir(parent) as scan:
        candidates = [entry for entry in scan if pattern.fullmatch(entry.name)]
    for entry in candidates:
        match = pattern.fullmatch(entry.name)
        if match is None or entry.is_symlink() or not entry.is_dir(follow_symlinks=False):
            continue
        pid = int(match["pid"])
        temp = Path(entry.path)
        if _pid_is_dead(pid) and _owner_is(temp, pid, name):
            with deferred_signals():
                remove_tree(temp)
            removed.append(temp)
    return removed


@cache
def _renameat2() -> Any:
    """libc's ``renameat2`` (glibc >= 2.28), or ``None``."""
    try:
        function = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError):
        return None
    function.argtypes = [
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_uint,
    ]
    function.restype = ctypes.c_int
    return function


def _rename_with_flags(source: Path, destination: Path, flags: int) -> bool:
    """``renameat2(source, destination, flags)``; False if unsupported here, OSError if failed."""
    function = _renameat2()
    if function is None:
        return False
    result = function(_AT_FDCWD, os.fsencode(source), _AT_FDCWD, os.fsencode(destination), flags)
    if result == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.ENOSYS, errno.EINVAL, errno.EOPNOTSUPP):
        return False
    raise OSError(code, os.strerror(code), str(source), None, str(destination))


def swap_into_place(new: Path, target: Path, spare: Path) -> None:
    """Put folder ``new`` at ``target``; an earlier ``target`` ends at ``new`` or ``spare``.

    Never delete-then-write: an existing target is exchanged with ``new`` atomically, or (where
    that is unsupported) renamed to ``spare`` (a path inside exotraj's own temporary) before
    ``new`` takes its place, and renamed back if that second step fails. The caller removes
    the folder that now holds the earlier output.
    """
    if not os.path.lexists(target):
        if not _rename_with_flags(new, target, _RENAME_NOREPLACE):
            os.rename(new, target)
        return
    if _rename_with_flags(new, target, _RENAME_EXCHANGE):
        return
    os.rename(target, spare)
    try:
        os.rename(new, target)
    except BaseException:
        os.rename(spare, target)
        raise
