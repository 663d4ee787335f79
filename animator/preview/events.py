"""Server-sent events to every open page: `reload` after a good save, `error` after a
bad one. Each page's event stream reads from its own queue; publishing puts the event
on every queue, so a slow page never holds up the others."""
from __future__ import annotations

import contextlib
import json
import queue
import threading
from typing import Iterator

#: What a stream gets when the server stops.
CLOSED = None


def message(event: str, data: dict, ident: int | None = None) -> bytes:
    """One event in the text/event-stream format."""
    lines = [f"event: {event}"]
    if ident is not None:
        lines.append(f"id: {ident}")
    lines.append(f"data: {json.dumps(data, allow_nan=False)}")
    return ("\n".join(lines) + "\n\n").encode()


class EventHub:
    """Hands every published event to every subscribed stream."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._streams: set[queue.Queue] = set()
        self._next = 1
        self._closed = False

    def publish(self, event: str, data: dict) -> None:
        with self._lock:
            ident, self._next = self._next, self._next + 1
            for stream in self._streams:
                stream.put((event, data, ident))

    @contextlib.contextmanager
    def subscribe(self) -> Iterator[queue.Queue]:
        """A queue of (event, data, id) tuples, CLOSED when the server stops."""
        stream: queue.Queue = queue.Queue()
        with self._lock:
            if self._closed:
                stream.put(CLOSED)
            self._streams.add(stream)
        try:
            yield stream
        finally:
            with self._lock:
                self._streams.discard(stream)

    def close(self) -> None:
        with self._lock:
            self._closed = True
            for stream in self._streams:
                stream.put(CLOSED)

    @property
    def subscribers(self) -> int:
        with self._lock:
            return len(self._streams)
