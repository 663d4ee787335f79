"""Motion blur: a frame as the mean, in linear light, of renders spread over the shutter.

`render.motion_blur: {samples: n, shutter: s}` makes the picture at time t the mean of
n renders at the times (STORYBOARD.md, "Output: transparency, motion blur, sound")

    t_k = t + ((k + 1/2) / n - 1/2) * s / fps,      k = 0 .. n - 1,

each clamped to [0, duration], or wrapped into [0, duration) when the output loops (so
the last frame of a loop blurs into the first). A `cut_to` is an edit, not motion: the
sub-frames are kept within the shot of the frame's own time (the stretch in which one
camera is live), clamped to its start or to just before its end, so no frame lays two
cameras' pictures over each other. The times are exact Fractions and
every frame is a pure function of (timeline, t), so a frame is the same whichever
process, worker or machine renders it: chunked renders, --workers, Dask, --manifest,
the sheet and `still` all come through `frame` here (api.render_frame, api.frames).
samples 1 is the plain render, untouched (byte for byte the frame without blur).

It sits above the renderer (the timeline's times and the renderer's frames): each sub-
frame is rendered to 8 bits as usual, decoded back to linear light (the inverse of
`render.encoding` and `render.tone`; alpha, when there is one, is coverage and stays
as it is), averaged (colors weighted by their alpha: straight alpha is averaged as
premultiplied and divided again), and encoded once more with the renderer's rounding
(its sRGB cell tables). The decoding and adding run in numba kernels, GROUP sub-frames
in one pass over the pixels. Decoding a level gives the middle of its interval, so n
equal sub-frames give the frame back exactly.

`_Mean.add` (decode and add) and `_Mean.result` (encode) are the only places that know
the frames are 8-bit: once the renderer can hand back its linear float output (before
dithering and 8-bit rounding), `add` sums that and `result` becomes the renderer's own
encoder (dither included), and the 8-bit round trip (at most half a level of error per
sub-frame, averaged) is gone.

Cost: `samples` renders per frame, plus the averaging (benchmarks/motion_blur.py).
"""
from __future__ import annotations

import threading
from fractions import Fraction
from typing import TYPE_CHECKING, Callable

import numpy as np
from numba import njit, prange

from animator.render.encode import LUT_SIZE

if TYPE_CHECKING:
    from animator.scene.state import FrameState
    from animator.tweening.track import Timeline, TimeLike

Renderer = Callable[["FrameState"], np.ndarray]


#: A sub-frame that would fall at or after a cut is taken this much before it (the
#: moment before a cut, as the storyboard sheet shows it).
BEFORE_CUT = Fraction(1, 10**6)


def sample_times(t: TimeLike, samples: int, shutter: Fraction, fps: Fraction,
                 duration: Fraction, loop: bool,
                 shot: tuple[Fraction | None, Fraction | None] = (None, None)
                 ) -> list[Fraction]:
    """The times of a frame's sub-frame renders (the contract's formula), kept within
    `shot` (from, until: until excluded, a sub-frame there taken BEFORE_CUT before it;
    None: no bound; in the unwrapped time of a loop), then clamped to [0, duration] or,
    when the output loops, wrapped into [0, duration)."""
    from animator.tweening.track import SNAP, exact_time

    t = exact_time(t)
    if samples <= 1:
        return [t]
    shutter, fps, duration = Fraction(shutter), Fraction(fps), Fraction(duration)
    start, until = shot
    times = []
    for k in range(samples):
        s = t + (Fraction(2 * k + 1, 2 * samples) - Fraction(1, 2)) * shutter / fps
        if start is not None and s < start:
            s = start
        if until is not None and s >= until - SNAP:  # live_camera: on the cut
            s = max(t, until - BEFORE_CUT)
        if loop and duration > 0:
            s = s % duration
        else:
            s = min(max(s, Fraction(0)), duration)
        times.append(s)
    return times


def _camera_changes(cuts) -> list[tuple[Fraction, str]]:
    """(time, camera) where the live camera changes: of several cuts at one time the
    last counts, and a cut to the camera already live changes nothing."""
    final: dict[Fraction, str] = {}
    for time, name in cuts:
        final[time] = name  # in time order; the last written at a time wins
    changes, live = [], "camera"
    for time, name in final.items():
        if name != live:
            changes.append((time, name))
            live = name
    return changes


