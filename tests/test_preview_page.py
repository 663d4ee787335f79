"""The preview page in a real Chromium (tests/preview_browser.py): it loads cleanly,
scrubbing shows the server's frame pixel for pixel, the keys step and jump, space plays
in real time, key marks, thumbnails and curves jump, explain follows the pointer, a bad
save shows its error over the last picture, and a narrow window still fits.

One server (conftest's preview_server, shared with the API tests) and one browser page
serve every test in this file, in order.
"""
from __future__ import annotations

import io
import json
import os
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from preview_browser import (THUMBNAILS_LOADED, canvas_pixels, launch, skip_or_fail, until,
                             wait_for_paint)
from preview_server import ROOT

pytestmark = pytest.mark.browser

BOUNCE = ROOT / "storyboards" / "bounce.yaml"
TEXT = BOUNCE.read_text()


def save(path: Path, text: str) -> None:
    path.write_text(text)
    stamp = time.time() + 2
    os.utime(path, (stamp, stamp))


@pytest.fixture(scope="module")
def board(preview_board) -> Path:
    return preview_board


@pytest.fixture(scope="module")
def server(request):
    skip_or_fail()  # before the server starts: skipping costs nothing
    return request.getfixturevalue("preview_server")


@pytest.fixture(scope="module")
def browser():
    skip_or_fail()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        chromium = launch(playwright)
        yield chromium
        chromium.close()


@pytest.fixture(scope="module")
def page(server, browser):
    context = browser.new_context(viewport={"width": 1400, "height": 950},
                                  device_scale_factor=1)
    page = context.new_page()
    page.console_errors = []
    page.on("console", lambda m: m.type == "error" and page.console_errors.append(m.text))
    page.on("pageerror", lambda e: page.console_errors.append(str(e)))
    page.goto(server.url)
    until(page, "() => window.preview && preview.state().curvesDrawn === 4",
                           timeout=60_000)
    wait_for_paint(page, 0)
    yield page
    context.close()


def state(page) -> dict:
    return page.evaluate("preview.state()")


def served(server, query: str) -> np.ndarray:
    status, _, body = server.get(f"/api/frame?{query}")
    assert status == 200, body
    return np.asarray(Image.open(io.BytesIO(body)))


def track_x(page, t: float) -> tuple[float, float]:
    box = page.locator("#track").bounding_box()
    return box["x"] + box["width"] * t / 4.0, box["y"] + box["height"] / 2


def test_the_page_loads_with_no_console_errors(page):
    until(page, THUMBNAILS_LOADED, timeout=60_000)
    assert page.console_errors == []
    assert page.evaluate("preview.errors") == []
    assert page.title() == "A ball drops, bounces and rolls · animator preview"
    assert page.locator(".mark").count() == 4 and page.locator(".thumb").count() == 4
    assert page.locator("#error").is_hidden()


def test_dragging_the_playhead_to_1_5_s_shows_the_frame_the_api_gives(page, server):
    page.select_option("#size", "1")  # 100 %: the output's size
    wait_for_paint(page, 0)
    start, y = track_x(page, 0)
    end, _ = track_x(page, 1.5)
    page.mouse.move(start + 1, y)
    page.mouse.down()
    page.mouse.move((start + end) / 2, y, steps=5)
    page.mouse.move(end, y, steps=5)
    page.mouse.up()
    wait_for_paint(page, 45)
    assert state(page)["time"] == 1.5
    got = canvas_pixels(page)
    assert got.shape == (360, 640, 3)
    assert np.array_equal(got, served(server, "t=1.5"))
    assert "1.5 s · frame 45 of 120" in page.locator("#clock").inner_text()


