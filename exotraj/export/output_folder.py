"""One owner for every output folder exotraj writes (``--out``).

A command calls ``prepare_output`` first, before it computes anything: that is where a bad
``--out`` is refused (``OutputFolderError``, exit 2) and where the folder's lock is taken
(``OutputInUse`` if another run holds it). It writes its files later, inside
``with target.write() as tmp:``; the folder then appears whole or not at all::

    with prepare_output(args.out, command="plan") as target:
        result = compute()                        # minutes; SIGTERM raises Terminated here
        with target.write() as tmp:               # a hidden temporary beside the target
            write_plan_files(result, tmp)         # the marker is added, then an atomic swap

The rules: a new folder is written into a hidden temporary sibling and renamed into place. An
existing folder is replaced only if it is exotraj's own, unmodified output (its marker, see
``output_manifest``) or empty, and never by delete-then-write (the swap, lock, signals and
temporaries live in ``output_guard``). Refused outright (``output_checks``): ``""``, ``/``,
the current directory and its ancestors, the home directory, a mount point, a symbolic link, a
file, a parent that is a file or not writable, too little free space.
Nothing exotraj creates (temporary, lock file, missing parents) survives success, failure,
Ctrl-C or SIGTERM, and nothing it did not create is ever removed.

Errors: ``OutputFolderError`` (and ``OutputInUse``) for a refused folder, before or (if someone
changed the folder meanwhile) at the swap; an ``OSError`` while writing (e.g. ``ENOSPC``)
propagates unchanged after the temporary is removed and the earlier output kept; ``Terminated``
(``exotraj.errors``) for SIGTERM/SIGHUP. ``open_growing_folder`` serves commands that add files
one at a time.
"""

from __future__ import annotations

import os
import shutil
import weakref
from collections.abc import Callable, Iterator, Mapping
from contextlib import ExitStack, contextmanager
from pathlib import Path
from types import TracebackType

from exotraj.errors import OutputFolderError
from exotraj.export.output_checks import (
    check_content,
    check_kind,
    check_parent,
    make_parents,
    remove_created,
    resolve_target,
)
from exotraj.export.output_guard import (
    FolderLock,
    deferred_signals,
    make_owned_temp,
    remove_stale_temps,
    remove_tree,
    swap_into_place,
    terminate_as_exception,
)
from exotraj.export.output_manifest import (
    Manifest,
    check_relative_path,
    collect_files,
    find_foreign,
    hash_file,
    now_utc,
    read_manifest,
    write_manifest,
)

__all__ = [
    "DEFAULT_MIN_FREE_BYTES",
    "GrowingFolder",
    "OutputTarget",
    "is_exotraj_output",
    "open_growing_folder",
    "output_folder",
    "prepare_output",
]

DEFAULT_MIN_FREE_BYTES = 50 * 1024 * 1024
"""Free space [bytes] the target's file system must have before a run starts."""


def _release(lock: FolderLock, created: list[Path]) -> None:
    lock.release()
    remove_created(created)


class OutputTarget:
    """A checked, locked output folder, not written yet; ``write()`` fills it atomically.

    Holds the lock and a SIGTERM/SIGHUP handler that raises ``Terminated`` from
    ``prepare_output`` until ``close()`` (or the end of its ``with`` block); the lock and the
    parents exotraj created are released even if the caller forgets, at interpreter exit.
    Close targets in the reverse order of their creation (the signal handlers nest).
    """

    def __init__(
        self, path: Path, command: str, lock: FolderLock, created: list[Path], signals: ExitStack
    ) -> None:
        self.path = path
        self.command = command
        self.lock_path = lock.path
        self._signals = signals
        self._finalizer = weakref.finalize(self, _release, lock, created)
        self._written = False

    def __enter__(self) -> OutputTarget:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def written(self) -> bool:
        """True once ``write()`` has put a complete output at ``path``."""
        return self._written

    def close(self) -> None:
        """Release the lock, remove unused parents exotraj created, restore signal handlers."""
        self._finalizer()
        self._signals.close()

    @contextmanager
    def write(self) -> Iterator[Path]:
        """Yield an empty hidden folder to fill; on success it replaces ``path`` atomically.

        On any exit by exception (including ``KeyboardInterrupt`` and ``Terminated``) the
        temporary is removed and an earlier output is left as it was. The folder must hold
        regular files only; empty sub-folders are dropped.
        """
        if not self._finalizer.alive:
            raise ValueError(f"{self.path}: the output target is closed")
        if self._written:
            raise ValueError(f"{self.path}: write() was already used for this target")
        with terminate_as_exception():
            with deferred_signals():
                staging = make_owned_temp(self.path.parent, self.path.name)
            try:
                payload = staging / self.path.name
                payload.mkdir()
                yield payload
                write_manifest(payload, Manifest(self.command, now_utc(), collect_files(payload)))
                with deferred_signals():
                    check_kind(self.path)
                    check_content(self.path)
                    swap_into_place(payload, self.path, staging / "earlier")
                    self._written = True
            finally:
                with deferred_signals():
                    remove_tree(staging)


