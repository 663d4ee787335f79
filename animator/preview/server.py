"""The preview's HTTP server: the page's assets, the API, the events; and serve().

The standard library's ThreadingHTTPServer, a thread per connection: the event stream
of each open page holds one thread, waiting; frames are drawn one at a time anyway (the
kernels use every core; animator.preview.gate), so an async server would buy nothing
here, and this one needs no dependency. HTTP/1.1 keep-alive, with Nagle's algorithm off,
so a frame goes out the moment it is encoded.

Security, for a server on the author's machine:
- it listens on 127.0.0.1 unless told otherwise (and then says so on stderr);
- a request whose Host header is not this server (the bound address or localhost, with
  its port) is refused with 403: a web page cannot reach it through DNS rebinding;
- an API request a browser marks as cross-site (Sec-Fetch-Site) is refused with 403;
- no Access-Control-Allow-Origin header is ever sent, so other sites cannot read it;
- only the page's own assets (a fixed table, read from the package) and the API are
  served: no part of a request's path reaches the file system;
- bad parameters, and times outside [0, duration], get 400 with a message.
"""
from __future__ import annotations

import errno
import ipaddress
import json
import os
import queue
import secrets
import signal
import socket
import sys
import threading
import time
import traceback
import webbrowser
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Callable, TextIO
from urllib.parse import urlsplit

from animator.errors import ExternalFailure
from animator.preview import data as api_data
from animator.preview.events import CLOSED, EventHub, message
from animator.preview.gate import RenderGate
from animator.preview.params import (BadRequest, client_of, query, time_of, track_of,
                                     width_of)
from animator.preview.png import encode_png
from animator.preview.project import Project
from animator.preview.watcher import Watcher

DEFAULT_HOST = "127.0.0.1"
#: Tried first when no --port is given; a free port is taken when it is in use.
DEFAULT_PORT = 8750
#: Seconds between the comments that keep an idle event stream open.
KEEPALIVE = 15.0

#: URL path -> (file in static/, content type): everything the page is made of.
ASSETS = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/preview.css": ("preview.css", "text/css; charset=utf-8"),
    "/preview.js": ("preview.js", "text/javascript; charset=utf-8"),
    "/favicon.svg": ("favicon.svg", "image/svg+xml"),
}

SECURITY_HEADERS = (
    ("Cache-Control", "no-store"),
    ("X-Content-Type-Options", "nosniff"),
    ("X-Frame-Options", "DENY"),
    ("Referrer-Policy", "no-referrer"),
    ("Content-Security-Policy",
     "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' blob:; "
     "connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'"),
)


def read_assets() -> dict[str, tuple[bytes, str]]:
    """The page's files, read once from the package."""
    folder = resources.files("animator.preview").joinpath("static")
    return {path: (folder.joinpath(name).read_bytes(), kind)
            for path, (name, kind) in ASSETS.items()}


def _is_ip(name: str) -> bool:
    try:
        ipaddress.ip_address(name)
    except ValueError:
        return False
    return True


def is_loopback(host: str) -> bool:
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def host_allowed(header: str | None, bound: str, port: int) -> bool:
    """Whether a Host header names this server: localhost, 127.0.0.1 or the bound
    address, with the bound port. Listening on every interface (0.0.0.0, ::), any IP
    address is this server too; a DNS name other than localhost never is, which is
    what defeats DNS rebinding."""
    if not header:
        return False
    header = header.strip().lower()
    if header.startswith("["):
        name, _, rest = header[1:].partition("]")
        given_port = rest[1:] if rest.startswith(":") else ""
    else:
        name, _, given_port = header.partition(":")
    if given_port != str(port):
        return False
    bound = bound.lower().strip("[]")
    if name in ("localhost", "127.0.0.1", bound):
        return True
    return bound in ("0.0.0.0", "::", "") and _is_ip(name)


def url_of(host: str, port: int) -> str:
    """The address a browser on this machine opens."""
    if host in ("0.0.0.0", ""):
        host = "127.0.0.1"
    elif host == "::":
        host = "::1"
    if ":" in host:
        host = f"[{host}]"
    return f"http://{host}:{port}/"


