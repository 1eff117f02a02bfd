"""Reading an OpenSim model for the export: the stock ones, and what a bad --osim-model says."""

from __future__ import annotations

import gzip
import hashlib
from pathlib import Path

import numpy as np
import pytest

from exotraj.cli import main
from exotraj.cli.common import EXIT_INVALID
from exotraj.errors import ExotrajError
from exotraj.export.opensim.model import load_osim_model
from exotraj.export.opensim.motion import neutral_pose
from tests.export.opensim import osim_fk

#: The reference copies: shared/ beside the repository (CI) or beside its worktree folder.
SHARED = next((p / "shared/reference/osim" for p in osim_fk.REPO.parents[:2]
               if (p / "shared/reference/osim").is_dir()), osim_fk.REPO / "missing")


@pytest.mark.parametrize("name", sorted(osim_fk.STOCK))
def test_the_shipped_models_are_the_reference_files(name: str) -> None:
    """The gzip copies decompress to the reference files byte for byte (where shared/ is)."""
    original = SHARED / osim_fk.STOCK[name].name.removesuffix(".gz")
    if not original.is_file():
        pytest.skip(f"{original} is not on this machine")
    shipped = gzip.decompress(osim_fk.STOCK[name].read_bytes())
    assert hashlib.sha256(shipped).digest() == hashlib.sha256(original.read_bytes()).digest()


def test_gait2392_geometry_as_the_issue_states() -> None:
    """gait2392's hip joint sits 0.0707 m behind, 0.0661 m below and 0.0835 m to the side of
    the pelvis origin; its knee angle is negative in flexion (range -120..+10 deg);
    Rajagopal locks its subtalar and mtp and flexes its knee positive (0..120 deg)."""
    g = load_osim_model("gait2392")
    np.testing.assert_allclose(g.joints["femur_r"].parent_offset[:3, 3],
                               [-0.0707, -0.0661, 0.0835])
    assert np.degrees(g.coordinates["knee_angle_r"].lower) == pytest.approx(-120.0, abs=0.01)
    r = load_osim_model("rajagopal")
    assert r.coordinates["subtalar_angle_r"].locked and r.coordinates["mtp_angle_l"].locked
    assert np.degrees(r.coordinates["knee_angle_r"].upper) == pytest.approx(120.0, abs=0.01)
    assert r.coordinates["knee_angle_r_beta"].rotational  # written in degrees, as OpenSim reads


def test_a_model_without_gait2392_names_is_refused(tmp_path: Path) -> None:
    text = gzip.decompress(osim_fk.STOCK["gait2392"].read_bytes()).decode()
    path = tmp_path / "renamed.osim"
    path.write_text(text.replace("knee_angle_r", "knee_r_angle"))
    with pytest.raises(ExotrajError, match="no coordinate knee_angle_r"):
        neutral_pose(load_osim_model(path))


@pytest.mark.parametrize(("value", "message"), [
    ("missing.osim", "no such OpenSim model"),
    (__file__, "not an XML file"),
])
def test_a_bad_osim_model_is_exit_2_before_planning(tmp_path: Path, value: str, message: str,
                                                   capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "out"
    code = main(["plan", "--exercise", "sit_to_stand", "--osim-model", value, "--out", str(out)])
    assert code == EXIT_INVALID
    err = capsys.readouterr().err
    assert message in err and "planning" not in err
    assert not out.exists()