def prepare_output(
    path: str | os.PathLike[str], *, command: str, min_free_bytes: int = DEFAULT_MIN_FREE_BYTES
) -> OutputTarget:
    """Check ``path`` as an output folder for ``command`` and lock it; nothing is written yet.

    Cheap: call it before computing. Raises ``OutputFolderError`` (one line: the path, what is
    wrong, what to do) or ``OutputInUse``. Missing parents are created (and removed again at
    ``close()`` if nothing was written); temporaries of dead exotraj runs beside it are removed.
    """
    if not command:
        raise ValueError("command must name the exotraj command, e.g. 'plan'")
    if min_free_bytes < 0:
        raise ValueError(f"min_free_bytes = {min_free_bytes} must be >= 0")
    signals = ExitStack()
    signals.enter_context(terminate_as_exception())
    try:
        target = resolve_target(path)
        check_kind(target)
        created = make_parents(target, check_parent(target, min_free_bytes))
        try:
            lock = FolderLock.acquire(target)
        except BaseException:
            remove_created(created)
            raise
        try:
            check_kind(target)
            check_content(target)
            remove_stale_temps(target.parent, target.name)
        except BaseException:
            _release(lock, created)
            raise
    except BaseException:
        signals.close()
        raise
    return OutputTarget(target, command, lock, created, signals)


@contextmanager
def output_folder(
    path: str | os.PathLike[str], *, command: str, min_free_bytes: int = DEFAULT_MIN_FREE_BYTES
) -> Iterator[Path]:
    """``prepare_output`` and ``write()`` in one: for commands with nothing long to compute."""
    with prepare_output(path, command=command, min_free_bytes=min_free_bytes) as target:
        with target.write() as temporary:
            yield temporary


def is_exotraj_output(path: str | os.PathLike[str]) -> bool:
    """True if ``path`` is a real folder with a valid marker and nothing exotraj did not write."""
    folder = Path(path)
    try:
        if folder.is_symlink() or not folder.is_dir():
            return False
        manifest = read_manifest(folder)
        return manifest is not None and find_foreign(folder, manifest) is None
    except (OSError, OutputFolderError):
        return False