def shot(timeline: Timeline, t: TimeLike) -> tuple[Fraction | None, Fraction | None]:
    """(from, until) around t in which the camera live at t stays live (until excluded;
    None where the shot reaches the storyboard's start or end). When the output loops
    and the shot runs into the seam with the same camera on the other side, it goes on
    across the seam (in unwrapped time); with another camera there it stops at 0 or at
    the duration."""
    from animator.tweening.track import SNAP, exact_time

    changes = _camera_changes(timeline.cuts)
    if not changes:
        return None, None
    t = exact_time(t)
    index = sum(1 for time, _ in changes if time <= t + SNAP)  # as live_camera
    start = changes[index - 1][0] if index else None
    until = changes[index][0] if index < len(changes) else None
    duration = Fraction(timeline.duration)
    if timeline.loop and duration > 0:
        here = timeline.live_camera(t)
        if start is None or start == 0:  # the first shot: what is live before the seam?
            same = timeline.live_camera(duration - BEFORE_CUT) == here
            start = changes[-1][0] - duration if same else Fraction(0)
        if until is None:  # the last shot: what is live after the seam?
            same = timeline.live_camera(0) == here
            later = [time for time, _ in changes if time > 0]
            until = (later[0] + duration if later else None) if same else duration
    return start, until


def timeline_times(timeline: Timeline, t: TimeLike) -> list[Fraction]:
    """The sub-frame times of the picture at t for this timeline's blur settings,
    within the shot of t (see `shot`)."""
    scene = timeline.scene
    within = shot(timeline, t) if scene.blur_samples > 1 else (None, None)
    return sample_times(t, scene.blur_samples, scene.blur_shutter, timeline.fps,
                        timeline.duration, timeline.loop, within)


#: Sub-frames decoded and added in one pass over the pixels (their 8-bit frames are
#: kept until then: GROUP frames of memory, and one pass instead of one per sub-frame).
GROUP = 8


def frame(timeline: Timeline, t: TimeLike, render: Renderer | None = None) -> np.ndarray:
    """The picture at time t: the plain render, or the mean of the blur's renders."""
    if render is None:
        from animator.render import render as render_state

        render = render_state
    times = timeline_times(timeline, t)
    if len(times) == 1:
        return render(timeline.at(times[0]))
    scene = timeline.scene
    mean = _Mean(scene.encoding, scene.tone)
    for s in times:
        mean.add(render(timeline.at(s)))
    return mean.result()


# -- what changes when the renderer hands back linear light ------------------------------

def _decode_table(encoding: str, tone: str) -> np.ndarray:
    """Linear light of each 8-bit level as written (after `tone`): the middle of what
    encodes to it."""
    levels = np.arange(256, dtype=np.float64) / 255.0
    if encoding == "srgb":
        from animator.render.encode import srgb_decode

        levels = srgb_decode(levels)
    if tone == "printer":  # a written v is the level 255 - v
        levels = levels[::-1]
    return np.ascontiguousarray(levels, dtype=np.float32)


class _Mean:
    """The mean in linear light of 8-bit frames, added one by one: decoded by
    `_decode_table` and summed GROUP frames at a time into a float32 buffer (colors
    premultiplied by alpha, alpha (coverage) last), encoded by `result`."""

    def __init__(self, encoding: str, tone: str) -> None:
        self.encoding, self.tone = encoding, tone
        self.table = _decode_table(encoding, tone)
        self.count = 0
        self.held: np.ndarray | None = None  # (GROUP, H, W, C) uint8 frames not yet added
        self.waiting = 0
        self.total: np.ndarray | None = None  # (H, W, C) float32

    def add(self, image: np.ndarray) -> None:
        if self.held is None:
            self.held, self.total = _buffers(image.shape)
        self.held[self.waiting] = image
        self.waiting += 1
        self.count += 1
        if self.waiting == GROUP:
            self._flush()

    def _flush(self) -> None:
        from animator.runtime import kernel_lock

        if not self.waiting:
            return
        frames = self.held[:self.waiting]
        with kernel_lock():
            if frames.shape[3] == 4:
                _add_rgba(frames, self.table, self.total)
            else:
                n = frames.shape[0]
                _add_flat(frames.reshape(n, -1), self.table, self.total.reshape(-1))
        self.waiting = 0

    def result(self) -> np.ndarray:
        """The mean as an 8-bit frame, rounded as the renderer rounds (its sRGB cell
        tables: floor(255 v + 0.5) after the sRGB curve); alpha as floor(255 a + 0.5)."""
        from animator.render.encode import SRGB_CELL_LEVEL, SRGB_CELL_THRESHOLD
        from animator.runtime import kernel_lock

        self._flush()
        out = np.empty(self.total.shape, np.uint8)
        with kernel_lock():
            _encode_mean(self.total, float(self.count), self.encoding == "srgb",
                         self.tone == "printer", SRGB_CELL_LEVEL, SRGB_CELL_THRESHOLD, out)
        return out


