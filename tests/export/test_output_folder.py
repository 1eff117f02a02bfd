"""Output folders (``exotraj.export.output_folder``): a bad ``--out`` is refused before anything
is computed, an earlier exotraj output is swapped atomically, and no byte outside exotraj's own
output changes on any exit (success, exception, Ctrl-C, SIGTERM, a full disk, a second run)."""

from __future__ import annotations

import errno
import hashlib
import json
import os
import select
import signal
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from exotraj.errors import OutputFolderError, OutputInUse, Terminated
from exotraj.export import output_folder as of
from exotraj.export import output_guard
from exotraj.export.output_folder import (
    is_exotraj_output,
    open_growing_folder,
    output_folder,
    prepare_output,
)
from exotraj.export.output_guard import deferred_signals, terminate_as_exception

ROOT = Path(__file__).resolve().parents[2]
MARKER = ".exotraj-output.json"
EARLIER = {"old.txt": b"earlier", "sub/deep.txt": b"deep"}
SUBPROCESS_TIMEOUT_S = 60.0  # generous: the child imports exotraj (numpy) before it is ready


def snapshot(root: Path, skip: Path | None = None) -> dict[str, str]:
    """Every entry under ``root`` (except ``skip``'s subtree) -> its kind or SHA-256."""
    entries: dict[str, str] = {}
    for folder, dirs, names in os.walk(root):
        for name in dirs + names:
            path = Path(folder) / name
            if path == skip:
                continue
            relative = path.relative_to(root).as_posix()
            if path.is_symlink():
                entries[relative] = "link:" + os.readlink(path)
            elif path.is_dir():
                entries[relative] = "dir"
            else:
                entries[relative] = hashlib.sha256(path.read_bytes()).hexdigest()
        dirs[:] = [d for d in dirs if Path(folder) / d != skip]
    return entries


def leftovers(folder: Path) -> list[str]:
    """exotraj's temporaries, probes and lock files in ``folder``."""
    names = os.listdir(folder)
    return [n for n in names if n.startswith(".exotraj-") or n.endswith(".exotraj-lock")]


def strict_json(text: str) -> object:
    def reject(name: str) -> object:
        raise ValueError(f"{name} in the marker")

    return json.loads(text, parse_constant=reject)


def read_tree(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != MARKER
    }


def assert_valid_output(folder: Path, expected: dict[str, bytes]) -> None:
    marker = strict_json((folder / MARKER).read_text())
    assert isinstance(marker, dict)
    assert set(marker) == {"exotraj_output", "command", "created_utc", "files"}
    assert marker["exotraj_output"] == 1
    assert marker["files"] == {k: hashlib.sha256(v).hexdigest() for k, v in expected.items()}
    assert read_tree(folder) == expected
    assert is_exotraj_output(folder)


def write_output(out: Path, files: dict[str, bytes], command: str = "plan") -> None:
    with output_folder(out, command=command) as tmp:
        for relative, data in files.items():
            (tmp / relative).parent.mkdir(parents=True, exist_ok=True)
            (tmp / relative).write_bytes(data)


@pytest.fixture
def earlier(tmp_path: Path) -> Path:
    """An earlier exotraj output ``out`` beside a user's own file."""
    (tmp_path / "user.txt").write_text("the user's")
    out = tmp_path / "out"
    write_output(out, EARLIER)
    return out


EDITS = {  # kind -> (file written into the target, its bytes)
    "user_file": ("notes.txt", b"the user's notes"),
    "modified": ("old.txt", b"edited"),
    "added": ("sub/extra.txt", b"the user's"),
    "nan_marker": (MARKER, b'{"exotraj_output": NaN}'),
}
PATHS = {"root": "/", "empty": "", "mount": "/proc", "parent_file": "user.txt/out",
         "unwritable": "/sys/exotraj-test-out"}  # fmt: skip


