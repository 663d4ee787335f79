"""One render at a time, newest request wins (animator.preview.gate), on its own and in
the server: while a frame is drawn, of a client's waiting requests only the newest is
drawn; the others are answered 204 at once."""
from __future__ import annotations

import http.client
import threading
import time

import pytest

from animator.preview.gate import RenderGate
from animator.preview.project import Project
from animator.preview.server import PreviewServer, host_allowed
from builders import small_board


def _until(condition, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError("timed out")
        time.sleep(0.005)


def _waiting(gate: RenderGate, client: str) -> int:
    with gate._cond:
        return gate._inside.get(client, 0)


class Request(threading.Thread):
    """A request through the gate that holds its turn until `release` is set."""

    def __init__(self, gate: RenderGate, client: str | None):
        super().__init__(daemon=True)
        self.gate, self.client = gate, client
        self.release = threading.Event()
        self.got: bool | None = None
        self.turn_started = threading.Event()

    def run(self) -> None:
        with self.gate.turn(self.client) as mine:
            self.got = mine
            if mine:
                self.turn_started.set()
                self.release.wait(10)


def test_of_a_clients_waiting_requests_only_the_newest_gets_a_turn():
    gate = RenderGate()
    drawing = Request(gate, "page")
    drawing.start()
    assert drawing.turn_started.wait(5)
    waiting = []
    for n in range(1, 6):  # five more while the first is drawn: each replaces the last
        request = Request(gate, "page")
        request.start()
        waiting.append(request)
        _until(lambda: _waiting(gate, "page") == 2)  # the one drawing and the newest
    for older in waiting[:-1]:
        older.join(5)
        assert older.got is False
    drawing.release.set()
    newest = waiting[-1]
    assert newest.turn_started.wait(5) and newest.got is True
    newest.release.set()
    newest.join(5)
    assert (gate.drawn, gate.superseded) == (2, 4)
    assert gate._newest == {} and gate._inside == {}  # nothing kept for a page that is done


def test_clients_do_not_replace_each_others_requests_and_turns_are_one_at_a_time():
    gate = RenderGate()
    first = Request(gate, "a")
    first.start()
    assert first.turn_started.wait(5)
    others = [Request(gate, "b"), Request(gate, None), Request(gate, None)]
    for request in others:
        request.start()
    _until(lambda: _waiting(gate, "b") == 1)
    time.sleep(0.05)
    assert not any(r.turn_started.is_set() for r in others)  # one turn at a time
    first.release.set()
    for turn in range(1, 4):  # each gets its turn, one after another
        _until(lambda: sum(r.turn_started.is_set() for r in others) == turn)
        time.sleep(0.02)
        drawing = [r for r in others if r.turn_started.is_set() and not r.release.is_set()]
        assert len(drawing) == 1
        drawing[0].release.set()
    for request in others:
        request.join(5)
        assert request.got is True
    assert gate.superseded == 0 and gate.drawn == 4


def test_a_turn_is_given_back_when_the_render_fails():
    gate = RenderGate()
    with pytest.raises(RuntimeError):
        with gate.turn("page") as mine:
            assert mine
            raise RuntimeError("the renderer failed")
    with gate.turn("page") as mine:
        assert mine


@pytest.fixture
def in_process(tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text(small_board())
    project = Project(path)
    project.load()
    server = PreviewServer(("127.0.0.1", 0), project)
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.05},
                              daemon=True)
    thread.start()
    yield server
    server.shutdown()
    server.server_close()


def _get(server: PreviewServer, path: str, out: dict, key) -> None:
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=30)
    conn.request("GET", path)
    response = conn.getresponse()
    out[key] = (response.status, response.read(), response.getheader("Animator-Superseded"))
    conn.close()


def test_the_server_answers_a_replaced_request_204_and_draws_the_newest(in_process):
    server = in_process
    results: dict = {}
    _get(server, "/api/frame?frame=0", results, "warm")  # the kernels, before timing
    assert results["warm"][0] == 200
    held = Request(server.gate, None)  # the renderer is busy drawing something else
    held.start()
    assert held.turn_started.wait(5)
    threads = []
    for n in range(3):  # three requests of one page while the renderer is busy
        before = server.gate._newest.get("page")
        thread = threading.Thread(target=_get, args=(
            server, f"/api/frame?frame={n + 1}&client=page", results, n))
        thread.start()
        threads.append(thread)
        _until(lambda: server.gate._newest.get("page") not in (None, before))  # it waits
    for thread in threads[:2]:
        thread.join(5)
    assert results[0][:1] == (204,) and results[0][1] == b"" and results[0][2] == "1"
    assert results[1][0] == 204
    assert 2 not in results  # the newest waits for its turn
    held.release.set()
    threads[2].join(10)
    status, body, superseded = results[2]
    assert status == 200 and body.startswith(b"\x89PNG") and superseded is None


@pytest.mark.parametrize("header,bound,ok", [
    ("127.0.0.1:8750", "127.0.0.1", True),
    ("localhost:8750", "127.0.0.1", True),
    ("LocalHost:8750", "127.0.0.1", True),
    ("127.0.0.1:8751", "127.0.0.1", False),
    ("127.0.0.1", "127.0.0.1", False),
    ("attacker.example:8750", "127.0.0.1", False),
    ("localhost.attacker.example:8750", "127.0.0.1", False),
    (None, "127.0.0.1", False),
    ("", "127.0.0.1", False),
    ("10.1.2.3:8750", "127.0.0.1", False),
    ("10.1.2.3:8750", "0.0.0.0", True),
    ("[fe80::1]:8750", "::", True),
    ("attacker.example:8750", "0.0.0.0", False),
    ("[::1]:8750", "::1", True),
    ("studio.local:8750", "studio.local", True),
])
def test_the_host_header_must_name_this_server(header, bound, ok):
    assert host_allowed(header, bound, 8750) is ok