_kept = threading.local()


def _buffers(shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """This thread's held frames and sum for frames of `shape` (the sum zeroed): kept
    from frame to frame, as the renderer keeps its workspace, so that a blurred video
    does not fault in fresh memory for every frame."""
    found = getattr(_kept, "buffers", None)
    if found is None or found[1].shape != shape:
        found = _kept.buffers = (np.empty((GROUP,) + shape, np.uint8),
                                 np.zeros(shape, np.float32))
    else:
        found[1].fill(0.0)
    return found


def mean_of(frames, encoding: str, tone: str) -> np.ndarray:
    """The blur's mean of these 8-bit frames (RGB, or RGBA with straight alpha)."""
    mean = _Mean(encoding, tone)
    for image in frames:
        mean.add(image)
    return mean.result()


@njit(parallel=True, cache=True)
def _add_flat(frames, table, total):
    """total += the decoded values of every frame (RGB: no alpha; flat views)."""
    n, size = frames.shape
    chunk = 4096
    for c in prange((size + chunk - 1) // chunk):
        for i in range(c * chunk, min(size, (c + 1) * chunk)):
            acc = np.float32(0.0)
            for j in range(n):
                acc += table[frames[j, i]]
            total[i] += acc


@njit(parallel=True, cache=True)
def _add_rgba(frames, table, total):
    """total += every frame's colors premultiplied by its alpha, and the alpha."""
    n, h, w, _ = frames.shape
    for y in prange(h):
        for x in range(w):
            r = np.float32(0.0)
            g = np.float32(0.0)
            b = np.float32(0.0)
            a_sum = np.float32(0.0)
            for j in range(n):
                a = np.float32(frames[j, y, x, 3]) / np.float32(255.0)
                r += table[frames[j, y, x, 0]] * a
                g += table[frames[j, y, x, 1]] * a
                b += table[frames[j, y, x, 2]] * a
                a_sum += a
            total[y, x, 0] += r
            total[y, x, 1] += g
            total[y, x, 2] += b
            total[y, x, 3] += a_sum


@njit(inline="always")
def _level(v, srgb, lut, thresholds):
    """The 8-bit level of a linear value, as the renderer's strips encode it
    (render/shading.py _level): clamped to [0, 1], then the sRGB cell table
    (render.encode.SRGB_CELL_LEVEL and SRGB_CELL_THRESHOLD) or floor(255 v + 0.5)."""
    v = min(1.0, max(0.0, v))
    if srgb:
        i = np.uint64(v * LUT_SIZE)
        return np.int64(lut[i]) + np.int64(v >= thresholds[i])
    return np.int64(v * 255.0 + 0.5)


@njit(parallel=True, cache=True)
def _encode_mean(total, count, srgb, printer, lut, thresholds, out):
    h, w, c = total.shape
    for y in prange(h):
        for x in range(w):
            weight = count
            if c == 4:
                a = np.float64(total[y, x, 3])
                weight = a
                level = np.int64(np.floor(255.0 * min(max(a / count, 0.0), 1.0) + 0.5))
                out[y, x, 3] = level
            for k in range(3):
                v = np.float64(total[y, x, k]) / weight if weight > 0 else 0.0
                level = _level(v, srgb, lut, thresholds)
                out[y, x, k] = 255 - level if printer else level
