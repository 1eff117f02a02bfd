"""``exotraj simulate`` and ``exotraj check`` through a local argparse parser (the same
sub-parsers the CLI wires in): files, JSON fields, exit codes, and clear invalid-input errors."""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np
import pytest

from exotraj.cli.options import EXIT_FAILED, EXIT_OK
from exotraj.cli.parsers import add_check_parser, add_simulate_parser
from exotraj.errors import ExotrajError, ProtocolError, SimulationInputError
from tests import cache

JSON_FIELDS = {
    "exercise",
    "scenario",
    "zmp_min_m",
    "zmp_max_m",
    "equilibrium_kept",
    "lost_at_s",
    "lost_direction",
    "zmp_rms_error_vs_plan_m",
    "zmp_rms_error_vs_reference_m",
    "real_time_factor",
}


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="exotraj")
    sub = parser.add_subparsers(dest="command", required=True)
    add_simulate_parser(sub)
    add_check_parser(sub)
    args = parser.parse_args(argv)
    with cache.stages_from_cache():  # the command's plans and runs shared with other tests
        return int(args.run(args))


@pytest.mark.acceptance
def test_simulate_writes_the_files_and_the_json(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "push"
    code = _run(
        [
            "simulate",
            "--exercise",
            "sit_stand_cycle",
            "--scenario",
            "ankle_push",
            "--push-nm",
            "45",  # the default 35 N m no longer reaches the inhibitor's 3 cm heel band
            "--references",
            "keyframe",
            "--out",
            str(out),
            "--json",
        ]
    )
    summary = json.loads(capsys.readouterr().out)
    assert code == EXIT_OK
    assert JSON_FIELDS <= set(summary)
    assert summary["equilibrium_kept"] and summary["lost_at_s"] is None
    assert {p.name for p in out.iterdir()} == {
        ".exotraj-output.json",  # exotraj's marker: the folder is its own output
        "simulation.csv",
        "simulation.npz",
        "simulation.mot",
        "grf.mot",
        "external_loads.xml",
        "metadata.json",
        "device.toml",  # the device the run was made with (the default here)
        "simulation.png",
        "report.html",
    }
    with open(out / "simulation.csv") as file:
        header = next(csv.reader(file))
    for column in (
        "time_s",
        "knee_pitch_rad",
        "hip_pitch_rad_s",
        "ankle_pitch_motor_nm",
        "ankle_pitch_patient_nm",
        "com_x_m",
        "com_z_m",
        "zmp_x_m",
        "zmp_ref_x_m",
        "zmp_plan_x_m",
        "zmp_est_x_m",
        "feet_force_z_n",
        "inhibitor_on",
    ):
        assert column in header
    data = np.loadtxt(out / "simulation.csv", delimiter=",", skiprows=1)
    assert data[:, header.index("zmp_x_m")].min() == pytest.approx(summary["zmp_min_m"])
    assert data[:, header.index("inhibitor_on")].max() == 1.0  # the 45 N m push trips it
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["scenario"] == "ankle_push" and meta["options"]["inhibitor"] is True
    assert meta["patient"]["mass_kg"] == 75.0 and "controller" in meta and "timings_s" in meta


@pytest.mark.acceptance
def test_simulate_exits_1_when_equilibrium_is_lost_and_still_writes(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "chair"
    code = _run(
        [
            "simulate",
            "--exercise",
            "sit_stand_cycle",
            "--scenario",
            "chair_posture",
            "--no-posture-control",
            "--no-supervisor",  # the patent's run (Fig. 22-23); supervised: a safe stop
            "--out",
            str(out),
            "--json",
        ]
    )
    summary = json.loads(capsys.readouterr().out)
    assert code == EXIT_FAILED
    assert not summary["equilibrium_kept"] and summary["lost_direction"] == "backward"
    assert (out / "simulation.png").is_file() and (out / "simulation.csv").is_file()


@pytest.mark.parametrize(
    ("argv", "error", "match"),
    [
        (["--exercise", "sit_stand_cycl"], ProtocolError, 'did you mean "sit_stand_cycle"'),
        (
            ["--exercise", "sit_stand_cycle", "--scenario", "ankel_push"],
            SimulationInputError,
            'did you mean "ankle_push"',
        ),
        (
            ["--exercise", "weight_shift", "--no-posture-control"],
            SimulationInputError,
            "are sagittal options",
        ),
        (
            ["--exercise", "quiet_standing", "--scenario", "chair_posture"],
            ExotrajError,
            "no seated keyframe",
        ),
    ],
)
def test_simulate_rejects_invalid_input(
    tmp_path: Path, argv: list[str], error: type, match: str
) -> None:
    with pytest.raises(error, match=match):
        _run(["simulate", *argv, "--out", str(tmp_path / "x")])
    assert not (tmp_path / "x").exists()


def test_check_runs_the_named_exercises(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    junit = tmp_path / "junit.xml"
    code = _run(["check", "--exercise", "sit_to_stand", "--json", "--junit", str(junit)])
    captured = capsys.readouterr()
    results = json.loads(captured.out)["results"]
    assert code == EXIT_OK
    assert [r["exercise"] for r in results] == ["sit_to_stand"]
    assert JSON_FIELDS <= set(results[0]) and results[0]["passed"]
    assert "[1/1] sit_to_stand" in captured.err
    assert 'failures="0"' in junit.read_text()


def test_check_fails_when_an_exercise_fails(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    """The gate can fail: with the postural loop forced off, the chair keyframes lose
    equilibrium backward (Fig. 22-23): the table says FAIL and the exit code is 1 (without
    the supervisor, which would stop it safely)."""
    import exotraj.cli.check as commands

    original = commands.SimulationSettings
    monkeypatch.setattr(
        commands, "SimulationSettings", lambda **kw: original(**(kw | {"posture_control": False}))
    )
    code = _run(["check", "--exercise", "sit_stand_cycle", "--scenario", "chair_posture",
                 "--no-supervisor"])
    out = capsys.readouterr().out.splitlines()
    assert code == EXIT_FAILED
    assert out[0].startswith("exercise") and "FAIL (zmp_region)" in out[1]


def test_the_cli_dispatches_to_the_commands(tmp_path: Path) -> None:
    """``exotraj.cli.main``: invalid input exits 2 with the message on stderr."""
    from exotraj import cli

    assert cli.main(["simulate", "--exercise", "weight_shift", "--scenario", "chair_posture"]
                    ) == cli.EXIT_INVALID
    assert cli.main(["check", "--exercise", "nope"]) == cli.EXIT_INVALID
