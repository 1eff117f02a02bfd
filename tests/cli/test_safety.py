"""The command line never loses a user's file (issue 10): every bad ``--out``, ``--junit`` or
option of the first table is refused with exit 2 and one line (no traceback) before anything is
computed; no byte outside exotraj's own output changes and no temporary is left; an earlier
exotraj output is replaced whole or kept whole (a full disk, Ctrl-C, SIGTERM); ``check
--junit`` always writes its file, with a <failure> for an infeasible plan."""

from __future__ import annotations

import errno
import hashlib
import os
import select
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

import pytest

from exotraj.cli import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_INVALID, EXIT_OK, main
from exotraj.cli.common import EXIT_TERMINATED
from exotraj.export.output_folder import is_exotraj_output, prepare_output

ROOT = Path(__file__).resolve().parents[2]
MARKER = ".exotraj-output.json"
SUBPROCESS_TIMEOUT_S = 120.0  # generous: the child imports exotraj before it plans
#: After the child printed "planning ...": inside the plan of sit_stand_cycle (about 2 s alone
#: on this machine, of which the joint NLP is most), before it writes.
INTERRUPT_AFTER_S = 0.5
AS_ROOT = os.geteuid() == 0

#: A protocol that validates but cannot be planned: its second keyframe leans back 10 deg at
#: the ankle, the static COG 15 cm behind the ankle, outside the support -0.05..0.25 m (plan's
#: static pre-check refuses it in milliseconds, before any solver).
LEAN_BACK = """\
name = "lean_back"
description = "Lean back past the heel: infeasible"
plane = "sagittal"
strategy = "ankle"
rate_hz = 200

[compliance]
ankle_pitch = { stiffness_nm_rad = 150.0, viscosity_nms_rad = 15.0 }
knee_pitch = { stiffness_nm_rad = 100.0, viscosity_nms_rad = 10.0 }
hip_pitch = { stiffness_nm_rad = 100.0, viscosity_nms_rad = 10.0 }

[[phases]]
label = "stand"
duration_s = 1.0
posture_deg = { ankle_pitch = 0.0, knee_pitch = 0.0, hip_pitch = 0.0 }
zmp_target_m = 0.0

[[phases]]
label = "lean back"
duration_s = 1.0
posture_deg = { ankle_pitch = -10.0, knee_pitch = 0.0, hip_pitch = 0.0 }
zmp_target_m = 0.0
"""


def snapshot(root: Path, skip: Path | None = None) -> dict[str, str]:
    """Every entry under ``root`` (except ``skip``'s subtree) -> its kind, mode and SHA-256."""
    entries: dict[str, str] = {}
    for folder, dirs, names in os.walk(root):
        for name in dirs + names:
            path = Path(folder) / name
            if path == skip:
                continue
            relative = path.relative_to(root).as_posix()
            mode = oct(path.lstat().st_mode)
            if path.is_symlink():
                entries[relative] = "link:" + os.readlink(path)
            elif path.is_dir():
                entries[relative] = "dir " + mode
            else:
                entries[relative] = mode + " " + hashlib.sha256(path.read_bytes()).hexdigest()
        dirs[:] = [d for d in dirs if Path(folder) / d != skip]
    return entries


def temporaries(root: Path) -> list[str]:
    """exotraj's temporaries, probes and lock files anywhere under ``root``."""
    return [
        str(Path(folder) / name)
        for folder, dirs, names in os.walk(root)
        for name in dirs + names
        if name.startswith(".exotraj-") and name != MARKER or name.endswith(".exotraj-lock")
    ]


def one_line(err: str) -> str:
    """The single message line of a refused command (no traceback)."""
    assert "Traceback" not in err, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    return lines[0]


# ------------------------------------------------------------------------------------------
# The refusals: each case builds what the user had in tmp_path and gives the argv (cwd is
# tmp_path/work). Every one is refused before computing, so the table runs in seconds.

Setup = Callable[[Path], list[str]]


def _user_folder(tmp: Path) -> list[str]:
    (tmp / "d" / "sub").mkdir(parents=True)
    (tmp / "d" / "notes.txt").write_text("the user's notes")
    (tmp / "d" / "sub" / "data.csv").write_text("1,2,3")
    return ["plan", "--exercise", "quiet_standing", "--out", str(tmp / "d")]