class GrowingFolder:
    """An exotraj output folder that a command fills one file at a time (e.g. a cohort run).

    Each file is written into exotraj's temporary beside the folder, listed in the marker (which
    is rewritten atomically), then renamed into place, so a reader never sees a half file and
    the marker always accounts for every file present. Holds the folder's lock until
    ``close()``. A crash between the marker and the rename leaves a listed file missing
    (tolerated) or, for a replaced file, its earlier bytes (the next open refuses it by name).
    """

    def __init__(self, target: OutputTarget, manifest: Manifest, staging: Path) -> None:
        self._target = target
        self._manifest = manifest
        self._staging = staging
        self._pending_count = 0
        self._finalizer = weakref.finalize(self, remove_tree, staging)

    def __enter__(self) -> GrowingFolder:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def path(self) -> Path:
        return self._target.path

    @property
    def manifest(self) -> Manifest:
        """The folder's marker as exotraj last wrote it."""
        return self._manifest

    @property
    def files(self) -> Mapping[str, str]:
        """The files written so far: relative POSIX path -> SHA-256 hex."""
        return self._manifest.files

    def close(self) -> None:
        """Remove exotraj's temporary and release the folder's lock; idempotent."""
        with deferred_signals():
            self._finalizer()
        self._target.close()

    def add_file(self, relative: str, data: bytes) -> Path:
        """Write ``data`` at ``relative`` (POSIX, inside the folder) atomically; return its path.

        An existing file may be replaced only if exotraj wrote it and it is unchanged.
        """
        return self._add(relative, lambda pending: pending.write_bytes(data))

    def add_from(self, source: str | os.PathLike[str], relative: str | None = None) -> Path:
        """Copy the file ``source`` into the folder, at ``relative`` (default: its name)."""
        source_path = Path(source)
        name = source_path.name if relative is None else relative
        return self._add(name, lambda pending: shutil.copyfile(source_path, pending))

    def _add(self, relative: str, fill: Callable[[Path], object]) -> Path:
        if not self._finalizer.alive:
            raise ValueError(f"{self.path}: the growing folder is closed")
        relative = check_relative_path(relative)
        destination = self._check_addable(relative)
        self._pending_count += 1
        pending = self._staging / f"pending-{self._pending_count}"
        try:
            fill(pending)
            digest = hash_file(pending)
            updated = self._manifest.with_file(relative, digest)
            with deferred_signals():
                write_manifest(self.path, updated, self._staging)
                try:
                    destination.parent.mkdir(parents=True, exist_ok=True)
                    os.replace(pending, destination)
                except BaseException:
                    write_manifest(self.path, self._manifest, self._staging)
                    raise
                self._manifest = updated
        finally:
            pending.unlink(missing_ok=True)
        return destination

    def _check_addable(self, relative: str) -> Path:
        """``relative``'s destination, after checking the folder is still exotraj's own."""
        check_kind(self.path)
        if not self.path.is_dir():
            raise OutputFolderError(str(self.path), "no longer exists", "open it again")
        if read_manifest(self.path) != self._manifest:
            raise OutputFolderError(
                str(self.path), "its marker changed since exotraj opened it", "open it again"
            )
        ours = {str(p) for listed in self._manifest.files for p in Path(listed).parents}
        for ancestor in reversed(Path(relative).parents[:-1]):
            folder = self.path / ancestor
            if os.path.lexists(folder) and (str(ancestor) not in ours or folder.is_symlink()):
                raise OutputFolderError(
                    str(folder), "is not a folder exotraj wrote", "add the file elsewhere"
                )
        destination = self.path / relative
        if os.path.lexists(destination):
            listed = self._manifest.files.get(relative)
            if (
                listed is None
                or destination.is_symlink()
                or not destination.is_file()
                or hash_file(destination) != listed
            ):
                raise OutputFolderError(
                    str(destination),
                    "was not written by exotraj or was changed since",
                    "move it away; exotraj never overwrites a file it did not write",
                )
        return destination


def open_growing_folder(
    path: str | os.PathLike[str], *, command: str, min_free_bytes: int = DEFAULT_MIN_FREE_BYTES
) -> GrowingFolder:
    """Create (atomically, with an empty marker) or reopen an output folder to add files to.

    The same refusals as ``prepare_output``; in addition a folder written by another command
    is refused. An existing empty folder is adopted (its marker is written).
    """
    target = prepare_output(path, command=command, min_free_bytes=min_free_bytes)
    try:
        if not os.path.lexists(target.path):
            with target.write():
                pass
        manifest = read_manifest(target.path)
        if manifest is not None and manifest.command != command:
            raise OutputFolderError(
                str(target.path),
                f"holds the output of 'exotraj {manifest.command}', not of '{command}'",
                "choose another --out",
            )
        with deferred_signals():
            staging = make_owned_temp(target.path.parent, target.path.name)
            folder = GrowingFolder(target, manifest or Manifest(command, now_utc()), staging)
    except BaseException:
        target.close()
        raise
    if manifest is None:
        try:
            write_manifest(target.path, folder.manifest, staging)
        except BaseException:
            folder.close()
            raise
    return folder
