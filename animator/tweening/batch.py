"""Every track of a timeline sampled at one time in a few vectorised calls.

`Track.value_at` samples one track: a few dozen numpy calls and Fraction operations
each, some 60 us of Python per track, so a storyboard of a hundred moving objects
spent most of a frame there. A `Batch` groups the tracks once (when the timeline is
first sampled) and then samples all of them together:

1. where the time falls, for every track at once, in exact integer arithmetic: every
   key time, delay and iteration end is written over one common denominator, so
   snapping a time within 1e-9 s of a key, the delay / iterations / direction
   mapping (animator.tweening.timing) and locating the segment are integer
   comparisons and floor divisions on one array (int64 where the numbers fit in 50
   bits, Python integers in an object array otherwise), and the progress in a
   segment is the ratio of two integers, rounded once to float64, as
   float(Fraction) rounds it;
2. each ease (spec, segment length) called once on all the progresses that use it;
3. each kind of curve (linear, step, Hermite, Bezier, slerp, the quaternion spline),
   for every channel width, evaluated once over all its tracks: their keys are
   concatenated into one curve of the same class, so the very same arithmetic runs
   on every row (curves.solve_time converges row by row, so a row's result does
   not depend on the others);
4. clamp and the physical bounds as Track.evaluate applies them.

The result is, value for value, what `Track.value_at` gives (tests/test_batch.py
checks it on random storyboards). Tracks whose value needs more than this (object
names as targets, `pace: uniform`, noise, directions) are sampled one by one, with
Track.value_at.

A Batch is plain data (arrays, strings, Fractions): it pickles with its timeline.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from typing import Any

import numpy as np

from animator.tweening import curves

#: Numbers of at most this many bits are worked in int64 (differences and sums of
#: a few of them stay below 2**53, so they convert to float64 exactly).
_INT64_BITS = 50
#: A float this close to a key is on it: 1e-9 s (track.SNAP), as 1 / this.
_SNAP_DENOMINATOR = 10**9
_FLOAT_SNAP = 1e-9  # the same for float times (track.FLOAT_SNAP, timing.SNAP)
_DIRECTIONS = {"normal": 0, "reverse": 1, "alternate": 2, "alternate-reverse": 3}
#: The curve classes whose rows can be concatenated and evaluated together.
_BATCHED_CURVES = (curves.LinearCurve, curves.StepCurve, curves.HermiteCurve,
                   curves.BezierCurve, curves.SlerpCurve, curves.QuaternionSpline)
#: Per-segment arrays of each batched curve class (n - 1 rows a track, padded to n).
_SEGMENT_FIELDS = {curves.HermiteCurve: ("m0", "m1"), curves.BezierCurve: ("tx", "ty"),
                   curves.SlerpCurve: ("chord",),
                   curves.QuaternionSpline: ("chord", "w1", "w2", "w3")}


@lru_cache(maxsize=512)
def _ease(spec: str, duration: float):
    """The ease of a spec over a segment of `duration` seconds (once per pair: a
    spring that does not settle warns once)."""
    from animator.tweening import easing

    return easing.get(spec, duration=duration)


def batchable(track) -> bool:
    """Whether a track's value at a time is what a Batch computes."""
    o = track.options
    if track.curve is None or o.noise is not None or track.paced:
        return False
    if track._kind == "discrete":
        return True
    return type(track.curve) in _BATCHED_CURVES and track._kind != "direction"


@dataclass(frozen=True, eq=False)
class _Group:
    """Continuous tracks whose curves are one class and one channel width: their
    rows concatenated into one curve of that class."""

    tracks: np.ndarray  # indices into the Batch's tracks
    offset: np.ndarray  # (len(tracks),) the first row of each track in `curve`
    curve: curves.Curve
    keys: np.ndarray  # the tracks' keys as Track._keys holds them, concatenated
    clamp: np.ndarray  # (len(tracks),) bool: options.clamp on a per-channel kind
    low: np.ndarray  # (len(tracks), 1) the physical bounds, -inf / inf for none
    high: np.ndarray
    bounded: bool  # any finite bound
    #: (len(tracks),) bool each: a low bound, a high bound (np.clip with one side
    #: None keeps the bound on a tie, -0.0 clipped at 0.0 gives 0.0; with both sides
    #: it keeps the value: so each track's rows are clipped as Track.evaluate does)
    has_low: np.ndarray
    has_high: np.ndarray
    number: np.ndarray  # (len(tracks),) bool: the value is a float, not a row


