"""A one-line terminal progress bar for rendering and encoding frames.

On a terminal it redraws a single line in place (``\\r``), at most about ten times a
second, so that printing it never slows the render down; anywhere else (a pipe, a log
file, CI) it is silent by default, because a stream of carriage returns is noise there.
"""
from __future__ import annotations

import math
import sys
import time
from types import TracebackType
from typing import Callable, TextIO

#: The shortest time between two redraws, in seconds (about ten redraws a second).
REDRAW_INTERVAL = 0.1
BAR_WIDTH = 20
#: What a terminal is told while numba compiles the renderer's kernels: the first run
#: after installing (or after animator changed), and the first run of a storyboard that
#: uses what none before it did (shadows, textures, point lights, transparency,
#: another shading model: the kernels are compiled for what a frame uses), some seconds
#: to half a minute on two cores.
COMPILING = "compiling the renderer, first run only for this kind of scene"


def _is_terminal(stream: TextIO) -> bool:
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty()) if callable(isatty) else False
    except (OSError, ValueError):  # closed or detached streams
        return False


def format_duration(seconds: float) -> str:
    """Seconds as ``m:ss``, or ``h:mm:ss`` from an hour on (rounded up, never negative)."""
    total = max(0, math.ceil(seconds))
    hours, rest = divmod(total, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes}:{secs:02d}"


class Progress:
    """Counts finished frames and shows ``[####....] done/total frames  fps  ETA``.

    The rate (and so the ETA) counts only the frames finished after the first update:
    the first frame of a run carries the start-up (and, on a first run, a minute of
    compiling), and a resumed render's first update is the chunks found finished. Until
    a second update there is no rate: ``ETA estimating``.

    ``enabled=None`` means: on only if ``stream`` is a terminal. When disabled it writes
    nothing at all, not even the final newline. ``clock`` is for tests.
    """

    def __init__(
        self,
        total: int,
        enabled: bool | None = None,
        stream: TextIO | None = None,
        *,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if total < 0:
            raise ValueError(f"Progress total must be 0 or more, not {total}")
        # sys.stderr is looked up now, not at import, so redirected streams are honoured.
        self.stream: TextIO = sys.stderr if stream is None else stream
        self.total = int(total)
        self.enabled = _is_terminal(self.stream) if enabled is None else bool(enabled)
        self.done = 0
        self._clock = clock
        self._start = clock()
        self._last_draw = -math.inf
        self._last_len = 0
        self._closed = False
        self._first: tuple[float, int] | None = None  # (time, frames done) at update 1

    def update(self, n: int = 1) -> None:
        """Record ``n`` more finished frames; redraws if enough time has passed."""
        self.done += n
        if self._first is None:
            self._first = (self._clock(), self.done)
        if not self.enabled or self._closed:
            return
        now = self._clock()
        if now - self._last_draw >= REDRAW_INTERVAL:
            self._draw(now)

    def line(self, now: float | None = None) -> str:
        """The text of the bar as it would be drawn now (without ``\\r``)."""
        now = self._clock() if now is None else now
        total = self.total
        fraction = 1.0 if total == 0 else min(max(self.done / total, 0.0), 1.0)
        filled = int(fraction * BAR_WIDTH)
        bar = "#" * filled + "." * (BAR_WIDTH - filled)
        first = self._first
        if first is not None and self.done > first[1] and now > first[0]:
            fps = (self.done - first[1]) / (now - first[0])
            rate = f"{fps:.1f} fps"
            eta = f"ETA {format_duration(max(total - self.done, 0) / fps)}"
        else:
            rate, eta = "-- fps", "ETA estimating"
        return f"[{bar}] {self.done}/{total} frames  {rate}  {eta}"

    def _draw(self, now: float) -> None:
        text = self.line(now)
        # Pad with spaces so a shorter line fully covers the previous one.
        pad = " " * max(self._last_len - len(text), 0)
        self.stream.write("\r" + text + pad)
        self.stream.flush()
        self._last_len = len(text)
        self._last_draw = now

    def close(self) -> None:
        """Draw the final state and end the line. Safe to call more than once."""
        if self._closed:
            return
        self._closed = True
        if self.enabled:
            self._draw(self._clock())
            self.stream.write("\n")
            self.stream.flush()

    def __enter__(self) -> Progress:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
