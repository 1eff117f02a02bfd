"""report.html in a real browser (headless Chromium through Selenium): it loads offline with no
console error and no network request, the slider and Play move the figure, the phase labels
follow the motion, the torques show in N m/kg; ``check --report`` of the whole gate links
every exercise to its view. Skipped, with the reason, where no browser can run."""

from __future__ import annotations

import importlib.util
import json
import time
from pathlib import Path

import pytest

from exotraj.model import Exoskeleton
from exotraj.protocol import find_exercise, list_exercises, load_protocol
from tests import cache

pytestmark = pytest.mark.acceptance

ROOT = Path(__file__).resolve().parents[3]


def _chromium_module():
    spec = importlib.util.spec_from_file_location(
        "headless_chromium", ROOT / "scripts" / "headless_chromium.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def driver():
    chromium = _chromium_module()
    missing = chromium.browser_missing()
    if missing:
        pytest.skip(f"no headless browser: {missing}")
    browser = chromium.start_chromium()
    yield browser
    browser.quit()


def _open(driver, page: Path) -> None:
    driver.get_log("browser")  # drop what an earlier page logged
    driver.get_log("performance")
    driver.get(page.resolve().as_uri())


def _requests(driver) -> list[str]:
    """Every URL the page asked for (Chrome DevTools' Network.requestWillBeSent)."""
    urls = []
    for entry in driver.get_log("performance"):
        message = json.loads(entry["message"])["message"]
        if message["method"] == "Network.requestWillBeSent":
            urls.append(message["params"]["request"]["url"])
    return urls


def _figure(driver) -> list[str]:
    return driver.execute_script(
        "return Array.from(document.querySelectorAll('.stage .limb'))"
        ".map(function (e) { return e.getAttribute('points'); });")


def test_page_loads_offline_without_errors(driver, sit_to_stand):
    page = sit_to_stand / "report.html"
    _open(driver, page)
    assert driver.execute_script("return document.readyState") == "complete"
    errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "WARNING")]
    assert errors == []
    others = [u for u in _requests(driver)
              if not u.startswith("data:") and u != page.resolve().as_uri()]
    assert others == []


def test_slider_moves_the_figure_and_the_phase_labels_follow(driver, sit_to_stand):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    _open(driver, sit_to_stand / "report.html")
    labels = [p.label for p in load_protocol(find_exercise("sit_to_stand"), Exoskeleton()).phases]
    items = driver.find_elements(By.CSS_SELECTOR, "ol.phases li")
    assert [item.text.split(" (")[0] for item in items] == labels
    assert len(labels) == 4
    now = driver.find_element(By.CSS_SELECTOR, ".stage .phase-label")
    assert now.text == labels[0]
    before = _figure(driver)
    slider = driver.find_element(By.CSS_SELECTOR, ".slider")
    slider.send_keys(Keys.END)  # the keyboard, as a person would: to the last sample
    after = _figure(driver)
    assert after != before
    assert now.text == labels[-1]
    assert driver.find_element(By.CSS_SELECTOR, "ol.phases li.now").text.startswith(labels[-1])
    seen = set()
    slider.send_keys(Keys.HOME)
    # Eight samples (0.32 s) a step: each phase (1 s or longer) is passed at least twice.
    for _ in range(int(slider.get_attribute("max")) // 8 + 1):
        seen.add(now.text)
        slider.send_keys(Keys.ARROW_RIGHT * 8)
    assert seen == set(labels)  # every phase label shows as the motion passes it


def test_torques_show_in_newton_metres_per_kg(driver, sit_to_stand):
    from selenium.webdriver.common.by import By

    _open(driver, sit_to_stand / "report.html")
    header = driver.find_element(By.CSS_SELECTOR, ".readout").text
    assert "[N m/kg]" in header and "torque [N m]" in header
    cells = driver.find_elements(By.CSS_SELECTOR, "[data-cell^='perkg:']")
    assert len(cells) == 3
    values = [float(c.text.replace("\u2212", "-")) for c in cells]
    data = json.loads(driver.find_element(By.CSS_SELECTOR, "script.view-data")
                      .get_attribute("textContent"))
    mass_kg = 75.0
    for j, value in enumerate(values):
        assert value == pytest.approx(data["nm"][0][j] / mass_kg, abs=0.006)


def test_play_runs_the_animation(driver, sit_to_stand):
    from selenium.webdriver.common.by import By

    _open(driver, sit_to_stand / "report.html")
    slider = driver.find_element(By.CSS_SELECTOR, ".slider")
    before = _figure(driver)
    driver.find_element(By.CSS_SELECTOR, ".play").click()
    time.sleep(2.5)  # past the 1 s seated rest, which is now exactly still
    assert int(slider.get_attribute("value")) > 0
    assert _figure(driver) != before


def gate_page(out: Path, exercises: tuple[str, ...]) -> int:
    from exotraj.cli import main

    named = [w for name in exercises for w in ("--exercise", name)]
    return main(["check", *named, "--report", str(out)])


def test_gate_page_has_every_exercise(driver, tmp_path):
    from selenium.webdriver.common.by import By

    folder = tmp_path / "gate"
    code = cache.cached_folder(gate_page, folder, ())
    assert code in (0, 1)  # the page is written whatever the verdict
    _open(driver, folder / "report.html")
    assert [e for e in driver.get_log("browser") if e["level"] == "SEVERE"] == []
    links = driver.find_elements(By.CSS_SELECTOR, "table.gate a")
    names = [name for name, _ in list_exercises()]
    text = driver.find_element(By.CSS_SELECTOR, "table.gate").text
    for name in names:
        assert name in text
    for link in links:
        target = link.get_attribute("href").split("#", 1)[1]
        assert driver.find_elements(By.ID, target), target
    sliders = driver.find_elements(By.CSS_SELECTOR, ".slider")
    assert len(sliders) == len(links) >= 1
