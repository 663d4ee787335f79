"""Benchmark: how fast `animator preview`'s page answers, in a real Chromium.

    python benchmarks/preview.py [--scrubs 100] [--play-seconds 6] [--screenshot PATH]

Prints:
- scrub latency: from the pointer event of a scrub on the page's timeline to the new
  frame painted (the page's requestAnimationFrame after it drew the frame), on
  storyboards/bounce.yaml at its 640x360, size 100 %; median and p95 over `--scrubs`
  scrubs, one at a time, each to a frame other than the one shown;
- a fast scrub: the same number of pointer moves 4 ms apart without waiting, how many
  frames were painted (the server draws only the newest waiting request of the page)
  and how long after the last move its frame was painted;
- playback: the frames painted per second while playing storyboards/lecture.yaml at
  1280x720 (size 100 %) for `--play-seconds`, against its 30 fps, and how many due
  frames were dropped.
`--screenshot PATH` also writes the page on bounce.yaml, as docs/preview.png shows it.

The browser is Debian's chromium driven by Playwright (tests/preview_browser.py); the
server runs in its own process (tests/preview_server.py). The machine may be shared:
the load average is printed before and after.
"""
from __future__ import annotations

import argparse
import os
import random
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "tests"))  # the server and browser helpers of the tests

from preview_browser import (FLAGS, THUMBNAILS_LOADED, chromium_path, launch,  # noqa: E402
                             unavailable, until, wait_for_paint)
from preview_server import PreviewProcess  # noqa: E402


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def percentile(values: list[float], share: float) -> float:
    ordered = sorted(values)
    index = min(len(ordered) - 1, max(0, round(share * (len(ordered) - 1))))
    return ordered[index]


def open_page(browser, url: str, width: int = 1400, height: int = 950):
    context = browser.new_context(viewport={"width": width, "height": height},
                                  device_scale_factor=1)
    page = context.new_page()
    page.goto(url)
    until(page, "() => window.preview && preview.state().shown", timeout=120_000)
    return context, page


def track_point(page, t: float, duration: float) -> tuple[float, float]:
    box = page.locator("#track").bounding_box()
    return box["x"] + box["width"] * t / duration, box["y"] + box["height"] / 2


def scrub_latency(browser, scrubs: int) -> None:
    with PreviewProcess(ROOT / "storyboards" / "bounce.yaml") as server:
        server.wait_until_drawing()
        context, page = open_page(browser, server.url)
        page.select_option("#size", "1")
        wait_for_paint(page)
        board = server.json("/api/storyboard")
        fps, duration, count = board["fps"], board["duration"], board["frame_count"]
        rng = random.Random(17)
        x, y = track_point(page, 0, duration)
        page.mouse.move(x + 1, y)
        page.mouse.down()
        wait_for_paint(page, 0)
        current = 0
        latencies = []
        page.evaluate("performance.setResourceTimingBufferSize(20000)")
        measured_from = None
        for i in range(scrubs + 5):  # the first five warm the page and the server
            target = rng.choice([f for f in range(count) if f != current])
            # the middle of the frame's stretch of the timeline
            x, _ = track_point(page, target / fps, duration)
            page.mouse.move(x, y)
            wait_for_paint(page, target)
            record = page.evaluate("preview.paints[preview.paints.length - 1]")
            assert record["kind"] == "scrub" and record["frame"] == target, record
            if i == 4:
                measured_from = page.evaluate("performance.now()")
            if i >= 5:
                latencies.append(record["paintedAt"] - record["eventAt"])
            current = target
        print(f"scrub -> frame painted, bounce.yaml 640x360, {len(latencies)} scrubs: "
              f"median {statistics.median(latencies):.1f} ms, "
              f"p95 {percentile(latencies, 0.95):.1f} ms "
              f"(min {min(latencies):.1f}, max {max(latencies):.1f}; "
              f"{server_timing(page, measured_from, page.evaluate('performance.now()'))})",
              flush=True)

        # a fast scrub: one drag across the whole timeline in `scrubs` pointer moves, as
        # fast as the browser takes them, not waiting for frames
        page.mouse.up()
        x0, _ = track_point(page, 0, duration)
        x1, _ = track_point(page, duration, duration)
        page.mouse.move(x0 + 1, y)
        page.mouse.down()
        wait_for_paint(page, 0)
        before = page.evaluate("preview.state()")
        first_paint = page.evaluate(
            "preview.paints.length ? preview.paints[preview.paints.length - 1].seq : 0")
        started = page.evaluate("performance.now()")
        page.mouse.move(x1, y, steps=scrubs)
        moved = page.evaluate("performance.now()")
        wait_for_paint(page, count - 1)
        after = page.evaluate("preview.state()")
        painted = page.evaluate(f"preview.paints.filter(p => p.seq > {first_paint})")
        page.mouse.up()
        print(f"fast scrub, one drag over the timeline in {scrubs} moves "
              f"({moved - started:.0f} ms): "
              f"{after['requests'] - before['requests']} requests, "
              f"{after['superseded'] - before['superseded']} answered 204 (replaced by a newer "
              f"one), {len(painted)} frames painted; the last frame painted "
              f"{painted[-1]['paintedAt'] - moved:.1f} ms after the last move", flush=True)
        context.close()