def _existing_file(tmp: Path) -> list[str]:
    (tmp / "existing_file.txt").write_text("keep me")
    return ["plan", "--exercise", "quiet_standing", "--out", str(tmp / "existing_file.txt")]


def _file_as_parent(tmp: Path) -> list[str]:
    (tmp / "realfile").write_text("a file, not a folder")
    return ["urdf", "--out", str(tmp / "realfile" / "sub")]


def _symlink_to_user_folder(tmp: Path) -> list[str]:
    _user_folder(tmp)
    (tmp / "link").symlink_to(tmp / "d")
    return ["urdf", "--out", str(tmp / "link")]


def _unwritable(tmp: Path) -> list[str]:
    if AS_ROOT:  # root may write everywhere on a normal file system: /proc refuses anyway
        return ["urdf", "--out", "/proc/exotraj_out"]
    locked = tmp / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    return ["urdf", "--out", str(locked / "out")]


def _junit_folder(tmp: Path) -> list[str]:
    (tmp / "reports").mkdir()
    return ["check", "--exercise", "quiet_standing", "--junit", str(tmp / "reports")]


def _junit_unwritable(tmp: Path) -> list[str]:
    where = "/proc/junit.xml" if AS_ROOT else str(tmp / "locked" / "junit.xml")
    if not AS_ROOT:
        (tmp / "locked").mkdir()
        (tmp / "locked").chmod(0o555)
    return ["check", "--exercise", "quiet_standing", "--junit", where]


def _plain(argv: list[str]) -> Setup:
    return lambda tmp: list(argv)


CASES: list[tuple[str, Setup, str]] = [
    ("user file inside --out", _user_folder, "is not an exotraj output: notes.txt"),
    ("--out $PWD", _plain(["plan", "--exercise", "quiet_standing", "--out", "{cwd}"]),
     "is the current directory"),
    ("--out .", _plain(["plan", "--exercise", "quiet_standing", "--out", "."]),
     "is the current directory"),
    ("--out ''", _plain(["plan", "--exercise", "quiet_standing", "--out", ""]),
     "is the current directory"),
    ("--out ..", _plain(["urdf", "--out", ".."]), "the current directory"),
    ("--out /", _plain(["urdf", "--out", "/"]), "is the root folder"),
    ("--out a mount point", _plain(["urdf", "--out", "/proc"]), "/proc"),
    ("--out existing_file.txt", _existing_file, "existing_file.txt"),
    ("--out realfile/sub", _file_as_parent, "realfile"),
    ("--out symlink to a user folder", _symlink_to_user_folder, "symbolic link"),
    ("--out unwritable", _unwritable, "not writable"),
    ("--junit a folder", _junit_folder, "is a folder, not a file"),
    ("--junit unwritable", _junit_unwritable, "not writable"),
    ("--seed=-1", _plain(["simulate", "--exercise", "quiet_standing", "--seed=-1"]),
     "--seed -1: expected an integer >= 0"),
    ("--push-nm with nominal",
     _plain(["simulate", "--exercise", "quiet_standing", "--push-nm", "100"]),
     "--push-nm 100.0: does not apply to --scenario nominal; it applies to --scenario push or "
     "ankle_push"),
    ("--push-joint with ankle_push",
     _plain(["simulate", "--exercise", "quiet_standing", "--scenario", "ankle_push",
             "--push-joint", "knee_pitch"]),
     "--push-joint knee_pitch: does not apply to --scenario ankle_push"),
    ("push time past the end",
     _plain(["simulate", "--exercise", "quiet_standing", "--scenario", "push",
             "--push-time-s", "25"]),
     "quiet_standing lasts 20 s"),
    ("--exercise /abs/path",
     _plain(["simulate", "--exercise", str(ROOT / "exotraj" / "data" / "problems" /
                                           "quiet_standing")]),
     "for a protocol file use --protocol"),
    ("plan --exercise path.toml",
     _plain(["plan", "--exercise", "problems/quiet_standing.toml"]),
     "for a protocol file use --protocol problems/quiet_standing.toml"),
    ("design --schedule-exercise a path",
     _plain(["design", "--schedule-exercise", "/tmp/sit_stand_cycle"]),
     "use --schedule-protocol /tmp/sit_stand_cycle"),
]


