"""An on-disk cache for the suite's expensive computations (plans, designs, closed-loop runs).

Test infrastructure, not part of exotraj. A result is stored once per *key* and reused by
every test, every module and both ``pytest-xdist`` workers: a session fixture is built once per
worker, this cache once per machine (and once per fresh checkout, as in CI).

The key of an entry is

- the code it runs (tests/code_key.py): a SHA-256 of the source files of the exotraj modules
  that the computation's functions import, transitively (an AST walk of exotraj), of the
  package's data files, the shipped exercises, Python, the platform and the numerical
  packages' versions. An edit to exotraj starts new entries only for the computations that
  can run the edited file: a change to ``exotraj/plots/`` leaves every plan, design and
  closed-loop run cached (no module of those stages imports ``plots``); a change to
  ``exotraj/reference/`` recomputes the plans and whatever is computed from them;
- the inputs: for :func:`run`, the function's qualified name and a SHA-256 of the pickled
  arguments bound to its signature (defaults applied, a ``progress`` callback left out, an
  omitted exoskeleton or plan setting keyed as its default; a result of :func:`run` stands for
  its recipe, any other argument for its content; the modules of the arguments' classes are
  part of the code); for a function defined outside ``exotraj`` (a test helper) the source
  file it lives in and the exotraj modules that file imports are part of the key too; for
  :func:`cli_folder` and :func:`cli_output`, the command line and the whole command line's code
  (and this file, where their runner lives).

A cached command line run is a run of exotraj's own code, except that the stage functions of
``STAGES`` (planning, the closed-loop simulations, the H-infinity design) come from the same
cache as the tests' own calls: ``exotraj check --exercise weight_shift`` and a test of the
weight_shift plan share one plan, ``exotraj design`` and a test of the default design one
design. Each is a pure function of its arguments (progress goes to stderr, which the cache does
not keep), so a result from the cache is the result the command would have computed.

What is kept: pickles of the results (frozen dataclasses, numpy arrays) and, for a command or
a builder that writes a folder (:func:`cached_folder`), the folder itself, copied afresh to
each test that asks for it, with the command's exit code and standard output.

Concurrency: each entry has its own ``fcntl`` lock file; the first process to ask computes
while the other waits, then reads. Entries are written to a temporary name and renamed, so a
killed run leaves no half-written entry. An entry that fails to load is computed again.

Location: ``$EXOTRAJ_TEST_CACHE`` or ``.pytest-exotraj-cache/`` in the repository root;
``EXOTRAJ_TEST_CACHE=off`` computes everything in place (no reads, no writes);
``EXOTRAJ_TEST_CACHE_LOG=FILE`` appends a line per use and per computation of an entry
(``_log``) to FILE: what is expensive, and which tests need it (``tests/tiers.py``). Old
entries are not pruned automatically: delete the directory to reclaim the space.
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import hashlib
import importlib
import importlib.util
import inspect
import io
import os
import pickle
import shutil
import sys
import tempfile
import time
import types
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

from tests import code_key

T = TypeVar("T")

REPO_ROOT = Path(__file__).resolve().parents[1]
#: Where the test helpers live whose source files are part of a key.
TESTS_DIR = REPO_ROOT / "tests"
#: The exotraj that the tests import (this worktree's with PYTHONPATH, else the installed one).
PACKAGE_DIR = Path(importlib.util.find_spec("exotraj").origin).resolve().parent
#: The directory of this cache's entries (inside the cache's location): the code is in each
#: entry's key, so one directory holds the entries of every version of the code.
ENTRIES = "entries-v2"


def cache_root() -> Path | None:
    """The cache's directory of entries, or None when the cache is off."""
    setting = os.environ.get("EXOTRAJ_TEST_CACHE", "")
    if setting.lower() in ("off", "0", "no"):
        return None
    base = Path(setting) if setting else REPO_ROOT / ".pytest-exotraj-cache"
    root = base / ENTRIES
    root.mkdir(parents=True, exist_ok=True)
    return root


def code_of(modules: frozenset[str] | set[str] | list[str]) -> bytes:
    """The code part of a key: ``modules``, their imports and the environment."""
    return _code_of(frozenset(modules))


@functools.cache
def _code_of(modules: frozenset[str]) -> bytes:
    return code_key.code_digest(modules, PACKAGE_DIR, REPO_ROOT)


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


def _entry_name(label: str, key: bytes) -> str:
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in label)[:60]
    return f"{safe}-{hashlib.sha256(key).hexdigest()[:24]}"


