"""The patient: body segments dimensioned from height and mass with a published table.

Two tables ship in ``exotraj/data/anthropometry.csv``, each row with its source: Winter 2009
(Dempster's data; the default) and de Leva 1996 (male or female). A model never mixes them.
Landmark heights that only place segments (ankle height, heel offset, foot width, hip-joint
separation, shoulder width) are in ``exotraj/data/landmarks.csv``.

Reading of the tables (all fractions of the segment length L or of the height H):
- Winter's foot CM and radius are given per the LMAL-MT2 length; they are applied to the
  heel-toe length (an approximation). Winter gives one radius of gyration per segment: it is
  used about the sagittal and the frontal axes alike; the longitudinal one (not given) is
  estimated as 0.4 x the sagittal one (it plays no role in the planar models).
- Winter's HAT (head-arms-trunk) runs from the hip (greater trochanter) to the shoulder, its CM
  0.626 L above the hip.
- de Leva has no HAT: the trunk (MIDH-SUPR), the head (vertex at stature, CM 0.5976 L below it)
  and both arms hanging from shoulders at the suprasternale height, half a shoulder width to
  each side, are lumped into one rigid HAT with Pinocchio's inertia algebra (parallel axes).
  For de Leva, the "sagittal" radius column is used about the y axis (normal to the sagittal
  plane) and the "transverse" one about x; the difference is at most 0.025 L (the tables are
  ambiguous about this, see the reference notes).
"""

from __future__ import annotations

import csv
import dataclasses
import math
from dataclasses import dataclass
from functools import cache
from importlib import resources

import numpy as np
import pinocchio as pin

from exotraj.errors import PatientError

__all__ = [
    "HEIGHT_RANGE_M",
    "MASS_RANGE_KG",
    "SEXES",
    "TABLES",
    "BodySegments",
    "Patient",
    "Segment",
]

HEIGHT_RANGE_M = (1.0, 2.3)
MASS_RANGE_KG = (20.0, 250.0)
SEXES = ("male", "female")
TABLES = ("winter", "deleva")
#: Winter gives no longitudinal radius of gyration; estimated as this fraction of the sagittal.
WINTER_LONGITUDINAL_RG_FACTOR = 0.4


@dataclass(frozen=True, slots=True)
class Segment:
    """One body segment of the patient (both legs: one leg's segment).

    length_m: joint-to-joint length [m] (foot: heel to toe); mass_kg [kg]; com_m: the COM in
    the segment frame [m] (origin at the lower joint when standing — ankle for the shank, knee
    for the thigh, hip for the HAT; for the foot the ankle axis; x forward, z up);
    inertia_kg_m2: 3x3 inertia about the COM in that frame [kg m^2]. ``source`` names the
    table rows used.
    """

    name: str
    length_m: float
    mass_kg: float
    com_m: np.ndarray
    inertia_kg_m2: np.ndarray
    source: str

    def __post_init__(self) -> None:
        for attr in ("com_m", "inertia_kg_m2"):
            arr = np.array(getattr(self, attr), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, attr, arr)

    def to_pinocchio(self) -> pin.Inertia:
        """The segment as a ``pinocchio.Inertia`` (mass, COM, rotational inertia about COM)."""
        return pin.Inertia(self.mass_kg, np.array(self.com_m), np.array(self.inertia_kg_m2))

    @staticmethod
    def from_pinocchio(name: str, length_m: float, inertia: pin.Inertia, source: str
                       ) -> Segment:
        return Segment(name, length_m, float(inertia.mass), np.array(inertia.lever),
                       np.array(inertia.inertia), source)


