"""`animator preview`'s HTTP API, from outside: a server in a subprocess on a free port.

One server (conftest's preview_server, on a copy of storyboards/bounce.yaml that the
reload tests edit and put back) answers most tests; the Ctrl-C and --host test starts
its own.
"""
from __future__ import annotations

import io
import json
import re
import signal
import socket
import time
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import animator
from animator.cli import main
from animator.inspect import explain_data, format_explain
from animator.sheet import panel_storyboard
from preview_server import ROOT, PreviewProcess

BOUNCE = ROOT / "storyboards" / "bounce.yaml"
TEXT = BOUNCE.read_text()
#: the line of `  rubber: {color: tomato, ...}`; its `color` is at column 12
RUBBER_LINE = next(i for i, line in enumerate(TEXT.splitlines(), 1) if "rubber:" in line)


@pytest.fixture
def board(preview_board) -> Path:
    return preview_board


@pytest.fixture
def server(preview_server) -> PreviewProcess:
    return preview_server


def pixels(png: bytes) -> np.ndarray:
    image = Image.open(io.BytesIO(png))
    assert image.format == "PNG" and image.mode == "RGB"
    return np.asarray(image)


def save(path: Path, text: str) -> None:
    """Write the storyboard as an editor saves it, moving the mtime on."""
    path.write_text(text)
    stamp = time.time() + 2
    import os

    os.utime(path, (stamp, stamp))


# ---------------------------------------------------------------- starting up

def test_the_first_line_is_the_address(server):
    assert re.fullmatch(r"preview: http://127\.0\.0\.1:\d+/\n", server.first_line)
    assert server.stdout[0] == server.first_line
    assert server.host == "127.0.0.1" and server.port > 0


def test_the_page_and_its_assets_come_from_the_package(server):
    folder = ROOT / "animator" / "preview" / "static"
    for path, name, kind in [("/", "index.html", "text/html"),
                             ("/preview.js", "preview.js", "text/javascript"),
                             ("/preview.css", "preview.css", "text/css"),
                             ("/favicon.svg", "favicon.svg", "image/svg+xml")]:
        status, headers, body = server.get(path)
        assert status == 200, path
        assert headers["content-type"].startswith(kind)
        assert body == (folder / name).read_bytes()
        assert headers["x-content-type-options"] == "nosniff"
        assert "script-src 'self'" in headers["content-security-policy"]
    page = server.get("/")[2].decode()
    assert '<script src="/preview.js"' in page
    for path in ("/", "/preview.js", "/preview.css"):  # nothing from elsewhere: no CDN
        assert b"http://" not in server.get(path)[2] and b"https://" not in server.get(path)[2]


def test_no_response_allows_other_origins(server):
    for path in ["/", "/preview.js", "/api/storyboard", "/api/frame?frame=3",
                 "/api/curves?track=ball.position", "/api/frame?t=99", "/nothing"]:
        _, headers, _ = server.get(path, headers={"Origin": "http://example.com"})
        assert "access-control-allow-origin" not in headers, path


# ---------------------------------------------------------------- the storyboard

def test_storyboard_describes_the_file(server, board):
    data = server.json("/api/storyboard")
    assert data["size"] == [640, 360] and data["fps"] == 30 and data["duration"] == 4
    assert data["frame_count"] == 121 and data["errors"] == []
    assert [k["time"] for k in data["keyframes"]] == [0, 1.5, 2, 4]
    assert [k["frame"] for k in data["keyframes"]] == [0, 45, 60, 120]
    assert [k["label"] for k in data["keyframes"]] == [
        "the ball is held up high", "it drops and bounces to rest", "a pause",
        "it rolls two units to the right"]
    tl = animator.timeline(animator.load(board))
    assert data["tracks"] == list(tl.tracks)
    assert data["file"] == str(board) and data["title"] == "A ball drops, bounces and rolls"


# ---------------------------------------------------------------- frames

