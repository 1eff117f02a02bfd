"""An on-disk cache for the suite's expensive computations (plans, designs, closed-loop runs).

Test infrastructure, not part of exotraj. A result is stored once per *key* and reused by
every test, every module and both ``pytest-xdist`` workers: a session fixture is built once per
worker, this cache once per machine (and once per fresh checkout, as in CI).

The key of an entry is

- the code version: a SHA-256 of every file of the ``exotraj`` source tree (``*.py`` and the
  data files: anthropometry tables, shipped exercises), of the Python version and of the
  versions of the numerical packages the results depend on; a change to any of them starts a
  new cache generation (its own directory), so a stale result is never read;
- the inputs: for :func:`plan`, the exercise, the patient and the settings; for :func:`run`,
  the function's qualified name and a SHA-256 of the pickled arguments bound to its signature
  (defaults applied; a plan made by :func:`plan` stands for its recipe, any other argument
  for its content); for a function defined outside ``exotraj`` (a test helper) the source
  file it lives in is part of the key too; for :func:`cli_folder` and :func:`cli_output`, the
  command line (and this file, where their runner lives).

What is kept: pickles of the results (frozen dataclasses, numpy arrays) and, for a command or
a builder that writes a folder (:func:`cached_folder`), the folder itself, copied afresh to
each test that asks for it, with the command's exit code and standard output.

Concurrency: each entry has its own ``fcntl`` lock file; the first process to ask computes
while the other waits, then reads. Entries are written to a temporary name and renamed, so a
killed run leaves no half-written entry. An entry that fails to load is computed again.

Location: ``$EXOTRAJ_TEST_CACHE`` or ``.pytest-exotraj-cache/`` in the repository root;
``EXOTRAJ_TEST_CACHE=off`` computes everything in place (no reads, no writes). Old
generations are not pruned automatically: delete the directory to reclaim the space.
``$EXOTRAJ_TEST_CACHE_LOG=FILE`` appends each computed entry's label and seconds to FILE.
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import hashlib
import importlib.metadata
import importlib.util
import inspect
import io
import os
import pickle
import platform
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

T = TypeVar("T")

REPO_ROOT = Path(__file__).resolve().parents[1]
#: The exotraj that the tests import (this worktree's with PYTHONPATH, else the installed one).
PACKAGE_DIR = Path(importlib.util.find_spec("exotraj").origin).resolve().parent
#: The packages whose numbers the cached results depend on (their versions are in the key).
NUMERICAL_PACKAGES = ("numpy", "scipy", "casadi", "pin", "eigenpy", "coal", "osqp", "control",
                      "slycot", "filterpy", "yourdfpy", "matplotlib")
#: Files of the source tree that are not code or data.
IGNORED_SUFFIXES = (".pyc", ".pyo")


def _package_version(name: str) -> str:
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return "absent"


@functools.cache
def code_version() -> str:
    """SHA-256 of the exotraj source tree (every file but byte code), the shipped exercises,
    Python, the platform and the numerical packages' versions."""
    digest = hashlib.sha256()
    for path in sorted(PACKAGE_DIR.rglob("*")):
        if not path.is_file() or "__pycache__" in path.parts or path.suffix in IGNORED_SUFFIXES:
            continue
        digest.update(str(path.relative_to(PACKAGE_DIR)).encode())
        digest.update(b"\0")
        digest.update(hashlib.sha256(path.read_bytes()).digest())
    # The shipped exercises the tests read: from a checkout, the repository's problems/ (outside
    # the package), which exotraj's catalogue prefers over its installed copy.
    for path in sorted((REPO_ROOT / "problems").glob("*.toml")):
        digest.update(path.name.encode() + b"\0" + hashlib.sha256(path.read_bytes()).digest())
    digest.update(sys.version.encode())
    digest.update(platform.platform().encode())
    for name in NUMERICAL_PACKAGES:
        digest.update(f"{name}={_package_version(name)}".encode())
    return digest.hexdigest()


