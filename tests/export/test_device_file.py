"""device.toml of an output folder: the plan's own device, read back equal, named in
metadata.json and on the folder's page."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

from exotraj.export.plan_files import write_plan_files
from exotraj.model.exoskeleton import Exoskeleton, Footplate, JointSpec
from exotraj.plots.report.sources import view_from_folder
from exotraj.protocol.device import default_device_file, load_device
from tests import cache


def test_a_plan_folder_holds_the_plans_device(tmp_path: Path) -> None:
    """The cached sit_to_stand plan, said to be of a device with a shorter plate and a weaker
    knee: its folder's device.toml is that device, metadata.json names the file it came from,
    and the page built from the folder lists it."""
    joints = dict(Exoskeleton().joints)
    joints["knee_pitch"] = JointSpec(math.radians(-110.0), math.radians(3.0), 150.0, 4.0)
    device = Exoskeleton(footplate=Footplate(toe_m=0.21), joints=joints)
    plan = dataclasses.replace(cache.plan("sit_to_stand"), exoskeleton=device)
    source = tmp_path / "clinic_device.toml"
    source.write_text(default_device_file().read_text())  # any file: its checksum is recorded
    out = tmp_path / "plan"
    out.mkdir()
    write_plan_files(plan, out, device_source=source)
    assert load_device(out / "device.toml") == device
    entry = json.loads((out / "metadata.json").read_text())["device"]
    assert entry["source"] == str(source) and entry["default"] is False
    assert entry["file"] == "device.toml" and len(entry["source_sha256"]) == 64
    view = view_from_folder(out)
    assert ("device", str(source)) in view.facts
