"""Tracks and the Timeline: key frames compiled into one track per keyed property.

Rules (STORYBOARD.md, "Key frames"):
- every property starts at t = 0 with its defined value: an implicit key at 0,
  unless the property is keyed at 0;
- the ease written on a key shapes the motion ARRIVING at it from the previous key;
- two keys of one property at one time make a cut: before the time the value tweens
  toward the first, at and after it the value is the last;
- after the last key the value holds, or the track repeats: its timing options
  (`delay`, `iterations`, `direction`, and `loop`, their shorthand) map the
  storyboard's time onto the keys' own clock as Web Animations does
  (animator.tweening.timing);
- `noise` adds smooth noise (animator.tweening.noise) on the storyboard's clock.

Between two keys the arriving ease re-times the segment (u = ease(p)) and the
track's curve (animator.tweening.curves: linear, step, smooth, tcb, bezier; slerp and its
spline for orientations, great circles for directions) gives the value at u. `pace:
uniform` instead moves along the whole curve at constant speed, eased by the track's
own ease. `loop: cycle` (iterations: infinite) makes f(t + period) == f(t) for every
t from the first key on (at each seam the next iteration has begun); `ping-pong`
(and direction: alternate) runs back and forth, continuous at the seams.

Time is exact: key times and frame times are Fractions; a float time within 1e-9 s
of a key counts as on it, and a time on a key returns that key's value exactly.
Colors are kept and tweened in the renderer's working space (linear light for
`encoding: srgb`); `sample` gives them back as the storyboard writes them (sRGB),
exactly as written on keys. `sample` is vectorised (floats in float64, Fractions
located exactly); see docs/testing-curves.md.

A Timeline is plain data (no closures): it pickles, so workers can receive it.
"""
from __future__ import annotations

import bisect
import difflib
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Iterable

import numpy as np

from animator.properties import CONTINUOUS
from animator.scene.build import (
    FrameBuilder, SceneTemplate, TargetBlend, build_frame_state, dependencies, resolve_target,
    world_positions,
)
from animator.scene.color import linear_to_srgb
from animator.scene.state import FrameState
from animator.tweening.batch import Batch, _ease
from animator.tweening import curves
from animator.tweening.noise import noise as noise_values
from animator.tweening.options import TrackOptions
from animator.tweening.timing import timing_of

TimeLike = Fraction | int | float
SNAP = Fraction(1, 10**9)  # a float this close to a key is on it
FLOAT_SNAP = 1e-9


def exact_time(t: TimeLike) -> Fraction:
    """A time as an exact Fraction of a second (floats convert exactly, then snap)."""
    if isinstance(t, Fraction):
        return t
    if isinstance(t, (int, np.integer)):
        return Fraction(int(t))
    return Fraction(float(t))


