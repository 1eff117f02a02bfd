"""The installed version of exotraj (the package metadata; a source tree without it: 0.0.0)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("exotraj")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"

__all__ = ["__version__"]