@dataclass(frozen=True, eq=False)
class Batch:
    """The batchable tracks of a timeline, grouped for sampling at one time."""

    names: tuple[str, ...]
    denominator: int  # every key time, delay and iteration end is an integer over this
    start: np.ndarray  # (n_tracks,) each track's first key in the flat key arrays
    count: np.ndarray  # (n_tracks,) its number of keys
    track_of_key: np.ndarray  # (n_keys,)
    key_numerators: tuple[int, ...]  # (n_keys,) key times * denominator
    timed: np.ndarray  # (n_tracks,) bool: delay, iterations or direction map the time
    first: tuple[int, ...]  # (n_tracks,) numerators: first key, span, delay, active end
    span: tuple[int, ...]
    delay: tuple[int, ...]
    active_end: tuple[int, ...]  # 0 where the track repeats forever
    finite: np.ndarray  # (n_tracks,) bool: a finite number of iterations
    direction: np.ndarray  # (n_tracks,) _DIRECTIONS
    clamp_u: np.ndarray  # (n_tracks,) bool: options.clamp (u kept in [0, 1])
    ease_of_key: np.ndarray  # (n_keys,) index into `eases` of the segment arriving there
    eases: tuple[tuple[str, float], ...]  # (spec, segment length in seconds)
    groups: tuple[_Group, ...]
    discrete: np.ndarray  # indices of the discrete tracks
    discrete_values: np.ndarray  # object (n_keys,) every key's value (discrete tracks)
    plain: np.ndarray  # (n_tracks,) bool: Timing.plain
    iterations: tuple  # (n_tracks,) Timing.iterations
    magnitude: int = 0  # the largest of the numerators above
    #: keys, first, span, delay, active_end as int64 arrays (None if they do not fit)
    int64: tuple[np.ndarray, ...] | None = None

    # ------------------------------------------------------------------ building
    @classmethod
    def of(cls, tracks: dict) -> "Batch":
        chosen = [(name, tr) for name, tr in tracks.items() if batchable(tr)]
        names = tuple(name for name, _ in chosen)
        items = [tr for _, tr in chosen]
        count = np.array([len(tr.times) for tr in items], dtype=np.int64)
        start = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64) \
            if items else np.zeros(0, dtype=np.int64)
        track_of_key = np.repeat(np.arange(len(items)), count)
        spans = [tr.times[-1] - tr.times[0] for tr in items]
        ends = []
        for tr, span in zip(items, spans):
            iterations = tr.timing.iterations
            ends.append(span * Fraction(iterations) if not math.isinf(iterations)
                        else Fraction(0))
        exact = [t for tr in items for t in tr.times] + \
            [Fraction(tr.timing.delay) for tr in items] + ends
        denominator = 1
        for x in exact:
            denominator = math.lcm(denominator, Fraction(x).denominator)

        def num(x) -> int:
            x = Fraction(x)
            return x.numerator * (denominator // x.denominator)

        eases: dict[tuple[str, float], int] = {}
        ease_of_key = np.zeros(len(track_of_key), dtype=np.int64)
        for tr, s in zip(items, start):
            for j in range(1, len(tr.times)):
                spec = (tr.eases[j], float(tr.times[j] - tr.times[j - 1]))
                ease_of_key[s + j] = eases.setdefault(spec, len(eases))
        discrete = np.array([i for i, tr in enumerate(items) if tr._kind == "discrete"],
                            dtype=np.int64)
        discrete_values = np.empty(len(track_of_key), dtype=object)
        for i in discrete:
            s = start[i]
            for j, v in enumerate(items[i].values):
                discrete_values[s + j] = v
        return cls(
            names=names, denominator=denominator, start=start, count=count,
            track_of_key=track_of_key,
            key_numerators=tuple(num(t) for tr in items for t in tr.times),
            timed=np.array([not tr.timing.plain and span > 0
                            for tr, span in zip(items, spans)], dtype=bool),
            first=tuple(num(tr.times[0]) for tr in items),
            span=tuple(num(s) for s in spans),
            delay=tuple(num(tr.timing.delay) for tr in items),
            active_end=tuple(num(e) for e in ends),
            finite=np.array([not math.isinf(tr.timing.iterations) for tr in items], dtype=bool),
            plain=np.array([tr.timing.plain for tr in items], dtype=bool),
            iterations=tuple(tr.timing.iterations for tr in items),
            direction=np.array([_DIRECTIONS[tr.timing.direction] for tr in items],
                               dtype=np.int64),
            clamp_u=np.array([bool(tr.options.clamp) for tr in items], dtype=bool),
            ease_of_key=ease_of_key, eases=tuple(eases),
            groups=_groups(items, start), discrete=discrete,
            discrete_values=discrete_values,
        )

    def __post_init__(self) -> None:
        seconds = np.array([float(Fraction(k, self.denominator)) for k in self.key_numerators])
        object.__setattr__(self, "seconds", seconds)  # Track._seconds, concatenated
        last = seconds[self.start + self.count - 1] if len(self.start) else seconds[:0]
        first = seconds[self.start] if len(self.start) else seconds[:0]
        object.__setattr__(self, "first_seconds", first)
        object.__setattr__(self, "span_seconds", last - first)
        object.__setattr__(self, "timed_float", ~self.plain & (last > first))
        object.__setattr__(self, "delay_seconds", np.array(
            [float(Fraction(d, self.denominator)) for d in self.delay]))
        object.__setattr__(self, "end_seconds", np.array(
            [(s * float(i)) if f else np.inf
             for s, i, f in zip(last - first, self.iterations, self.finite.tolist())]))
        exact = (self.key_numerators, self.first, self.span, self.delay, self.active_end)
        magnitude = max((abs(x) for column in exact for x in column), default=0)
        object.__setattr__(self, "magnitude", magnitude)
        if magnitude.bit_length() <= _INT64_BITS:
            object.__setattr__(self, "int64", tuple(np.array(c, dtype=np.int64) for c in exact))

    # ------------------------------------------------------------------ sampling
    def values(self, t) -> dict[str, Any]:
        """Every batched track's value at time t, as Track.value_at gives it: a
        Fraction located exactly, any other number in float64 (as value_at does)."""
        if not self.names:
            return {}
        k0, k1, p = self.locate(t) if isinstance(t, Fraction) else self.locate_float(t)
        out: list[Any] = [None] * len(self.names)
        between = k0 != k1
        u = np.zeros(len(p))
        if between.any():
            tracks = np.flatnonzero(between)
            u[tracks] = self._eased(tracks, k1[tracks], p[tracks])
            u = np.where(between & self.clamp_u, np.clip(u, 0.0, 1.0), u)
        for g in self.groups:
            self._evaluate(g, k0[g.tracks], k1[g.tracks], u[g.tracks], out)
        if len(self.discrete):
            picked = self.discrete_values[self.start[self.discrete] + k0[self.discrete]]
            for i, v in zip(self.discrete.tolist(), picked):
                out[i] = v
        return dict(zip(self.names, out))

    def locate_float(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(left key, right key, progress) of every track at float time t, in float64:
        Track._locate_float (which value_at uses for a time that is not a Fraction)
        for all tracks at once."""
        keys = self.seconds
        n = len(self.names)
        t_all = self._snap_float(np.full(n, float(t)), keys)
        timed = self.timed_float
        if timed.any():
            t_all = np.where(timed, self._snap_float(self._timing_float(t_all), keys), t_all)
        at_or_before = np.add.reduceat((keys <= t_all[self.track_of_key]).astype(np.int64),
                                       self.start)
        on = (at_or_before == 0) | (at_or_before == self.count) | \
            (keys[self.start + np.maximum(at_or_before - 1, 0)] == t_all)
        left = np.where(at_or_before == 0, 0, at_or_before - 1)
        right = np.where(on, left, at_or_before)
        p = np.zeros(n)
        between = ~on
        if between.any():
            lo = keys[self.start[between] + left[between]]
            hi = keys[self.start[between] + right[between]]
            p[between] = (t_all[between] - lo) / (hi - lo)
        return left, right, p

    def _snap_float(self, t: np.ndarray, keys: np.ndarray) -> np.ndarray:
        """Track._snap_float for every track: the key before t, then the key at or
        after it, each replacing t when within 1e-9 s of it."""
        before = np.add.reduceat((keys < t[self.track_of_key]).astype(np.int64), self.start)
        for cand in (np.maximum(before - 1, 0), np.minimum(before, self.count - 1)):
            k = keys[self.start + cand]
            t = np.where(np.abs(k - t) <= _FLOAT_SNAP, k, t)
        return t

    def _timing_float(self, t: np.ndarray) -> np.ndarray:
        """timing.Timing.local_float for every track (meaningful where timed_float)."""
        first, span = self.first_seconds, self.span_seconds
        active = t - first - self.delay_seconds
        end = self.end_seconds
        active = np.clip(active, 0.0, end)
        safe = np.where(span > 0, span, 1.0)
        overall = active / safe
        nearest = np.round(overall)
        overall = np.where(np.abs(overall - nearest) * safe <= _FLOAT_SNAP, nearest, overall)
        iteration = np.floor(overall)
        simple = overall - iteration
        ended = self.finite & (simple == 0) & (np.abs(active - end) <= _FLOAT_SNAP) & \
            (active > 0)
        simple = np.where(ended, 1.0, simple)
        iteration = np.where(ended, iteration - 1, iteration)
        odd = iteration % 2 == 1
        d = self.direction
        backwards = (d == 1) | ((d == 2) & odd) | ((d == 3) & (iteration % 2 == 0))
        progress = np.where(backwards, 1.0 - simple, simple)
        return first + progress * safe

    def locate(self, t: Fraction) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(left key, right key, progress) of every track at exact time t, the keys
        counted from each track's first: Track._locate_exact for all at once."""
        q = t.denominator
        common = math.lcm(self.denominator, q)
        scale = common // self.denominator
        here = t.numerator * (common // q)
        small = self.int64 is not None and \
            max(self.magnitude * scale, abs(here)).bit_length() <= _INT64_BITS
        dtype = np.int64 if small else object
        if small:
            keys, first, span, delay, end = (c * scale if scale != 1 else c for c in self.int64)
        else:  # Python integers, exact whatever their size
            keys, first, span, delay, end = (np.array(c, dtype=object) * scale for c in (
                self.key_numerators, self.first, self.span, self.delay, self.active_end))
        near = common // _SNAP_DENOMINATOR
        n = len(self.names)
        t_all = np.full(n, here, dtype=dtype) if small else \
            np.array([here] * n, dtype=object)
        t_all = self._snap(t_all, keys, near)
        if self.timed.any():
            t_all = self._timing(t_all, first, span, delay, end)
        t_all = self._snap(t_all, keys, near)
        # bisect_right: how many keys are at or before the time
        at_or_before = np.add.reduceat((keys <= t_all[self.track_of_key]).astype(np.int64),
                                       self.start)
        count = self.count
        left = np.where(at_or_before == 0, 0, at_or_before - 1)
        left_key = keys[self.start + left]
        on = (at_or_before == 0) | (at_or_before == count) | (left_key == t_all)
        right = np.where(on, left, left + 1)
        p = np.zeros(n)
        if not on.all():
            between = ~on
            lo = left_key[between]
            hi = keys[self.start[between] + right[between]]
            a, b = t_all[between] - lo, hi - lo
            if small:
                p[between] = a.astype(np.float64) / b.astype(np.float64)
            else:  # Python integers: int / int rounds once, as float(Fraction) does
                p[between] = np.array([x / y for x, y in zip(a, b)], dtype=np.float64)
        return left, right, p

    def _snap(self, t: np.ndarray, keys: np.ndarray, near: int) -> np.ndarray:
        """Track._snap for every track: the key before t, else the key at or after it,
        if it is within `near` (1e-9 s) of t."""
        before = np.add.reduceat((keys < t[self.track_of_key]).astype(np.int64), self.start)
        has_lo, has_hi = before > 0, before < self.count
        lo = keys[self.start + np.where(has_lo, before - 1, 0)]
        hi = keys[self.start + np.where(has_hi, before, 0)]
        near_lo = has_lo & (abs(lo - t) <= near)
        near_hi = has_hi & (abs(hi - t) <= near)
        return np.where(near_lo, lo, np.where(near_hi, hi, t))

    def _timing(self, t, first, span, delay, end) -> np.ndarray:
        """timing.Timing.local_exact for every timed track, in integers."""
        timed = self.timed
        safe = np.where(timed, span, 1)
        active = t - first - delay
        active = np.where(active < 0, 0, active)
        finite = self.finite
        active = np.where(finite & (active > end), end, active)
        iteration = active // safe
        rest = active - iteration * safe
        ended = finite & (rest == 0) & (active == end) & (active > 0)
        rest = np.where(ended, safe, rest)
        iteration = np.where(ended, iteration - 1, iteration)
        odd = (iteration % 2) == 1
        d = self.direction
        backwards = (d == 1) | ((d == 2) & odd) | ((d == 3) & ~odd)
        local = first + np.where(backwards, safe - rest, rest)
        return np.where(timed, local, t)

    def _eased(self, tracks: np.ndarray, k1: np.ndarray, p: np.ndarray) -> np.ndarray:
        """u = ease(p) for these tracks, between keys k1 - 1 and k1: each ease (spec,
        segment length) called once on every progress that uses it."""
        which = self.ease_of_key[self.start[tracks] + k1]
        u = np.empty(len(p))
        for e in np.unique(which).tolist():
            mask = which == e
            spec, duration = self.eases[e]
            u[mask] = _ease(spec, duration)(p[mask])
        return u

    def _evaluate(self, g: _Group, k0: np.ndarray, k1: np.ndarray, u: np.ndarray,
                  out: list) -> None:
        """One group's values into `out` (by track index): Track.evaluate's rules."""
        on = k0 == k1
        row = g.offset + k0
        values = np.empty((len(k0), g.keys.shape[1]))
        values[on] = g.keys[row[on]]
        between = ~on
        if between.any():
            seg = row[between]
            v = g.curve.evaluate(seg, u[between])
            clamp = g.clamp[between]
            if clamp.any():  # each channel inside its two keys
                a, b = g.keys[seg], g.keys[seg + 1]
                v = np.where(clamp[:, None], np.clip(v, np.minimum(a, b), np.maximum(a, b)), v)
            if g.bounded:
                v = _bound(v, g.low[between], g.high[between], g.has_low[between],
                           g.has_high[between])
            values[between] = v
        index = g.tracks.tolist()
        numbers = g.number
        if numbers.all():
            for i, x in zip(index, values[:, 0].tolist()):
                out[i] = x
        else:
            for i, number, r in zip(index, numbers.tolist(), values):
                out[i] = float(r[0]) if number else r


def _bound(v: np.ndarray, low: np.ndarray, high: np.ndarray, has_low: np.ndarray,
           has_high: np.ndarray) -> np.ndarray:
    """v clipped row by row as Track.evaluate clips one track's values: np.clip with
    None for a missing bound (not -inf / inf: the one-sided clip settles a tie with
    the bound, -0.0 at a bound of 0.0 becomes 0.0, the two-sided clip with v)."""
    both = has_low & has_high
    if both.all():
        return np.clip(v, low, high)
    v = v.copy()
    for rows, lo, hi in ((both, low, high), (has_low & ~has_high, low, None),
                         (~has_low & has_high, None, high)):
        if rows.any():
            v[rows] = np.clip(v[rows], None if lo is None else lo[rows],
                              None if hi is None else hi[rows])
    return v


def _pad(rows: np.ndarray, n: int) -> np.ndarray:
    """A track's per-segment rows (n - 1 of them) padded to one per key."""
    extra = n - len(rows)
    if extra <= 0:
        return rows
    return np.concatenate([rows, np.zeros((extra,) + rows.shape[1:])])


def _groups(items: list, start: np.ndarray) -> tuple[_Group, ...]:
    """The continuous tracks by (curve class, channel width)."""
    by: dict[tuple, list[int]] = {}
    for i, tr in enumerate(items):
        if tr._kind == "discrete":
            continue
        by.setdefault((type(tr.curve), tr._keys.shape[1]), []).append(i)
    groups = []
    for (cls, width), members in by.items():
        chosen = [items[i] for i in members]
        sizes = [len(tr.times) for tr in chosen]
        offset = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        fields = {"values": np.concatenate([tr.curve.values for tr in chosen])}
        for name in _SEGMENT_FIELDS.get(cls, ()):
            fields[name] = np.concatenate([_pad(getattr(tr.curve, name), n)
                                           for tr, n in zip(chosen, sizes)])
        if cls is curves.BezierCurve:  # the handles as computed: not used to evaluate
            fields["left"] = fields["right"] = np.zeros((0, 2, width))
        lows = [tr.bounds[0] for tr in chosen]
        highs = [tr.bounds[1] for tr in chosen]
        groups.append(_Group(
            tracks=np.array(members, dtype=np.int64), offset=offset, curve=cls(**fields),
            keys=np.concatenate([tr._keys for tr in chosen]),
            clamp=np.array([bool(tr.options.clamp) and tr._kind in curves.PER_CHANNEL
                            for tr in chosen], dtype=bool),
            low=np.array([[-np.inf if x is None else x] for x in lows], dtype=np.float64),
            high=np.array([[np.inf if x is None else x] for x in highs], dtype=np.float64),
            bounded=any(x is not None for x in lows + highs),
            has_low=np.array([x is not None for x in lows], dtype=bool),
            has_high=np.array([x is not None for x in highs], dtype=bool),
            number=np.array([tr._kind == "number" for tr in chosen], dtype=bool),
        ))
    return tuple(groups)