@dataclass(frozen=True, eq=False)
class Track:
    """The keys of one property: times, values (working space), arriving eases.

    Plain data: the curve through the keys (and, for `pace: uniform`, its arc-length
    table) is built from the keys when the track is made, as numpy arrays; eases are
    looked up from their spec strings when they are used. So a Track pickles.

    How a time becomes a value:
    1. a float within 1e-9 s of a key is moved onto it; after the last key a looping
       track maps the time back into its keys (and snaps again);
    2. on a key (or before the first, or holding after the last) the value is that
       key's value, exactly (as the track keeps it: orientations sign-aligned with
       their neighbours, since q and -q are one rotation; directions as unit vectors);
    3. between keys i-1 and i, p = (t - t[i-1]) / (t[i] - t[i-1]) is eased by key i's
       ease, u = ease(p), and the curve gives the value at u (clamp: true keeps u in
       [0, 1] and each channel inside its two keys); with `pace: uniform`, p runs
       over the whole track instead, is eased by the track's own ease, and picks the
       point that far along the path's length;
    4. the physical bounds (a color >= 0, fov inside (0, 180)) apply last.
    """

    target: str
    kind: str  # one of curves.KINDS, or "target" (a point or an object's name)
    times: tuple[Fraction, ...]
    values: tuple[Any, ...]
    eases: tuple[str, ...]  # eases[i] shapes the segment arriving at key i
    options: TrackOptions = field(default_factory=TrackOptions)
    bounds: tuple[float | None, float | None] = (None, None)
    written: tuple[Any, ...] | None = None  # colors as the storyboard writes them (sRGB)
    #: curve: bezier: per key (left type, right type, free left, free right), a free
    #: handle as (time offset in seconds, value offsets in working space), else None
    handles: tuple | None = None
    # derived from the fields above in __post_init__: plain arrays
    curve: curves.Curve | None = field(init=False, repr=False)
    path: curves.ArcLength | None = field(init=False, repr=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "_seconds", np.array([float(t) for t in self.times]))
        kind = self.kind
        if kind == "target" and all(not isinstance(v, str) for v in self.values):
            kind = "vector"  # camera.look_at keyed with points only: a vector
        set_(self, "_kind", kind)
        keys = None
        if kind in CONTINUOUS:
            keys = np.array([np.asarray(v, dtype=np.float64).reshape(-1) for v in self.values])
            if kind == "quaternion":  # q and -q are one rotation: keep neighbours alike
                keys = curves.align_signs(keys)
            elif kind == "direction":  # a direction's length means nothing
                keys = curves.unit(keys)
        set_(self, "_keys", keys)
        set_(self, "timing", timing_of(self.options))
        curve = path = None
        if kind in CONTINUOUS or kind == "discrete":
            o = self.options
            curve = curves.build(kind, self._seconds, keys if keys is not None else self.values,
                                 o.curve if kind != "discrete" else "step",
                                 cyclic=self.timing.repeats, tension=o.tension,
                                 continuity=o.continuity, bias=o.bias, handles=self.handles,
                                 smoothing=o.smoothing)
            if self.paced and len(self.times) >= 2 and self.times[-1] > self.times[0]:
                path = curves.arc_length(curve, self._seconds)
        set_(self, "curve", curve)
        set_(self, "path", path)

    @property
    def paced(self) -> bool:
        """`pace: uniform` on a continuous, non-step track."""
        return (self.options.pace == "uniform" and self._kind in CONTINUOUS
                and self.options.curve != "step")

    # --- where a time falls -----------------------------------------------------
    def _local(self, t: Fraction) -> Fraction:
        """The storyboard's time on the keys' clock, by the track's timing (delay,
        iterations, direction; `loop` is their shorthand)."""
        return self.timing.local_exact(t, self.times[0], self.times[-1])

    def local_time(self, t: TimeLike) -> Fraction:
        """The time on the keys' own clock: t itself, or mapped by the track's timing."""
        return self._snap(self._local(self._snap(exact_time(t))))

    def iteration(self, t: TimeLike) -> tuple[int, bool]:
        """(iteration from 0, played backwards?) at storyboard time t."""
        span = self.times[-1] - self.times[0]
        if span <= 0:
            return 0, False
        _, iteration, backwards = self.timing.phase(exact_time(t) - self.times[0], span)
        return iteration, backwards

    def pass_times(self) -> tuple[Fraction, ...]:
        """When the motion passes each key: its written time, except under
        `pace: uniform`, where key i is reached once the track's own ease has carried
        it over key i's share of the path's length (the first time, for an ease that
        overshoots)."""
        if not (self.paced and self.path is not None) or self.path.length <= 0:
            return self.times
        share = self.path.key_distance / self.path.length
        p = np.linspace(0.0, 1.0, 8193)
        u = np.maximum.accumulate(np.asarray(_ease(self.options.ease, float(
            self.times[-1] - self.times[0]))(p), dtype=np.float64))
        reached = np.interp(share, u, p)
        first, span = self.times[0], self.times[-1] - self.times[0]
        inner = tuple(first + span * Fraction(float(x)) for x in reached[1:-1])
        return (self.times[0],) + inner + (self.times[-1],)

    def _snap(self, t: Fraction) -> Fraction:
        i = bisect.bisect_left(self.times, t)
        for j in (i - 1, i):
            if 0 <= j < len(self.times) and abs(self.times[j] - t) <= SNAP:
                return self.times[j]
        return t

    def _locate_exact(self, t: Fraction) -> tuple[int, int, float]:
        t = self._snap(self._local(self._snap(t)))
        times, n = self.times, len(self.times)
        if self.paced and self.path is not None:
            if t <= times[0]:
                return 0, 0, 0.0
            if t >= times[-1]:
                return n - 1, n - 1, 0.0
            return 0, n - 1, float((t - times[0]) / (times[-1] - times[0]))
        i = bisect.bisect_right(times, t)
        if i == 0:
            return 0, 0, 0.0
        if i == n or times[i - 1] == t:
            return i - 1, i - 1, 0.0
        return i - 1, i, float((t - times[i - 1]) / (times[i] - times[i - 1]))

    def _snap_float(self, t: np.ndarray) -> np.ndarray:
        keys = self._seconds
        j = np.searchsorted(keys, t)
        for cand in (np.maximum(j - 1, 0), np.minimum(j, len(keys) - 1)):
            near = np.abs(keys[cand] - t) <= FLOAT_SNAP
            t = np.where(near, keys[cand], t)
        return t

    def _locate_float(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        keys, n = self._seconds, len(self._seconds)
        t = self._snap_float(np.asarray(t, dtype=np.float64))
        first, last = keys[0], keys[-1]
        if not self.timing.plain and last > first:
            t = self._snap_float(self.timing.local_float(t, first, last))
        k0 = np.zeros(len(t), dtype=np.int64)
        k1 = np.zeros(len(t), dtype=np.int64)
        p = np.zeros(len(t))
        if self.paced and self.path is not None:
            inside = (t > first) & (t < last)
            k0[t >= last] = k1[t >= last] = n - 1
            k1[inside] = n - 1
            p[inside] = (t[inside] - first) / (last - first)
            return k0, k1, p
        i = np.searchsorted(keys, t, side="right")
        on = (i == 0) | (i == n) | (keys[np.maximum(i - 1, 0)] == t)
        k0 = np.where(i == 0, 0, i - 1)
        k1 = np.where(on, k0, i)
        between = ~on
        lo, hi = keys[k0[between]], keys[k1[between]]
        p[between] = (t[between] - lo) / (hi - lo)
        return k0, k1, p

    def locate(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(left key, right key, progress) at each time; on a key, or holding, the
        two keys are the same. Fractions are located exactly, floats in float64."""
        times = list(times) if not isinstance(times, np.ndarray) else times
        if isinstance(times, np.ndarray) or not any(isinstance(t, Fraction) for t in times):
            return self._locate_float(np.asarray(times, dtype=np.float64).reshape(-1))
        k0, k1, p = (np.zeros(len(times), dtype=np.int64), np.zeros(len(times), dtype=np.int64),
                     np.zeros(len(times)))
        for j, t in enumerate(times):
            k0[j], k1[j], p[j] = self._locate_exact(exact_time(t))
        return k0, k1, p

    def segment(self, t: TimeLike) -> tuple[int, int, float, float]:
        """(previous key, next key, local progress, eased progress) at time t.

        On or before the first key, and after the last (holding), both indices are
        the same key and the progresses are 0. For a paced track the keys are the
        first and last, and the progresses run over the whole track.
        """
        (k0,), (k1,), (p,) = self.locate([t])
        if k0 == k1:
            return int(k0), int(k1), 0.0, 0.0
        return int(k0), int(k1), float(p), float(self._eased(np.array([k1]), np.array([p]))[0])

    # --- values -------------------------------------------------------------------
    def _eased(self, k1: np.ndarray, p: np.ndarray) -> np.ndarray:
        """u = ease(p) for samples inside segments ending at keys k1 (clamp applied)."""
        u = np.empty(len(p))
        if self.paced:
            span = float(self.times[-1] - self.times[0])
            u[:] = _ease(self.options.ease, span)(p)
        else:
            for j in np.unique(k1):
                mask = k1 == j
                span = float(self.times[j] - self.times[j - 1])
                u[mask] = _ease(self.eases[j], span)(p[mask])
        if self.options.clamp:
            u = np.clip(u, 0.0, 1.0)
        return u

    def evaluate(self, times) -> tuple[np.ndarray, np.ndarray]:
        """Values at many times and, per time, the key it is on (-1 between keys).

        Values: (n, d) float64 in working space for continuous kinds (d = 1 for
        numbers), an object array of the keys' values for discrete kinds.
        """
        if self.curve is None:
            raise ValueError(f"{self.target} is keyed with object names: use value_at "
                             "with the objects' world matrices")
        k0, k1, p = self.locate(times)
        on = k0 == k1
        hit = np.where(on, k0, -1)
        between = ~on
        if self._kind == "discrete":  # steps at the key's time, whatever its ease
            index = k0
            out = np.empty(len(index), dtype=object)
            out[:] = [self.values[i] for i in index]
            return out, hit
        out = np.empty((len(k0), self._keys.shape[1]))
        out[on] = self._keys[k0[on]]
        if between.any():
            u = self._eased(k1[between], p[between])
            if self.paced:
                seg, su = self.path.locate(u * self.path.length, self.curve)
            else:
                seg, su = k0[between], u
            values = self.curve.evaluate(seg, su)
            if self.options.clamp and self._kind in curves.PER_CHANNEL and not self.paced:
                a, b = self._keys[seg], self._keys[seg + 1]
                values = np.clip(values, np.minimum(a, b), np.maximum(a, b))
            out[between] = values
        noisy = self.options.noise is not None
        if noisy:
            out = out + self.noise_at(times)
        low, high = self.bounds
        if low is not None or high is not None:  # where physics demands it
            if noisy:
                out = np.clip(out, low, high)
            else:
                out[between] = np.clip(out[between], low, high)
        return out, hit

    def noise_at(self, times) -> np.ndarray:
        """(n, d): what the track's noise adds at each storyboard time (zeros without
        noise). The noise runs on the storyboard's clock, not the keys'."""
        width = self._keys.shape[1] if self._keys is not None else 3
        t = np.array([float(x) for x in times], dtype=np.float64) \
            if not isinstance(times, np.ndarray) else times.astype(np.float64).reshape(-1)
        n = self.options.noise
        if n is None:
            return np.zeros((len(t), width))
        values = noise_values(t, width, frequency=n.frequency, seed=n.seed, octaves=n.octaves)
        return values * np.asarray(n.amplitude, dtype=np.float64)

    def value_at(self, t: TimeLike) -> Any:
        """The track's value at time t (in working space).

        A camera.look_at keyed with object names gives a name, a point, or (between
        two keys) a scene.build.TargetBlend of the two: object names are resolved
        to world positions only where the frame state is built (scene.build)."""
        if self.curve is None:  # camera.look_at keyed with object names
            k0, k1, _, u = self.segment(t)
            a = self.values[k0]
            offset = self.noise_at([t])[0] if self.options.noise is not None else None
            if k0 == k1:
                return a if offset is None else TargetBlend(a, a, 0.0, offset)
            b = self.values[k1]
            if self.options.curve == "step":
                chosen = a if u < 1.0 else b
                return chosen if offset is None else TargetBlend(chosen, chosen, 0.0, offset)
            return TargetBlend(a, b, u, offset)
        values, _ = self.evaluate([t])
        value = values[0]
        if self._kind == "discrete":
            return value
        return float(value[0]) if self._kind == "number" else value


@dataclass(frozen=True, eq=False)
class Timeline:
    """All tracks of a storyboard, the static scene, and the frame timing."""

    name: str
    fps: Fraction
    duration: Fraction
    loop: bool
    base: dict[str, Any]  # every property's defined value (working space)
    kinds: dict[str, str]  # every property's value kind
    tracks: dict[str, Track]
    scene: SceneTemplate
    written: dict[str, Any] = field(default_factory=dict)  # defined colors, as written
    #: (time, camera) of every cut_to, in order; before the first, "camera" is live
    cuts: tuple[tuple[Fraction, str], ...] = ()

    def __getstate__(self) -> dict:
        """What pickles: the fields, not the batch and the frame builder built from
        them when sampled (so a timeline pickles the same before and after)."""
        state = dict(self.__dict__)
        for cached in ("_batch", "_one_by_one", "_builder", "_moved_by"):
            state.pop(cached, None)
        return state

    # --- timing ---------------------------------------------------------------
    @property
    def frame_count(self) -> int:
        from animator.frames import frame_count

        return frame_count(self.duration, self.fps, self.loop)

    def frame_time(self, index: int) -> Fraction:
        """Frame i is at exactly i / fps seconds."""
        return Fraction(index) / self.fps

    # --- values ---------------------------------------------------------------
    def _check(self, name: str) -> None:
        if name not in self.base:
            close = difflib.get_close_matches(name, list(self.base), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise KeyError(f"no property '{name}'{hint}")

    def keys(self, name: str) -> list[Fraction]:
        """The key times of a property (with its implicit key at 0); [] if unkeyed."""
        self._check(name)
        track = self.tracks.get(name)
        return list(track.times) if track else []

    def values_at(self, t: TimeLike) -> dict[str, Any]:
        """Every property's value at time t, in working space (a target keyed with
        object names stays a name or a TargetBlend: see Track.value_at). The tracks
        are sampled together (animator.tweening.batch), value for value as
        `values_one_by_one` samples them."""
        if not isinstance(t, Fraction):  # value_at locates other numbers in float64
            t = float(t)
        batch = self.batch
        values = dict(self.base)
        values.update(batch.values(t))
        for name in self._one_by_one:
            values[name] = self.tracks[name].value_at(t)
        return values

    def values_one_by_one(self, t: TimeLike) -> dict[str, Any]:
        """values_at, one Track.value_at per track: the reference the batch is
        checked against."""
        values = dict(self.base)
        for name, track in self.tracks.items():
            values[name] = track.value_at(t)
        return values

    @property
    def batch(self) -> Batch:
        """The batchable tracks grouped for sampling together (built once)."""
        found = self.__dict__.get("_batch")
        if found is None:
            found = Batch.of(self.tracks)
            object.__setattr__(self, "_batch", found)
            batched = set(found.names)
            object.__setattr__(self, "_one_by_one",
                               tuple(n for n in self.tracks if n not in batched))
        return found

    def live_camera(self, t: TimeLike) -> str:
        """The camera live at time t: the last cut_to at or before t ("camera" before
        any). A float time within 1e-9 s of a cut is on it."""
        t = exact_time(t)
        live = "camera"
        for time, name in self.cuts:
            if time <= t + SNAP:
                live = name
        return live

    def at(self, t: TimeLike) -> FrameState:
        """The whole frame state at time t, ready for the renderer."""
        values = self.values_at(t)
        directions = self._path_directions(t) if self.scene.along else None
        return self.builder.build(values, camera=self.live_camera(t), directions=directions)

    def at_one_by_one(self, t: TimeLike) -> FrameState:
        """`at` the way it was first written: every track sampled alone
        (values_one_by_one), the frame state built object by object
        (scene.build.build_frame_state). The reference `at` is checked against."""
        values = self.values_one_by_one(t)
        directions = self._path_directions(t) if self.scene.along else None
        return build_frame_state(self.scene, values, camera=self.live_camera(t),
                                 directions=directions)

    @property
    def builder(self) -> FrameBuilder:
        """The scene's FrameBuilder (built once; it keeps what no track changes)."""
        found = self.__dict__.get("_builder")
        if found is None:
            found = FrameBuilder(self.scene, frozenset(self.tracks))
            object.__setattr__(self, "_builder", found)
        return found

    # --- aims along the path --------------------------------------------------------
    #: the time step of the velocity's differences, and the chord used for the
    #: direction an object eases to a stop with (or out of rest with)
    PATH_STEP = 1e-5
    REST_CHORD = 1e-4

    def _world_positions(self, name: str, times, directions: dict) -> np.ndarray:
        """(m, 3): an object's world position at many times at once (its transform
        tracks sampled together; scene.build.world_positions does the rest)."""
        times = np.asarray(times, dtype=np.float64)
        values = dict(self.base)
        for track_name in self._transform_tracks_of(name):
            values[track_name] = self.tracks[track_name].evaluate(times)[0]
        return world_positions(self.scene, values, len(times), name, directions)

    def _transform_tracks_of(self, name: str) -> tuple[str, ...]:
        """The transform tracks that move object `name`: its own, its parents', those
        of what they aim at (world_positions needs no others)."""
        cache = self.__dict__.setdefault("_moved_by", {})
        found = cache.get(name)
        if found is None:
            needed = dependencies(self.scene, name)
            found = cache[name] = tuple(n for n in self.scene.transform_tracks
                                        if n.partition(".")[0] in needed)
        return found

    def _path_directions(self, t: TimeLike) -> dict[str, np.ndarray | None]:
        """The world direction each `aim: {along: path}` object moves in at t (parents
        first, so a child's path sees its parent's aim): its world position's velocity,
        or, at rest, the direction it arrived with (the direction it will leave in,
        before it first moves; None if it never moves)."""
        directions: dict[str, np.ndarray | None] = {}
        t = float(t)
        for name in self.scene.along:
            def positions(times, name=name) -> np.ndarray:
                return self._world_positions(name, times, directions)

            directions[name] = self._path_direction(positions, t)
        return directions

    def _path_direction(self, positions, t: float) -> np.ndarray | None:
        """The unit velocity at t: a central difference, or a one-sided one of second
        order where one side holds (the start of a motion, the moment it stops)."""
        h = self.PATH_STEP
        far_before, before, here, after, far_after = positions(
            [t - 2 * h, t - h, t, t + h, t + 2 * h])
        tiny = 1e-12 * (1.0 + float(np.linalg.norm(here)))
        moves_before = float(np.linalg.norm(here - before)) > tiny
        moves_after = float(np.linalg.norm(after - here)) > tiny
        if moves_before and moves_after:
            velocity = after - before
        elif moves_after:
            velocity = 4 * after - 3 * here - far_after
        elif moves_before:
            velocity = 3 * here - 4 * before + far_before
        else:
            return self._rest_direction(positions, t, here)
        norm = float(np.linalg.norm(velocity))
        return velocity / norm if norm > 0 else None

    def _rest_direction(self, positions, t: float, rest: np.ndarray) -> np.ndarray | None:
        """At rest at t: how it arrived (the latest time it was elsewhere, found on a
        widening grid back from t, then the edge of the rest narrowed on finer grids),
        else how it leaves; each grid is sampled in one batch."""
        end = max(float(self.duration), t)
        scale = 1e-12 * (1.0 + float(np.linalg.norm(rest)))

        def moved(times: np.ndarray) -> np.ndarray:
            return np.linalg.norm(positions(times) - rest, axis=1) > scale

        for sign in (-1.0, 1.0):
            limit = t if sign < 0 else end - t
            if limit <= 0:
                continue
            reach = np.minimum(1e-3 * 2.0 ** np.arange(0, 64), limit)
            reach = np.unique(reach)
            away = moved(t + sign * reach)
            if not away.any():
                continue
            k = int(np.argmax(away))  # the nearest time (going out from t) it was elsewhere
            elsewhere, still = t + sign * reach[k], t + sign * (reach[k - 1] if k else 0.0)
            for _ in range(6):  # narrow the edge of the rest: 1/32 of the gap each time
                grid = np.linspace(still, elsewhere, 33)
                away = moved(grid)
                k = int(np.argmax(away))
                if k == 0:  # the edge is where it was: as fine as it gets
                    break
                elsewhere, still = grid[k], grid[k - 1]
            h, chord = self.PATH_STEP, self.REST_CHORD
            if sign < 0:  # how it arrived at `still`
                a, b, c, d = positions([still - chord, still - 2 * h, still - h, still])
                far, near = d - a, 3 * d - 4 * c + b
            else:  # how it leaves `still`
                a, b, c, d = positions([still, still + h, still + 2 * h, still + chord])
                far, near = d - a, 4 * b - 3 * a - c
            norm_far = float(np.linalg.norm(far))
            if norm_far == 0:
                continue
            # moving at speed there: the tangent; easing to a stop: the chord's way
            speed_near = float(np.linalg.norm(near)) / (2 * h)
            if speed_near > 0.1 * norm_far / chord:
                return near / float(np.linalg.norm(near))
            return far / norm_far
        return None

    def _target_point(self, name: str, t: TimeLike) -> np.ndarray:
        """A target property's world point at time t (object names resolved)."""
        values = self.values_at(t)
        return resolve_target(self.scene, values, values[name])

    def value(self, name: str, t: TimeLike) -> Any:
        """One property at time t, as a storyboard writes it (colors in sRGB)."""
        self._check(name)
        if self.kinds[name] == "target":
            return self._target_point(name, t)
        if name not in self.tracks:
            return self._shown(name)
        value = self.sample(name, [t])[0]
        return float(value) if self.kinds[name] == "number" else value

    def _shown(self, name: str) -> Any:
        """An unkeyed property's defined value, as the storyboard writes it."""
        value = self.base[name]
        if self.kinds[name] == "color" and self.scene.encoding == "srgb":
            return np.asarray(self.written.get(name, linear_to_srgb(value)), dtype=np.float64)
        return value

    def sample(self, name: str, times: Iterable[TimeLike]) -> np.ndarray:
        """A property at many times, vectorised: shape (n,) for numbers, (n, d) for
        vectors ((n, 3) positions, colors in sRGB 0..1; (n, 4) orientations w, x, y, z),
        an object array for discrete values (visibility, shading)."""
        self._check(name)
        times = times if isinstance(times, np.ndarray) else list(times)
        kind = self.kinds[name]
        track = self.tracks.get(name)
        if kind == "target" and (track is None or track.curve is None):
            rows = [self._target_point(name, t) for t in times]
            return np.array(rows, dtype=np.float64).reshape(len(rows), 3)
        if track is None:
            value = self._shown(name)
            if kind == "discrete":
                out = np.empty(len(times), dtype=object)
                out[:] = [value] * len(times)
                return out
            row = np.asarray(value, dtype=np.float64)
            return np.tile(row, (len(times),) + (1,) * row.ndim)
        values, hit = track.evaluate(times)
        if kind == "discrete":
            return values
        if kind == "color" and self.scene.encoding == "srgb":
            values = linear_to_srgb(values)
            if track.written is not None and track.options.noise is None:
                # on a key: the color exactly as written
                for j in np.flatnonzero(hit >= 0):
                    values[j] = track.written[hit[j]]
        return values[:, 0] if kind == "number" else values


