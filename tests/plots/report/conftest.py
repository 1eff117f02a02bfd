"""The sit_to_stand plan folder (``exotraj plan``, through the test cache) that the page's
tests and the browser's share."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests import cache


@pytest.fixture(scope="module")
def sit_to_stand(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("plan") / "sit_to_stand"
    code, _ = cache.cli_folder(["plan", "--exercise", "sit_to_stand"], folder)
    assert code == 0
    return folder
