"""Reading a run back for its page: an output folder of ``plan`` or ``simulate``, or a run
held in memory with the same columns and metadata (``view_from_record``).

The figure is drawn on the run's own model: a plan folder's ``model.urdf``; for a simulation,
the URDF that exotraj builds for the patient in its ``metadata.json`` (the simulation's model).
The protocol (phase labels) is the file named in the metadata, else the shipped exercise of
that name, else none (the page then says so). The device (footplates, motor limits) is the
folder's ``device.toml``, else the default one.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from exotraj._version import __version__
from exotraj.errors import ExotrajError
from exotraj.export.device_file import DEVICE_FILE
from exotraj.model import Exoskeleton, Patient, build_urdf, robot_from_xml
from exotraj.plots.report.view import ReportView, build_view, own_checks
from exotraj.protocol import Protocol, find_exercise, load_protocol
from exotraj.protocol.device import load_device

__all__ = ["read_columns", "view_from_folder", "view_from_record"]


def read_columns(path: Path) -> dict[str, np.ndarray]:
    """A CSV of ``exotraj.export.columns``: name -> (n_samples,) array."""
    with open(path, encoding="utf-8") as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(names)}


def _protocol(metadata: dict, exo: Exoskeleton) -> Protocol | None:
    named = metadata.get("protocol")
    named = named if isinstance(named, dict) else {}  # a plan's; a simulation names its exercise
    source = named.get("source")
    name = named.get("name") or metadata.get("exercise")
    try:
        if source and Path(source).is_file():
            return load_protocol(Path(source), exo)
        return load_protocol(find_exercise(str(name)), exo) if name else None
    except ExotrajError:
        return None


def _sha256(protocol: Protocol | None, metadata: dict) -> str:
    named = metadata.get("protocol")
    if isinstance(named, dict) and named.get("sha256"):
        return str(named["sha256"])
    if protocol is not None and protocol.source and Path(protocol.source).is_file():
        return hashlib.sha256(Path(protocol.source).read_bytes()).hexdigest()
    return "unknown"


def _facts(kind: str, metadata: dict, protocol: Protocol | None, patient: Patient
           ) -> tuple[tuple[str, str], ...]:
    facts = [("patient", f"{patient.height_m:g} m, {patient.mass_kg:g} kg "
                         f"({patient.table} table, {patient.sex})"),
             ("exercise", protocol.name if protocol is not None else
              str(metadata.get("exercise", "?"))),
             ("protocol file", protocol.source if protocol is not None and protocol.source
              else "(not found: no phase labels)"),
             ("protocol SHA-256", _sha256(protocol, metadata))]
    device = metadata.get("device")
    if isinstance(device, dict):
        facts.append(("device", str(device.get("source") or "exotraj's default device")))
    if kind == "simulation":
        facts.append(("scenario", str(metadata.get("scenario", "?"))))
    facts.append(("made by", f"exotraj {metadata.get('exotraj_version', __version__)}"
                  f" (page: exotraj {__version__})"))
    return tuple(facts)


def _checks(metadata: dict) -> tuple[tuple[str, bool, str], ...]:
    return tuple((str(c["name"]), bool(c["passed"]), str(c.get("detail", "")))
                 for c in metadata.get("checks") or ())


def view_from_record(*, kind: str, columns: dict[str, np.ndarray], metadata: dict,
                     protocol: Protocol | None = None, urdf_xml: str | None = None,
                     reference_rad: np.ndarray | None = None, seat: object = None,
                     title: str | None = None, exo: Exoskeleton | None = None
                     ) -> ReportView:
    """The view of one run: ``kind`` "plan" or "simulation", its CSV ``columns`` and
    ``metadata.json`` content; ``urdf_xml``: the model it ran on (None: built from the patient
    in ``metadata``); ``reference_rad``: a simulation's planned angles (n_samples, n_joints);
    ``exo``: the device it ran on (None: the default)."""
    exo = exo or Exoskeleton()
    protocol = protocol or _protocol(metadata, exo)
    p = metadata.get("patient") or {}
    patient = Patient(float(p.get("height_m", 1.75)), float(p.get("mass_kg", 75.0)),
                      sex=str(p.get("sex", "male")), table=str(p.get("table", "winter")))
    plane = protocol.plane if protocol is not None else (
        "frontal" if "com_y_m" in columns else "sagittal")
    model = "sagittal" if plane != "frontal" else \
        f"frontal_{(protocol.stance if protocol else None) or 'right'}"
    robot = robot_from_xml(urdf_xml or build_urdf(model, patient, exo).xml, model)
    name = protocol.name if protocol is not None else str(metadata.get("exercise", "run"))
    if title is None:
        title = (f"{name}: plan" if kind == "plan"
                 else f"{name} / {metadata.get('scenario', '?')}: simulation")
    view = build_view(title=title, kind=kind, columns=columns, robot=robot, protocol=protocol,
                      mass_kg=patient.mass_kg, trunk_length_m=patient.segments().hat.length_m,
                      facts=_facts(kind, metadata, protocol, patient), exo=exo,
                      checks=_checks(metadata), reference_rad=reference_rad,
                      seat=seat if seat is not None else metadata.get("seat"))
    if kind == "plan" and not view.checks:
        angle = np.column_stack([columns[f"{j}_rad"] for j in robot.joint_names])
        view = _with_checks(view, own_checks(view, robot, angle))
    return view


def _with_checks(view: ReportView, checks: tuple[tuple[str, bool, str], ...]) -> ReportView:
    from dataclasses import replace

    return replace(view, checks=checks)


def view_from_folder(folder: str | Path, protocol: Protocol | None = None,
                     seat: object = None, reference_rad: np.ndarray | None = None
                     ) -> ReportView:
    """The view of an output folder of ``exotraj plan`` (reference.csv, model.urdf) or
    ``exotraj simulate`` (simulation.csv, simulation.npz: a sagittal run's planned angles;
    ``reference_rad`` gives them where the folder does not); ``ExotrajError`` if neither."""
    folder = Path(folder)
    meta_path = folder / "metadata.json"
    if not meta_path.is_file():
        raise ExotrajError(f"{folder}: no metadata.json: expected an output folder of "
                           "`exotraj plan` or `exotraj simulate`")
    metadata = json.loads(meta_path.read_text(encoding="utf-8"))
    device = folder / DEVICE_FILE
    exo = load_device(device) if device.is_file() else None
    if (folder / "reference.csv").is_file():
        urdf = folder / "model.urdf"
        return view_from_record(kind="plan", columns=read_columns(folder / "reference.csv"),
                                metadata=metadata, protocol=protocol,
                                urdf_xml=urdf.read_text() if urdf.is_file() else None,
                                seat=seat, exo=exo)
    if (folder / "simulation.csv").is_file():
        reference = reference_rad
        npz = folder / "simulation.npz"
        if reference is None and npz.is_file():
            with np.load(npz) as data:
                if "reference_angle_rad" in data:
                    reference = np.asarray(data["reference_angle_rad"])
        return view_from_record(kind="simulation",
                                columns=read_columns(folder / "simulation.csv"),
                                metadata=metadata, protocol=protocol, reference_rad=reference,
                                seat=seat, exo=exo)
    raise ExotrajError(f"{folder}: neither reference.csv nor simulation.csv: expected an "
                       "output folder of `exotraj plan` or `exotraj simulate`")