def _setup(kind: str, tmp: Path, mp: pytest.MonkeyPatch) -> str:
    """Build the situation ``kind`` under ``tmp`` and return the ``--out`` to refuse."""
    (tmp / "user.txt").write_text("the user's")
    (tmp / "a" / "b").mkdir(parents=True)
    mp.chdir(tmp)
    out = tmp / "out"
    if kind == "user_file":
        out.mkdir()
    elif kind in EDITS or kind == "added_dir":
        write_output(out, EARLIER)
    if kind in EDITS:
        relative, data = EDITS[kind]
        (out / relative).write_bytes(data)
    elif kind == "added_dir":
        (out / "mine").mkdir()
    elif kind == "file":
        out.write_text("not a folder")
    elif kind.startswith("symlink"):
        out.symlink_to(tmp / ("a" if kind == "symlink_dir" else "nowhere"))
    elif kind in ("dot", "cwd", "dotdot", "cwd_ancestor"):
        inside = kind in ("dot", "cwd")
        mp.chdir(tmp / "a" if inside else tmp / "a" / "b")
        return str(tmp / "a") if kind.startswith("cwd") else ("." if inside else "..")
    elif kind == "no_access":  # what a non-root user sees in a folder of mode 0o555
        mp.setattr(os, "access", lambda *args, **kwargs: False)
    elif kind == "home":
        mp.setenv("HOME", str(tmp / "a" / "b"))
        return str(tmp / "a" / "b")
    return PATHS.get(kind, "out")


HAVE_PROC_AND_SYS = os.path.ismount("/proc") and os.path.isdir("/sys")
REFUSALS = [
    ("user_file", r"out: is not an exotraj output: notes.txt was not written by exotraj"),
    ("file", r"out: is a regular file, not a folder"),
    ("dot", r"is the current directory"),
    ("cwd", r"is the current directory"),
    ("cwd_ancestor", r"is an ancestor of the current directory"),
    ("dotdot", r"is an ancestor of the current directory"),
    ("root", r"^/: is the root folder"),
    ("empty", r"^'': is an empty path"),
    ("symlink_dir", r"is a symbolic link .*does not write through links"),
    ("symlink_dangling", r"is a symbolic link"),
    ("parent_file", r"its parent .*user.txt is not a folder"),
    ("unwritable", r"^/sys/exotraj-test-out: its parent /sys is not writable"),
    ("no_access", r"out: its parent .* is not writable \(permission denied\)"),
    ("no_space", r"MB are free on .*exotraj needs"),
    ("home", r"is your home directory"),
    ("mount", r"^/proc: is a mount point"),
    ("modified", r"is a changed exotraj output: old.txt was modified since exotraj wrote it"),
    ("added", r"is a changed exotraj output: sub/extra.txt was not written by exotraj"),
    ("added_dir", r"is a changed exotraj output: mine/ is a folder exotraj did not write"),
    ("nan_marker", r"has an invalid exotraj marker .*NaN is not strict JSON"),
]


@pytest.mark.parametrize(("kind", "message"), REFUSALS, ids=[k for k, _ in REFUSALS])
def test_refused_before_anything_and_nothing_changes(kind, message, tmp_path, monkeypatch) -> None:
    """Each refusal is one line naming the path, what is wrong and what to do; no byte changes."""
    if kind in ("unwritable", "mount") and not HAVE_PROC_AND_SYS:
        pytest.skip("needs Linux's /proc and /sys")
    out = _setup(kind, tmp_path, monkeypatch)
    before = snapshot(tmp_path)
    min_free_bytes = 2**62 if kind == "no_space" else 0
    with pytest.raises(OutputFolderError, match=message) as caught:
        prepare_output(out, command="plan", min_free_bytes=min_free_bytes)
    assert "\n" not in str(caught.value) and caught.value.hint and caught.value.reason
    assert snapshot(tmp_path) == before
    assert leftovers(tmp_path) == [] and not os.path.lexists("/sys/exotraj-test-out")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a mode 0o555 folder")
def test_unwritable_parent_by_mode_is_refused(tmp_path) -> None:
    (tmp_path / "locked").mkdir(mode=0o555)
    with pytest.raises(OutputFolderError, match="is not writable"):
        prepare_output(tmp_path / "locked" / "out", command="plan")


