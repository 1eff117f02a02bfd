"""The test cache's key (tests/cache.py, tests/code_key.py): a cached computation is keyed by
the source of the exotraj modules it can run and by its inputs, nothing more and nothing less."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from exotraj.model import Exoskeleton, Patient
from exotraj.protocol import load_exercise
from exotraj.reference.plan import PlanSettings, plan_protocol
from exotraj.simulation.frontal.scenarios import simulate_plan
from tests import cache, code_key

#: The stages above ``reference`` (the layers: no module of reference imports one of them).
ABOVE_REFERENCE = ("exotraj.cli", "exotraj.plots", "exotraj.export", "exotraj.checks",
                   "exotraj.simulation", "exotraj.control", "exotraj.design")


@pytest.fixture
def package(tmp_path: Path) -> Path:
    """A copy of the exotraj source tree that a test may edit."""
    root = tmp_path / "exotraj"
    shutil.copytree(cache.PACKAGE_DIR, root, ignore=shutil.ignore_patterns("__pycache__"))
    return root


def _edit(path: Path) -> None:
    path.write_text(path.read_text() + "\n# an edit\n")


PLAN = ["exotraj.reference.plan", "exotraj.protocol.catalogue"]
COMMAND_LINE = ["exotraj.cli"]


def test_an_edit_to_plots_keeps_the_plans_key(package: Path) -> None:
    repo = package.parent
    plan_before = code_key.code_digest(PLAN, package, repo)
    cli_before = code_key.code_digest(COMMAND_LINE, package, repo)
    _edit(package / "plots" / "plan.py")
    assert code_key.code_digest(PLAN, package, repo) == plan_before
    assert code_key.code_digest(COMMAND_LINE, package, repo) != cli_before  # it draws plan.png


def test_an_edit_to_reference_changes_the_plans_key(package: Path) -> None:
    repo = package.parent
    before = code_key.code_digest(PLAN, package, repo)
    _edit(package / "reference" / "cog_qp.py")
    assert code_key.code_digest(PLAN, package, repo) != before


def test_an_edit_to_a_stage_package_face_changes_its_modules_keys(package: Path) -> None:
    """Importing ``exotraj.model.robot`` runs ``exotraj/model/__init__.py`` and the root
    face: both are in the key of any computation that imports a model module."""
    repo = package.parent
    before = code_key.code_digest(PLAN, package, repo)
    _edit(package / "model" / "__init__.py")
    middle = code_key.code_digest(PLAN, package, repo)
    _edit(package / "__init__.py")
    assert len({before, middle, code_key.code_digest(PLAN, package, repo)}) == 3


def test_a_data_file_and_an_exercise_are_in_every_key(package: Path) -> None:
    repo = package.parent
    (repo / "problems").mkdir()
    exercise = repo / "problems" / "x.toml"
    exercise.write_text('name = "x"\n')
    keys = {code_key.code_digest(["exotraj.errors"], package, repo)}
    code_key.environment_digest.cache_clear()
    exercise.write_text('name = "y"\n')
    keys.add(code_key.code_digest(["exotraj.errors"], package, repo))
    code_key.environment_digest.cache_clear()
    _edit(package / "data" / "anthropometry.csv")
    keys.add(code_key.code_digest(["exotraj.errors"], package, repo))
    code_key.environment_digest.cache_clear()
    assert len(keys) == 3


def test_the_closures_follow_the_layers_and_not_the_package_face() -> None:
    """A plan runs no module of a higher stage; a frontal closed-loop run none of plots,
    export, checks or cli; the root face's lazy imports are not followed (errors imports
    nothing: its closure is itself and the face)."""
    root = cache.PACKAGE_DIR
    plan = code_key.closure(PLAN, root)
    assert "exotraj.reference.cog_qp" in plan and "exotraj.model.robot" in plan
    assert not [m for m in plan if m.startswith(ABOVE_REFERENCE)]
    run = code_key.closure(["exotraj.simulation.frontal.scenarios"], root)
    assert "exotraj.control.frontal.controller" in run
    assert not [m for m in run if m.startswith(("exotraj.plots", "exotraj.export",
                                                 "exotraj.checks", "exotraj.cli"))]
    assert code_key.closure(["exotraj.errors"], root) == {"exotraj", "exotraj.errors"}
    assert code_key.closure(COMMAND_LINE, root) >= {"exotraj.plots.plan", "exotraj.cli.check"}


def test_a_run_key_is_its_inputs_with_the_defaults_applied() -> None:
    """An omitted exoskeleton or plan setting is the default one; a progress callback is not
    part of the key; another patient or another setting is another entry."""
    protocol = load_exercise("sit_to_stand")
    implied = cache.call_key(plan_protocol, protocol, Patient())
    given = cache.call_key(plan_protocol, protocol, Patient(), Exoskeleton(), PlanSettings())
    assert implied is not None and implied == given
    assert cache.call_key(plan_protocol, protocol, Patient(1.55, 50.0)) != implied
    actuated = PlanSettings(passive_stance_ankle=False)
    assert cache.call_key(plan_protocol, protocol, Patient(), None, actuated) != implied
    assert cache.call_key(plan_protocol, load_exercise("stand_to_sit"), Patient()) != implied


def test_a_test_helpers_file_is_part_of_its_key(tmp_path: Path) -> None:
    """A function defined in a test file: its file's content is in the key (a local function
    does not pickle: no key, computed in place)."""
    key = cache.call_key(_helper, 1.0)
    assert key is not None and Path(__file__).read_bytes() not in key  # a digest, not text
    assert cache.call_key(_helper, 2.0) != key
    assert cache.call_key(simulate_plan, None, "nominal", progress=lambda f: None) is not None
    assert cache.call_key(_helper, lambda: None) is None


def _helper(x: object) -> object:
    return x


def test_a_cached_command_takes_its_stages_from_the_cache_and_gives_them_back() -> None:
    """Inside ``stages_from_cache`` every exotraj module that imported a stage function
    (``from ... import``) calls it through the cache; outside, the original again."""
    import exotraj.checks.run as checks_run
    import exotraj.reference.plan as reference_plan

    original = reference_plan.plan_protocol
    assert checks_run.plan_protocol is original
    with cache.stages_from_cache():
        assert reference_plan.plan_protocol is not original
        assert checks_run.plan_protocol is reference_plan.plan_protocol
        assert reference_plan.plan_protocol.__wrapped__ is original
    assert reference_plan.plan_protocol is original and checks_run.plan_protocol is original


@pytest.fixture
def fresh_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("EXOTRAJ_TEST_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache" / cache.ENTRIES


def _builder_planning(folder: Path) -> float:
    """A cached builder whose test helper asks for a plan (``cache.plan`` finds the stage
    function rebound inside the builder)."""
    folder.mkdir()
    return float(cache.plan("quiet_standing").time_s[-1])


def test_a_plan_asked_for_inside_a_cached_builder_is_the_tests_own_entry(
        fresh_cache: Path, tmp_path: Path) -> None:
    """The stage's wrapper is keyed as the stage: one entry, computed once, no wait on itself
    (flock is per open file: a second lock in the same process would never be granted)."""
    end_s = cache.cached_folder(_builder_planning, tmp_path / "out")
    plans = sorted(fresh_cache.glob("plan_protocol-*.pkl"))
    assert len(plans) == 1
    assert cache.plan("quiet_standing").time_s[-1] == end_s
    assert sorted(fresh_cache.glob("plan_protocol-*.pkl")) == plans
    with pytest.raises(RuntimeError, match="inside its own computation"):
        cache.cached("again", b"k", lambda: cache.cached("again", b"k", lambda: 1))


def _refuse_to_load() -> None:
    raise RuntimeError("this value does not load")


class _DoesNotLoad:
    def __reduce__(self) -> tuple:
        return (_refuse_to_load, ())


def test_an_entry_that_does_not_load_back_is_not_kept_and_says_so(fresh_cache: Path) -> None:
    with pytest.warns(UserWarning, match="does not load back"):
        value = cache.cached("unloadable", b"k", _DoesNotLoad)
    assert isinstance(value, _DoesNotLoad)
    assert not list(fresh_cache.glob("unloadable-*.pkl"))
    assert cache.cached("loadable", b"k", lambda: 2.0) == 2.0
    assert len(list(fresh_cache.glob("loadable-*.pkl"))) == 1