def test_a_frame_is_render_frame_pixel_for_pixel(server, board):
    sb = animator.load(board)
    expected = animator.render_frame(sb, Fraction(3, 2))
    for query in ["t=1.5", "t=1.5s", "t=1500ms", "t=45f", "frame=45"]:
        status, headers, body = server.get(f"/api/frame?{query}")
        assert status == 200 and headers["content-type"] == "image/png", query
        got = pixels(body)
        assert got.shape == (360, 640, 3)
        assert np.array_equal(got, expected), query
    assert headers["animator-time"] == "1.5"


def test_a_frame_is_what_animator_still_writes(server, board, tmp_path, capsys):
    out = tmp_path / "still.png"
    assert main(["still", str(board), "--at", "2.25s", "-o", str(out), "-q"]) == 0
    status, _, body = server.get("/api/frame?t=2.25")
    assert status == 200
    assert np.array_equal(pixels(body), np.asarray(Image.open(out)))


def test_a_narrower_frame_is_render_frame_at_that_size(server, board):
    sb = animator.load(board)
    status, headers, body = server.get("/api/frame?t=0.5&width=320")
    assert status == 200 and headers["animator-size"] == "320x180"
    expected = animator.render_frame(panel_storyboard(sb, (320, 180)), Fraction(1, 2))
    assert np.array_equal(pixels(body), expected)
    # the last frame, at 4 s, and an odd width
    status, headers, body = server.get("/api/frame?frame=120&width=101")
    assert headers["animator-size"] == "101x57"
    assert np.array_equal(pixels(body), animator.render_frame(
        panel_storyboard(sb, (101, 57)), 4))


@pytest.mark.parametrize("query,message", [
    ("t=4.01", "t=4.01 is outside the storyboard, which runs from 0 s to 4 s"),
    ("t=-0.5", "outside the storyboard"),
    ("t=soon", "t= takes a time like 1.5"),
    ("t=nan", "t= takes a time"),
    ("t=1e999999", "t= takes a time"),
    ("t=", "t= takes a time"),
    ("frame=121", "frame=121 is past the last frame, 120"),
    ("frame=1.5", "frame= takes a frame number, got '1.5'"),
    ("frame=-1", "frame= takes a frame number"),
    ("t=1&frame=3", "give t= or frame=, not both"),
    ("", "give the time as t=SECONDS (or frame=N)"),
    ("width=320", "give the time as t=SECONDS"),
    ("t=1&width=0", "width= takes a whole number of pixels from 1 to the output's width, 640"),
    ("t=1&width=641", "from 1 to the output's width, 640; got '641'"),
    ("t=1&width=wide", "width= takes a whole number"),
    ("t=1&t=2", "give t= once, not 2 times"),
    ("t=1&zoom=2", "/api/frame has no parameter 'zoom'; it takes t=, frame=, width=, client= "
                   "and gen="),
    ("t=1&client=a%20b", "client= takes 1 to 64 letters"),
])
def test_bad_frame_requests_get_400_with_a_message(server, query, message):
    status, headers, body = server.get(f"/api/frame?{query}")
    assert status == 400
    assert headers["content-type"] == "application/json"
    assert message in json.loads(body)["error"]


def test_bad_requests_elsewhere_get_400(server):
    status, _, body = server.get("/api/curves?track=ball.positon")
    assert status == 400 and "did you mean 'ball.position'?" in json.loads(body)["error"]
    status, _, body = server.get("/api/curves")
    assert status == 400 and "the animated ones are ball.position" in json.loads(body)["error"]
    status, _, body = server.get("/api/storyboard?x=1")
    assert status == 400 and "has no parameter 'x'; it takes no parameters" in \
        json.loads(body)["error"]
    status, _, body = server.get("/api/explain?track=ball.position&t=9")
    assert status == 400 and "outside the storyboard" in json.loads(body)["error"]


# ---------------------------------------------------------------- curves and explain