def test_new_folder_appears_whole_with_a_strict_marker(tmp_path) -> None:
    (tmp_path / "user.txt").write_text("the user's")
    before = snapshot(tmp_path)
    files = {"joints.mot": b"t q\n", "plots/zmp.png": b"\x89PNG", "a/b/c.json": b"{}"}
    with prepare_output(tmp_path / "new" / "deeper" / "out", command="plan") as target:
        with target.write() as tmp:
            assert tmp.name == "out" and not (tmp_path / "new/deeper/out").exists()
            for relative, data in files.items():
                (tmp / relative).parent.mkdir(parents=True, exist_ok=True)
                (tmp / relative).write_bytes(data)
            (tmp / "empty").mkdir()
        assert target.written
    out = tmp_path / "new" / "deeper" / "out"
    assert_valid_output(out, files)
    assert not (out / "empty").exists()
    assert snapshot(tmp_path, skip=tmp_path / "new") == before
    assert leftovers(tmp_path) == leftovers(out.parent) == []


def test_missing_parents_are_removed_when_nothing_was_written(tmp_path) -> None:
    before = snapshot(tmp_path)
    prepare_output(tmp_path / "x" / "y" / "out", command="plan").close()
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two_step_rename"])
def test_earlier_output_is_replaced(exchange, earlier, tmp_path, monkeypatch) -> None:
    """The earlier output's files are gone, the new ones there, the user's sibling untouched."""
    if not exchange:
        monkeypatch.setattr(output_guard, "_renameat2", lambda: None)
    before = snapshot(tmp_path, skip=earlier)
    write_output(earlier, {"new.txt": b"new"}, command="design")
    assert_valid_output(earlier, {"new.txt": b"new"})
    assert json.loads((earlier / MARKER).read_text())["command"] == "design"
    assert snapshot(tmp_path, skip=earlier) == before and leftovers(tmp_path) == []


def test_empty_folder_is_filled(tmp_path) -> None:
    (tmp_path / "out").mkdir()
    write_output(tmp_path / "out", {"new.txt": b"new"})
    assert_valid_output(tmp_path / "out", {"new.txt": b"new"})


