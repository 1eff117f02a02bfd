"""``device.toml`` of an output folder: the exoskeleton the files were made for.

Every folder of ``plan`` and ``simulate`` holds the device it was computed for, as a device file
(`exotraj.protocol.device.device_toml`, read back equal to the `Exoskeleton`), so that the
folder's page (``report.html``, ``exotraj report``) draws its footplates and motor limits, and a
reader knows the limits its files hold. ``metadata.json`` names it (``device``).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from exotraj.model.exoskeleton import Exoskeleton
from exotraj.protocol.device import device_toml

__all__ = ["DEVICE_FILE", "write_device_file"]

#: The device file's name in an output folder.
DEVICE_FILE = "device.toml"


def write_device_file(folder: Path, exoskeleton: Exoskeleton,
                      source: str | os.PathLike[str] | None = None) -> dict[str, object]:
    """Write ``folder/device.toml`` of ``exoskeleton``; its ``metadata.json`` entry: the file,
    its SHA-256, and ``source``, the device file it was read from (None: the default device),
    with that file's SHA-256."""
    text = device_toml(exoskeleton)
    (Path(folder) / DEVICE_FILE).write_text(text, encoding="utf-8")
    entry: dict[str, object] = {"file": DEVICE_FILE,
                                "sha256": hashlib.sha256(text.encode()).hexdigest(),
                                "source": None if source is None else os.fspath(source),
                                "default": exoskeleton == Exoskeleton()}
    if source is not None and Path(source).is_file():
        entry["source_sha256"] = hashlib.sha256(Path(source).read_bytes()).hexdigest()
    return entry