@dataclass(frozen=True, slots=True)
class BodySegments:
    """The four segments of the link models plus the landmarks that place them.

    ankle_height_m: ankle axis above the sole [m]; heel_behind_ankle_m, foot_width_m,
    hip_separation_m (hip joint centres) [m].
    """

    foot: Segment
    shank: Segment
    thigh: Segment
    hat: Segment
    ankle_height_m: float
    heel_behind_ankle_m: float
    foot_width_m: float
    hip_separation_m: float

    @property
    def total_mass_kg(self) -> float:
        """Both feet, shanks and thighs plus the HAT [kg]: the patient's mass."""
        return 2.0 * (self.foot.mass_kg + self.shank.mass_kg + self.thigh.mass_kg) \
            + self.hat.mass_kg

    @property
    def hip_height_m(self) -> float:
        """Hip joint height above the sole, standing [m]."""
        return self.ankle_height_m + self.shank.length_m + self.thigh.length_m


@dataclass(frozen=True, slots=True)
class _Row:
    segment: str
    mass_frac: float
    length_frac: float
    com_frac: float
    rg: tuple[float, float, float]  # about x (frontal), y (sagittal), z (longitudinal)
    source: str


@cache
def _rows(table: str, sex: str) -> dict[str, _Row]:
    text = resources.files("exotraj.data").joinpath("anthropometry.csv").read_text()
    wanted_sex = "any" if table == "winter" else sex
    out: dict[str, _Row] = {}
    for r in csv.DictReader(text.splitlines()):
        if r["table"] != table or r["sex"] != wanted_sex:
            continue
        sag, front = float(r["rg_sagittal"]), float(r["rg_frontal"])
        long_ = float(r["rg_longitudinal"]) if r["rg_longitudinal"] else \
            WINTER_LONGITUDINAL_RG_FACTOR * sag
        out[r["segment"]] = _Row(r["segment"], float(r["mass_frac"]),
                                 float(r["length_frac_height"]),
                                 float(r["com_frac_from_proximal"]), (front, sag, long_),
                                 f"{r['table']}/{r['sex']}/{r['segment']}: {r['source']}")
    # The published fractions are rounded (de Leva female sums to 0.9999): renormalise so that
    # the segments add up to the patient's mass exactly.
    legs = ("foot", "shank", "thigh")
    total = sum(2.0 * out[s].mass_frac if s in legs else out[s].mass_frac for s in out
                if s in legs or s in ("hat", "trunk", "head"))
    total += sum(2.0 * out[s].mass_frac for s in ("upper_arm", "forearm", "hand") if s in out)
    for name, row in out.items():
        out[name] = dataclasses.replace(row, mass_frac=row.mass_frac / total)
    return out


@cache
def _landmarks() -> dict[str, float]:
    text = resources.files("exotraj.data").joinpath("landmarks.csv").read_text()
    return {r["quantity"]: float(r["frac_height"]) for r in csv.DictReader(text.splitlines())}


def _rod(row: _Row, height_m: float, mass_kg: float, com_from_lower_frac: float,
         long_axis: int = 2) -> tuple[float, float, np.ndarray, np.ndarray]:
    length = row.length_frac * height_m
    mass = row.mass_frac * mass_kg
    com = np.zeros(3)
    com[long_axis] = com_from_lower_frac * length
    radii = np.array(row.rg) * length
    if long_axis == 0:  # the foot: its long axis is x; swap the frontal and longitudinal radii
        radii = radii[[2, 1, 0]]
    return length, mass, com, np.diag(mass * radii**2)