def cache_root() -> Path | None:
    """This code version's cache directory, or None when the cache is off."""
    setting = os.environ.get("EXOTRAJ_TEST_CACHE", "")
    if setting.lower() in ("off", "0", "no"):
        return None
    base = Path(setting) if setting else REPO_ROOT / ".pytest-exotraj-cache"
    root = base / code_version()[:20]
    root.mkdir(parents=True, exist_ok=True)
    return root


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    with open(path.with_name(path.name + ".lock"), "a+b") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _load(path: Path) -> tuple[bool, Any]:
    try:
        with open(path, "rb") as handle:
            return True, pickle.load(handle)
    except FileNotFoundError:
        return False, None
    except Exception:  # a truncated or incompatible entry: compute it again
        return False, None


def _store(path: Path, value: Any) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".tmp-")
    try:
        with os.fdopen(fd, "wb") as handle:
            pickle.dump(value, handle, protocol=pickle.HIGHEST_PROTOCOL)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def _timed(label: str) -> Iterator[None]:
    """With ``$EXOTRAJ_TEST_CACHE_LOG`` set to a file: append a line per computed entry (its
    label, wall and CPU seconds of this process), to see which shared computations a cold
    run spends its time on."""
    log = os.environ.get("EXOTRAJ_TEST_CACHE_LOG")
    wall, cpu = time.perf_counter(), time.process_time()
    yield
    if log:
        with open(log, "a", encoding="utf-8") as handle:
            handle.write(f"{label}\t{time.perf_counter() - wall:.2f}\t"
                         f"{time.process_time() - cpu:.2f}\n")


def _entry_name(label: str, key: bytes) -> str:
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in label)[:60]
    return f"{safe}-{hashlib.sha256(key).hexdigest()[:24]}"


def cached(label: str, key: bytes, compute: Callable[[], T]) -> T:
    """``compute()``, stored under ``label`` + ``key`` in this code version's cache."""
    root = cache_root()
    if root is None:
        return compute()
    path = root / (_entry_name(label, key) + ".pkl")
    found, value = _load(path)
    if found:
        return value
    with _locked(path):
        found, value = _load(path)  # the other worker may have written it meanwhile
        if found:
            return value
        with _timed(label):
            value = compute()
        with contextlib.suppress(pickle.PicklingError, TypeError, AttributeError):
            _store(path, value)  # a result that does not pickle is simply not kept
    return value


def _function_key(function: Callable[..., Any]) -> bytes:
    module = inspect.getmodule(function)
    name = f"{getattr(module, '__name__', '?')}.{function.__qualname__}"
    key = name.encode()
    source = inspect.getsourcefile(function)
    if source is not None and PACKAGE_DIR not in Path(source).resolve().parents:
        key += b"\0" + Path(source).read_bytes()  # a test helper: its file is part of the key
    return key


def cached_folder(build: Callable[..., T], dest: Path, /, *args: Any) -> T:
    """``build(folder, *args)``, which writes ``folder``, once per code version (the key: the
    builder and ``args``); its folder is copied to ``dest`` (a fresh copy per caller: tests
    may change theirs) and its return value, recorded when it ran, is returned."""
    root = cache_root()
    if root is None:
        return build(dest, *args)
    arguments = pickle.dumps(args, protocol=pickle.HIGHEST_PROTOCOL)
    key = _function_key(build) + b"\0" + hashlib.sha256(arguments).digest()
    entry = root / _entry_name(f"folder-{build.__name__}", key)
    record = entry.with_name(entry.name + ".pkl")
    found, value = _load(record)
    if not found:
        with _locked(record):
            found, value = _load(record)
            if not found:
                value = _build_into(build, args, entry, record)
    if (entry / "out").is_dir():
        shutil.copytree(entry / "out", dest, symlinks=True)
    return value


def _build_into(build: Callable[..., T], args: tuple, entry: Path, record: Path) -> T:
    """Build into a temporary folder renamed to ``entry`` when done (the lock held)."""
    shutil.rmtree(entry, ignore_errors=True)
    work = Path(tempfile.mkdtemp(dir=entry.parent, prefix=entry.name + ".tmp-"))
    try:
        with _timed(entry.name):
            value = build(work / "out", *args)
        os.rename(work, entry)
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    _store(record, value)
    return value


def _refuse_interrupted(code: int, argv: tuple[str, ...] | list[str]) -> None:
    """An interrupted or terminated run (exit 128 + signal) is no result: raise instead of
    storing it, so that a Ctrl-C during a cold run is not replayed by every later run."""
    if code >= 128:
        raise RuntimeError(f"exotraj {' '.join(argv)} was interrupted (exit {code}): not cached")


