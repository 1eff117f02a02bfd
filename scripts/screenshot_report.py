"""Make docs/report.png: the report.html of ``exotraj plan --exercise sit_to_stand``, shown in
headless Chromium (``headless_chromium.py``) with the slider in the lift-off phase.

    python scripts/screenshot_report.py [--out docs/report.png] [--page FOLDER/report.html]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

from headless_chromium import browser_missing, start_chromium  # noqa: E402


def _page(given: Path | None, work: Path) -> Path:
    if given is not None:
        return given
    from exotraj.cli import main

    code = main(["plan", "--exercise", "sit_to_stand", "--out", str(work / "sit_to_stand")])
    if code != 0:
        raise SystemExit(f"exotraj plan failed (exit {code})")
    return work / "sit_to_stand" / "report.html"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=HERE.parent / "docs" / "report.png")
    parser.add_argument("--page", type=Path, default=None, help="an existing report.html")
    parser.add_argument("--time-s", type=float, default=1.6, help="where to put the slider")
    args = parser.parse_args()
    missing = browser_missing()
    if missing:
        print(f"screenshot_report: {missing}", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as work:
        page = _page(args.page, Path(work))
        driver = start_chromium(1100, 1250)
        try:
            driver.get(page.resolve().as_uri())
            driver.execute_script(
                "var s = document.querySelector('.slider');"
                "var d = JSON.parse(document.querySelector('script.view-data').textContent);"
                "var k = 0; while (k < d.t.length - 1 && d.t[k] < arguments[0]) { k++; }"
                "s.value = String(k); s.dispatchEvent(new Event('input'));", args.time_s)
            args.out.parent.mkdir(parents=True, exist_ok=True)
            driver.save_screenshot(str(args.out))
        finally:
            driver.quit()
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
