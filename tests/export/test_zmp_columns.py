"""One meaning per column (issue 12, item 6): ``zmp_ref_<axis>_m`` is the ZMP reference the plan
was made to follow in reference.csv and simulation.csv alike, ``zmp_plan_<axis>_m`` the plan's
ZMP in simulation.csv, and the JSON names each tracking error by what it is measured against."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from exotraj.cli import EXIT_OK
from exotraj.protocol import load_exercise
from tests import cache

#: The CSV's nine significant digits on values under 0.2 m, and the time grids' round-off [m].
SAME_COLUMN_M = 1e-9
#: The JSON's RMS against the one recomputed from the CSV's nine digits [-].
RMS_RELATIVE = 1e-6


def _table(path: Path) -> np.ndarray:
    return np.genfromtxt(path, delimiter=",", names=True)


def _common(plan_t: np.ndarray, sim_t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices into the plan's and the simulation's rows that share a time (to 1e-9 s)."""
    k = np.clip(np.round(sim_t * (len(plan_t) - 1) / plan_t[-1]).astype(int), 0,
                len(plan_t) - 1)
    same = np.abs(plan_t[k] - sim_t) < 1e-9
    return k[same], np.flatnonzero(same)


@pytest.fixture(scope="module", params=["sit_stand_cycle", "weight_shift"])
def folders(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
            ) -> tuple[str, Path, Path, dict]:
    exercise = request.param
    root = tmp_path_factory.mktemp(exercise)
    code, _ = cache.cli_folder(["plan", "--exercise", exercise], root / "plan")
    assert code == EXIT_OK
    code, stdout = cache.cli_folder(["simulate", "--exercise", exercise, "--json"], root / "sim")
    assert code == EXIT_OK
    return exercise, root / "plan", root / "sim", json.loads(stdout)


@pytest.mark.acceptance
def test_zmp_ref_is_the_same_column_in_both_files(folders: tuple[str, Path, Path, dict]
                                                  ) -> None:
    """At the samples the two files share, simulation.csv's ``zmp_ref`` equals reference.csv's
    and its ``zmp_plan`` the plan's ZMP (reference.csv's ``zmp``), to 1e-9 m."""
    exercise, plan_dir, sim_dir, _ = folders
    axis = "y" if load_exercise(exercise).plane == "frontal" else "x"
    plan, sim = _table(plan_dir / "reference.csv"), _table(sim_dir / "simulation.csv")
    k_plan, k_sim = _common(plan["time_s"], sim["time_s"])
    assert len(k_sim) > 0.9 * len(plan["time_s"])
    ref = f"zmp_ref_{axis}_m"
    assert np.abs(sim[ref][k_sim] - plan[ref][k_plan]).max() <= SAME_COLUMN_M
    planned = f"zmp_plan_{axis}_m"
    assert np.abs(sim[planned][k_sim] - plan[f"zmp_{axis}_m"][k_plan]).max() <= SAME_COLUMN_M


@pytest.mark.acceptance
def test_the_json_names_the_errors_by_what_they_measure(folders: tuple[str, Path, Path, dict]
                                                        ) -> None:
    """``zmp_rms_error_vs_plan_m`` / ``_vs_reference_m`` are the RMS of simulation.csv's ZMP
    minus its ``zmp_plan`` / ``zmp_ref`` column, in the --json and in metadata.json."""
    exercise, _, sim_dir, summary = folders
    axis = "y" if load_exercise(exercise).plane == "frontal" else "x"
    sim = _table(sim_dir / "simulation.csv")
    result = json.loads((sim_dir / "metadata.json").read_text()).get("result", summary)
    for against, column in (("plan", "zmp_plan"), ("reference", "zmp_ref")):
        rms = float(np.sqrt(np.mean((sim[f"zmp_{axis}_m"] - sim[f"{column}_{axis}_m"]) ** 2)))
        key = f"zmp_rms_error_vs_{against}_m"
        assert summary[key] == pytest.approx(rms, rel=RMS_RELATIVE)
        assert result[key] == pytest.approx(rms, rel=RMS_RELATIVE)


@pytest.mark.acceptance
def test_metadata_keeps_the_protocols_raw_targets(folders: tuple[str, Path, Path, dict]
                                                  ) -> None:
    """Both metadata.json files carry the protocol's ZMP targets as written, per keyframe."""
    exercise, plan_dir, sim_dir, _ = folders
    protocol = load_exercise(exercise)
    for folder in (plan_dir, sim_dir):
        targets = json.loads((folder / "metadata.json").read_text())["zmp_targets"]
        assert targets["zmp_m"] == pytest.approx(list(protocol.zmp_targets_m), abs=0.0)
        assert targets["times_s"] == pytest.approx(list(protocol.keyframe_times_s), abs=0.0)


@pytest.mark.acceptance
def test_the_feet_loads_are_written(folders: tuple[str, Path, Path, dict]) -> None:
    """reference.csv and simulation.csv carry the feet's vertical forces (and, frontal, each
    foot's centre of pressure); at t = 0 they carry the weight the plan's COG needs at rest."""
    exercise, plan_dir, sim_dir, _ = folders
    frontal = load_exercise(exercise).plane == "frontal"
    names = ([f"{side}_foot_{q}" for side in ("right", "left")
              for q in ("force_z_n", "cop_x_m", "cop_y_m")] if frontal else ["feet_force_z_n"])
    forces = [n for n in names if n.endswith("_n")]
    totals = []
    for path in (plan_dir / "reference.csv", sim_dir / "simulation.csv"):
        table = _table(path)
        assert set(names) <= set(table.dtype.names)
        totals.append(sum(table[n][0] for n in forces))
    # Both files start from the same posture at rest: the same weight on the floor.
    assert totals[1] == pytest.approx(totals[0], rel=1e-3)


@pytest.mark.acceptance
def test_frontal_runs_report_their_contact(folders: tuple[str, Path, Path, dict]) -> None:
    """A frontal run's JSON reports the free foot's contact: its smallest force while bound
    (the simulation.csv's force column over double stance), its deepest point below the
    floor, and each touchdown against the plan's (issue 12, "honest contact")."""
    exercise, _, sim_dir, summary = folders
    if load_exercise(exercise).plane != "frontal":
        pytest.skip("the sagittal feet stay on the floor")
    sim = _table(sim_dir / "simulation.csv")
    double = sim["stance"] == 0.0
    free = "left" if (load_exercise(exercise).stance or "right") == "right" else "right"
    assert summary["free_foot_min_force_n"] == pytest.approx(
        sim[f"{free}_foot_force_z_n"][double].min(), rel=RMS_RELATIVE)
    assert summary["free_foot_max_penetration_m"] == pytest.approx(
        max(0.0, -sim["foot_z_m"].min()), abs=SAME_COLUMN_M)
    touchdowns = [k for k in summary["switch_kinds"] if k == "single->double"]
    assert len(summary["touchdown_vs_plan_s"]) == len(touchdowns)