def test_curves_are_timeline_sample_at_their_times(server, board):
    tl = animator.timeline(animator.load(board))
    for name in tl.tracks:
        data = server.json(f"/api/curves?track={name}")
        values = tl.sample(name, data["times"])
        assert np.array_equal(np.array(data["values"]), values), name
        assert len(data["speed"]) == len(data["times"])
        assert [k["time"] for k in data["keys"]] == [float(t) for t in tl.keys(name)]
    data = server.json("/api/curves?track=ball.position")
    assert data["channels"] == ["x", "y", "z"] and data["speed_unit"] == "units/s"
    times = np.array(data["times"])
    assert times[0] == 0 and times[-1] == 4 and np.all(np.diff(times) > 0)
    assert set(np.round(np.arange(121) / 30, 12)) <= set(np.round(times, 12))  # every frame
    # at 3 s the ball rolls: the speed is the slope of the samples around it
    i = int(np.flatnonzero(times == 3.0)[0])
    v = np.array(data["values"])
    slope = np.linalg.norm(v[i + 1] - v[i - 1]) / (times[i + 1] - times[i - 1])
    assert data["speed"][i] == pytest.approx(slope, rel=0.02)
    assert data["speed"][i] > 0.5


def test_explain_is_animator_explain(server, board):
    sb = animator.load(board)
    tl = animator.timeline(sb)
    data = server.json("/api/explain?track=ball.position&t=1.25")
    assert data["text"] == format_explain(explain_data(sb, tl, "ball.position", Fraction(5, 4)))
    assert data["where"] == "between" and data["ease"] == "out-bounce"
    assert data["from"]["time"] == 0 and data["to"]["time"] == 1.5
    assert data["to"]["location"].endswith(":35:12")
    assert data["u"] == pytest.approx(0.9392, abs=1e-4)
    assert data["value"] == pytest.approx([-2, 0.621528, 0], abs=1e-6)
    on_key = server.json("/api/explain?track=ball.position&frame=45")
    assert on_key["where"] == "on" and on_key["time"] == 1.5


# ---------------------------------------------------------------- security

@pytest.mark.parametrize("host", ["evil.example:{port}", "127.0.0.1.nip.io:{port}",
                                  "localhost:1", "127.0.0.1", "", "[::1]:{port}"])
def test_a_foreign_host_header_is_refused(server, host):
    for path in ["/", "/api/storyboard", "/api/frame?t=1"]:
        status, _, body = server.get(path, host=host.format(port=server.port))
        assert status == 403, (host, path)
        assert b"refused" in body and b"bounce" not in body


def test_localhost_is_this_server(server):
    for host in (f"localhost:{server.port}", f"LOCALHOST:{server.port}",
                 f"127.0.0.1:{server.port}"):
        assert server.get("/api/storyboard", host=host)[0] == 200


def test_a_cross_site_api_request_is_refused(server):
    status, _, body = server.get("/api/frame?t=1", headers={"Sec-Fetch-Site": "cross-site"})
    assert status == 403 and b"cross-site" in body
    assert server.get("/api/frame?t=1", headers={"Sec-Fetch-Site": "same-origin"})[0] == 200


@pytest.mark.parametrize("path", [
    "/../../../../etc/passwd", "/%2e%2e/%2e%2e/%2e%2e/etc/passwd", "//etc/passwd",
    "/static/preview.js", "/static/../server.py", "/preview.js/../server.py",
    "/animator/preview/server.py", "/server.py", "/index.html", "/api/../preview.js",
    "/api/frame/../../../etc/passwd", "/.%2e/.%2e/etc/passwd", "/preview.js%00.png",
    "/?../../etc/passwd", "/api", "/api/",
])
def test_no_path_reaches_the_file_system(server, path):
    status, _, body = server.get(path)
    assert status == 404, path
    assert b"root:" not in body and b"import" not in body


def test_only_get_is_answered(server):
    for method in ("POST", "PUT", "DELETE", "PATCH", "OPTIONS"):
        status, headers, _ = server.get("/api/frame?t=1", method=method,
                                        headers={"Origin": "http://example.com"})
        assert status == 405 and "access-control-allow-origin" not in headers, method
    assert server.get("/", method="HEAD")[0] == 200


# ---------------------------------------------------------------- live reload

