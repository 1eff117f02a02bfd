"""``exotraj plan --controller DIR``: the design is validated before planning, copied into the
plan folder and recorded in its metadata; bad input writes nothing."""

from __future__ import annotations

import filecmp
import json
from pathlib import Path

import numpy as np
import pytest

from exotraj.cli import EXIT_INVALID, EXIT_OK
from exotraj.design.folder import read_design
from tests import cache


@pytest.fixture(scope="module")
def design(tmp_path_factory) -> Path:
    """The default sagittal design (``exotraj design``: the suite's one computation of it,
    tests/cache.py)."""
    out = tmp_path_factory.mktemp("design") / "standing"
    code, _ = cache.cli_folder(cache.SAGITTAL_DESIGN, out)
    assert code == 0
    return out


@pytest.mark.acceptance
def test_plan_copies_the_design_and_records_its_compliance(design, tmp_path, capsys) -> None:
    out = tmp_path / "plan"
    assert cache.main(["plan", "--exercise", "sit_to_stand", "--controller", str(design),
                 "--out", str(out), "--json"]) == EXIT_OK
    summary = json.loads(capsys.readouterr().out)
    assert summary["controller"] == str(out / "controller")
    copy = out / "controller"
    same, differ, missing = filecmp.cmpfiles(design, copy, ["controller.npz", "controller.json"],
                                             shallow=False)
    assert same == ["controller.npz", "controller.json"] and not differ and not missing
    original, copied = read_design(design), read_design(copy)
    np.testing.assert_array_equal(copied.A_d, original.A_d)
    np.testing.assert_array_equal(copied.D_d, original.D_d)
    entry = json.loads((out / "metadata.json").read_text())["controller"]
    assert entry["plane"] == "sagittal" and entry["folder"] == "controller"
    assert entry["design"]["stiffness_nm_rad"] == original.stiffness_nm_rad.tolist()
    # sit_to_stand asks k_o 500/400/400 N m/rad; the default design has 150 per joint.
    assert entry["design"]["protocol_compliance_replaced"] is True


@pytest.mark.acceptance
def test_a_missing_design_is_invalid_input_and_keeps_the_earlier_plan(tmp_path, capsys) -> None:
    out = tmp_path / "plan"
    assert cache.main(["plan", "--exercise", "sit_to_stand", "--out", str(out)]) == EXIT_OK
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    missing = tmp_path / "no_such_design"
    assert cache.main(["plan", "--exercise", "sit_to_stand", "--controller", str(missing),
                 "--out", str(out)]) == EXIT_INVALID
    err = capsys.readouterr().err
    assert str(missing) in err and "exotraj design" in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


@pytest.mark.acceptance
def test_a_sagittal_design_for_a_frontal_exercise_is_invalid_input(design, tmp_path,
                                                                   capsys) -> None:
    out = tmp_path / "plan"
    assert cache.main(["plan", "--exercise", "weight_shift", "--controller", str(design),
                 "--out", str(out)]) == EXIT_INVALID
    assert "frontal" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.acceptance
def test_plan_ankle_option_is_for_frontal_exercises(tmp_path, capsys) -> None:
    """``--ankle`` on a sagittal exercise is invalid input, before anything is planned."""
    out = tmp_path / "plan"
    assert cache.main(["plan", "--exercise", "quiet_standing", "--ankle", "passive",
                 "--out", str(out)]) == EXIT_INVALID
    err = capsys.readouterr().err
    assert "--ankle passive" in err and "frontal" in err and "planning" not in err
    assert not out.exists()


@pytest.mark.acceptance
def test_frontal_plan_defaults_to_the_passive_ankle(tmp_path, capsys) -> None:
    """[0074]: the default frontal plan needs no stance-ankle roll torque in single stance; the
    actuated plan leans on it (its stance-ankle torque column is far from zero there)."""
    torque = {}
    for ankle in (None, "actuated"):
        out = tmp_path / str(ankle)
        argv = ["plan", "--exercise", "weight_shift", "--out", str(out), "--json"]
        assert cache.main(argv + ([] if ankle is None else ["--ankle", ankle])) == EXIT_OK
        summary = json.loads(capsys.readouterr().out)
        assert summary["stance_ankle"] == (ankle or "passive")
        data = np.load(out / "reference.npz")
        single = data["double_stance"] < 0.5
        name = next(k for k in data.files if k.endswith("ankle_roll_nm"))
        torque[ankle] = np.abs(data[name][single]).max()
    # the passive plan's bound is +-0.05 N m (PlanSettings.passive_stance_ankle), rechecked
    # by RNEA within 0.10 N m; the actuated plan uses the ankle to shift the weight
    assert torque[None] <= 0.10
    assert torque["actuated"] > 10 * torque[None]
