"""Chromium for the preview's browser tests (tests/test_preview_page.py) and
benchmarks/preview.py: Debian's chromium, driven by Playwright's Python package. No
browser is downloaded (never `playwright install`): Playwright starts the one found.

The browser is $ANIMATOR_CHROMIUM if set, else `chromium` on PATH, else
/usr/bin/chromium. Without it (or without Playwright) the browser tests skip, saying
how to enable them; with ANIMATOR_REQUIRE_BROWSER=1 in the environment (CI sets it)
they fail instead.
"""
from __future__ import annotations

import base64
import io
import os
import shutil
from pathlib import Path

import numpy as np

REQUIRE = "ANIMATOR_REQUIRE_BROWSER"
HOW = ("to run them: apt-get install chromium (or set ANIMATOR_CHROMIUM to a Chromium "
       "binary) and pip install playwright (the Python package only); "
       f"{REQUIRE}=1 makes a missing browser a failure")
#: Headless, and quiet on a machine with no network: without the background-networking
#: flags Chromium keeps trying (and failing) to reach its services.
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run",
         "--disable-dev-shm-usage", "--disable-default-apps", "--mute-audio"]


def chromium_path() -> str | None:
    """Where Chromium is: $ANIMATOR_CHROMIUM, `chromium` on PATH, /usr/bin/chromium."""
    given = os.environ.get("ANIMATOR_CHROMIUM")
    if given:
        return given if Path(given).is_file() else None
    for name in ("chromium", "chromium-browser"):
        found = shutil.which(name)
        if found:
            return found
    return "/usr/bin/chromium" if Path("/usr/bin/chromium").is_file() else None


def unavailable() -> str | None:
    """Why the browser tests cannot run here, or None."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright's Python package is not installed"
    if chromium_path() is None:
        given = os.environ.get("ANIMATOR_CHROMIUM")
        return (f"ANIMATOR_CHROMIUM={given} is not a file" if given else
                "no Chromium found (chromium on PATH, /usr/bin/chromium)")
    return None


def required() -> bool:
    return os.environ.get(REQUIRE, "") not in ("", "0")


def skip_or_fail() -> None:
    """Skip (or, when required, fail) the calling test when the browser is missing."""
    import pytest

    reason = unavailable()
    if reason is None:
        return
    if required():
        pytest.fail(f"{reason}; {REQUIRE} is set, so the browser tests must run ({HOW})")
    pytest.skip(f"browser tests: {reason}; {HOW}")


def launch(playwright):
    """Chromium, headless, as this machine needs it."""
    return playwright.chromium.launch(executable_path=chromium_path(), headless=True,
                                      args=FLAGS)


def canvas_pixels(page) -> np.ndarray:
    """The frame canvas's pixels, (H, W, 3) uint8 (read through a lossless PNG)."""
    from PIL import Image

    url = page.evaluate("preview.pixels()")
    data = base64.b64decode(url.split(",", 1)[1])
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))


def until(page, expression: str, arg=None, timeout: float = 30_000) -> None:
    """Poll `expression` (a JavaScript function of `arg`) until it is truthy.

    Playwright's wait_for_function evaluates its predicate with eval, which the page's
    Content-Security-Policy refuses (as it should); page.evaluate is not subject to it."""
    import time

    deadline = time.monotonic() + timeout / 1000
    while True:
        if page.evaluate(expression, arg):
            return
        if time.monotonic() > deadline:
            raise TimeoutError(f"timed out after {timeout / 1000:g} s waiting for {expression}")
        page.wait_for_timeout(15)


THUMBNAILS_LOADED = ("() => [...document.querySelectorAll('.thumb img')]"
                     ".every(i => i.complete && i.naturalWidth)")


def wait_for_paint(page, frame: int | None = None, timeout: float = 60_000) -> None:
    """Until the frame `frame` (or any) is on the canvas and painted."""
    until(page, """(frame) => {
            const s = window.preview && preview.state();
            const last = s && preview.paints[preview.paints.length - 1];
            return !!(s && s.shown && (frame === null || s.shown.frame === frame) &&
                      last && last.seq === s.shown.seq && last.paintedAt !== null);
        }""", frame, timeout)
