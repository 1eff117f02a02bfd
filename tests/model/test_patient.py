"""Patient dimensioning against the published tables and the worked example."""

from __future__ import annotations

import math

import numpy as np
import pytest

from exotraj.errors import PatientError
from exotraj.model import Patient
from exotraj.model.from_urdf import standing_com_height_m

# The worked example (reference/anthropometry.md 3.4) prints lengths to 1 mm, masses to 10 g
# and inertias to 1e-3 (3.18 to 1e-2): half a unit of the last printed digit.
LENGTH_TOL_M = 0.5e-3 + 1e-9  # 0.246 x 1.75 = 0.4305 sits on the rounding edge
MASS_TOL_KG = 0.005
INERTIA_TOL = 0.5e-3


def test_winter_reproduces_the_worked_example() -> None:
    """1.75 m / 75 kg, Winter: lengths, masses, COM from the proximal joint, inertias."""
    body = Patient(1.75, 75.0).segments()
    assert body.shank.length_m == pytest.approx(0.430, abs=LENGTH_TOL_M)
    assert body.thigh.length_m == pytest.approx(0.429, abs=LENGTH_TOL_M)
    assert body.hat.length_m == pytest.approx(0.504, abs=LENGTH_TOL_M)
    assert body.foot.length_m == pytest.approx(0.266, abs=LENGTH_TOL_M)
    assert body.shank.mass_kg == pytest.approx(3.49, abs=MASS_TOL_KG)
    assert body.thigh.mass_kg == pytest.approx(7.50, abs=MASS_TOL_KG)
    assert body.hat.mass_kg == pytest.approx(50.85, abs=MASS_TOL_KG)
    # COM from the proximal joint: shank from the knee, thigh from the hip, HAT from the hip.
    assert body.shank.length_m - body.shank.com_m[2] == pytest.approx(0.186, abs=LENGTH_TOL_M)
    assert body.thigh.length_m - body.thigh.com_m[2] == pytest.approx(0.186, abs=LENGTH_TOL_M)
    assert body.hat.com_m[2] == pytest.approx(0.316, abs=LENGTH_TOL_M)
    assert body.shank.inertia_kg_m2[1, 1] == pytest.approx(0.059, abs=INERTIA_TOL)
    assert body.thigh.inertia_kg_m2[1, 1] == pytest.approx(0.144, abs=INERTIA_TOL)
    assert body.hat.inertia_kg_m2[1, 1] == pytest.approx(3.18, abs=5e-3)
    # Heel about 0.05 m behind the ankle, toe about 0.216 m ahead.
    assert body.heel_behind_ankle_m == pytest.approx(0.05, abs=1e-3)


def test_standing_cog_height_is_winters_0_584_h() -> None:
    """Whole-body standing COG of the patient: 1.02 m = 0.584 H (Winter, H = 1.75 m).

    Tolerance 5 mm: the example rounds to 1 cm.
    """
    assert standing_com_height_m(Patient().segments()) == pytest.approx(1.02, abs=5e-3)


@pytest.mark.parametrize("table, sex", [("winter", "male"), ("deleva", "male"),
                                        ("deleva", "female")])
@pytest.mark.parametrize("height_m, mass_kg", [(1.55, 50.0), (1.75, 75.0), (1.95, 110.0)])
def test_segments_add_up_to_the_patient(table: str, sex: str, height_m: float,
                                        mass_kg: float) -> None:
    body = Patient(height_m, mass_kg, sex=sex, table=table).segments()
    assert body.total_mass_kg == pytest.approx(mass_kg, rel=1e-12)
    for seg in (body.foot, body.shank, body.thigh, body.hat):
        assert np.all(np.linalg.eigvalsh(seg.inertia_kg_m2) > 0)


def test_a_model_never_mixes_tables() -> None:
    for table, sex in (("winter", "male"), ("deleva", "male"), ("deleva", "female")):
        body = Patient(table=table, sex=sex).segments()
        for seg in (body.foot, body.shank, body.thigh, body.hat):
            parts = seg.source.split(" + ")
            assert all(p.startswith(f"{table}/") for p in parts), seg.source


def test_deleva_hat_is_trunk_head_and_arms() -> None:
    """de Leva male HAT = 0.4346 + 0.0694 + 2 (0.0271 + 0.0162 + 0.0061) = 0.6028 M."""
    body = Patient(1.741, 73.0, table="deleva").segments()
    assert body.hat.mass_kg / 73.0 == pytest.approx(0.6028, abs=1e-4)
    # Its COM lies between the trunk's (0.55 L above the hip) and the head's.
    assert 0.4 * body.hat.length_m < body.hat.com_m[2] < 0.9 * body.hat.length_m


@pytest.mark.parametrize("kwargs, field", [
    ({"height_m": 0.0}, "Patient.height_m"),
    ({"height_m": 2.5}, "Patient.height_m"),
    ({"height_m": math.nan}, "Patient.height_m"),
    ({"height_m": math.inf}, "Patient.height_m"),
    ({"height_m": "1.75"}, "Patient.height_m"),
    ({"mass_kg": 10.0}, "Patient.mass_kg"),
    ({"mass_kg": 300.0}, "Patient.mass_kg"),
    ({"mass_kg": -75.0}, "Patient.mass_kg"),
    ({"sex": "other"}, "Patient.sex"),
    ({"table": "dempster"}, "Patient.table"),
])
def test_bad_patient_values_name_field_value_and_range(kwargs: dict, field: str) -> None:
    with pytest.raises(PatientError) as info:
        Patient(**kwargs)
    message = str(info.value)
    assert message.startswith(field)
    assert repr(next(iter(kwargs.values()))) in message
    assert "expected" in message
