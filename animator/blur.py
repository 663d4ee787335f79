"""Motion blur: a frame as the mean, in linear light, of renders spread over the shutter.

`render.motion_blur: {samples: n, shutter: s}` makes the picture at time t the mean of
n renders at the times (STORYBOARD.md, "Output: transparency, motion blur, sound")

    t_k = t + ((k + 1/2) / n - 1/2) * s / fps,      k = 0 .. n - 1,

each clamped to [0, duration], or wrapped into [0, duration) when the output loops (so
the last frame of a loop blurs into the first). The times are exact Fractions and
every frame is a pure function of (timeline, t), so a frame is the same whichever
process, worker or machine renders it: chunked renders, --workers, Dask, --manifest,
the sheet and `still` all come through `frame` here (api.render_frame, api.frames).
samples 1 is the plain render, untouched (byte for byte the frame without blur).

It sits above the renderer (the timeline's times and the renderer's frames): each sub-
frame is rendered to 8 bits as usual, decoded back to linear light (the inverse of
`render.encoding` and `render.tone`; alpha, when there is one, is coverage and stays
as it is), averaged (colors weighted by their alpha: straight alpha is averaged as
premultiplied and divided again), and encoded once more with the renderer's rounding
(render.encode.to_8bit). Decoding a level gives the middle of its interval, so n
equal sub-frames give the frame back exactly. The two functions `_linear_render` and
`_encode` are the only places that know this: once the renderer can hand back its
linear float output (before dithering and 8-bit rounding), `_linear_render` returns
that and `_encode` becomes the renderer's own encoder (dither included), and the
8-bit round trip (at most half a level of error per sub-frame, averaged) is gone.

Cost: `samples` renders per frame, plus the averaging (a few ms a 640x480 frame).
"""
from __future__ import annotations

from fractions import Fraction
from typing import TYPE_CHECKING, Callable

import numpy as np

if TYPE_CHECKING:
    from animator.scene.state import FrameState
    from animator.tweening.track import Timeline, TimeLike

Renderer = Callable[["FrameState"], np.ndarray]


def sample_times(t: TimeLike, samples: int, shutter: Fraction, fps: Fraction,
                 duration: Fraction, loop: bool) -> list[Fraction]:
    """The times of a frame's sub-frame renders (the contract's formula), clamped to
    [0, duration] or, when the output loops, wrapped into [0, duration)."""
    from animator.tweening.track import exact_time

    t = exact_time(t)
    if samples <= 1:
        return [t]
    shutter, fps, duration = Fraction(shutter), Fraction(fps), Fraction(duration)
    times = []
    for k in range(samples):
        s = t + (Fraction(2 * k + 1, 2 * samples) - Fraction(1, 2)) * shutter / fps
        if loop and duration > 0:
            s = s % duration
        else:
            s = min(max(s, Fraction(0)), duration)
        times.append(s)
    return times


def timeline_times(timeline: Timeline, t: TimeLike) -> list[Fraction]:
    """The sub-frame times of the picture at t for this timeline's blur settings."""
    scene = timeline.scene
    return sample_times(t, scene.blur_samples, scene.blur_shutter, timeline.fps,
                        timeline.duration, timeline.loop)


def frame(timeline: Timeline, t: TimeLike, render: Renderer | None = None) -> np.ndarray:
    """The picture at time t: the plain render, or the mean of the blur's renders."""
    if render is None:
        from animator.render import render as render_state

        render = render_state
    times = timeline_times(timeline, t)
    if len(times) == 1:
        return render(timeline.at(times[0]))
    scene = timeline.scene
    total = None
    for s in times:
        linear = _linear_render(render(timeline.at(s)), scene.encoding, scene.tone)
        total = linear if total is None else total + linear
    return _encode(total / len(times), scene.encoding, scene.tone)


# -- what changes when the renderer hands back linear light ------------------------------

def _decode_table(encoding: str) -> np.ndarray:
    """Linear light of each 8-bit level: the middle of what encodes to it."""
    levels = np.arange(256, dtype=np.float64) / 255.0
    if encoding == "srgb":
        from animator.render.encode import srgb_decode

        levels = srgb_decode(levels)
    return levels


def _linear_render(image: np.ndarray, encoding: str, tone: str) -> np.ndarray:
    """A rendered 8-bit frame as float64 linear light; with alpha, the colors
    premultiplied by it and alpha (coverage, 0..1) last."""
    values = 255 - image[:, :, :3] if tone == "printer" else image[:, :, :3]
    linear = _decode_table(encoding)[values]
    if image.shape[2] == 4:
        alpha = image[:, :, 3:4] / 255.0
        return np.concatenate((linear * alpha, alpha), axis=2)
    return linear


def _encode(mean: np.ndarray, encoding: str, tone: str) -> np.ndarray:
    """The mean of `_linear_render` outputs as an 8-bit frame (as the renderer rounds)."""
    from animator.render.encode import to_8bit

    color = mean[:, :, :3]
    if mean.shape[2] == 4:
        alpha = mean[:, :, 3:4]
        color = np.divide(color, alpha, out=np.zeros_like(color), where=alpha > 0)
        levels = to_8bit(color, encoding, tone)
        a = np.floor(255.0 * np.clip(alpha, 0.0, 1.0) + 0.5).astype(np.uint8)
        return np.ascontiguousarray(np.concatenate((levels, a), axis=2))
    return np.ascontiguousarray(to_8bit(color, encoding, tone))
