"""``--device FILE``: the exoskeleton a command plans, simulates, checks, designs and exports
for (``docs/device.md``), read and validated before anything runs (exit 2 naming the file and
the key). Without it, the default device (``Exoskeleton()``, the same as the shipped
``exotraj/data/devices/default.toml``).

A design folder records the device it was designed for (``device.toml``, written by
``record_device``); ``check_controller_device`` refuses ``--controller DIR`` for another device:
a controller designed on one device's plant and motors is not the law of another. A folder
without ``device.toml`` (made before design folders recorded it) is of the default device."""

from __future__ import annotations

import argparse
import hashlib
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from exotraj.model import Exoskeleton

__all__ = ["add_device_argument", "check_controller_device", "device_sha256",
           "load_device_option", "record_device"]

_HELP = ("a device file (TOML, docs/device.md): the exoskeleton's joint ranges, motors, "
         "footplate and frame masses, the one source of limits (default: exotraj's own, "
         "exotraj/data/devices/default.toml)")


def add_device_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--device FILE`` to ``parser``."""
    parser.add_argument("--device", type=Path, default=None, metavar="FILE", help=_HELP)


def load_device_option(args: argparse.Namespace) -> Exoskeleton:
    """The `Exoskeleton` of ``--device`` (a ``DeviceError`` listing every problem of the file,
    which the cli prints and exits 2 on), else the default one."""
    from exotraj.model import Exoskeleton
    from exotraj.protocol.device import load_device

    path = getattr(args, "device", None)
    return Exoskeleton() if path is None else load_device(path)


def device_sha256(exoskeleton: Exoskeleton) -> str:
    """The SHA-256 of the device's canonical file (``device_toml``): the checksum an output
    folder's ``device.toml`` has, whatever file (comments, key order) it was read from."""
    from exotraj.protocol.device import device_toml

    return hashlib.sha256(device_toml(exoskeleton).encode()).hexdigest()


def record_device(folder: Path, args: argparse.Namespace, exoskeleton: Exoskeleton
                  ) -> dict[str, object]:
    """Write ``folder/device.toml`` (``export.device_file``); its entry for the folder's
    JSON (``device``: file, sha256, source, default)."""
    from exotraj.export.device_file import write_device_file

    return write_device_file(folder, exoskeleton, getattr(args, "device", None))


def _describe(exoskeleton: Exoskeleton, where: str) -> str:
    return f"{where} (sha256 {device_sha256(exoskeleton)[:12]})"


def check_controller_device(args: argparse.Namespace) -> None:
    """Refuse (``ExotrajUsageError``, exit 2) ``--controller DIR`` designed for another device
    than this command's ``--device`` (or the default device), naming both devices' files and
    checksums."""
    from exotraj.cli.common import ExotrajUsageError
    from exotraj.export.device_file import DEVICE_FILE
    from exotraj.model import Exoskeleton
    from exotraj.protocol.device import load_device

    controller = getattr(args, "controller", None)
    if controller is None or not Path(controller).is_dir():
        return  # no design, or not a folder: the loader says what is wrong with it
    recorded = Path(controller) / DEVICE_FILE
    if recorded.is_file():
        design_exo = load_device(recorded)
        design_where = str(recorded)
    else:
        design_exo = Exoskeleton()
        design_where = f"the default device (no {DEVICE_FILE} in {controller})"
    exo = load_device_option(args)
    if exo == design_exo:
        return
    device = getattr(args, "device", None)
    here = f"--device {device}" if device is not None else "the default device (no --device)"
    redo = f" --device {device}" if device is not None else ""
    raise ExotrajUsageError(
        f"--controller {controller}: designed for {_describe(design_exo, design_where)}, not "
        f"for {_describe(exo, here)}: a design made for another device is not the law of this "
        f"one; give the design's device with --device, or re-run `exotraj design{redo}`")
