"""The Exoskeleton survives a pickle round trip (a Dask worker, the test cache and a plan that
holds its device all pickle it) and stays frozen after it."""

from __future__ import annotations

import copy
import dataclasses
import math
import pickle

import pytest

from exotraj.model import Exoskeleton


def _stiff_knee() -> Exoskeleton:
    joints = dict(Exoskeleton().joints)
    joints["knee_pitch"] = dataclasses.replace(joints["knee_pitch"], lower_rad=math.radians(-80))
    return Exoskeleton(joints=joints)


@pytest.mark.parametrize("exo", [Exoskeleton(), _stiff_knee()], ids=["default", "stiff_knee"])
def test_an_exoskeleton_pickles_back_equal_and_frozen(exo: Exoskeleton) -> None:
    back = pickle.loads(pickle.dumps(exo, protocol=pickle.HIGHEST_PROTOCOL))
    assert back == exo and hash(back) == hash(exo)
    assert back.joint("knee_pitch").lower_rad == exo.joint("knee_pitch").lower_rad
    assert copy.deepcopy(exo) == exo
    with pytest.raises(TypeError, match="read-only"):
        back.joints["knee_pitch"] = exo.joints["hip_pitch"]  # type: ignore[index]