def test_the_arrow_keys_step_a_frame_and_shift_jumps_to_key_frames(page):
    page.evaluate("preview.setTime(1.5)")
    wait_for_paint(page, 45)
    page.keyboard.press("ArrowRight")
    wait_for_paint(page, 46)
    page.keyboard.press("Shift+ArrowRight")
    wait_for_paint(page, 60)  # the key frame at 2 s
    page.keyboard.press("Shift+ArrowRight")
    wait_for_paint(page, 120)
    page.keyboard.press("Shift+ArrowRight")  # no key frame after the last: stays
    page.keyboard.press("ArrowLeft")
    wait_for_paint(page, 119)
    page.keyboard.press("Shift+ArrowLeft")
    wait_for_paint(page, 60)
    page.keyboard.press("Home")
    wait_for_paint(page, 0)
    assert state(page)["time"] == 0


def test_clicking_a_key_frame_mark_jumps_there(page, server):
    mark = page.locator('.mark[data-index="1"]')
    mark.hover()
    assert page.locator("#tooltip").inner_text() == \
        "it drops and bounces to rest · 1.5 s · frame 45"
    mark.click()
    wait_for_paint(page, 45)
    assert state(page)["time"] == 1.5
    assert "current" in mark.get_attribute("class")
    page.locator('.mark[data-index="3"]').click()
    wait_for_paint(page, 120)
    assert np.array_equal(canvas_pixels(page), served(server, "t=4"))


def test_space_plays_in_real_time_at_the_storyboards_fps(page):
    page.keyboard.press("Home")
    wait_for_paint(page, 0)
    page.keyboard.press("Space")
    until(page, "() => preview.state().playing && preview.state().time > 0.2")
    a = page.evaluate("({t: preview.state().time, now: performance.now()})")
    page.wait_for_timeout(2000)
    b = page.evaluate("({t: preview.state().time, now: performance.now(), "
                      "frame: preview.state().shown.frame})")
    page.keyboard.press("Space")
    frames_per_second = (b["t"] - a["t"]) * 30 / ((b["now"] - a["now"]) / 1000)
    assert frames_per_second == pytest.approx(30, rel=0.10)
    # what was painted kept up with the clock (frames may be dropped, never late)
    assert b["frame"] is not None and abs(b["frame"] - b["t"] * 30) <= 6
    until(page, "() => !preview.state().playing")
    played = page.locator("#fps").inner_text()
    assert played.startswith("played ") and played.endswith(" / 30 fps")
    assert float(played.split()[1]) > 5


def test_the_sheet_strip_jumps_to_its_key_frame(page):
    page.locator('.thumb[data-index="2"]').click()
    wait_for_paint(page, 60)
    assert state(page)["time"] == 2


def test_explain_follows_the_pointer_and_a_click_on_a_curve_jumps(page, server):
    plot = page.locator('.curve[data-track="ball.position"] .plot.value')
    box = plot.bounding_box()
    # the plot's time axis: 4 px of padding each side
    x = box["x"] + 4 + (box["width"] - 8) * 1.0 / 4.0
    page.mouse.move(x, box["y"] + box["height"] / 2)
    until(page, "() => document.querySelector('#explain-text').textContent"
                ".startsWith('ball.position at 1 s')")
    text = page.locator("#explain-text").inner_text()
    assert "between key 1 at 0 s" in text and "ease out-bounce" in text
    status, _, body = server.get("/api/explain?track=ball.position&frame=30")
    assert text == json.loads(body)["text"]
    page.mouse.click(x, box["y"] + box["height"] / 2)
    wait_for_paint(page, 30)
    assert state(page)["time"] == 1


def test_a_bad_save_shows_the_error_over_the_last_picture_and_a_good_one_clears_it(
        page, server, board):
    page.evaluate("preview.setTime(1)")
    wait_for_paint(page, 30)
    before = canvas_pixels(page)
    generation = state(page)["generation"]
    try:
        save(board, TEXT.replace("rubber: {color: tomato", "rubber: {colour: tomato"))
        page.wait_for_selector("#error", state="visible", timeout=10_000)
        line = next(i for i, text in enumerate(TEXT.splitlines(), 1) if "rubber:" in text)
        shown = page.locator("#error-text").inner_text()
        assert shown.startswith(f"{board}:{line}:12: unknown key 'colour'")
        assert np.array_equal(canvas_pixels(page), before)  # the last good picture
    finally:
        painted = page.evaluate("preview.paints[preview.paints.length - 1].seq")
        save(board, TEXT.replace("rubber: {color: tomato", "rubber: {color: royalblue"))
    try:
        page.wait_for_selector("#error", state="hidden", timeout=10_000)
        until(page, f"() => preview.state().generation === {generation + 1}")
        # the reloaded storyboard's picture: a paint after the last one before the save
        until(page, "(seq) => preview.paints[preview.paints.length - 1].seq > seq", painted,
              timeout=30_000)
        wait_for_paint(page, 30)
        assert state(page)["time"] == 1  # the time is kept
        after = canvas_pixels(page)
        assert not np.array_equal(after, before)
        assert np.array_equal(after, served(server, "frame=30"))
    finally:
        save(board, TEXT)
        until(page, f"() => preview.state().generation === {generation + 2}")


