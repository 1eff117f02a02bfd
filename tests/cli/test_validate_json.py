"""``exotraj validate FILE ... --json``: one strict JSON object per file, the same verdict as
the plain command, and every problem with its key path, value, allowed range and message."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from exotraj.cli import EXIT_INVALID, EXIT_OK, main

BAD = sorted((Path(__file__).parents[1] / "protocol" / "bad").glob("*.toml"))
SHIPPED = sorted((Path(__file__).parents[2] / "problems").glob("*.toml"))


def _refuse(token: str) -> float:
    raise ValueError(f"non-strict JSON token {token}")


def _validate_json(files: list[Path], capsys: pytest.CaptureFixture[str]) -> tuple[int, list]:
    code = main(["validate", *map(str, files), "--json"])
    return code, json.loads(capsys.readouterr().out, parse_constant=_refuse)


def test_shipped_protocols_are_valid_in_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, objects = _validate_json(SHIPPED, capsys)
    assert code == EXIT_OK
    assert [Path(o["file"]).name for o in objects] == [p.name for p in SHIPPED]
    assert all(o["valid"] and o["problems"] == [] for o in objects)


def test_every_bad_protocol_is_reported_with_its_keys(capsys: pytest.CaptureFixture[str]
                                                     ) -> None:
    """The whole bad-protocol table in one call: exit 2, one object per file, each invalid
    with at least one problem naming the key, the value, what is allowed and the file."""
    code, objects = _validate_json([SHIPPED[0], *BAD], capsys)
    assert code == EXIT_INVALID
    assert len(objects) == len(BAD) + 1 and objects[0]["valid"]
    for path, entry in zip(BAD, objects[1:], strict=True):
        assert not entry["valid"], path.name
        assert entry["problems"], path.name
        for problem in entry["problems"]:
            assert {"key", "value", "allowed", "message"} <= set(problem), path.name
            assert path.name in problem["message"], path.name


def test_plain_and_json_verdicts_agree(capsys: pytest.CaptureFixture[str]) -> None:
    for path in (SHIPPED[0], BAD[0]):
        plain = main(["validate", str(path)])
        capsys.readouterr()
        code, _ = _validate_json([path], capsys)
        assert plain == code