class PreviewServer(ThreadingHTTPServer):
    """The HTTP server with what its handlers share."""

    daemon_threads = True  # an open event stream never keeps the process alive

    def __init__(self, address: tuple[str, int], project: Project, *,
                 hub: EventHub | None = None):
        self.address_family = socket.AF_INET6 if ":" in address[0] else socket.AF_INET
        self.project = project
        self.hub = hub or EventHub()
        self.gate = RenderGate()
        self.assets = read_assets()
        self.instance = secrets.token_hex(6)  # a page tells a restarted server by it
        super().__init__(address, Handler)
        self.bound_host = address[0]
        self.port = self.server_address[1]

    def render(self, params: dict[str, str], endpoint: str):
        """(PNG bytes or None when superseded, headers) for a frame request."""
        from animator.api import render_frame

        loaded = self.project.good
        t = time_of(params, loaded, endpoint)
        width = width_of(params, loaded, endpoint)
        client = client_of(params, endpoint)
        tl = self.project.timeline_for(loaded, width)
        started = time.perf_counter()
        with self.gate.turn(client) as mine:
            if not mine:
                return None, {"Animator-Superseded": "1"}
            drawing = time.perf_counter()
            image = render_frame(tl, t)
            drawn = time.perf_counter()
        body = encode_png(image)
        done = time.perf_counter()
        headers = {
            "Animator-Time": repr(float(t)), "Animator-Generation": str(loaded.generation),
            "Animator-Size": f"{image.shape[1]}x{image.shape[0]}",
            # waiting for the turn, drawing, encoding (Server-Timing, milliseconds)
            "Server-Timing": f"wait;dur={1000 * (drawing - started):.2f}, "
                             f"render;dur={1000 * (drawn - drawing):.2f}, "
                             f"png;dur={1000 * (done - drawn):.2f}",
        }
        return body, headers


class Handler(BaseHTTPRequestHandler):
    """One connection: the Host check, then an asset, an API answer or the events."""

    server: PreviewServer
    protocol_version = "HTTP/1.1"
    server_version = "animator-preview"
    sys_version = ""
    disable_nagle_algorithm = True

    # ------------------------------------------------------------- plumbing
    def log_message(self, format: str, *args) -> None:  # noqa: A002 (the base's name)
        pass  # the terminal shows reloads and errors, not every request

    def _send(self, status: int, body: bytes, content_type: str,
              headers: dict[str, str] | None = None) -> None:
        self.send_response(status)
        for name, value in SECURITY_HEADERS:
            self.send_header(name, value)
        if content_type:
            self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        for name, value in (headers or {}).items():
            self.send_header(name, value)
        self.end_headers()
        if self.command != "HEAD" and body:
            self.wfile.write(body)

    def _text(self, status: int, text: str) -> None:
        self._send(status, (text + "\n").encode(), "text/plain; charset=utf-8")

    def _json(self, value, status: int = 200) -> None:
        body = json.dumps(value, allow_nan=False, separators=(",", ":")).encode()
        self._send(status, body, "application/json")

    # ------------------------------------------------------------- requests
    def do_GET(self) -> None:
        self._handle()

    def do_HEAD(self) -> None:
        self._handle()

    def _refuse(self, verb: str) -> None:
        self._text(405, f"animator preview answers GET (and HEAD) only, not {verb}")

    def do_POST(self) -> None:
        self._refuse("POST")

    def do_PUT(self) -> None:
        self._refuse("PUT")

    def do_DELETE(self) -> None:
        self._refuse("DELETE")

    def do_PATCH(self) -> None:
        self._refuse("PATCH")

    def do_OPTIONS(self) -> None:  # a CORS preflight gets no Access-Control-* either
        self._refuse("OPTIONS")

    def _handle(self) -> None:
        server = self.server
        host = self.headers.get("Host")
        if not host_allowed(host, server.bound_host, server.port):
            shown = url_of(server.bound_host, server.port)
            self._text(403, f"animator preview: refused: the Host header {host!r} is not "
                            f"this server ({shown}, or localhost:{server.port})")
            return
        parts = urlsplit(self.path)
        path = parts.path
        if path in server.assets and not parts.query:
            body, kind = server.assets[path]
            self._send(200, body, kind)
            return
        route = API.get(path)
        if route is None:
            self._text(404, f"animator preview: no such page or API: {path[:200]}")
            return
        site = self.headers.get("Sec-Fetch-Site")
        if site is not None and site not in ("same-origin", "none"):
            self._json({"error": f"refused: a {site} request"}, 403)
            return
        try:
            route(self, parts.query, path)
        except BadRequest as error:
            self._json({"error": str(error)}, 400)
        except (BrokenPipeError, ConnectionResetError):
            self.close_connection = True
        except Exception as error:  # a bug in animator: answer, and show it in the terminal
            traceback.print_exc(file=sys.stderr)
            self._json({"error": f"internal error (a bug in animator): {error}"}, 500)

    # ------------------------------------------------------------- the API
    def _storyboard(self, text: str, endpoint: str) -> None:
        query(text, (), endpoint)
        project = self.server.project
        self._json(api_data.storyboard_data(project.good, project.errors))

    def _frame(self, text: str, endpoint: str) -> None:
        params = query(text, ("t", "frame", "width", "client", "gen"), endpoint)
        body, headers = self.server.render(params, endpoint)
        if body is None:  # a newer request of this client took its place
            self._send(204, b"", "", headers)
        else:
            self._send(200, body, "image/png", headers)

    def _curves(self, text: str, endpoint: str) -> None:
        params = query(text, ("track", "gen"), endpoint)
        loaded = self.server.project.good
        name = track_of(params, loaded, endpoint)
        self._json(api_data.curves_data(loaded.timeline, name))

    def _explain(self, text: str, endpoint: str) -> None:
        params = query(text, ("track", "t", "frame"), endpoint)
        loaded = self.server.project.good
        name = track_of(params, loaded, endpoint)
        t = time_of(params, loaded, endpoint)
        self._json(api_data.explain_json(loaded, name, t))

    def _events(self, text: str, endpoint: str) -> None:
        query(text, (), endpoint)
        server = self.server
        self.send_response(200)
        for name, value in SECURITY_HEADERS:
            self.send_header(name, value)
        self.send_header("Content-Type", "text/event-stream; charset=utf-8")
        self.send_header("Connection", "close")  # the stream ends when the connection does
        self.end_headers()
        self.close_connection = True
        if self.command == "HEAD":
            return
        with server.hub.subscribe() as stream:
            project = server.project
            errors = list(project.errors)
            self.wfile.write(b"retry: 1000\n\n" + message(
                "hello", {"generation": project.good.generation, "errors": errors,
                          "instance": server.instance}))
            if errors:
                self.wfile.write(message("error", {"errors": errors,
                                                   "generation": project.good.generation}))
            while True:
                try:
                    item = stream.get(timeout=KEEPALIVE)
                except queue.Empty:
                    self.wfile.write(b": keep-alive\n\n")
                    continue
                if item is CLOSED:
                    return
                event, payload, ident = item
                self.wfile.write(message(event, payload, ident))


