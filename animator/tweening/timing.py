"""Track timing: delay, iterations and direction, as Web Animations defines them.

A track's keys span one iteration, from its first key to its last (duration D). Its
timing options place iterations of that span on the storyboard's clock, with the
Web Animations model (Level 1, "Core animation model: calculating progress"):

    active duration   A = D * iterations           (infinite: never ends)
    active time       a = 0 before `delay` (backwards fill), t - delay while active,
                      A after the last iteration (forwards fill)
    overall progress  P = a / D
    simple progress   s = P mod 1, except s = 1 where a = A > 0 and P mod 1 == 0
                      (the end of the last iteration)
    current iteration i = floor(P), minus 1 where s = 1
    directed progress s, or 1 - s when the iteration plays in reverse:
                      reverse: always; alternate: odd i; alternate-reverse: even i

and the time on the keys' own clock is first + directed progress * D. So at a
boundary between two iterations the next one has begun (s = 0), and after a
fractional last iteration its end value holds. `loop: cycle` is iterations: infinite,
`loop: ping-pong` adds direction: alternate (`timing_of`).

Times are exact Fractions where they can be (`local_exact`); `local_float` is the same
mapping vectorised over float64 times, with a time within SNAP of an iteration
boundary counted as on it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

#: A float time this close (in seconds) to an iteration boundary is on it.
SNAP = 1e-9


@dataclass(frozen=True)
class Timing:
    """When a track's keys play: after `delay`, `iterations` times (math.inf: forever;
    fractions allowed), each forwards or backwards as `direction` says."""

    delay: Fraction = Fraction(0)
    iterations: Fraction | float = Fraction(1)
    direction: str = "normal"

    @property
    def plain(self) -> bool:
        """No delay, one iteration, forwards: the keys' clock is the storyboard's."""
        return self.delay == 0 and self.iterations == 1 and self.direction == "normal"

    @property
    def repeats(self) -> bool:
        """The keys play more than once in one direction (their curve should be
        cycle-aware at the seam, as Blender's is under a Cycles modifier)."""
        return self.iterations > 1 and self.direction in ("normal", "reverse")

    def _reversed(self, iteration: float) -> bool:
        if self.direction == "reverse":
            return True
        if self.direction == "alternate":
            return iteration % 2 == 1
        if self.direction == "alternate-reverse":
            return iteration % 2 == 0
        return False

    def phase(self, t: Fraction, span: Fraction) -> tuple[Fraction, int, bool]:
        """(directed progress in [0, 1], current iteration from 0, reversed?) at t,
        exactly, for keys lasting `span` > 0."""
        active_end = None if math.isinf(self.iterations) else span * Fraction(self.iterations)
        active = t - self.delay
        if active < 0:
            active = Fraction(0)
        elif active_end is not None and active > active_end:
            active = active_end
        overall = active / span
        iteration = math.floor(overall)
        simple = overall - iteration
        if simple == 0 and active_end is not None and active == active_end and active > 0:
            simple, iteration = Fraction(1), iteration - 1
        backwards = self._reversed(iteration)
        return (1 - simple if backwards else simple), iteration, backwards

    def local_exact(self, t: Fraction, first: Fraction, last: Fraction) -> Fraction:
        """The time on the keys' clock (first..last) at storyboard time t."""
        span = last - first
        if self.plain or span <= 0:
            return t
        progress, _, _ = self.phase(t - first, span)
        return first + progress * span

    def local_float(self, t: np.ndarray, first: float, last: float) -> np.ndarray:
        """`local_exact` for float64 times, vectorised."""
        span = last - first
        if self.plain or span <= 0:
            return t
        active = np.asarray(t, dtype=np.float64) - first - float(self.delay)
        finite = not math.isinf(self.iterations)
        active_end = span * float(self.iterations) if finite else np.inf
        active = np.clip(active, 0.0, active_end)
        overall = active / span
        nearest = np.round(overall)
        overall = np.where(np.abs(overall - nearest) * span <= SNAP, nearest, overall)
        iteration = np.floor(overall)
        simple = overall - iteration
        if finite:
            ended = (simple == 0) & (np.abs(active - active_end) <= SNAP) & (active > 0)
            simple = np.where(ended, 1.0, simple)
            iteration = np.where(ended, iteration - 1, iteration)
        if self.direction == "reverse":
            backwards = np.ones(len(simple), dtype=bool)
        elif self.direction == "alternate":
            backwards = iteration % 2 == 1
        elif self.direction == "alternate-reverse":
            backwards = iteration % 2 == 0
        else:
            backwards = np.zeros(len(simple), dtype=bool)
        progress = np.where(backwards, 1.0 - simple, simple)
        return first + progress * span


def timing_of(options) -> Timing:
    """A track's Timing from its options (TrackOptions): `loop` is the shorthand
    (cycle: iterations infinite; ping-pong: and direction alternate)."""
    loop = getattr(options, "loop", "hold")
    if loop == "cycle":
        return Timing(delay=options.delay, iterations=math.inf, direction="normal")
    if loop == "ping-pong":
        return Timing(delay=options.delay, iterations=math.inf, direction="alternate")
    return Timing(delay=options.delay, iterations=options.iterations,
                  direction=options.direction)