@pytest.fixture
def workdir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """tmp_path/work as the current directory (``--out .`` and ``$PWD`` point there)."""
    work = tmp_path / "work"
    work.mkdir()
    (work / "keep.txt").write_text("a file in the current directory")
    monkeypatch.chdir(work)
    return work


@pytest.mark.parametrize(("setup", "message"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_a_bad_output_or_option_is_refused_before_computing(
    setup: Setup, message: str, tmp_path: Path, workdir: Path, capsys: pytest.CaptureFixture
) -> None:
    argv = [a.replace("{cwd}", str(workdir)) for a in setup(tmp_path)]
    before = snapshot(tmp_path)
    assert main(argv) == EXIT_INVALID
    line = one_line(capsys.readouterr().err)
    assert line.startswith(f"exotraj {argv[0]}: error: ") and message in line, line
    assert snapshot(tmp_path) == before
    assert temporaries(tmp_path) == []


def test_a_second_run_on_the_same_folder_is_refused_as_in_use(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "o"
    with prepare_output(out, command="plan"):
        assert main(["urdf", "--out", str(out)]) == EXIT_INVALID
    assert "in use by process" in one_line(capsys.readouterr().err)
    assert not out.exists() and temporaries(tmp_path) == []


# ------------------------------------------------------------------------------------------
# Earlier outputs: replaced only whole and only when exotraj's own.


def test_an_earlier_exotraj_output_is_replaced_and_a_modified_one_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "models"
    (tmp_path / "beside.txt").write_text("the user's")
    assert main(["urdf", "--height-m", "1.6", "--mass-kg", "55", "--out", str(out)]) == EXIT_OK
    assert is_exotraj_output(out) and (out / MARKER).is_file()
    first = (out / "exotraj_sagittal.urdf").read_bytes()
    outside = snapshot(tmp_path, skip=out)
    assert main(["urdf", "--height-m", "1.8", "--mass-kg", "80", "--out", str(out)]) == EXIT_OK
    assert (out / "exotraj_sagittal.urdf").read_bytes() != first and is_exotraj_output(out)
    assert snapshot(tmp_path, skip=out) == outside and temporaries(tmp_path) == []
    capsys.readouterr()
    # the user edits one file: the folder is theirs now, refused by name
    (out / "exotraj_sagittal.urdf").write_text("<robot name='edited'/>")
    before = snapshot(tmp_path)
    assert main(["urdf", "--out", str(out)]) == EXIT_INVALID
    assert "exotraj_sagittal.urdf" in one_line(capsys.readouterr().err)
    assert snapshot(tmp_path) == before and temporaries(tmp_path) == []


def test_a_full_disk_while_writing_exits_1_and_keeps_the_earlier_output(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    import exotraj.model as model

    out = tmp_path / "models"
    assert main(["urdf", "--out", str(out)]) == EXIT_OK
    capsys.readouterr()
    before = snapshot(tmp_path)

    def full_disk(body: object, exo: object, folder: Path, **options: object) -> dict[str, Path]:
        (folder / "exotraj_sagittal.urdf").write_text("<robot")  # half written
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(folder / "x.urdf"))

    monkeypatch.setattr(model, "write_urdfs", full_disk)
    assert main(["urdf", "--out", str(out)]) == EXIT_FAILED
    line = one_line(capsys.readouterr().err)
    assert "No space left on device" in line and str(out) in line
    assert snapshot(tmp_path) == before and temporaries(tmp_path) == []


# ------------------------------------------------------------------------------------------
# check --junit: always written.


@pytest.mark.acceptance
def test_check_writes_junit_with_both_cases_when_a_protocol_is_infeasible(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    """The demonstration of issue 10: ``check --protocol my.toml --exercise quiet_standing
    --junit j.xml`` runs both; the infeasible protocol is a <failure> with the reason; exit 1."""
    mine = tmp_path / "lean_back.toml"
    mine.write_text(LEAN_BACK)
    junit = tmp_path / "j.xml"
    argv = ["check", "--protocol", str(mine), "--exercise", "quiet_standing",
            "--junit", str(junit)]
    assert main(argv) == EXIT_FAILED
    out = capsys.readouterr().out
    assert "quiet_standing" in out and "PASS" in out and "INFEASIBLE" in out
    suite = ET.parse(junit).getroot().find("testsuite")
    assert suite is not None
    cases = list(suite.iter("testcase"))
    names = [case.get("name", "") for case in cases]
    assert sum(n.startswith("quiet_standing / 1.75 m 75 kg / nominal: ") for n in names) == 3
    assert "lean_back / 1.75 m 75 kg / nominal: run" in names
    failed = [case for case in cases if case.find("failure") is not None]
    assert [case.get("name") for case in failed] == ["lean_back / 1.75 m 75 kg / nominal: run"]
    failure = failed[0].find("failure")
    assert failure is not None and failure.get("type") == "infeasible"
    message = failure.get("message", "")
    # The plan's pre-check language: the phase, the quantity against its bound, a suggestion.
    assert "phases[1] 'lean back'" in message and "static COG" in message
    assert "outside the 2 cm planning margin" in message and "lean the trunk forward" in message
    assert all(float(case.get("time", "nan")) >= 0.0 for case in cases)
    assert (suite.get("tests"), suite.get("failures"), suite.get("errors")) == ("4", "1", "0")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["j.xml", "lean_back.toml"]


def test_check_writes_an_error_case_for_an_invalid_protocol_and_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    bad = tmp_path / "broken.toml"
    bad.write_text(LEAN_BACK.replace('rate_hz = 200', 'rate_hz = "fast"'))
    junit = tmp_path / "j.xml"
    junit.write_text("the previous run's report")  # replaced whole
    assert main(["check", "--protocol", str(bad), "--junit", str(junit)]) == EXIT_INVALID
    err = capsys.readouterr().err
    assert "Traceback" not in err and "rate_hz" in err
    suite = ET.parse(junit).getroot().find("testsuite")
    assert suite is not None and suite.get("errors") == "1" and suite.get("tests") == "1"
    case = next(suite.iter("testcase"))
    error = case.find("error")
    assert error is not None and "rate_hz" in error.get("message", "")
    assert str(bad) in case.get("name", "")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken.toml", "j.xml"]


# ------------------------------------------------------------------------------------------
# Ctrl-C and SIGTERM in a real process, during the plan.


@pytest.mark.parametrize(
    ("signum", "code", "word"),
    [(signal.SIGINT, EXIT_INTERRUPTED, "interrupted"),
     (signal.SIGTERM, EXIT_TERMINATED, "terminated")],
    ids=["ctrl-c", "sigterm"],
)
@pytest.mark.acceptance
def test_a_signal_while_planning_keeps_the_earlier_output(
    signum: int, code: int, word: str, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    """Ctrl-C inside the joint NLP is an interrupt (130), never 'infeasible'; SIGTERM is 143;
    the earlier output stays as it was and no temporary is left."""
    out = tmp_path / "plan"
    assert main(["urdf", "--out", str(out)]) == EXIT_OK  # an earlier exotraj output
    capsys.readouterr()
    before = snapshot(tmp_path)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    child = subprocess.Popen(
        [sys.executable, "-c", "import sys; from exotraj.cli import main; sys.exit(main())",
         "plan", "--exercise", "sit_stand_cycle", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )
    assert child.stderr is not None
    ready, _, _ = select.select([child.stderr], [], [], SUBPROCESS_TIMEOUT_S)
    assert ready and child.stderr.readline().startswith("planning sit_stand_cycle")
    select.select([], [], [], INTERRUPT_AFTER_S)
    child.send_signal(signum)
    _, err = child.communicate(timeout=SUBPROCESS_TIMEOUT_S)
    assert child.returncode == code, err
    assert f"exotraj plan: {word}" in err and "infeasible" not in err and "Traceback" not in err
    assert snapshot(tmp_path) == before and temporaries(tmp_path) == []


@pytest.mark.parametrize(
    ("signum", "code", "word"),
    [(signal.SIGINT, EXIT_INTERRUPTED, "interrupted"),
     (signal.SIGTERM, EXIT_TERMINATED, "terminated")],
    ids=["ctrl-c", "sigterm"],
)
def test_a_signal_inside_the_joint_nlp_is_not_infeasible(
    signum: int, code: int, word: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture
) -> None:
    """CasADi reports a Ctrl-C (or SIGTERM's exception) inside Ipopt as the status
    NonIpopt_Exception_Thrown; the plan raises it again: exit 130 'interrupted' (143
    'terminated'), nothing written. The signal is sent 0.05 s after the solver started (Ipopt
    checks for it at every iteration)."""
    import threading

    import exotraj.reference.joint_plan as joint_plan

    real = joint_plan.ca.nlpsol

    class Interrupted:
        #: (solve start, signal sent, solve end) [s]: the signal must land inside the solve.
        times: list[float] = []

        def __init__(self, solver: object) -> None:
            self.solver = solver

        def _send(self) -> None:
            Interrupted.times.append(time.perf_counter())
            os.kill(os.getpid(), signum)

        def __call__(self, **kwargs: object) -> object:
            Interrupted.times[:] = [time.perf_counter()]
            threading.Timer(0.05, self._send).start()
            try:
                return self.solver(**kwargs)  # type: ignore[operator]
            finally:
                Interrupted.times.append(time.perf_counter())

        def stats(self) -> object:
            return self.solver.stats()  # type: ignore[attr-defined]

    monkeypatch.setattr(joint_plan.ca, "nlpsol", lambda *a, **k: Interrupted(real(*a, **k)))
    out = tmp_path / "plan"
    assert main(["plan", "--exercise", "sit_stand_cycle", "--out", str(out)]) == code
    err = capsys.readouterr().err
    assert f"exotraj plan: {word}" in err and "infeasible" not in err
    assert not out.exists() and temporaries(tmp_path) == []
    start, sent, end = Interrupted.times
    assert start < sent < end  # delivered while Ipopt ran: the NonIpopt_Exception_Thrown path


# ------------------------------------------------------------------------------------------
# The gate takes the author's own files (--protocol); names resolve in the catalogue only.

MY_STANDING = LEAN_BACK.replace('name = "lean_back"', 'name = "my_standing"').replace(
    "ankle_pitch = -10.0", "ankle_pitch = 2.0")


@pytest.mark.acceptance
def test_simulate_runs_the_authors_protocol_file(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture) -> None:
    """A protocol outside the catalogue runs as written (its name, its 2 s)."""
    import json

    mine = tmp_path / "my_standing.toml"
    mine.write_text(MY_STANDING)
    out = tmp_path / "run"
    assert main(["simulate", "--protocol", str(mine), "--out", str(out), "--json"]) == EXIT_OK
    summary = json.loads(capsys.readouterr().out)
    assert summary["exercise"] == "my_standing" and summary["passed"]
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["exercise"] == "my_standing" and is_exotraj_output(out)


def test_simulate_of_an_infeasible_protocol_exits_1_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    mine = tmp_path / "lean_back.toml"
    mine.write_text(LEAN_BACK)
    before = snapshot(tmp_path)
    assert main(["simulate", "--protocol", str(mine), "--out", str(tmp_path / "o")]) == (
        EXIT_FAILED)
    err = capsys.readouterr().err
    assert "exotraj simulate: infeasible:" in err and "Traceback" not in err
    assert snapshot(tmp_path) == before and temporaries(tmp_path) == []


@pytest.mark.parametrize(("argv", "message"), [
    (["--schedule-protocol", str(ROOT / "exotraj" / "data" / "problems" / "weight_shift.toml")],
     "expected a sagittal one"),
    (["--schedule-exercise", "sit_to_stand", "--schedule-protocol", "x.toml"],
     "give one of --schedule-exercise NAME or --schedule-protocol FILE"),
    (["--plane", "frontal", "--schedule-protocol", "x.toml"],
     "--schedule-protocol x.toml with --plane frontal"),
])
def test_design_schedule_protocol_refusals(argv: list[str], message: str, tmp_path: Path,
                                           capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "never"
    assert main(["design", *argv, "--out", str(out)]) == EXIT_INVALID
    assert message in one_line(capsys.readouterr().err)
    assert not out.exists() and temporaries(tmp_path) == []


def test_list_json_names_every_shipped_exercise(capsys: pytest.CaptureFixture) -> None:
    import json

    from exotraj.protocol import list_exercises

    assert main(["list", "--json"]) == EXIT_OK
    entries = json.loads(capsys.readouterr().out)
    assert [e["name"] for e in entries] == [name for name, _ in list_exercises()]
    for entry in entries:
        assert set(entry) == {"name", "plane", "description", "duration_s", "file"}
        assert entry["plane"] in ("sagittal", "frontal") and entry["duration_s"] > 0
        assert Path(entry["file"]).stem == entry["name"]
