"""Headless Chromium through Selenium, as the browser tests and ``screenshot_report.py`` use it.

Debian's ``chromium`` and ``chromium-driver`` (``apt-get install chromium chromium-driver``;
``.ci/run`` installs them) and ``selenium`` (the project's ``test`` extra). The driver is named
explicitly, so Selenium never tries to download one.
"""

from __future__ import annotations

import shutil
from pathlib import Path

__all__ = ["browser_missing", "start_chromium"]

BINARIES = ("chromium", "chromium-browser")
DRIVERS = ("chromedriver", "chromium-driver")


def _which(names: tuple[str, ...]) -> str | None:
    for name in names:
        found = shutil.which(name) or (f"/usr/bin/{name}" if Path(f"/usr/bin/{name}").exists()
                                       else None)
        if found:
            return found
    return None


def browser_missing() -> str | None:
    """Why no headless Chromium can run here (None: it can)."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install -e '.[test]')"
    if _which(BINARIES) is None:
        return "no chromium binary (apt-get install chromium chromium-driver)"
    if _which(DRIVERS) is None:
        return "no chromedriver (apt-get install chromium-driver)"
    return None


def start_chromium(width: int = 1200, height: int = 1600):
    """A headless Chromium WebDriver that records the browser's console and network logs."""
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    options = Options()
    options.binary_location = _which(BINARIES) or "chromium"
    for argument in ("--headless=new", "--no-sandbox", "--disable-gpu",
                     "--disable-dev-shm-usage", f"--window-size={width},{height}",
                     "--hide-scrollbars", "--force-device-scale-factor=1"):
        options.add_argument(argument)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    return webdriver.Chrome(service=Service(_which(DRIVERS) or "chromedriver"), options=options)