API: dict[str, Callable[[Handler, str, str], None]] = {
    "/api/storyboard": Handler._storyboard,
    "/api/frame": Handler._frame,
    "/api/curves": Handler._curves,
    "/api/explain": Handler._explain,
    "/api/events": Handler._events,
}


def bind(project: Project, host: str, port: int | None,
         hub: EventHub | None = None) -> PreviewServer:
    """The server listening on host:port (port None: DEFAULT_PORT, or any free port
    when that one is taken; 0: any free port)."""
    try:
        return PreviewServer((host, DEFAULT_PORT if port is None else port), project,
                             hub=hub)
    except OSError as error:
        if port is None and error.errno == errno.EADDRINUSE:
            return bind(project, host, 0, hub)
        if error.errno == errno.EADDRINUSE:
            raise ExternalFailure(f"port {port} on {host} is in use; choose another with "
                                  "--port N (or leave --port out: a free one is found)") from None
        raise ExternalFailure(f"cannot listen on {host}:{port}: "
                              f"{error.strerror or error}") from None


def _warm_up(server: PreviewServer) -> None:
    """Draw frame 0 once, so the kernels are compiled (or loaded from their cache)
    before the page asks for its first frame."""
    try:
        server.render({"frame": "0"}, "warm-up")
    except Exception:  # the page's own request will show whatever this was
        pass


def serve(path: str, *, host: str = DEFAULT_HOST, port: int | None = None,
          open_browser: bool = True, out: TextIO | None = None,
          err: TextIO | None = None) -> int:
    """Serve the preview of the storyboard at `path` until Ctrl-C (or SIGTERM).

    Prints `preview: URL` as the first line on `out`; a bad storyboard raises its
    StoryboardError before anything listens. Returns 0 once stopped, the port released.
    """
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    project = Project(path)
    project.load()
    watcher = Watcher(project, EventHub(), out=err)  # the files as loaded, from now on
    server = bind(project, host, port, watcher.hub)
    url = url_of(host, server.port)
    print(f"preview: {url}", file=out, flush=True)
    if not is_loopback(host):
        print(f"animator: warning: the preview listens on {host}, port {server.port}: "
              "anyone who can reach this machine there can see the storyboard's pictures "
              "and curves (leave out --host to keep it on 127.0.0.1)", file=err, flush=True)
    watcher.start()
    threading.Thread(target=_warm_up, args=(server,), daemon=True,
                     name="animator-preview-warm-up").start()
    print(f"watching {path} and its files for changes (Ctrl-C to stop)", file=err, flush=True)
    if open_browser and _graphical():
        threading.Thread(target=webbrowser.open, args=(url,), daemon=True).start()
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        server.serve_forever(poll_interval=0.25)
    except KeyboardInterrupt:
        pass
    finally:
        watcher.stop()
        server.hub.close()
        server.server_close()
        server.gate.wait_idle(5.0)  # a frame being drawn: let its kernels finish
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    print("preview: stopped", file=err, flush=True)
    return 0


def _graphical() -> bool:
    """Whether a browser can open a window here: on Linux and the BSDs only with a
    display (without one, Python's webbrowser would start a text browser in this very
    terminal)."""
    if sys.platform.startswith(("linux", "freebsd", "openbsd", "netbsd")):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt
