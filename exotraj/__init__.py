"""exotraj: control software toolkit for a lower-limb rehabilitation exoskeleton.

Data flow: model -> protocol -> reference -> design -> control -> simulation -> checks.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("exotraj")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"

__all__ = ["__version__"]