def cached(label: str, key: bytes, compute: Callable[[], T]) -> T:
    """``compute()``, stored under ``label`` + ``key`` (``key`` holds the code: ``code_of``)."""
    root = cache_root()
    if root is None:
        return compute()
    path = root / (_entry_name(label, key) + ".pkl")
    _log(path.stem)
    found, value = _load(path)
    if found:
        return value
    if path in _COMPUTING:  # flock is per open file: this process would wait on itself
        raise RuntimeError(f"test cache: {path.name} is asked for inside its own computation")
    with _locked(path):
        found, value = _load(path)  # the other worker may have written it meanwhile
        if found:
            return value
        with _computing(path):
            value = compute()
        with contextlib.suppress(pickle.PicklingError, TypeError, AttributeError):
            _store(path, value)  # a result that does not pickle is simply not kept
            if not _load(path)[0]:  # kept but unreadable: every later use would compute again
                path.unlink()
                warnings.warn(f"test cache: {label} pickles but does not load back; not kept",
                              stacklevel=2)
    return value


#: The entries this process is computing now, outermost first, and the CPU seconds of the
#: entries computed inside each.
_COMPUTING: list[Path] = []
_NESTED: list[float] = []


@contextlib.contextmanager
def _computing(path: Path) -> Iterator[None]:
    """While inside: this process computes the entry ``path`` (logged with its CPU seconds)."""
    started = time.process_time()
    _COMPUTING.append(path)
    _NESTED.append(0.0)
    try:
        yield
    finally:
        _COMPUTING.pop()
        nested = _NESTED.pop()
    seconds = time.process_time() - started
    if _NESTED:
        _NESTED[-1] += seconds
    _log(path.stem, (seconds, seconds - nested))


def _log(entry: str, seconds: tuple[float, float] | None = None) -> None:
    """One line of ``$EXOTRAJ_TEST_CACHE_LOG``, tab-separated: ``use`` or ``computed``, the
    entry, the entry whose computation asked for it ("-": a test's own call), the test (pytest's
    id and phase), and for ``computed`` the CPU seconds with and without the entries computed
    inside it. ``tests/tiers.py`` reads it to choose the tiers by what each test costs."""
    log = os.environ.get("EXOTRAJ_TEST_CACHE_LOG")
    if not log:
        return
    parent = _COMPUTING[-1].stem if _COMPUTING else "-"
    fields = ["use" if seconds is None else "computed", entry, parent,
              os.environ.get("PYTEST_CURRENT_TEST", "-")]
    if seconds is not None:
        fields += [f"{seconds[0]:.2f}", f"{seconds[1]:.2f}"]
    with open(log, "a") as handle:
        handle.write("\t".join(fields) + "\n")


def _module_name(obj: Any) -> str:
    return getattr(inspect.getmodule(obj), "__name__", "?")


def _code_key(modules: set[str], files: set[Path]) -> bytes:
    """The code of a key: the closure of the exotraj ``modules``, and the other source
    ``files`` (test helpers) with the exotraj modules each imports."""
    key = b""
    for path in sorted(files):
        key += str(path.relative_to(REPO_ROOT)).encode() + b"\0" + _helper_file(path) + b"\0"
        modules = modules | code_key.imported_by_file(path, PACKAGE_DIR)
    return key + code_of(modules)


@functools.cache
def _helper_file(path: Path) -> bytes:
    return hashlib.sha256(path.read_bytes()).digest()


def _source_of(obj: Any, modules: set[str], files: set[Path]) -> None:
    """Add the module of the function or class ``obj`` to ``modules`` (exotraj's) or its
    source file to ``files`` (a test helper's); a builtin or a library's adds nothing."""
    name = _module_name(obj)
    if name == "exotraj" or name.startswith("exotraj."):
        modules.add(name)
        return
    with contextlib.suppress(TypeError, OSError):
        source = Path(inspect.getsourcefile(obj) or "").resolve()
        if TESTS_DIR in source.parents and source.suffix == ".py":
            files.add(source)


def _function_key(function: Callable[..., Any]) -> bytes:
    """The function's qualified name and its code (:func:`_code_key`)."""
    modules: set[str] = set()
    files: set[Path] = set()
    _source_of(function, modules, files)
    name = f"{_module_name(function)}.{function.__qualname__}"
    return name.encode() + b"\0" + _code_key(modules, files)


class _ArgumentPickler(pickle.Pickler):
    """Pickles the arguments and notes the code of every class and function among them."""

    def __init__(self, file: io.BytesIO) -> None:
        super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
        self.modules: set[str] = set()
        self.files: set[Path] = set()
        self._seen: set[type] = set()

    def persistent_id(self, obj: Any) -> None:
        kind = obj if isinstance(obj, type) else type(obj)
        if kind not in self._seen:
            self._seen.add(kind)
            _source_of(kind, self.modules, self.files)
        if isinstance(obj, types.FunctionType):
            _source_of(obj, self.modules, self.files)
        return None


