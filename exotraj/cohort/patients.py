"""The patients of a cohort: read from a CSV file, or sampled over height and BMI.

A CSV has the header ``id,height_m,mass_kg`` and optionally ``sex`` (male/female, default
male) and ``table`` (the anthropometric table, ``winter`` or ``deleva``, default winter).
Every problem (a missing column, a value that is not a number or is out of range, an unknown
sex or table, a duplicate id, an empty file) is a ``CohortInputError`` naming the file, the
row (1 = the header) and the column, with what was expected; all are reported at once.

``sample_patients`` draws a seeded Latin hypercube (``scipy.stats.qmc.LatinHypercube``) over
height [m] and BMI [kg/m^2] (mass = BMI x height^2), alternating the sexes so both are
represented equally: each of the n strata of either range holds exactly one patient. Sampled
patients are dimensioned by de Leva's table, which has rows per sex (Winter's has one for both).
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path

from exotraj.errors import ExotrajError
from exotraj.model import Patient
from exotraj.model.patient import HEIGHT_RANGE_M, MASS_RANGE_KG, SEXES, TABLES

__all__ = ["CohortInputError", "CohortPatient", "read_patients_csv", "sample_patients"]

#: The CSV's required and optional columns.
REQUIRED_COLUMNS = ("id", "height_m", "mass_kg")
OPTIONAL_COLUMNS = ("sex", "table")


class CohortInputError(ExotrajError, ValueError):
    """Invalid cohort input; ``problems`` holds one line per problem (file, row, column)."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


@dataclass(frozen=True, slots=True)
class CohortPatient:
    """One patient of a cohort: ``id`` (unique in the cohort), height [m], mass [kg], sex and
    anthropometric table (``exotraj.model.Patient``)."""

    id: str
    height_m: float
    mass_kg: float
    sex: str = "male"
    table: str = "winter"

    @property
    def bmi_kg_m2(self) -> float:
        """Body-mass index [kg/m^2]."""
        return self.mass_kg / self.height_m**2

    def patient(self) -> Patient:
        """The model's patient."""
        return Patient(self.height_m, self.mass_kg, self.sex, self.table)


def _number(text: str, where: str, column: str, lo: float, hi: float, unit: str,
            problems: list[str]) -> float | None:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and lo <= value <= hi):
        problems.append(f"{where}, column {column}: {text!r}: expected a number in "
                        f"{lo:g}..{hi:g} {unit}")
        return None
    return value


def _row(record: dict[str, str], where: str, seen: dict[str, int], line: int,
         problems: list[str]) -> CohortPatient | None:
    """One CSV row as a patient (None after reporting its problems)."""
    before = len(problems)
    pid = (record.get("id") or "").strip()
    if not pid:
        problems.append(f"{where}, column id: empty: expected a patient id")
    elif pid in seen:
        problems.append(f"{where}, column id: {pid!r}: duplicate of row {seen[pid]}: "
                        "expected a unique id")
    else:
        seen[pid] = line
    height = _number(record.get("height_m") or "", where, "height_m", *HEIGHT_RANGE_M, "m",
                     problems)
    mass = _number(record.get("mass_kg") or "", where, "mass_kg", *MASS_RANGE_KG, "kg",
                   problems)
    sex = (record.get("sex") or "male").strip()
    table = (record.get("table") or "winter").strip()
    if sex not in SEXES:
        problems.append(f"{where}, column sex: {sex!r}: expected one of {', '.join(SEXES)}")
    if table not in TABLES:
        problems.append(f"{where}, column table: {table!r}: expected one of "
                        f"{', '.join(TABLES)}")
    if len(problems) > before or height is None or mass is None:
        return None
    return CohortPatient(pid, height, mass, sex, table)


def read_patients_csv(path: str | os.PathLike[str]) -> tuple[CohortPatient, ...]:
    """The patients of the CSV file ``path`` (module docstring); raises ``CohortInputError``."""
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise CohortInputError([f"{name}: cannot be read ({err}): expected a UTF-8 CSV "
                                "file"]) from err
    reader = csv.DictReader(text.splitlines())
    header = [c.strip() for c in reader.fieldnames or ()]
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    unknown = [c for c in header if c not in REQUIRED_COLUMNS + OPTIONAL_COLUMNS]
    problems = [f"{name}, row 1: missing column {c!r}: expected the header "
                f"{','.join(REQUIRED_COLUMNS)}[,sex,table]" for c in missing]
    problems += [f"{name}, row 1: unknown column {c!r}: expected "
                 f"{', '.join(REQUIRED_COLUMNS + OPTIONAL_COLUMNS)}" for c in unknown]
    if problems:
        raise CohortInputError(problems)
    patients, seen = [], dict[str, int]()
    for line, record in enumerate(reader, start=2):
        record = {(k or "").strip(): (v or "") for k, v in record.items()}
        patient = _row(record, f"{name}, row {line}", seen, line, problems)
        if patient is not None:
            patients.append(patient)
    if not patients and not problems:
        problems.append(f"{name}: no patients: expected at least one row after the header")
    if problems:
        raise CohortInputError(problems)
    return tuple(patients)


def sample_patients(n: int, seed: int, height_range_m: tuple[float, float] = (1.5, 2.0),
                    bmi_range_kg_m2: tuple[float, float] = (18.5, 32.0)
                    ) -> tuple[CohortPatient, ...]:
    """``n`` patients of a seeded Latin hypercube over height and BMI (module docstring),
    ids ``p01``, ``p02``, ...; sexes alternate (male first)."""
    from scipy.stats import qmc

    problems = []
    if n < 1:
        problems.append(f"--sample {n}: expected at least 1 patient")
    for label, (lo, hi) in (("--height-m", height_range_m), ("--bmi", bmi_range_kg_m2)):
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo <= hi):
            problems.append(f"{label} {lo:g}:{hi:g}: expected LOW:HIGH with 0 < LOW <= HIGH")
    if problems:
        raise CohortInputError(problems)
    unit = qmc.LatinHypercube(d=2, seed=seed).random(n)
    (h_lo, h_hi), (b_lo, b_hi) = height_range_m, bmi_range_kg_m2
    width = len(str(n))
    patients = []
    for i, (u_height, u_bmi) in enumerate(unit):
        height = round(h_lo + float(u_height) * (h_hi - h_lo), 4)
        mass = round((b_lo + float(u_bmi) * (b_hi - b_lo)) * height**2, 3)
        patients.append(CohortPatient(f"p{i + 1:0{width}d}", height, mass,
                                      SEXES[i % len(SEXES)], "deleva"))
    return tuple(patients)
