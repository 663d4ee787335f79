"""The curve atlas: every animated property plotted over time, value and speed.

Everything drawn comes from `Timeline.sample` (see :func:`curve_data`): the curve
itself on a dense grid of times (the frame times, a fine uniform grid, every key time
and the instant before each key, so jumps are drawn as jumps), the frames as dots on
it (their spacing is the easing), the keys as diamonds, and the speed, which is the
distance between neighbouring samples over the time between them (angles for
orientations and directions). Where a value leaves the range of the two keys it runs
between (a `back` or `elastic` ease, a spring) the curve is drawn thick in red: that
is overshoot. Where a value jumps (a cut, `hold`, `steps`) the speed is left out and
a dotted line marks the jump.

A bezier track's handles are drawn from their keys (thin lines ending in dots), and a
storyboard with several cameras gets a strip on top naming the camera live at each
time. Noise is part of the sampled values, so it shows as it moves.

matplotlib draws it (`pip install '.[plot]'` in a clone, or `pip install matplotlib`),
through its Agg canvas only: no pyplot, no global backend switch.
"""
from __future__ import annotations

import bisect
import os
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np

from animator.errors import ExternalFailure
from animator.inspect import channel_names
from animator.output.files import atomic_write
from animator.tweening.track import Timeline

#: Samples of the uniform grid over the whole duration (frame times are added to it).
GRID = 600
#: How long before a key the "just before" sample is taken, as a share of the gap to
#: the previous sample time: small enough to look like the key, large enough not to
#: snap onto it (the timeline snaps within 1e-9 s).
BEFORE = Fraction(1, 1000)
#: A step between two samples is a jump when it is this many times both its neighbours.
JUMP_RATIO = 8.0

OVERSHOOT = "#f0a020"
CHANNEL_COLORS = {"x": "#d6453d", "y": "#3f9e4d", "z": "#3b6fd1", "w": "#7a7a7a",
                  "r": "#d6453d", "g": "#3f9e4d", "b": "#3b6fd1", "u": "#d6453d",
                  "v": "#3f9e4d", "": "#333340"}


@dataclass(frozen=True, eq=False)
class Curve:
    """What the atlas draws for one property; every value is from `Timeline.sample`."""

    name: str
    kind: str
    channels: tuple[str, ...]  # column names of `values` ("x", "y", "z"; ("",) for a number)
    times: tuple[Fraction, ...]  # the dense sample times, sorted
    values: np.ndarray  # timeline.sample(name, times): (n,) or (n, d); object for discrete
    frame_times: tuple[Fraction, ...]  # every output frame's time
    frame_values: np.ndarray  # timeline.sample(name, frame_times)
    key_times: tuple[Fraction, ...]  # the track's keys (with the implicit one at 0)
    key_values: np.ndarray  # the value at each key (just before it for a cut's first key)
    speed: np.ndarray  # (n,) distance per second; NaN at jumps and for discrete values
    speed_unit: str
    jumps: tuple[Fraction, ...]  # times where the value jumps
    overshoot: np.ndarray  # (n, d) bool: outside the range of the two keys around it

    @property
    def seconds(self) -> np.ndarray:
        return np.array([float(t) for t in self.times])

    def matrix(self) -> np.ndarray:
        """The values as an (n, d) float array (numbers get one column)."""
        return self.values.reshape(len(self.times), -1).astype(np.float64)


def animated(timeline: Timeline) -> list[str]:
    """The names of the properties that have keys, in the timeline's order."""
    return list(timeline.tracks)


def sample_times(timeline: Timeline, grid: int = GRID) -> tuple[list[Fraction], list[Fraction]]:
    """(dense times, frame times): the grid the curves are drawn on, and the frames."""
    duration = timeline.duration
    frames = [timeline.frame_time(i) for i in range(timeline.frame_count)]
    dense = set(frames)
    if duration > 0:
        dense.update(duration * Fraction(i, grid) for i in range(grid + 1))
    keys = sorted({t for track in timeline.tracks.values() for t in track.times})
    dense.update(t for t in keys if t <= max(duration, frames[-1]))
    ordered = sorted(dense)
    before = []
    for t in keys:
        i = bisect.bisect_left(ordered, t)
        if 0 < i and ordered[i - 1] < t:
            before.append(t - (t - ordered[i - 1]) * BEFORE)
    return sorted(dense.union(before)), frames