def _arguments_key(arguments: Any) -> bytes:
    """SHA-256 of the pickled ``arguments`` and the code of their classes and functions
    (raises ``pickle.PicklingError``, ``TypeError`` or ``AttributeError`` if they do not
    pickle, e.g. a local function)."""
    buffer = io.BytesIO()
    pickler = _ArgumentPickler(buffer)
    pickler.dump(arguments)
    return hashlib.sha256(buffer.getvalue()).digest() + _code_key(pickler.modules, pickler.files)


def cached_folder(build: Callable[..., T], dest: Path, /, *args: Any) -> T:
    """``build(folder, *args)``, which writes ``folder``, once per key (the builder, its
    code and ``args``); its folder is copied to ``dest`` (a fresh copy per caller: tests may
    change theirs) and its return value, recorded when it ran, is returned."""
    root = cache_root()
    if root is None:
        return build(dest, *args)
    key = _function_key(build) + b"\0" + _arguments_key(args)
    entry = root / _entry_name(f"folder-{build.__name__}", key)
    record = entry.with_name(entry.name + ".pkl")
    _log(record.stem)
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
        with _computing(record), stages_from_cache():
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


def _main(argv: list[str]) -> tuple[int, str]:
    """``exotraj ARGV`` in this process, its stages from the cache (:func:`main`): (exit
    code, stdout)."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(argv)
    _refuse_interrupted(code, argv)
    return code, buf.getvalue()


def main(argv: list[str]) -> int:
    """``exotraj ARGV`` run here, for a test that looks at the command's own effects (its
    files in the test's folders, its exit code, what it refuses and keeps): the command runs
    unchanged, but its stages (``STAGES``: plans, simulations, designs) come from the cache,
    as a cached command's do; the result is the one the command computes (the stages are pure)."""
    from exotraj.cli import main as command

    with stages_from_cache():
        return command(argv)


def _cli(out: Path, argv: tuple[str, ...]) -> tuple[int, str]:
    return _main([*argv, "--out", str(out)])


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
    named = {str(folder): _folder_digest(folder) for folder in inputs}
    words = ["cli", *(f"folder:{named[a]}" if a in named else a for a in argv)]
    key = "\0".join(words).encode() + b"\0" + _function_key(_main)
    return cached("cli-" + "-".join(argv[:1]), key, lambda: _main(list(argv)))


#: The default sagittal design (``exotraj design``; JSON summary on standard output).
SAGITTAL_DESIGN = ["design", "--plane", "sagittal", "--json"]
#: The default frontal design (``exotraj design --plane frontal``).
FRONTAL_DESIGN = ["design", "--plane", "frontal", "--json"]


# --- the suite's shared computations -------------------------------------------------------

#: Where each result of :func:`run` came from (id -> (recipe, result)): a computation on it
#: is keyed by that recipe, not by the result's pickle.
_RECIPES: dict[int, tuple[bytes, Any]] = {}
#: Arguments that only report (a progress callback): not part of a key.
REPORTING = frozenset({"progress"})


def _exoskeleton() -> Any:
    from exotraj.model import Exoskeleton

    return Exoskeleton()


def _plan_settings() -> Any:
    from exotraj.reference.plan import PlanSettings

    return PlanSettings()


#: For each function (module, name): an argument left None and what the function uses in its
#: place (``exo or Exoskeleton()``), so that the omitted and the given default are one entry.
DEFAULTS: dict[tuple[str, str], dict[str, Callable[[], Any]]] = {
    ("exotraj.reference.plan", "plan_protocol"): {"exoskeleton": _exoskeleton,
                                                  "settings": _plan_settings},
    ("exotraj.simulation.frontal.scenarios", "simulate_plan"): {"exo": _exoskeleton},
}

#: The stage functions that a cached command line run takes from the cache (module docstring):
#: (module, name). Each is pure: its result depends on its arguments only.
STAGES = (
    ("exotraj.reference.plan", "plan_protocol"),
    ("exotraj.simulation.frontal.scenarios", "simulate_plan"),
    ("exotraj.simulation.sagittal.scenarios", "build_problem"),
    ("exotraj.simulation.sagittal.simulator", "simulate"),
    ("exotraj.design.pipeline", "design_controller"),
    ("exotraj.design.frontal.pipeline", "design_frontal"),
    ("exotraj.design.sagittal.family", "design_posture_schedule"),
    ("exotraj.design.sagittal.coverage", "measure_coverage"),
)


def plan(exercise: str, patient: Any = None, settings: Any = None) -> Any:
    """``plan_protocol`` of the shipped ``exercise`` for ``patient`` (default: the protocol's,
    ``patient_for``) with ``settings`` (default ``PlanSettings()``), from the cache."""
    from exotraj.protocol import load_exercise
    from exotraj.reference.plan import patient_for, plan_protocol

    protocol = load_exercise(exercise)
    patient = patient_for(protocol) if patient is None else patient
    return run(plan_protocol, protocol, patient, None, settings)


