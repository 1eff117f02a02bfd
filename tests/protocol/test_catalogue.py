"""The exercise catalogue: listing, finding by name, and the two shipped copies."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from exotraj.errors import ProtocolError
from exotraj.protocol import find_exercise, list_exercises, load_exercise, shipped_problems_dir

REPO = Path(__file__).parents[2]
REPO_PROBLEMS = REPO / "problems"
PACKAGE_PROBLEMS = REPO / "exotraj" / "data" / "problems"


def test_from_a_source_tree_the_repository_folder_is_used() -> None:
    assert shipped_problems_dir() == REPO_PROBLEMS.resolve()


def test_the_package_data_copy_is_identical_to_the_repository_folder() -> None:
    """exotraj/data/problems/ (what an installed package finds) == problems/ file by file."""
    repo = {p.name: p.read_bytes() for p in REPO_PROBLEMS.glob("*.toml")}
    package = {p.name: p.read_bytes() for p in PACKAGE_PROBLEMS.glob("*.toml")}
    assert sorted(package) == sorted(repo)
    for name, content in repo.items():
        assert package[name] == content, f"{name} differs: copy problems/{name} over it"


def test_list_exercises_gives_names_and_descriptions_sorted() -> None:
    entries = list_exercises()
    names = [name for name, _ in entries]
    assert names == sorted(names) == sorted(p.stem for p in REPO_PROBLEMS.glob("*.toml"))
    assert all(description and "\n" not in description for _, description in entries)
    assert list_exercises(PACKAGE_PROBLEMS) == entries


def test_find_exercise_returns_the_file() -> None:
    assert find_exercise("step_machine") == shipped_problems_dir() / "step_machine.toml"
    assert load_exercise("step_machine").name == "step_machine"


def test_an_unknown_exercise_gets_a_did_you_mean() -> None:
    with pytest.raises(ProtocolError, match=r'exercise "sit_to_stnd" is not in .* \(did you '
                                            r'mean "sit_to_stand"\?\); known exercises: '
                                            r"limits_of_equilibrium, "):
        find_exercise("sit_to_stnd")


def test_a_folder_of_my_own(tmp_path: Path) -> None:
    (tmp_path / "balance.toml").write_text(
        (REPO_PROBLEMS / "quiet_standing.toml").read_text().replace(
            'name = "quiet_standing"', 'name = "balance"'))
    assert [name for name, _ in list_exercises(tmp_path)] == ["balance"]
    assert find_exercise("balance", tmp_path) == tmp_path / "balance.toml"
    assert load_exercise("balance", problems_dir=tmp_path).name == "balance"


def test_listing_reports_files_whose_name_is_not_their_stem(tmp_path: Path) -> None:
    (tmp_path / "renamed.toml").write_text((REPO_PROBLEMS / "quiet_standing.toml").read_text())
    (tmp_path / "broken.toml").write_text("name = \n")
    with pytest.raises(ProtocolError) as raised:
        list_exercises(tmp_path)
    problems = raised.value.problems
    assert len(problems) == 2
    assert re.search(r"broken\.toml: cannot be read: .*line 1", problems[0])
    assert re.search(r'renamed\.toml: name = "quiet_standing" is not allowed: expected '
                     r'"renamed", the file stem', problems[1])


def test_a_missing_folder_is_reported(tmp_path: Path) -> None:
    with pytest.raises(ProtocolError, match="is not a folder of exercise files"):
        list_exercises(tmp_path / "nowhere")
