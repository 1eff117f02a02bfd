"""report.html written into an output folder: the page's text, checked to be self-contained.

The page itself is drawn by ``exotraj.plots.report``; this writer only refuses a page that
would reach the network (a ``src``/``href`` to a URL, a CSS ``url()`` or ``@import`` of one), so
that report.html always opens offline, from a USB stick on a clinic PC.
"""

from __future__ import annotations

import re
from pathlib import Path

from exotraj.errors import ExotrajError

__all__ = ["REPORT_FILE", "network_references", "write_report_html"]

#: The page's file name in an output folder.
REPORT_FILE = "report.html"

_NETWORK = re.compile(
    r"""(?:\b(?:src|href|action|poster|data)\s*=\s*["']?\s*(?:https?:|ftp:|//))"""
    r"""|(?:url\(\s*["']?\s*(?:https?:|//))|(?:@import)""", re.IGNORECASE)


def network_references(html: str) -> list[str]:
    """Every place in ``html`` that would make the browser fetch from the network."""
    return [m.group(0) for m in _NETWORK.finditer(html)]


def write_report_html(path: Path, html: str) -> Path:
    """Write ``html`` to ``path`` (UTF-8); ``ExotrajError`` if it refers to the network."""
    found = network_references(html)
    if found:
        raise ExotrajError(f"{path}: the page would reach the network ({found[0]!r}); "
                           "report.html must be self-contained")
    path = Path(path)
    path.write_text(html, encoding="utf-8")
    return path
