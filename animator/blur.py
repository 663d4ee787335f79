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

It sits above the renderer (the timeline's times and the renderer's frames), and takes
from it the frames before they are encoded: each sub-frame is rendered in linear light
(`render.render_linear`: before `render.encoding`, `tone`, `dither` and the rounding;
with alpha, the colors premultiplied by the coverage, and the coverage) and added, in
float64, into one sum, which the renderer's own encoder (`render.encode_linear`: the
same per-value encoders and dither pattern as a plain frame's) turns into the frame
once: sum / n, the colors divided by the summed alpha when there is one (straight
alpha averaged as premultiplied). The sub-frames are added as they are drawn, row by
row, so there is no pass over the pixels per sub-frame but the renderer's, and one
encoding pass a frame. n equal sub-frames give the plain frame back.

Cost: `samples` renders per frame, plus adding each one's rows to the sum and one
encoding (benchmarks/motion_blur.py).
"""
from __future__ import annotations

import threading
from fractions import Fraction
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from animator.tweening.track import Timeline, TimeLike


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


def frame(timeline: Timeline, t: TimeLike) -> np.ndarray:
    """The picture at time t: the plain render, or the mean of the blur's renders."""
    from animator.render import encode_linear, render, render_linear

    times = timeline_times(timeline, t)
    if len(times) == 1:
        return render(timeline.at(times[0]))
    total = None
    for k, s in enumerate(times):
        state = timeline.at(s)
        if total is None:
            total = _sum_buffer((int(state.size[1]), int(state.size[0]),
                                 4 if state.transparent else 3))
        render_linear(state, into=total, add=k > 0)
    return encode_linear(total, state.encoding, state.tone, state.dither, len(times))


_kept = threading.local()


def _sum_buffer(shape: tuple[int, ...]) -> np.ndarray:
    """This thread's sum for frames of `shape` (its contents stale: the first sub-frame
    is written, not added): kept from frame to frame, as the renderer keeps its
    workspace, so that a blurred video does not fault in fresh memory for every frame."""
    found = getattr(_kept, "total", None)
    if found is None or found.shape != shape:
        found = _kept.total = np.empty(shape, np.float64)
    return found


def mean_of(frames, encoding: str, tone: str, dither: bool = False) -> np.ndarray:
    """The blur's mean of these linear frames (render.render_linear's: RGB, or RGBA with
    the colors premultiplied), encoded as the renderer encodes."""
    from animator.render import encode_linear

    frames = list(frames)
    total = np.zeros(frames[0].shape, np.float64)
    for linear in frames:
        total += linear
    return encode_linear(total, encoding, tone, dither, len(frames))