def test_failed_second_rename_puts_the_earlier_output_back(earlier, tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(output_guard, "_renameat2", lambda: None)
    real_rename = os.rename
    calls: list[str] = []

    def rename(source: str, destination: str) -> None:
        calls.append(str(source))
        if len(calls) == 2:
            raise OSError(errno.EIO, "simulated failure of the second rename")
        real_rename(source, destination)

    monkeypatch.setattr(os, "rename", rename)
    before = snapshot(tmp_path)
    with pytest.raises(OSError, match="second rename"):
        write_output(earlier, {"new.txt": b"new"})
    assert snapshot(tmp_path) == before and leftovers(tmp_path) == []


def _raise(error: BaseException) -> None:
    raise error


def _full_disk(*args: object) -> None:
    raise OSError(errno.ENOSPC, "No space left on device")


FAILURES: list[tuple[str, type[BaseException], Callable[[Path], None]]] = [
    ("exception", ValueError, lambda tmp: _raise(ValueError("bad"))),
    ("ctrl_c", KeyboardInterrupt, lambda tmp: _raise(KeyboardInterrupt())),
    ("enospc_in_command", OSError, lambda tmp: _raise(OSError(errno.ENOSPC, "disk full", tmp))),
    ("enospc_in_marker", OSError, lambda tmp: None),
]


@pytest.mark.parametrize(("name", "error", "fail"), FAILURES, ids=[f[0] for f in FAILURES])
def test_failure_keeps_the_earlier_output(
    name, error, fail, earlier, tmp_path, monkeypatch
) -> None:
    """An exception, Ctrl-C or a full disk (in the command or in exotraj's own marker write)."""
    if name == "enospc_in_marker":
        monkeypatch.setattr(of, "write_manifest", _full_disk)
    before = snapshot(tmp_path)
    with pytest.raises(error) as caught:
        with output_folder(earlier, command="plan") as tmp:
            (tmp / "half.txt").write_bytes(b"half")
            fail(tmp)
    assert name.startswith("enospc") is (getattr(caught.value, "errno", 0) == errno.ENOSPC)
    assert snapshot(tmp_path) == before and leftovers(tmp_path) == []


CHILD = """
import sys, time
from exotraj.export.output_folder import prepare_output
with prepare_output(sys.argv[1], command="plan") as target:
    if sys.argv[2] == "compute":
        print("ready", flush=True); time.sleep(60)
    with target.write() as tmp:
        (tmp / "new.txt").write_text("new")
        print("ready", flush=True); time.sleep(60)
"""


def start_child(out: Path, phase: str) -> subprocess.Popen[str]:
    """A run of exotraj on ``out``, paused in ``phase`` (it printed "ready")."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(out), phase],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip
    assert child.stdout is not None
    ready, _, _ = select.select([child.stdout], [], [], SUBPROCESS_TIMEOUT_S)
    assert ready and child.stdout.readline() == "ready\n", child.stderr
    return child


@pytest.mark.parametrize("phase", ["compute", "write"])
def test_sigterm_leaves_no_temporary_and_keeps_the_earlier_output(phase, earlier, tmp_path) -> None:
    before = snapshot(tmp_path)
    child = start_child(earlier, phase)
    child.send_signal(signal.SIGTERM)
    _, stderr = child.communicate(timeout=SUBPROCESS_TIMEOUT_S)
    assert child.returncode == 1 and "Terminated: terminated by signal 15" in stderr
    assert snapshot(tmp_path) == before and leftovers(tmp_path) == []


def test_sigterm_in_process_raises_terminated_and_releases(earlier, tmp_path) -> None:
    handler = signal.getsignal(signal.SIGTERM)
    before = snapshot(tmp_path)
    with pytest.raises(Terminated):
        with prepare_output(earlier, command="plan") as target, target.write() as tmp:
            (tmp / "new.txt").write_text("new")
            os.kill(os.getpid(), signal.SIGTERM)
    assert snapshot(tmp_path) == before and leftovers(tmp_path) == []
    assert signal.getsignal(signal.SIGTERM) == handler


def test_deferred_signals_deliver_after_the_block() -> None:
    steps: list[str] = []
    with pytest.raises(Terminated), terminate_as_exception():
        with deferred_signals():
            os.kill(os.getpid(), signal.SIGTERM)
            steps.append("after kill")
        steps.append("not reached")
    assert steps == ["after kill"]


def test_second_run_gets_output_in_use(earlier, tmp_path) -> None:
    """In this process (another lock fd) and from another process: the holder's PID is named."""
    with prepare_output(earlier, command="plan"):
        with pytest.raises(OutputInUse, match=rf"in use by process {os.getpid()}") as caught:
            prepare_output(earlier, command="plan")
        assert caught.value.pid == os.getpid() and isinstance(caught.value, OutputFolderError)
    before = snapshot(tmp_path)
    child = start_child(earlier, "compute")
    try:
        with pytest.raises(OutputInUse, match=rf"in use by process {child.pid} "):
            prepare_output(earlier, command="plan")
    finally:
        child.kill()
        child.communicate(timeout=SUBPROCESS_TIMEOUT_S)
    prepare_output(earlier, command="plan").close()  # the dead holder's lock file is reused
    assert snapshot(tmp_path) == before and leftovers(tmp_path) == []


def dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", ""])
    child.wait()
    return child.pid


def make_temp(parent: Path, pid: int, owner: dict[str, object] | None, name: str = "out") -> Path:
    temp = parent / f".exotraj-tmp-{name}-{pid}-{len(os.listdir(parent)):08d}"
    (temp / name).mkdir(parents=True)
    (temp / name / "half.txt").write_text("half")
    if owner is not None:
        (temp / ".exotraj-temporary.json").write_text(json.dumps(owner))
    return temp


def test_only_provably_stale_temporaries_are_removed(earlier, tmp_path) -> None:
    dead, alive = dead_pid(), os.getppid()
    stale = make_temp(tmp_path, dead, {"exotraj_temporary": 1, "pid": dead, "target": "out"})
    kept = [
        make_temp(tmp_path, dead, None),
        make_temp(tmp_path, alive, {"exotraj_temporary": 1, "pid": alive, "target": "out"}),
        make_temp(tmp_path, dead, {"exotraj_temporary": 1, "pid": dead, "target": "other"}),
        make_temp(tmp_path, dead, {"exotraj_temporary": 1, "pid": dead}, name="other"),
    ]
    (tmp_path / f".exotraj-tmp-out-{dead}-linkto12").symlink_to(stale)
    (tmp_path / f".exotraj-tmp-out-{dead}-afile123").write_text("a file")
    before = snapshot(tmp_path, skip=stale)
    prepare_output(earlier, command="plan").close()
    assert not stale.exists() and all(k.exists() for k in kept)
    assert snapshot(tmp_path) == before


def test_temporary_of_a_killed_run_is_removed_by_the_next_run(earlier, tmp_path) -> None:
    before = snapshot(tmp_path)
    child = start_child(earlier, "write")
    child.kill()
    child.communicate(timeout=SUBPROCESS_TIMEOUT_S)
    assert any(n.startswith(f".exotraj-tmp-out-{child.pid}-") for n in leftovers(tmp_path))
    prepare_output(earlier, command="plan").close()
    assert snapshot(tmp_path) == before and leftovers(tmp_path) == []


def test_growing_folder_adds_files_and_keeps_the_marker_current(tmp_path, monkeypatch) -> None:
    source = tmp_path / "summary.csv"
    source.write_bytes(b"a,b\n")
    with open_growing_folder(tmp_path / "cohort", command="cohort") as folder:
        assert_valid_output(folder.path, {})
        folder.add_file("p01/plan.json", b"{}")
        folder.add_from(source)
        assert_valid_output(folder.path, {"p01/plan.json": b"{}", "summary.csv": b"a,b\n"})
        with pytest.raises(OutputInUse):
            open_growing_folder(tmp_path / "cohort", command="cohort")
        for bad in ("../escape", "/abs", "a//b", MARKER, ""):
            with pytest.raises(ValueError):
                folder.add_file(bad, b"x")
    with open_growing_folder(tmp_path / "cohort", command="cohort") as folder:
        folder.add_file("p01/plan.json", b'{"v": 2}')
        folder.add_file("p02/plan.json", b"{}")
        (folder.path / "notes.txt").write_text("the user's")
        with pytest.raises(OutputFolderError, match="notes.txt: was not written by exotraj"):
            folder.add_file("notes.txt", b"overwrite")
        with monkeypatch.context() as full:
            full.setattr(of, "write_manifest", _full_disk)
            with pytest.raises(OSError, match="No space left"):
                folder.add_file("p03/plan.json", b"{}")
        assert "p03/plan.json" not in folder.files and not (folder.path / "p03").exists()
    expected = {"p01/plan.json": b'{"v": 2}', "p02/plan.json": b"{}", "summary.csv": b"a,b\n"}
    assert read_tree(tmp_path / "cohort") == {**expected, "notes.txt": b"the user's"}
    (tmp_path / "cohort" / "notes.txt").unlink()
    assert_valid_output(tmp_path / "cohort", expected)
    assert leftovers(tmp_path) == []


def test_growing_folder_refuses_a_foreign_or_other_command_folder(earlier, tmp_path) -> None:
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "data.txt").write_text("the user's")
    before = snapshot(tmp_path)
    with pytest.raises(OutputFolderError, match="is not an exotraj output: data.txt"):
        open_growing_folder(tmp_path / "mine", command="cohort")
    with pytest.raises(OutputFolderError, match="output of 'exotraj plan', not of 'cohort'"):
        open_growing_folder(earlier, command="cohort")
    assert snapshot(tmp_path) == before and leftovers(tmp_path) == []


def test_is_exotraj_output(earlier, tmp_path) -> None:
    (tmp_path / "link").symlink_to(earlier)
    assert is_exotraj_output(earlier)
    assert not is_exotraj_output(tmp_path / "link")
    assert not is_exotraj_output(tmp_path) and not is_exotraj_output(tmp_path / "user.txt")
    (earlier / "sub" / "deep.txt").write_bytes(b"changed")
    assert not is_exotraj_output(earlier)