def test_a_narrow_window_fits_the_frame_and_renders_it_smaller(page):
    page.select_option("#size", "fit")
    page.set_viewport_size({"width": 480, "height": 900})
    until(page, "() => preview.state().shown && preview.state().shown.width <= 480",
                           timeout=20_000)
    wait_for_paint(page)
    assert page.evaluate("document.documentElement.scrollWidth") <= 480
    frame = page.locator("#frame").bounding_box()
    assert frame["width"] <= 480 and frame["x"] >= 0
    atlas, stage = page.locator("#atlas").bounding_box(), page.locator("#stage").bounding_box()
    assert atlas["y"] >= stage["y"] + stage["height"] - 1  # the curves go under the frame
    assert page.console_errors == []


def test_a_transparent_frame_is_shown_over_a_checkerboard_not_over_the_last_one(
        browser, tmp_path, monkeypatch):
    """A transparent storyboard's frames are RGBA: where a frame is clear the page
    shows the sheet's checkerboard, never what the previous frame had there. (The
    test clears the left half of every frame after frame 0 itself, so that the ball
    drawn there at 0 s must vanish.)"""
    import threading

    import animator.api
    from animator.preview.project import Project
    from animator.preview.server import PreviewServer
    from builders import small_board

    path = tmp_path / "clear.yaml"
    path.write_text(small_board(output={"background": "transparent", "file": "c.webm"}))
    real = animator.api.render_frame

    def left_half_clear_after_the_start(storyboard, t):
        image = real(storyboard, t).copy()
        assert image.shape[2] == 4
        if t > 0:
            image[:, : image.shape[1] // 2, 3] = 0
        return image

    monkeypatch.setattr(animator.api, "render_frame", left_half_clear_after_the_start)
    project = Project(path)
    project.load()
    server = PreviewServer(("127.0.0.1", 0), project)
    threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.05},
                     daemon=True).start()
    context = browser.new_context(viewport={"width": 1400, "height": 950},
                                  device_scale_factor=1)
    try:
        page = context.new_page()
        page.goto(f"http://127.0.0.1:{server.port}/")
        until(page, "() => window.preview && preview.state().generation === 1", timeout=60_000)
        page.select_option("#size", "1")
        wait_for_paint(page, 0)
        first = canvas_pixels(page)
        left = first[:, :32]
        assert (left[..., 0] > 150).any()  # the ball reaches into the left half at 0 s
        page.keyboard.press("ArrowRight")
        wait_for_paint(page, 1)
        pixels = canvas_pixels(page)
        assert pixels.shape == first.shape == (48, 64, 3)
        greys = {(236, 236, 236), (206, 206, 206)}
        assert {tuple(p) for p in pixels[:, :32].reshape(-1, 3)} == greys
        # the right half as rendered: the ball where it is opaque, the checkerboard
        # where nothing is drawn
        want = real(project.good.timeline, 0.1)[:, 32:]
        opaque, clear = want[..., 3] == 255, want[..., 3] == 0
        assert opaque.any() and clear.any()
        assert np.array_equal(pixels[:, 32:][opaque], want[..., :3][opaque])
        assert {tuple(p) for p in pixels[:, 32:][clear]} == greys
    finally:
        context.close()
        server.shutdown()
        server.server_close()
