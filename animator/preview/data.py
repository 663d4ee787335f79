"""What the preview's API answers, as plain data that `json.dumps` takes as it is.

Times are seconds as floats (JSON numbers); every value comes from the compiled
timeline: the curves from `Timeline.sample` (through the curve atlas's
`plot.curve_data`, so the page draws what `animator curves` draws), the words under
the pointer from `explain`, the key frames' captions from the sheet.
"""
from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np

from animator.inspect import explain_data, fps_text, format_explain, show_value
from animator.plot import curve_data, sample_times
from animator.preview.project import Loaded
from animator.sheet import shots
from animator.tweening.track import Timeline


def plain(value: Any) -> Any:
    """numpy scalars and arrays, Fractions and NaN as JSON takes them (NaN: null)."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating, Fraction)):
        number = float(value)
        return number if math.isfinite(number) else None
    if isinstance(value, np.ndarray):
        return [plain(v) for v in value.tolist()] if value.dtype != object else \
            [plain(v) for v in value]
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if value is None or isinstance(value, str):
        return value
    return str(value)


def frame_number(t: Fraction, fps: Fraction) -> int | float:
    """Where a time falls in frames: a whole number on a frame, else a fraction."""
    f = t * fps
    return f.numerator if f.denominator == 1 else float(f)


def storyboard_data(loaded: Loaded, errors: tuple[dict, ...]) -> dict:
    """GET /api/storyboard."""
    sb, tl = loaded.storyboard, loaded.timeline
    out = sb.output
    keyframes = []
    for shot in shots(sb):
        if shot.kind != "key" or shot.keyframe is None:
            continue
        kf = sb.keyframes[shot.keyframe]
        keyframes.append({
            "index": shot.keyframe, "time": float(kf.time),
            "frame": frame_number(kf.time, out.fps), "label": kf.label,
            "heading": shot.heading, "caption": list(shot.lines),
            # the time the sheet shows it at: just before a cut for a cut's earlier key
            "shown": float(shot.time),
        })
    return {
        "file": sb.path, "name": sb.name, "title": sb.title or sb.name,
        "generation": loaded.generation,
        "size": list(out.size), "fps": float(out.fps), "fps_text": fps_text(out.fps),
        "duration": float(out.duration), "frame_count": tl.frame_count,
        "loop": bool(out.loop), "transparent": bool(tl.scene.transparent),
        "keyframes": keyframes, "tracks": list(tl.tracks),
        "errors": list(errors),
    }


def _runs(mask: np.ndarray) -> list[list[int]]:
    """[[channel, first, last], ...]: the runs of True samples of each channel."""
    runs = []
    for c in range(mask.shape[1]):
        column = mask[:, c]
        i, n = 0, len(column)
        while i < n:
            if column[i]:
                j = i
                while j + 1 < n and column[j + 1]:
                    j += 1
                runs.append([c, i, j])
                i = j + 1
            else:
                i += 1
    return runs


def curves_data(tl: Timeline, name: str) -> dict:
    """GET /api/curves?track=NAME: the atlas's samples of one property.

    `values` is `tl.sample(name, times)` at exactly the float `times` given (the atlas's
    grid: every frame, a fine uniform grid, each key and the instant before it)."""
    dense, frames = sample_times(tl)
    times = [float(t) for t in dense]
    curve = curve_data(tl, name, times=(times, [float(t) for t in frames]))
    discrete = curve.kind == "discrete"
    return {
        "track": name, "kind": curve.kind, "channels": list(curve.channels),
        "times": times, "values": plain(curve.values),
        "speed": None if discrete else plain(curve.speed), "speed_unit": curve.speed_unit,
        "keys": [{"time": float(t), "value": plain(v)}
                 for t, v in zip(curve.key_times, curve.key_values)],
        "jumps": [float(t) for t in curve.jumps],
        "overshoot": [] if discrete else _runs(curve.overshoot),
    }


def _key(key) -> dict:
    return {"index": key.index, "time": float(key.time), "implicit": key.implicit,
            "location": str(key.location) if key.location else None}


def explain_json(loaded: Loaded, name: str, t: Fraction) -> dict:
    """GET /api/explain?track=NAME&t=SECONDS: `animator explain` for one property."""
    sb, tl = loaded.storyboard, loaded.timeline
    data = explain_data(sb, tl, name, t)
    result = {"track": name, "time": float(t), "frame": frame_number(t, tl.fps),
              "keyed": data["keyed"], "value": plain(data["value"]),
              "value_text": show_value(data["kind"], data["value"]),
              "text": format_explain(data)}
    if data["keyed"]:
        result.update({"where": data["where"], "from": _key(data["k0"]), "to": _key(data["k1"]),
                       "ease": data["ease"], "p": plain(data["p"]), "u": plain(data["u"]),
                       "curve": data["curve"]})
    return result