def _canonical(value: Any) -> Any:
    known = _RECIPES.get(id(value))
    if known is not None and known[1] is value:
        return ("recipe", known[0])
    return value


def call_key(function: Callable[..., Any], /, *args: Any, **kwargs: Any) -> bytes | None:
    """The key of ``function(*args, **kwargs)`` in :func:`run`, or None if the arguments do
    not pickle (e.g. a local function): the arguments bound to the signature with its defaults
    (``ankle="passive"`` given or implied is one entry; ``DEFAULTS``; ``REPORTING`` left out),
    results of :func:`run` standing for their recipe, and the code."""
    bound = inspect.signature(function).bind(*args, **kwargs)
    bound.apply_defaults()
    defaults = DEFAULTS.get((_module_name(function), function.__name__), {})
    canonical = [
        (name, _canonical(defaults[name]() if value is None and name in defaults else value))
        for name, value in bound.arguments.items() if name not in REPORTING
    ]
    try:
        arguments = _arguments_key(canonical)
    except (pickle.PicklingError, AttributeError, TypeError):
        return None
    return _function_key(function) + b"\0" + arguments


def run(function: Callable[..., T], /, *args: Any, **kwargs: Any) -> T:
    """``function(*args, **kwargs)`` (a plan, a design, a simulation) from the cache, under
    :func:`call_key` (computed in place if it has none)."""
    # A stage's wrapper (a test's ``cache.plan`` inside a cached builder finds the exotraj
    # name rebound) has its original's key: computed as the original, not through itself.
    function = getattr(function, "__cache_original__", function)
    recipe = call_key(function, *args, **kwargs)
    if recipe is None:
        return function(*args, **kwargs)
    result = cached(function.__qualname__, recipe, lambda: _inside(function, args, kwargs))
    _RECIPES[id(result)] = (recipe, result)
    return result


def _inside(function: Callable[..., T], args: tuple, kwargs: dict[str, Any]) -> T:
    with stages_from_cache():
        return function(*args, **kwargs)


def _from_cache(function: Callable[..., T]) -> Callable[..., T]:
    @functools.wraps(function)
    def stage(*args: Any, **kwargs: Any) -> T:
        return run(function, *args, **kwargs)

    stage.__cache_original__ = function  # type: ignore[attr-defined]
    return stage


def _rebind(replace: dict[int, Callable[..., Any]]) -> None:
    """Every global of a loaded exotraj module that is one of ``replace``'s functions (by
    id) is bound to its replacement (the defining module and every ``from ... import``)."""
    for module in list(sys.modules.values()):
        name = getattr(module, "__name__", "")
        if not (name == "exotraj" or name.startswith("exotraj.")):
            continue
        namespace = vars(module)
        for key, value in list(namespace.items()):
            if id(value) in replace and callable(value):
                namespace[key] = replace[id(value)]


#: How many cached computations are running in this process (the stages are rebound while
#: one is).
_ACTIVE = [0]


@contextlib.contextmanager
def _rebound(stages: tuple[tuple[str, str], ...]) -> Iterator[None]:
    """While inside: the ``stages`` (module, name), wherever exotraj imported them, run
    through :func:`run` (a module imported meanwhile takes them from their home module)."""
    wrappers: dict[int, Callable[..., Any]] = {}
    originals: dict[int, Callable[..., Any]] = {}
    for module_name, name in stages:
        original = getattr(importlib.import_module(module_name), name)
        stage = _from_cache(original)
        wrappers[id(original)] = stage
        originals[id(stage)] = original
    _rebind(wrappers)
    try:
        yield
    finally:
        _rebind(originals)


@contextlib.contextmanager
def stages_from_cache() -> Iterator[None]:
    """While inside: the ``STAGES`` functions come from the cache (:func:`_rebound`). Entered
    by every cached computation, so that a design's inner design or a command's plan is shared
    too; a test's own calls outside them run exotraj unchanged."""
    if _ACTIVE[0]:
        _ACTIVE[0] += 1
        try:
            yield
        finally:
            _ACTIVE[0] -= 1
        return
    with _rebound(STAGES):
        _ACTIVE[0] = 1
        try:
            yield
        finally:
            _ACTIVE[0] = 0


#: Stages that come from the cache in the whole session, the tests' own calls included
#: (``session_stages``, entered by tests/conftest.py): pure, and no test looks inside one
#: (no test patches what they call). The OpenSim motion fit is the costliest of a ``plan``'s
#: and a ``simulate``'s files, and many tests write the same plan's files.
SESSION_STAGES = (("exotraj.export.opensim.motion", "fit_motion"),)


def session_stages() -> contextlib.AbstractContextManager[None]:
    """While inside: the ``SESSION_STAGES`` come from the cache."""
    return _rebound(SESSION_STAGES)
