"""The committed reference report in a real browser (headless Chromium, 1280 px wide):
every image loads, nothing overflows the page horizontally, the console stays clean.

Needs Chromium and its driver (Debian: ``apt-get install chromium chromium-driver``) and
selenium (the ``test`` extra); skipped where they are missing.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import pytest

#: On one pytest-xdist worker: one browser for the module, not one on every worker that
#: gets one of its tests.
pytestmark = pytest.mark.xdist_group("browser")

REPORT = Path(__file__).resolve().parents[2] / "reports" / "index.html"
WIDTH, HEIGHT = 1280, 900


def _binary(name: str) -> str | None:
    return shutil.which(name) or next(
        (p for p in (f"/usr/bin/{name}", f"/usr/lib/chromium/{name}") if Path(p).is_file()), None
    )


@pytest.fixture(scope="module")
def browser():
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed")
    chromium, driver_bin = _binary("chromium"), _binary("chromedriver")
    if chromium is None or driver_bin is None:
        pytest.skip("chromium and chromedriver are not installed")
    profile = tempfile.mkdtemp(prefix="reachpark-chromium-")
    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium
    for flag in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--window-size={WIDTH},{HEIGHT}",
        f"--user-data-dir={profile}",
    ):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=webdriver.ChromeService(driver_bin), options=opts)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture(scope="module")
def page(browser):
    from selenium.webdriver.support.ui import WebDriverWait

    if not REPORT.is_file():
        pytest.skip(f"no reference report at {REPORT.name}")
    browser.get(REPORT.as_uri())
    # lazy images load only once in view, and scrolling past one quickly may never start
    # it: ask for every image at once (the test checks that each loads, not when)
    browser.execute_script("document.querySelectorAll('img').forEach(i => i.loading = 'eager')")
    WebDriverWait(browser, 120).until(  # generous: a loaded machine starves the browser
        lambda d: d.execute_script("return Array.from(document.images).every(i => i.complete)")
    )
    browser.execute_script("window.scrollTo(0, 0);")
    return browser


def test_window_is_1280_px_wide(page):
    assert page.execute_script("return window.innerWidth") == WIDTH


def test_every_image_loaded(page):
    images = page.execute_script(
        "return Array.from(document.images).map(i => [i.getAttribute('src'), i.naturalWidth])"
    )
    assert len(images) >= 20
    broken = [src for src, width in images if width == 0]
    assert not broken, broken


def test_no_horizontal_overflow(page):
    scroll, inner = page.execute_script(
        "return [document.documentElement.scrollWidth, window.innerWidth]"
    )
    assert scroll <= inner
    # and the wide tables scroll inside their own box
    wide = page.execute_script(
        "return Array.from(document.querySelectorAll('.table-wrap'))"
        ".filter(w => w.scrollWidth > w.clientWidth).length"
    )
    assert wide >= 1


def test_console_has_no_error(page):
    errors = [e for e in page.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
    assert not errors, errors
