"""A protocol's chair: [seat] and support = "seat" load into the Protocol, errors name the key."""

from __future__ import annotations

import pytest

from exotraj.errors import ProtocolError
from exotraj.protocol import Phase, Protocol, SeatSpec, parse_protocol, seated_phases
from exotraj.protocol.protocol import Compliance


def _mapping(**seat: float) -> dict[str, object]:
    return {
        "name": "chair", "description": "Sit, then stand", "plane": "sagittal",
        "strategy": "ankle", "seat": dict(seat),
        "compliance": {j: {"stiffness_nm_rad": 400.0, "viscosity_nms_rad": 40.0}
                       for j in ("ankle_pitch", "knee_pitch", "hip_pitch")},
        "phases": [
            {"duration_s": 1.0, "support": "seat",
             "start_posture_deg": {"ankle_pitch": 10.0, "knee_pitch": -90.0, "hip_pitch": 90.0}},
            {"duration_s": 2.0, "posture_deg": {"ankle_pitch": 0.0, "knee_pitch": 0.0,
                                                "hip_pitch": 0.0}},
        ],
    }


def test_seat_and_seated_phases_load() -> None:
    protocol = parse_protocol(_mapping(height_m=0.46, x_m=-0.35), "<test>")
    assert protocol.seat == SeatSpec(height_m=0.46, x_m=-0.35)
    assert [p.support for p in protocol.phases] == ["seat", None]
    assert seated_phases([p.support for p in protocol.phases]).tolist() == [True, False]


def test_an_empty_seat_table_takes_the_defaults() -> None:
    assert parse_protocol(_mapping(), "<test>").seat == SeatSpec()


def test_seat_x_out_of_range_is_reported_with_its_key() -> None:
    with pytest.raises(ProtocolError, match=r"<test>: seat\.x_m = 0\.5 is outside the allowed "
                                            r"range -0\.8\.\.0\.1 m"):
        parse_protocol(_mapping(x_m=0.5), "<test>")


def test_a_seated_zmp_target_may_lie_behind_the_footplate() -> None:
    """Seated, the ZMP bound is the combined support of seat and feet: behind the heel is
    allowed back to the seat's contact, not further."""
    mapping = _mapping(x_m=-0.35)
    mapping["phases"][0]["zmp_target_m"] = -0.2  # type: ignore[index]
    parse_protocol(mapping, "<test>")
    mapping["phases"][0]["zmp_target_m"] = -0.4  # type: ignore[index]
    with pytest.raises(ProtocolError, match=r"phases\[0\]\.zmp_target_m = -0\.4 is outside the "
                                            r"support region -0\.35\.\.0\.25 m \(seated"):
        parse_protocol(mapping, "<test>")


def test_protocols_built_in_code_check_seat_and_supports() -> None:
    compliance = tuple(Compliance(j, 400.0, 40.0) for j in ("ankle_pitch", "knee_pitch",
                                                           "hip_pitch"))
    with pytest.raises(ProtocolError, match="support = 'double' is invalid with plane "
                                            "'sagittal'"):
        Protocol("x", "x", "sagittal", "ankle", (Phase(1.0, support="double"),), compliance)
    with pytest.raises(ProtocolError, match=r"SeatSpec.height_m = 2\.0 is outside"):
        SeatSpec(height_m=2.0)
