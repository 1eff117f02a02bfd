"""report.html without a browser: written by ``plan``, self-contained, its embedded data equal
to the CSV it was drawn from, its stick figure equal to a closed-form planar chain, its
numbers equal to the plan's own; ``exotraj report`` of several folders, and its refusals."""

from __future__ import annotations

import json
import math
import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from exotraj.cli import main
from exotraj.export.report_file import network_references, write_report_html
from exotraj.model import Exoskeleton, Patient
from exotraj.plots.report import view_from_folder
from exotraj.plots.report.sources import read_columns
from exotraj.protocol import find_exercise, load_protocol
from tests import cache

#: Pinocchio's frame placements against the closed-form chain: round-off of a few products.
FK_TOLERANCE_M = 1e-12
#: The page's and the CSV's numbers are both nine significant digits of the same double.
CSV_DIGITS_TOLERANCE = 1e-8


class _Collect(HTMLParser):
    """Every attribute of every tag, and the JSON of each view."""

    def __init__(self) -> None:
        super().__init__()
        self.attributes: list[tuple[str, str, str]] = []
        self.data: list[dict] = []
        self._in_data = False

    def handle_starttag(self, tag, attrs):
        self.attributes += [(tag, k, v or "") for k, v in attrs]
        self._in_data = tag == "script" and ("class", "view-data") in attrs

    def handle_data(self, data):
        if self._in_data:
            self.data.append(json.loads(data))
            self._in_data = False


def _parse(html: str) -> _Collect:
    parser = _Collect()
    parser.feed(html)
    return parser


def test_plan_writes_a_self_contained_page(sit_to_stand):
    html = (sit_to_stand / "report.html").read_text(encoding="utf-8")
    page = _parse(html)
    assert network_references(html) == []
    for tag, name, value in page.attributes:
        if name in ("src", "href"):
            assert value.startswith(("#", "data:")), (tag, name, value)
    assert not any(tag in ("link", "img", "iframe", "object", "embed")
                   for tag, _, _ in page.attributes)
    assert "<script src" not in html and "url(" not in html


def test_page_data_equals_the_csv(sit_to_stand):
    """The embedded columns are the CSV's rows at the animated samples, every column."""
    columns = read_columns(sit_to_stand / "reference.csv")
    (data,) = _parse((sit_to_stand / "report.html").read_text(encoding="utf-8")).data
    rows = np.array(data["rows"])
    assert rows[0] == 0 and rows[-1] == len(columns["time_s"]) - 1
    assert set(data["columns"]) == set(columns)
    for name, values in data["columns"].items():
        np.testing.assert_array_equal(np.array(values, dtype=float), columns[name][rows],
                                      err_msg=name)
    # The animation runs at about 25 frames/s of the 200 Hz plan: every 8th sample.
    assert np.all(np.diff(rows)[:-1] == 8)


def test_page_shows_the_phases_and_torques_per_kg(sit_to_stand):
    html = (sit_to_stand / "report.html").read_text(encoding="utf-8")
    protocol = load_protocol(find_exercise("sit_to_stand"), Exoskeleton())
    labels = [phase.label for phase in protocol.phases]
    assert len(labels) == 4
    for label in labels:
        assert f"<li>{label} " in html
    assert "N m/kg" in html and "data-cell='perkg:0'" in html
    assert "knee flexion" in html and "flexion positive" in html
    sha = json.loads((sit_to_stand / "metadata.json").read_text())["protocol"]["sha256"]
    assert sha in html


def _planar_chain(angle_rad: np.ndarray, patient: Patient) -> dict[str, np.ndarray]:
    """The sagittal model by hand: pitch about +y turns the segment's +z towards +x."""
    body = patient.segments()
    a = np.cumsum(angle_rad, axis=1)
    ankle = np.tile([0.0, body.ankle_height_m], (len(a), 1))

    def step(start, length, theta):
        return start + length * np.column_stack([np.sin(theta), np.cos(theta)])

    knee = step(ankle, body.shank.length_m, a[:, 0])
    hip = step(knee, body.thigh.length_m, a[:, 1])
    return {"ankle": ankle, "knee": knee, "hip": hip,
            "shoulder": step(hip, body.hat.length_m, a[:, 2])}


def test_stick_figure_is_the_models_kinematics(sit_to_stand):
    view = view_from_folder(sit_to_stand)
    columns = read_columns(sit_to_stand / "reference.csv")
    angle = np.column_stack([columns[f"{j}_rad"] for j in view.joint_names])[view.rows]
    for name, expected in _planar_chain(angle, Patient()).items():
        np.testing.assert_allclose(view.points[name], expected, atol=FK_TOLERANCE_M,
                                   err_msg=name)