def _cli(out: Path, argv: tuple[str, ...]) -> tuple[int, str]:
    from exotraj.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main([*argv, "--out", str(out)])
    _refuse_interrupted(code, argv)
    return code, buf.getvalue()


def cli_folder(argv: list[str], dest: Path) -> tuple[int, str]:
    """``exotraj ARGV --out DEST`` from the cache: (exit code, standard output) of the run,
    its folder copied to ``dest``."""
    return cached_folder(_cli, dest, tuple(argv))


def _folder_digest(folder: Path) -> str:
    digest = hashlib.sha256()
    for path in sorted(p for p in Path(folder).rglob("*") if p.is_file()):
        digest.update(str(path.relative_to(folder)).encode() + b"\0")
        digest.update(hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()


def cli_output(argv: list[str], inputs: tuple[Path, ...] = ()) -> tuple[int, str]:
    """``exotraj ARGV`` (a command that writes no folder, e.g. ``check``) from the cache: its
    exit code and standard output. An argument naming one of the ``inputs`` folders (e.g. a
    design's ``--controller``) is keyed by that folder's content, not its temporary path."""
    from exotraj.cli import main

    def command() -> tuple[int, str]:
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            code = main(list(argv))
        _refuse_interrupted(code, argv)
        return code, buf.getvalue()

    named = {str(folder): _folder_digest(folder) for folder in inputs}
    words = ["cli", *(f"folder:{named[a]}" if a in named else a for a in argv)]
    key = "\0".join(words).encode() + b"\0" + Path(__file__).read_bytes()
    return cached("cli-" + "-".join(argv[:1]), key, command)


#: The default sagittal design (``exotraj design``; JSON summary on standard output).
SAGITTAL_DESIGN = ["design", "--plane", "sagittal", "--json"]
#: The default frontal design (``exotraj design --plane frontal``).
FRONTAL_DESIGN = ["design", "--plane", "frontal", "--json"]


# --- the suite's shared computations -------------------------------------------------------

#: Where each result of :func:`plan` and :func:`run` came from (id -> (recipe, result)): a
#: computation on it is keyed by that recipe, not by the result's pickle.
_RECIPES: dict[int, tuple[bytes, Any]] = {}


def plan(exercise: str, patient: Any = None, settings: Any = None) -> Any:
    """``plan_protocol`` of the shipped ``exercise`` for ``patient`` (default: the protocol's,
    ``patient_for``) with ``settings`` (default ``PlanSettings()``), from the cache."""
    from exotraj.protocol import load_exercise
    from exotraj.reference.plan import PlanSettings, patient_for, plan_protocol

    protocol = load_exercise(exercise)
    patient = patient_for(protocol) if patient is None else patient
    settings = PlanSettings() if settings is None else settings
    recipe = f"plan\0{exercise}\0{patient!r}\0{settings!r}".encode()
    result = cached(f"plan-{exercise}", recipe,
                    lambda: plan_protocol(protocol, patient, None, settings))
    _RECIPES[id(result)] = (recipe, result)
    return result


def _canonical(value: Any) -> Any:
    known = _RECIPES.get(id(value))
    if known is not None and known[1] is value:
        return ("recipe", known[0])
    return value


def run(function: Callable[..., T], /, *args: Any, **kwargs: Any) -> T:
    """``function(*args, **kwargs)`` (a simulation) from the cache: the arguments are bound to
    the signature with its defaults (``ankle="passive"`` given or implied is one entry) and
    results of :func:`plan` and :func:`run` stand for their recipe."""
    bound = inspect.signature(function).bind(*args, **kwargs)
    bound.apply_defaults()
    canonical = [(name, _canonical(v)) for name, v in bound.arguments.items()]
    try:
        arguments = pickle.dumps(canonical, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, AttributeError, TypeError):  # e.g. a local function
        return function(*args, **kwargs)
    recipe = _function_key(function) + b"\0" + hashlib.sha256(arguments).digest()
    result = cached(function.__qualname__, recipe, lambda: function(*args, **kwargs))
    _RECIPES[id(result)] = (recipe, result)
    return result
