"""``--device FILE``: the exoskeleton a command plans, simulates, checks, designs and exports
for (``docs/device.md``), read and validated before anything runs (exit 2 naming the file and
the key). Without it, the default device (``Exoskeleton()``, the same as the shipped
``exotraj/data/devices/default.toml``)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from exotraj.model import Exoskeleton

__all__ = ["add_device_argument", "load_device_option"]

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