def test_clinical_angles_and_margin_equal_the_plan(sit_to_stand):
    view = view_from_folder(sit_to_stand)
    columns = read_columns(sit_to_stand / "reference.csv")
    rows = view.rows
    knee = view.joint_names.index("knee_pitch")
    np.testing.assert_array_equal(view.angle_rad[:, knee], -columns["knee_pitch_rad"][rows])
    np.testing.assert_array_equal(view.torque_nm[:, knee], -columns["knee_pitch_nm"][rows])
    # seated: the protocol's 100 deg, fitted onto the chair (the plan's note says by how much)
    assert math.degrees(view.angle_rad[0, knee]) == pytest.approx(
        -math.degrees(columns["knee_pitch_rad"][0]), abs=1e-6)
    assert 90.0 <= math.degrees(view.angle_rad[0, knee]) <= 100.0
    # On the chair the margin is the footplate's centre of pressure's to the footplate's edges
    # (-0.05 and 0.25 m), as the gate reads it.
    feet = columns["feet_zmp_x_m"]
    expected = min(float(np.min(feet + 0.05)), float(np.min(0.25 - feet)))
    assert view.margin_m == pytest.approx(expected, abs=CSV_DIGITS_TOLERANCE)
    peak = np.abs(columns["knee_pitch_nm"]).max()
    assert view.peak_torque_nm[knee] == peak
    assert view.torque_limit_nm[knee] == 400.0  # both knee motors of the paired model


@pytest.mark.acceptance
def test_step_machine_page_size(tmp_path):
    """The longest shipped exercise (12 s at 200 Hz, 2401 rows) stays small once decimated."""
    folder = tmp_path / "step_machine"
    code, _ = cache.cli_folder(["plan", "--exercise", "step_machine"], folder)
    assert code == 0
    size_kb = (folder / "report.html").stat().st_size / 1024
    assert size_kb < 400, size_kb
    view = view_from_folder(folder)
    assert view.plane == "frontal" and len(view.rows) == 301
    # The stance ankle stays on its footplate: the right ankle at y = -0.10 m.
    np.testing.assert_allclose(view.points["stance_ankle"][:, 0], -0.10, atol=1e-12)
    assert [label for _, _, label in view.phases][1] == "single stance on the right foot"


def test_report_command_compares_folders(sit_to_stand, tmp_path, capsys):
    out = tmp_path / "both.html"
    assert main(["report", str(sit_to_stand), str(sit_to_stand), "--out", str(out)]) == 0
    html = out.read_text(encoding="utf-8")
    assert re.findall(r'<section class="view" id="([^"]+)"', html) == [
        "sit-to-stand-plan", "sit-to-stand-plan-2"]
    assert "<h2>Comparison</h2>" in html and 'href="#sit-to-stand-plan-2"' in html
    folder = tmp_path / "pages"
    assert main(["report", str(sit_to_stand), "--out", str(folder)]) == 0
    assert (folder / "report.html").read_text(encoding="utf-8").count('<section class="view"') == 1
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize("case, message", [
    ("not_output", "no metadata.json"),
    ("foreign_file", "is not an exotraj report"),
])
def test_report_command_refuses(case, message, sit_to_stand, tmp_path, capsys):
    foreign = tmp_path / "notes.html"
    foreign.write_text("<p>mine</p>")
    args = ([str(tmp_path), "--out", str(tmp_path / "x.html")] if case == "not_output"
            else [str(sit_to_stand), "--out", str(foreign)])
    assert main(["report", *args]) == 2
    assert message in capsys.readouterr().err
    assert foreign.read_text() == "<p>mine</p>"


@pytest.mark.parametrize("snippet", [
    '<script src="https://cdn.example.org/plot.js"></script>',
    '<link rel="stylesheet" href="http://example.org/a.css">',
    "<style>@import 'x.css';</style>",
    '<div style="background: url(//example.org/a.png)"></div>',
])
def test_writer_refuses_a_page_that_reaches_the_network(snippet, tmp_path):
    from exotraj.errors import ExotrajError

    with pytest.raises(ExotrajError, match="self-contained"):
        write_report_html(tmp_path / "report.html", f"<html>{snippet}</html>")
    assert not (tmp_path / "report.html").exists()


def gate_page(out: Path, exercises: tuple[str, ...]) -> int:
    """``exotraj check --report OUT`` of ``exercises`` (all shipped ones if empty)."""
    named = [w for name in exercises for w in ("--exercise", name)]
    return main(["check", *named, "--report", str(out)])


def test_check_report_writes_the_gate_page(tmp_path):
    folder = tmp_path / "gate"
    assert cache.cached_folder(gate_page, folder, ("sit_to_stand",)) == 0
    html = (folder / "report.html").read_text(encoding="utf-8")
    assert "<h2>Gate</h2>" in html
    ids = re.findall(r'<section class="view" id="([^"]+)"', html)
    assert len(ids) == 1 and f'href="#{ids[0]}"' in html
    for check in ("zmp_region", "joint_limits", "torque_limits"):
        assert check in html
    assert "planned" in html  # the reference against the simulated motion


