"""One render at a time; per client, the newest request wins.

The renderer's kernels use every core, so frames are drawn one after another: a second
frame drawn at the same time would only make both late. A request takes a ticket
(the order it arrived in) and waits for its turn. A page names itself with `client=`:
while a request of that client waits, a newer request of the same client takes its
place, and the older one gets no turn at all (the server answers it at once, 204). So
a page scrubbing fast has at most one frame being drawn and one waiting, however many
requests it sends, and the one waiting is always the newest. A frame already being
drawn is finished and sent: while the pointer moves, the picture follows it. Requests
without a client (thumbnails, scripts) never replace each other; they wait their turn.

    with gate.turn(client) as mine:
        if not mine:
            ...  # superseded: answer 204
        image = render(...)
"""
from __future__ import annotations

import contextlib
import itertools
import threading
from typing import Iterator


class RenderGate:
    """Lets one render through at a time; an older waiting request of a client that
    has sent a newer one is turned away."""

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._busy = False
        self._tickets = itertools.count(1)
        self._newest: dict[str, int] = {}  # client -> its newest ticket
        self._inside: dict[str, int] = {}  # client -> its requests waiting or drawing
        self.drawn = 0  # turns given
        self.superseded = 0  # requests turned away

    def _ticket(self, client: str | None) -> int:
        with self._cond:
            number = next(self._tickets)
            if client is not None:
                self._newest[client] = number
                self._inside[client] = self._inside.get(client, 0) + 1
                self._cond.notify_all()  # an older waiting request of this client gives way
            return number

    def _out(self, client: str | None) -> None:
        """A request leaves (called with the lock held)."""
        if client is None:
            return
        self._inside[client] -= 1
        if not self._inside[client]:
            del self._inside[client], self._newest[client]

    def _wait(self, client: str | None, number: int) -> bool:
        with self._cond:
            while True:
                if client is not None and self._newest[client] != number:
                    self.superseded += 1
                    self._out(client)
                    return False
                if not self._busy:
                    self._busy = True
                    self.drawn += 1
                    return True
                self._cond.wait()

    def _leave(self, client: str | None) -> None:
        with self._cond:
            self._busy = False
            self._out(client)
            self._cond.notify_all()

    def wait_idle(self, timeout: float) -> bool:
        """Wait (up to `timeout` s) until no frame is being drawn: True if none is."""
        with self._cond:
            return self._cond.wait_for(lambda: not self._busy, timeout)

    @contextlib.contextmanager
    def turn(self, client: str | None) -> Iterator[bool]:
        """True once it is this request's turn (the gate is held until the block
        ends); False at once when a newer request of the same client arrived first."""
        number = self._ticket(client)
        if not self._wait(client, number):
            yield False
            return
        try:
            yield True
        finally:
            self._leave(client)