@dataclass(frozen=True, slots=True)
class Patient:
    """A patient by height [m], mass [kg], sex and anthropometric table.

    ``Patient(1.75, 75.0)`` is the default patient (Winter 2009). ``sex`` only selects the
    de Leva rows (Winter's table is for both sexes).
    """

    height_m: float = 1.75
    mass_kg: float = 75.0
    sex: str = "male"
    table: str = "winter"

    def __post_init__(self) -> None:
        for name, (lo, hi), unit in (("height_m", HEIGHT_RANGE_M, "m"),
                                     ("mass_kg", MASS_RANGE_KG, "kg")):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise PatientError(f"Patient.{name}", value, f"a number in {lo}..{hi} {unit}")
            if not (math.isfinite(value) and lo <= value <= hi):
                raise PatientError(f"Patient.{name}", value, f"a number in {lo}..{hi} {unit}")
        if self.sex not in SEXES:
            raise PatientError("Patient.sex", self.sex, f"one of {', '.join(SEXES)}")
        if self.table not in TABLES:
            raise PatientError("Patient.table", self.table, f"one of {', '.join(TABLES)}")

    def segments(self) -> BodySegments:
        """Dimension the foot, shank, thigh and HAT from the table (see the module notes)."""
        rows = _rows(self.table, self.sex)
        lm = _landmarks()
        h, m = self.height_m, self.mass_kg
        heel = lm["heel_behind_ankle"] * h
        ankle_height = lm["ankle_height"] * h

        foot_row = rows["foot"]
        f_len, f_mass, f_com, f_inertia = _rod(foot_row, h, m, foot_row.com_frac, long_axis=0)
        f_com = np.array([-heel + f_com[0], 0.0, -0.5 * ankle_height])
        foot = Segment("foot", f_len, f_mass, f_com, f_inertia, foot_row.source)

        # Shank and thigh rows give the CM from the proximal (upper) joint; our frames start
        # at the lower joint when standing.
        shank_row, thigh_row = rows["shank"], rows["thigh"]
        shank = Segment("shank", *_rod(shank_row, h, m, 1.0 - shank_row.com_frac),
                        source=shank_row.source)
        thigh = Segment("thigh", *_rod(thigh_row, h, m, 1.0 - thigh_row.com_frac),
                        source=thigh_row.source)
        hat = self._winter_hat(rows) if self.table == "winter" else self._deleva_hat(rows, lm)
        return BodySegments(foot, shank, thigh, hat, ankle_height_m=ankle_height,
                            heel_behind_ankle_m=heel, foot_width_m=lm["foot_width"] * h,
                            hip_separation_m=lm["hip_joint_separation"] * h)

    def _winter_hat(self, rows: dict[str, _Row]) -> Segment:
        row = rows["hat"]
        return Segment("hat", *_rod(row, self.height_m, self.mass_kg, row.com_frac),
                       source=row.source)

    def _deleva_hat(self, rows: dict[str, _Row], lm: dict[str, float]) -> Segment:
        """Trunk + head + two arms as one rigid body, in a frame at the mid-hip point."""
        h, m = self.height_m, self.mass_kg
        trunk_row = rows["trunk"]
        trunk_len, t_mass, t_com, t_inertia = _rod(trunk_row, h, m, 1.0 - trunk_row.com_frac)
        total = pin.Inertia(t_mass, t_com, t_inertia)
        hip_height = (lm["ankle_height"] + rows["shank"].length_frac
                      + rows["thigh"].length_frac) * h
        head_row = rows["head"]
        head_len, hd_mass, hd_com, hd_inertia = _rod(head_row, h, m, 1.0 - head_row.com_frac)
        head_base = h - head_len - hip_height  # vertex at stature
        total += pin.Inertia(hd_mass, hd_com + [0.0, 0.0, head_base], hd_inertia)
        sources = [trunk_row.source, head_row.source]
        half_shoulder = 0.5 * lm["shoulder_width"] * h
        for side in (-1.0, 1.0):
            top = np.array([0.0, side * half_shoulder, trunk_len])
            for name in ("upper_arm", "forearm", "hand"):
                row = rows[name]
                seg_len, s_mass, s_com, s_inertia = _rod(row, h, m, 0.0)
                com = top - np.array([0.0, 0.0, row.com_frac * seg_len])
                total += pin.Inertia(s_mass, com, s_inertia)
                top = top - np.array([0.0, 0.0, seg_len])
                if side > 0:
                    sources.append(row.source)
        return Segment.from_pinocchio("hat", trunk_len, total, " + ".join(sources))