@pytest.mark.acceptance
def test_simulation_folder_view_finds_its_protocol_and_reference(tmp_path):
    """A simulate folder read back: the exercise's phases and SHA-256, the planned angles
    (simulation.npz) against the simulated ones, the run's own checks."""
    folder = tmp_path / "sim"
    code, _ = cache.cli_folder(["simulate", "--exercise", "sit_to_stand"], folder)
    assert code == 0
    view = view_from_folder(folder)
    assert view.kind == "simulation" and len(view.phases) == 4
    facts = dict(view.facts)
    source = Path(facts["protocol file"])
    import hashlib

    assert facts["protocol SHA-256"] == hashlib.sha256(source.read_bytes()).hexdigest()
    assert view.reference_rad is not None
    assert [name for name, _, _ in view.checks] == ["zmp_region", "joint_limits",
                                                    "torque_limits"]
    html = (folder / "report.html").read_text(encoding="utf-8")
    assert "knee flexion planned" in html and "PASS" in html


@pytest.mark.acceptance
def test_a_seat_is_drawn_only_when_the_plan_has_one(sit_to_stand, tmp_path):
    """sit_to_stand sits on a chair (its metadata's seat); sit_stand_cycle, the patent's
    chair-less experiment, has none."""
    from exotraj.plots.report import render_page

    chair = view_from_folder(sit_to_stand)
    metadata = json.loads((sit_to_stand / "metadata.json").read_text())
    assert chair.seat_m is not None and chair.seat_m[0] == pytest.approx(
        metadata["seat"]["height_m"])
    assert 'class="seat"' in render_page([chair])
    folder = tmp_path / "sit_stand_cycle"
    assert cache.cli_folder(["plan", "--exercise", "sit_stand_cycle"], folder)[0] == 0
    assert view_from_folder(folder).seat_m is None
    assert 'class="seat"' not in render_page([view_from_folder(folder)])
    seated = view_from_folder(folder, seat={"height_m": 0.45, "front_x_m": -0.12})
    assert seated.seat_m == (0.45, -0.12)
    assert 'class="seat"' in render_page([seated])


def _moved(robot, joint: str, clinical_rad: float, frame: str) -> np.ndarray:
    """How far ``frame`` moves [m] when ``joint`` alone turns by a clinical angle from upright."""
    import pinocchio as pin

    from exotraj.plots.report.view import clinical_joint

    data = robot.model.createData()
    q = np.zeros(robot.nq)
    pin.framesForwardKinematics(robot.model, data, q)
    start = data.oMf[robot.frame_id(frame)].translation.copy()
    q[robot.joint_names.index(joint)] = clinical_joint(joint)[1] * clinical_rad
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.frame_id(frame)].translation - start


@pytest.mark.parametrize("model, joint, frame, axis, direction", [
    ("sagittal", "ankle_pitch", "thighs", 0, +1),   # dorsiflexion: the knee goes forward
    ("sagittal", "knee_pitch", "trunk", 0, -1),     # knee flexion: the hip goes back
    ("sagittal", "hip_pitch", "shoulder", 0, +1),   # hip flexion: the trunk leans forward
    ("frontal_right", "right_ankle_roll", "pelvis", 1, -1),  # the leg tilts outward (right)
    ("frontal_right", "right_hip_roll", "left_hip", 2, +1),  # abduction: the far hip rises
    ("frontal_right", "left_hip_roll", "left_foot", 1, +1),  # abduction: the foot goes out
    ("frontal_right", "left_hip_pitch", "left_foot", 0, +1),  # flexion: the foot forward
    ("frontal_right", "left_knee_pitch", "left_foot", 0, -1),  # knee flexion: the foot back
])
def test_clinical_signs_are_the_named_motions(robots, model, joint, frame, axis, direction):
    """A positive clinical angle is the motion its word names, on the model's own kinematics."""
    moved = _moved(robots[model], joint, 0.1, frame)
    assert direction * moved[axis] > 0.005, moved


def test_a_constant_series_gets_one_tick_and_a_unit_band() -> None:
    """A hold at rest plots a constant (round-off apart): one tick, not 1e18 of them."""
    import numpy as np

    from exotraj.plots.report.svg import Series, _ticks, chart_svg

    assert list(_ticks(5.0, 5.0 + 1e-15)) == [5.0]
    t = np.linspace(0.0, 1.0, 11)
    svg = chart_svg("hold", "deg", t, [Series("knee", np.full(11, 5.0) + 1e-15 * t, "#000")],
                    ())
    assert svg.count('class="grid"') < 20