def test_a_save_sends_reload_within_two_seconds_and_the_frame_follows(server, board):
    before = pixels(server.get("/api/frame?t=1")[2])
    events = server.events()
    try:
        name, hello = events.next()
        assert name == "hello" and hello["errors"] == []
        generation = hello["generation"]
        saved = time.monotonic()
        save(board, TEXT.replace("rubber: {color: tomato", "rubber: {color: royalblue"))
        name, data = events.next(timeout=5)
        took = time.monotonic() - saved
        assert name == "reload" and data["generation"] == generation + 1
        assert took <= 2.0, took
        after = pixels(server.get("/api/frame?t=1")[2])
        assert not np.array_equal(before, after)
        assert np.array_equal(after, animator.render_frame(animator.load(board), 1))
        assert server.json("/api/storyboard")["generation"] == generation + 1
    finally:
        save(board, TEXT)
        try:
            assert events.next(timeout=5)[0] == "reload"
        finally:
            events.close()


def test_a_bad_save_is_reported_with_its_line_and_the_last_good_frame_stays(server, board):
    good = server.get("/api/frame?t=1")[2]
    events = server.events()
    try:
        assert events.next()[0] == "hello"
        bad = TEXT.replace("rubber: {color: tomato", "rubber: {colour: tomato")
        save(board, bad)
        name, data = events.next(timeout=5)
        assert name == "error"
        [error] = data["errors"]
        assert error["file"] == str(board) and error["line"] == RUBBER_LINE
        assert error["column"] == 12
        assert "unknown key 'colour'" in error["message"] and "did you mean 'color'?" in \
            error["message"]
        assert error["text"] == f"{board}:{RUBBER_LINE}:12: {error['message']}"
        described = server.json("/api/storyboard")
        assert described["errors"] == [error] and described["size"] == [640, 360]
        assert server.get("/api/frame?t=1")[2] == good  # the last good picture
        # a page opened now hears of it at once
        late = server.events()
        try:
            assert late.next()[1]["errors"] == [error]
            assert late.next()[0] == "error"
        finally:
            late.close()
        save(board, TEXT)
        name, data = events.next(timeout=5)
        assert name == "reload"
        assert server.json("/api/storyboard")["errors"] == []
    finally:
        save(board, TEXT)
        events.close()


def test_the_event_stream_is_text_event_stream(server):
    events = server.events()
    try:
        assert events.content_type.startswith("text/event-stream")
        assert "access-control-allow-origin" not in {
            k.lower() for k, _ in events.response.getheaders()}
    finally:
        events.close()


# ---------------------------------------------------------------- stopping, --host

def _port_is_free(port: int) -> bool:
    """Whether a server can listen on the port again (as the preview's own socket does,
    with SO_REUSEADDR: connections the server closed may linger in TIME_WAIT)."""
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
            s.listen()
        except OSError:
            return False
    return True


def test_another_host_is_warned_about_and_ctrl_c_stops_it_with_exit_0_freeing_the_port():
    with PreviewProcess(BOUNCE, "--host", "0.0.0.0") as server:
        assert server.first_line.startswith("preview: http://127.0.0.1:")
        # listening on every interface, any IP address names it; other names do not
        assert server.get("/api/storyboard", host=f"192.0.2.7:{server.port}")[0] == 200
        assert server.get("/api/storyboard", host=f"evil.example:{server.port}")[0] == 403
        events = server.events()
        assert events.next()[0] == "hello"  # an open stream does not keep it running
        assert not _port_is_free(server.port)
        assert server.stop(signal.SIGINT) == 0
        events.close()
    stderr = "".join(server.stderr)
    assert "warning: the preview listens on 0.0.0.0" in stderr
    assert "Traceback" not in stderr and stderr.rstrip().endswith("preview: stopped")
    assert _port_is_free(server.port)


def test_a_bad_storyboard_stops_it_before_it_listens(write_board, capsys):
    path = write_board("version: 1\noutput: {size: [64, 48], fsp: 10}\n")
    assert main(["preview", str(path), "--no-browser", "--port", "0"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert re.match(rf"{re.escape(str(path))}:2:\d+: unknown key 'fsp'", captured.err)
    assert main(["preview", str(path.with_name("missing.yaml")), "--no-browser"]) == 2
