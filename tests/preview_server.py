"""`animator preview` in a subprocess, for the preview's tests and benchmarks/preview.py.

    with PreviewProcess(path) as server:      # --port 0: the port it prints
        status, headers, body = server.get("/api/storyboard")
        events = server.events()               # the server-sent events, parsed
        server.stop()                          # Ctrl-C (SIGINT): its exit code

The server is this checkout's (`python -m animator` with the repository on PYTHONPATH).
"""
from __future__ import annotations

import http.client
import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from urllib.parse import urlsplit

ROOT = Path(__file__).resolve().parents[1]
#: The first frame compiles the renderer's kernels when their cache is empty.
FIRST_FRAME_TIMEOUT = 300.0


class PreviewProcess:
    """`python -m animator preview PATH --port 0 --no-browser [ARGS]`, running."""

    def __init__(self, storyboard: str | os.PathLike, *args: str, cwd: Path = ROOT,
                 start_timeout: float = 120.0):
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + [p for p in (
            env.get("PYTHONPATH") or "").split(os.pathsep) if p])
        command = [sys.executable, "-u", "-m", "animator", "preview", str(storyboard),
                   "--port", "0", "--no-browser", *args]
        self.process = subprocess.Popen(command, cwd=cwd, env=env, stdin=subprocess.DEVNULL,
                                        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                        text=True)
        self.stdout: list[str] = []
        self.stderr: list[str] = []
        self._lines: queue.Queue = queue.Queue()
        threading.Thread(target=self._read, args=(self.process.stdout, self.stdout, True),
                         daemon=True).start()
        threading.Thread(target=self._read, args=(self.process.stderr, self.stderr, False),
                         daemon=True).start()
        try:
            first = self._lines.get(timeout=start_timeout)
        except queue.Empty:
            self.kill()
            raise RuntimeError(f"animator preview printed nothing in {start_timeout} s; "
                               f"stderr: {''.join(self.stderr)}") from None
        if first is None or not first.startswith("preview: http://"):
            self.process.wait(timeout=30)
            raise RuntimeError(f"animator preview did not start: {first!r}; stderr: "
                               f"{''.join(self.stderr)}")
        self.first_line = first
        self.url = first.removeprefix("preview: ").strip()
        parts = urlsplit(self.url)
        self.host, self.port = parts.hostname, parts.port

    def _read(self, stream, lines: list[str], announce: bool) -> None:
        for line in stream:
            lines.append(line)
            if announce:
                self._lines.put(line)
        if announce:
            self._lines.put(None)

    # ------------------------------------------------------------- requests
    def connection(self, timeout: float = 60.0) -> http.client.HTTPConnection:
        return http.client.HTTPConnection(self.host, self.port, timeout=timeout)

    def get(self, path: str, *, host: str | None = None, headers: dict | None = None,
            timeout: float = 60.0, method: str = "GET"):
        """(status, headers as a dict with lower-case names, body bytes)."""
        conn = self.connection(timeout)
        try:
            conn.putrequest(method, path, skip_host=True, skip_accept_encoding=True)
            conn.putheader("Host", host if host is not None else f"{self.host}:{self.port}")
            for name, value in (headers or {}).items():
                conn.putheader(name, value)
            conn.endheaders()
            response = conn.getresponse()
            body = response.read()
            return response.status, {k.lower(): v for k, v in response.getheaders()}, body
        finally:
            conn.close()

    def json(self, path: str, **kwargs):
        status, headers, body = self.get(path, **kwargs)
        assert status == 200, (status, body)
        return json.loads(body)

    def wait_until_drawing(self, timeout: float = FIRST_FRAME_TIMEOUT) -> None:
        """Block until a frame comes back (the kernels compiled or loaded)."""
        status, _, body = self.get("/api/frame?frame=0", timeout=timeout)
        assert status == 200, body

    def events(self, timeout: float = 10.0) -> "EventStream":
        return EventStream(self, timeout)

    # ------------------------------------------------------------- stopping
    def stop(self, sig: int = signal.SIGINT, timeout: float = 30.0) -> int:
        """Send `sig` (Ctrl-C by default) and wait: the exit code."""
        if self.process.poll() is None:
            self.process.send_signal(sig)
        try:
            return self.process.wait(timeout=timeout)
        finally:
            self.kill()

    def kill(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait(timeout=30)

    def __enter__(self) -> "PreviewProcess":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


class EventStream:
    """GET /api/events, read one event at a time: (name, data as parsed JSON)."""

    def __init__(self, server: PreviewProcess, timeout: float):
        self.conn = server.connection(timeout)
        self.conn.putrequest("GET", "/api/events", skip_host=True)
        self.conn.putheader("Host", f"{server.host}:{server.port}")
        self.conn.endheaders()
        self.sock = self.conn.sock  # the response owns it once read (Connection: close)
        self.response = self.conn.getresponse()
        assert self.response.status == 200
        self.content_type = self.response.getheader("Content-Type")

    def next(self, timeout: float = 10.0) -> tuple[str, dict]:
        """The next event (comments and retry lines skipped); TimeoutError if none."""
        self.sock.settimeout(timeout)
        deadline = time.monotonic() + timeout
        name, data = "message", []
        while True:
            if time.monotonic() > deadline:
                raise TimeoutError("no event")
            try:
                raw = self.response.fp.readline()
            except OSError as error:  # socket.timeout
                raise TimeoutError("no event") from error
            if not raw:
                raise EOFError("the event stream ended")
            line = raw.decode().rstrip("\n")
            if line == "":
                if data:
                    return name, json.loads("\n".join(data))
                name = "message"
                continue
            if line.startswith(":"):
                continue
            field, _, value = line.partition(":")
            value = value[1:] if value.startswith(" ") else value
            if field == "event":
                name = value
            elif field == "data":
                data.append(value)

    def close(self) -> None:
        self.response.close()
        self.conn.close()