def playback(browser, seconds: float) -> None:
    with PreviewProcess(ROOT / "storyboards" / "lecture.yaml") as server:
        server.wait_until_drawing()
        context, page = open_page(browser, server.url, 1700, 1000)
        page.select_option("#size", "1")
        wait_for_paint(page)
        board = server.json("/api/storyboard")
        fps = board["fps"]
        page.keyboard.press("Home")
        wait_for_paint(page, 0)
        page.evaluate("performance.setResourceTimingBufferSize(20000)")
        page.keyboard.press("Space")
        started = page.evaluate("performance.now()")
        page.wait_for_timeout(seconds * 1000)
        ended = page.evaluate("performance.now()")
        result = page.evaluate("preview.state()")
        page.keyboard.press("Space")
        # the first second warms up the request pipeline; count the rest
        window = page.evaluate(
            f"preview.paints.filter(p => p.kind === 'play' && p.drawnAt >= {started + 1000} "
            f"&& p.drawnAt <= {ended})")
        span = (ended - started - 1000) / 1000
        achieved = len(window) / span
        due = round(span * fps)
        size = page.evaluate("[document.querySelector('#frame').width, "
                             "document.querySelector('#frame').height]")
        turnaround = [p["drawnAt"] - p["requestedAt"] for p in window]
        timing = server_timing(page, started + 1000, ended)
        print(f"playback, lecture.yaml {size[0]}x{size[1]} at {board['fps_text']} fps, "
              f"{span:.1f} s counted: {achieved:.1f} frames/s painted ({len(window)} of "
              f"{due} due; {max(0, due - len(window))} dropped); request to drawn: median "
              f"{statistics.median(turnaround):.1f} ms ({timing}); the page showed "
              f"{result['lastFps']:.1f} fps", flush=True)
        context.close()


def server_timing(page, start: float, end: float) -> str:
    """The medians of the frames' Server-Timing parts (waiting for the turn, drawing,
    PNG) for the /api/frame requests that started between `start` and `end`."""
    entries = page.evaluate(
        f"""performance.getEntriesByType('resource').filter(e => e.name.includes('/api/frame')
            && e.startTime >= {start} && e.startTime <= {end})
            .map(e => Object.fromEntries(e.serverTiming.map(s => [s.name, s.duration])))""")
    drawn = [e for e in entries if "render" in e]  # 204s (superseded) carry no timing
    parts = [f"{name} {statistics.median(e[name] for e in drawn):.1f}"
             for name in ("wait", "render", "png") if drawn]
    return "server: " + ", ".join(parts) + " ms" if parts else "no server timing"


def screenshot(browser, path: Path) -> None:
    with PreviewProcess("storyboards/bounce.yaml") as server:  # as the README runs it
        server.wait_until_drawing()
        context, page = open_page(browser, server.url, 1360, 860)
        until(page, "() => preview.state().curvesDrawn === 4", timeout=60_000)
        until(page, THUMBNAILS_LOADED)
        page.evaluate("preview.setTime(1.2)")
        wait_for_paint(page, 36)
        plot = page.locator('.curve[data-track="ball.position"] .plot.value').bounding_box()
        x = plot["x"] + 4 + (plot["width"] - 8) * 1.2 / 4.0
        page.mouse.move(x, plot["y"] + plot["height"] / 2)
        until(page, "() => document.querySelector('#explain').classList.contains('active')")
        page.wait_for_timeout(200)
        page.screenshot(path=str(path))
        context.close()
    print(f"screenshot: {path}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scrubs", type=int, default=100)
    parser.add_argument("--play-seconds", type=float, default=6.0)
    parser.add_argument("--screenshot", type=Path, metavar="PATH",
                        help="also write a screenshot of the page on bounce.yaml")
    parser.add_argument("--skip-latency", action="store_true")
    parser.add_argument("--skip-playback", action="store_true")
    args = parser.parse_args()
    reason = unavailable()
    if reason:
        sys.exit(f"benchmarks/preview.py needs the browser: {reason}")
    from playwright.sync_api import sync_playwright

    print(f"{os.cpu_count()} cores; load {load()}; chromium {chromium_path()} "
          f"({' '.join(FLAGS[:2])} ...)", flush=True)
    with sync_playwright() as playwright:
        browser = launch(playwright)
        try:
            if not args.skip_latency:
                scrub_latency(browser, args.scrubs)
            if not args.skip_playback:
                playback(browser, args.play_seconds)
            if args.screenshot:
                screenshot(browser, args.screenshot)
        finally:
            browser.close()
    print(f"load {load()}", flush=True)


if __name__ == "__main__":
    main()