def _distance(kind: str, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance between consecutive rows: degrees for rotations and directions."""
    if kind == "quaternion":
        dots = np.abs(np.sum(a * b, axis=-1))
        return np.degrees(2 * np.arccos(np.clip(dots, 0.0, 1.0)))
    if kind == "direction":
        na = a / np.linalg.norm(a, axis=-1, keepdims=True)
        nb = b / np.linalg.norm(b, axis=-1, keepdims=True)
        return np.degrees(np.arccos(np.clip(np.sum(na * nb, axis=-1), -1.0, 1.0)))
    return np.linalg.norm(b - a, axis=-1)


def _unit(name: str, kind: str) -> str:
    prop = name.split(".", 1)[1] if "." in name else name
    if kind in ("quaternion", "direction", "euler") or prop == "fov":
        return "°/s"
    if kind in ("vector", "target") and prop in ("position", "look_at", "up"):
        return "units/s"
    return "/s"


def _jumps(kind: str, m: np.ndarray, times: list[Fraction]) -> np.ndarray:
    """Boolean per interval (n - 1,): does the value jump between samples i and i+1?"""
    n = len(times)
    if n < 2:
        return np.zeros(0, dtype=bool)
    steps = _distance(kind, m[:-1], m[1:])
    scale = float(np.nanmax(np.ptp(m, axis=0))) if len(m) else 0.0
    tiny = 1e-9 * (scale + 1e-12) + 1e-12
    left = np.concatenate([[0.0], steps[:-1]])
    right = np.concatenate([steps[1:], [0.0]])
    return (steps > tiny) & (steps > JUMP_RATIO * left) & (steps > JUMP_RATIO * right)


def _speed(kind: str, m: np.ndarray, times: list[Fraction], jumps: np.ndarray) -> np.ndarray:
    n = len(times)
    speed = np.full(n, np.nan)
    if n < 2:
        return speed
    t = np.array([float(x) for x in times])
    dt = np.diff(t)
    rates = _distance(kind, m[:-1], m[1:]) / np.where(dt > 0, dt, np.nan)
    rates[jumps] = np.nan
    # the instants just before keys are there to draw jumps sharply; over so short an
    # interval a rate says more about rounding (or a jump) than about the motion
    rates[dt < 0.25 * np.median(dt)] = np.nan
    # a sample's speed: the mean of the rates on either side (only the one side at the
    # ends and next to a jump; NaN with neither)
    both = np.stack([np.concatenate([[np.nan], rates]), np.concatenate([rates, [np.nan]])])
    finite = np.isfinite(both)
    count = finite.sum(axis=0)
    total = np.where(finite, both, 0.0).sum(axis=0)
    return np.where(count > 0, total / np.maximum(count, 1), np.nan)


def _key_values(timeline: Timeline, name: str, times: tuple[Fraction, ...]) -> np.ndarray:
    """The value at each key; for a cut's earlier key, the value the moment before."""
    at = []
    for i, t in enumerate(times):
        if i + 1 < len(times) and times[i + 1] == t and t > 0:
            previous = next((p for p in reversed(times[:i]) if p < t), Fraction(0))
            at.append(t - max((t - previous) * Fraction(1, 10**6), Fraction(1, 10**8)))
        else:
            at.append(t)
    return timeline.sample(name, at)


def _overshoot(kind: str, curve_times: list[Fraction], m: np.ndarray,
               key_times: tuple[Fraction, ...], key_m: np.ndarray, track) -> np.ndarray:
    """Per sample and channel: outside the range of the two keys around it (by more
    than 0.1 % of the channel's range). Rotations and directions leave the arc between
    their keys instead: every channel is marked where the value is farther from
    either key than the keys are from each other."""
    out = np.zeros(m.shape, dtype=bool)
    if len(key_times) < 2:
        return out
    span = np.ptp(np.vstack([m, key_m]), axis=0)
    tol = 1e-3 * span + 1e-9
    angular = kind in ("quaternion", "direction")
    for i, t in enumerate(curve_times):
        local = track.local_time(t)
        j = bisect.bisect_right(key_times, local)
        if j == 0 or j >= len(key_times):
            continue
        k0 = j - 1
        while k0 + 1 < len(key_times) and key_times[k0 + 1] == key_times[k0]:
            k0 += 1  # after a cut: from the last key at that time
        k1 = j
        if key_times[k1] <= local:
            continue
        if angular:
            a, b, v = key_m[k0][None], key_m[k1][None], m[i][None]
            arc = float(_distance(kind, a, b)[0])
            far = max(float(_distance(kind, a, v)[0]), float(_distance(kind, b, v)[0]))
            out[i] = far > arc * 1.001 + 1e-6
            continue
        low = np.minimum(key_m[k0], key_m[k1]) - tol
        high = np.maximum(key_m[k0], key_m[k1]) + tol
        out[i] = (m[i] < low) | (m[i] > high)
    return out


def curve_data(timeline: Timeline, name: str, grid: int = GRID,
               times: tuple[list[Fraction], list[Fraction]] | None = None) -> Curve:
    """The samples the atlas draws for one property, all from `timeline.sample`.

    `times`: (dense, frames) from :func:`sample_times`, when already made."""
    timeline.keys(name)  # KeyError with a did-you-mean for an unknown name
    kind = timeline.kinds[name]
    track = timeline.tracks.get(name)
    times, frames = sample_times(timeline, grid) if times is None else times
    values = timeline.sample(name, times)
    frame_values = timeline.sample(name, frames)
    # where the motion passes its keys (not their written times under pace: uniform)
    key_times = tuple(track.pass_times()) if track is not None else ()
    key_values = _key_values(timeline, name, key_times) if key_times else values[:0]
    n = len(times)
    if kind == "discrete":
        channels: tuple[str, ...] = ("",)
        return Curve(name, kind, channels, tuple(times), values, tuple(frames), frame_values,
                     key_times, key_values, np.full(n, np.nan), "", (),
                     np.zeros((n, 1), dtype=bool))
    m = values.reshape(n, -1).astype(np.float64)
    channels = channel_names(kind, m.shape[1]) if m.shape[1] > 1 else ("",)
    jumps = _jumps(kind, m, times)
    speed = _speed(kind, m, times, jumps)
    jump_times = tuple(times[i + 1] for i in np.flatnonzero(jumps))
    key_m = key_values.reshape(len(key_times), -1).astype(np.float64) if key_times else \
        np.zeros((0, m.shape[1]))
    overshoot = _overshoot(kind, times, m, key_times, key_m, track) if key_times else \
        np.zeros(m.shape, dtype=bool)
    return Curve(name, kind, channels, tuple(times), values, tuple(frames), frame_values,
                 key_times, key_values, speed, _unit(name, kind), jump_times, overshoot)


# ---------------------------------------------------------------- drawing

def _matplotlib():
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise ExternalFailure(
            "animator curves needs matplotlib: pip install matplotlib (in a clone of "
            "animator, .venv/bin/pip install '.[plot]' does it)") from None
    return Figure, FigureCanvasAgg


def _fmt(v: float) -> str:
    return f"{v:.4g}"


def _seconds(t: Fraction) -> str:
    return f"{t.numerator} s" if t.denominator == 1 else f"{float(t):.3g} s"


def _describe(timeline: Timeline, name: str) -> str:
    track = timeline.tracks.get(name)
    if track is None:
        return "not keyed"
    count = len(track.times)
    parts = [f"{count} key{'s' if count != 1 else ''}", f"curve {track.options.curve}"]
    if track.paced:  # the keys' own eases are ignored; the track's shapes the whole
        parts.append(f"ease {track.options.ease} over the whole path")
    else:
        eases = []
        for i in range(1, len(track.times)):
            if track.times[i] > track.times[i - 1] and track.eases[i] not in eases:
                eases.append(track.eases[i])
        if eases:
            parts.append("eases " + ", ".join(eases))
    o = track.options
    if o.curve == "bezier":
        parts[1] += f" ({o.handles}, smoothing {o.smoothing})"
    if o.loop != "hold":
        parts.append(f"loop {o.loop}")
    if o.pace:
        parts.append(f"pace {o.pace}")
    if o.delay:
        parts.append(f"delay {_seconds(o.delay)}")
    if o.iterations != 1:
        parts.append("iterations " + ("infinite" if o.iterations == float("inf")
                                      else f"{float(o.iterations):g}"))
    if o.direction != "normal":
        parts.append(o.direction)
    if o.noise is not None:
        amplitude = ", ".join(f"{a:g}" for a in o.noise.amplitude)
        parts.append(f"noise {amplitude} at {o.noise.frequency:g}/s (dashed: the noise "
                     "alone, right axis)")
    return " · ".join(parts)


def handle_lines(timeline: Timeline, name: str) -> list[tuple[int, np.ndarray]]:
    """A bezier track's handles as drawn: (channel, 3 x 2 points: left handle, key,
    right handle as (seconds, value)), values as `sample` gives them (sRGB colors).
    Only for tracks whose keys' clock is the storyboard's (no delay or repeats)."""
    track = timeline.tracks.get(name)
    if track is None or track.options.curve != "bezier" or not track.timing.plain or \
            not hasattr(track.curve, "left"):
        return []
    curve = track.curve
    color = timeline.kinds[name] == "color" and timeline.scene.encoding == "srgb"
    out = []
    for k in range(len(track.times)):
        for c in range(curve.values.shape[1]):
            points = np.array([[curve.left[k, 0, c], curve.left[k, 1, c]],
                               [float(track.times[k]), curve.values[k, c]],
                               [curve.right[k, 0, c], curve.right[k, 1, c]]])
            if color:
                from animator.scene.color import linear_to_srgb

                points[:, 1] = linear_to_srgb(np.clip(points[:, 1], 0, None))
            out.append((c, points))
    return out


def camera_spans(timeline: Timeline) -> list[tuple[float, float, str]]:
    """(from, to, camera) for each stretch of the storyboard one camera is live."""
    end = float(max(timeline.duration, timeline.frame_time(max(timeline.frame_count - 1, 0))))
    spans: list[tuple[float, float, str]] = []
    live, since = "camera", 0.0
    for time, name in timeline.cuts:
        t = float(time)
        if name != live or t == 0:
            if t > since:
                spans.append((since, t, live))
            live, since = name, t
    spans.append((since, max(end, since), live))
    return spans


def figure(timeline: Timeline, names: list[str] | None = None, *, title: str | None = None,
           subtitle: str | None = None, width: float = 11.0):
    """A matplotlib Figure of the curves (one row per property: value, speed)."""
    Figure, FigureCanvasAgg = _matplotlib()
    from matplotlib.gridspec import GridSpec

    names = animated(timeline) if names is None else list(names)
    samples = sample_times(timeline)
    curves = [curve_data(timeline, n, times=samples) for n in names]
    rows = max(1, len(curves))
    strip = len(timeline.scene.cameras) > 1 or bool(timeline.cuts)
    row_h, head, foot = 2.1, 1.55, 0.35  # inches
    strip_h = 1.25 if strip else 0.0
    height = head + strip_h + rows * row_h + foot
    fig = Figure(figsize=(width, height), dpi=100, facecolor="white")
    FigureCanvasAgg(fig)
    grid = GridSpec(rows, 2, figure=fig, width_ratios=[3, 2], left=0.085, right=0.985,
                    top=1 - (head + strip_h) / height, bottom=foot / height, hspace=0.75,
                    wspace=0.16)
    fig.text(0.085, 1 - 0.22 / height, title or timeline.name, fontsize=15,
             fontweight="bold", va="top")
    if subtitle:
        fig.text(0.085, 1 - 0.52 / height, subtitle, fontsize=9.5, color="#666", va="top",
                 linespacing=1.5)
    if not curves:
        ax = fig.add_subplot(grid[0, :])
        ax.text(0.5, 0.5, "nothing is animated: no property has keys", ha="center",
                va="center", fontsize=12, color="#666", transform=ax.transAxes)
        ax.set_axis_off()
        return fig
    end = float(max(timeline.duration, timeline.frame_time(timeline.frame_count - 1)))
    if strip:
        _draw_cameras(fig, timeline, end, (head - 0.05) / height, 0.4 / height)
    for row, curve in enumerate(curves):
        value_ax = fig.add_subplot(grid[row, 0])
        speed_ax = fig.add_subplot(grid[row, 1], sharex=value_ax)
        _draw_value(value_ax, curve, timeline)
        _draw_handles(value_ax, curve, timeline)
        _draw_noise(value_ax, curve, timeline)
        _draw_speed(speed_ax, curve)
        for ax in (value_ax, speed_ax):
            _time_axis(ax, curve, end)
        value_ax.set_title(curve.name, loc="left", fontsize=11, fontweight="bold", pad=14)
        value_ax.text(0, 1.015, _describe(timeline, curve.name), transform=value_ax.transAxes,
                      fontsize=8, color="#666", va="bottom")
        speed_ax.set_title(f"speed ({curve.speed_unit})" if curve.speed_unit else "speed",
                           loc="left", fontsize=9, color="#444", pad=14)
    return fig


CAMERA_COLORS = ("#e8e2d4", "#cfe0f0", "#f3d9c8", "#d8ecd2", "#e6d6ee", "#f0e7b8")


def _draw_cameras(fig, timeline: Timeline, end: float, top: float, height: float) -> None:
    """A strip over the curves: which camera is live when (cuts as its edges)."""
    # as wide as the value column below it (GridSpec: 3:2 columns, wspace 0.16)
    value_width = (0.985 - 0.085) / (2 + 0.16) * 2 * 3 / 5
    ax = fig.add_axes((0.085, 1 - top - height, value_width, height))
    ax.set_gid("cameras")
    names = list(timeline.scene.cameras)
    for start, stop, name in camera_spans(timeline):
        color = CAMERA_COLORS[names.index(name) % len(CAMERA_COLORS)]
        ax.axvspan(start, stop, color=color, linewidth=0)
        ax.text((start + stop) / 2, 0.5, name, ha="center", va="center", fontsize=8.5,
                color="#333", clip_on=True)
    for time, _ in timeline.cuts:
        ax.axvline(float(time), color="#d6453d", linewidth=0.8, linestyle=":")
    ax.set_xlim(-0.01 * max(end, 1e-9), end * 1.01 if end > 0 else 1)
    ax.set_ylim(0, 1)
    ax.set_yticks([])
    ax.xaxis.set_major_formatter(_seconds_formatter())
    ax.tick_params(axis="x", labelsize=7)
    ax.set_title("live camera", loc="left", fontsize=9, color="#444", pad=3)
    for side in ("top", "right", "left"):
        ax.spines[side].set_visible(False)


def _draw_noise(ax, curve: Curve, timeline: Timeline) -> None:
    """A noisy track's noise alone, on its own axis at the right (thin lines): small
    beside the values it moves, it would not show on theirs."""
    track = timeline.tracks.get(curve.name)
    if track is None or track.options.noise is None or curve.kind == "discrete":
        return
    noise = track.noise_at(curve.seconds)
    twin = ax.twinx()
    twin.set_gid(f"noise:{curve.name}")
    for c in range(noise.shape[1]):
        if not np.any(noise[:, c]):
            continue  # amplitude 0 in this channel
        name = curve.channels[c] if c < len(curve.channels) else ""
        line, = twin.plot(curve.seconds, noise[:, c], color=CHANNEL_COLORS.get(name, "#333340"),
                          linewidth=0.7, alpha=0.55, linestyle="--", zorder=2)
        line.set_gid(f"noise:{curve.name}:{name}")
    top = float(np.abs(noise).max()) or 1.0
    twin.set_ylim(-1.15 * top, 1.15 * top)
    twin.tick_params(axis="y", labelsize=7, colors="#888")
    for side in ("top", "left"):
        twin.spines[side].set_visible(False)


def _draw_handles(ax, curve: Curve, timeline: Timeline) -> None:
    """A bezier track's handles: a thin line from each handle through its key."""
    lines = handle_lines(timeline, curve.name)
    if not lines:
        return
    m = curve.matrix()
    for c, points in lines:
        if c >= m.shape[1] or np.ptp(m[:, c]) <= 1e-12 * (abs(m[0, c]) + 1):
            continue  # a channel that never moves: no handles to show
        color = CHANNEL_COLORS.get(curve.channels[c] if c < len(curve.channels) else "",
                                   "#333340")
        line, = ax.plot(points[:, 0], points[:, 1], color=color, linewidth=0.7, alpha=0.6,
                        zorder=4)
        line.set_gid(f"handles:{curve.name}:{curve.channels[c]}")
        ax.plot(points[[0, 2], 0], points[[0, 2], 1], "o", markersize=2.6, color=color,
                alpha=0.75, zorder=4)


def _time_axis(ax, curve: Curve, end: float) -> None:
    ax.set_xlim(-0.01 * max(end, 1e-9), end * 1.01 if end > 0 else 1)
    # the frame times as ticks along the bottom: where the video samples the curve
    # (one collection of short lines: as many tick objects would be slow to draw)
    ticks = ax.vlines([float(t) for t in curve.frame_times], 0, 0.045,
                      transform=ax.get_xaxis_transform(), colors="#9a9a9a", linewidth=0.5,
                      zorder=1)
    ticks.set_gid(f"frames:{curve.name}")
    ax.tick_params(axis="both", labelsize=8)
    ax.xaxis.set_major_formatter(_seconds_formatter())
    for t in sorted(set(curve.key_times)):
        ax.axvline(float(t), color="#c9c4b8", linewidth=0.8, linestyle="--", zorder=0)
    for t in curve.jumps:
        ax.axvline(float(t), color="#d6453d", linewidth=0.8, linestyle=":", zorder=0)
    ax.grid(axis="y", color="#eee", linewidth=0.6)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


def _seconds_formatter():
    from matplotlib.ticker import FuncFormatter

    return FuncFormatter(lambda v, _: f"{v:g} s")


def _label(v) -> str:
    """A discrete value as a storyboard writes it: true, false, phong."""
    return str(v).lower() if isinstance(v, (bool, np.bool_)) else str(v)


def _draw_value(ax, curve: Curve, timeline: Timeline) -> None:
    x = curve.seconds
    fx = np.array([float(t) for t in curve.frame_times])
    kx = np.array([float(t) for t in curve.key_times])
    if curve.kind == "discrete":
        labels: list[str] = []  # in the order they first appear, from the bottom up
        for v in [*curve.values, *curve.key_values]:
            if _label(v) not in labels:
                labels.append(_label(v))
        index = {label: i for i, label in enumerate(labels)}
        y = np.array([index[_label(v)] for v in curve.values], dtype=float)
        line, = ax.plot(x, y, drawstyle="steps-post", color=CHANNEL_COLORS[""], linewidth=1.4)
        line.set_gid(f"value:{curve.name}:")
        ax.plot(fx, [index[_label(v)] for v in curve.frame_values], "o", markersize=2,
                color=CHANNEL_COLORS[""])
        if len(kx):
            ax.plot(kx, [index[_label(v)] for v in curve.key_values], "D", markersize=5,
                    color="#222", zorder=5)
        ax.set_yticks(range(len(labels)), labels)
        ax.set_ylim(-0.5, len(labels) - 0.5)
        return
    m = curve.matrix()
    fm = curve.frame_values.reshape(len(curve.frame_times), -1).astype(np.float64)
    km = curve.key_values.reshape(len(curve.key_times), -1).astype(np.float64) \
        if len(curve.key_times) else np.zeros((0, m.shape[1]))
    handles = []
    overshoot_shown = False
    for c, label, same in _channel_groups(curve, m):
        color = CHANNEL_COLORS.get(curve.channels[c], "#333340") if len(same) == 1 else "#333340"
        column = m[:, c]
        constant = np.ptp(column) <= 1e-12 * (abs(column[0]) + 1)
        if constant and len(curve.channels) > 1:
            line, = ax.plot(x, column, color=color, linewidth=0.9, linestyle=":", alpha=0.7,
                            label=f"{label} = {_fmt(column[0])}")
            line.set_gid(f"value:{curve.name}:{curve.channels[c]}")
            handles.append(line)
            continue
        line, = ax.plot(x, column, color=color, linewidth=1.4, label=label, zorder=3)
        line.set_gid(f"value:{curve.name}:{curve.channels[c]}")
        handles.append(line)
        ax.plot(fx, fm[:, c], "o", markersize=2.2, color=color, zorder=4)
        if len(km):
            ax.plot(kx, km[:, c], "D", markersize=5, markerfacecolor="white",
                    markeredgecolor=color, markeredgewidth=1.3, zorder=5)
        over = curve.overshoot[:, c]
        if np.any(over):
            bound = _bounds(curve, c, m)
            band = ax.fill_between(x, bound, column, where=over, color=OVERSHOOT, alpha=0.45,
                                   linewidth=0, zorder=2, interpolate=True, label="overshoot")
            band.set_gid(f"overshoot:{curve.name}:{curve.channels[c]}")
            if not overshoot_shown:
                overshoot_shown = True
                overshoot_handle = band
    if overshoot_shown:
        handles.append(overshoot_handle)
    if len(handles) > 1 or overshoot_shown:
        # on the title's line, at the right: out of the way of the curves and the text
        from matplotlib.transforms import offset_copy

        above = offset_copy(ax.transAxes, fig=ax.figure, y=15, units="points")
        ax.legend(handles=handles, fontsize=7.5, loc="lower right", bbox_to_anchor=(1.0, 1.0),
                  bbox_transform=above, ncol=len(handles), frameon=False, handlelength=1.4,
                  borderaxespad=0.0, columnspacing=1.0)


def _channel_groups(curve: Curve, m: np.ndarray) -> list[tuple[int, str, list[int]]]:
    """(column, label, columns it stands for): channels equal everywhere are drawn once
    ('x = y = z' for a uniform scale)."""
    groups: list[tuple[int, str, list[int]]] = []
    taken: set[int] = set()
    for c in range(m.shape[1]):
        if c in taken:
            continue
        same = [d for d in range(c, m.shape[1]) if d not in taken
                and np.array_equal(m[:, c], m[:, d])]
        taken.update(same)
        names = [curve.channels[d] for d in same]
        label = " = ".join(names) if names[0] else curve.name.split(".", 1)[-1]
        groups.append((c, label, same))
    return groups


def _bounds(curve: Curve, c: int, m: np.ndarray) -> np.ndarray:
    """Per sample, the nearer edge of the keyed range it overshoots (for the band)."""
    km = curve.key_values.reshape(len(curve.key_times), -1).astype(np.float64)
    lo, hi = km[:, c].min(), km[:, c].max()
    column = m[:, c]
    bound = column.copy()
    for i in np.flatnonzero(curve.overshoot[:, c]):
        t = curve.times[i]
        j = min(max(bisect.bisect_right(curve.key_times, t), 1), len(curve.key_times) - 1)
        a, b = km[j - 1, c], km[j, c]
        low, high = (min(a, b), max(a, b)) if len(km) > 1 else (lo, hi)
        bound[i] = high if column[i] > high else low
    return bound


def _draw_speed(ax, curve: Curve) -> None:
    x = curve.seconds
    if curve.kind == "discrete":
        ax.text(0.5, 0.5, "switches: no speed", ha="center", va="center", fontsize=9,
                color="#888", transform=ax.transAxes)
        ax.set_yticks([])
        return
    line, = ax.plot(x, curve.speed, color="#555560", linewidth=1.2)
    line.set_gid(f"speed:{curve.name}")
    ax.fill_between(x, 0, np.nan_to_num(curve.speed), color="#555560", alpha=0.08, linewidth=0)
    fx = np.array([float(t) for t in curve.frame_times])
    idx = np.searchsorted(np.array(curve.times, dtype=object), np.array(curve.frame_times,
                                                                         dtype=object))
    ax.plot(fx, curve.speed[np.clip(idx, 0, len(x) - 1)], "o", markersize=1.8,
            color="#555560", zorder=4)
    finite = curve.speed[np.isfinite(curve.speed)]
    top = float(finite.max()) if finite.size else 1.0
    ax.set_ylim(0, top * 1.12 if top > 0 else 1.0)


def write_curves(timeline: Timeline, out: str | os.PathLike, names: list[str] | None = None,
                 *, title: str | None = None, subtitle: str | None = None) -> Path:
    """Draw the curves and write them as PNG (the file appears only when complete)."""
    path = Path(out)
    if path.suffix.lower() not in (".png", ".svg", ".pdf"):
        raise ValueError(f"the curves are written as .png, .svg or .pdf; '{path}' is not")
    fig = figure(timeline, names, title=title, subtitle=subtitle)
    def write(temp: Path) -> None:
        if path.suffix.lower() == ".png":  # RGB, no alpha: a third smaller, same picture
            from PIL import Image

            fig.canvas.draw()
            rgba = np.asarray(fig.canvas.buffer_rgba())
            Image.fromarray(np.ascontiguousarray(rgba[:, :, :3]), "RGB").save(
                temp, "PNG", optimize=True)
        else:
            fig.savefig(temp, format=path.suffix.lower()[1:], dpi=100, facecolor="white")

    return atomic_write(path, write)


def default_curves_path(name: str) -> Path:
    return Path("renders") / f"{name}-curves.png"
