"""Looking into a storyboard without rendering it: info, explain and bake.

- :func:`info_data` / :func:`format_info`: duration, frames, objects with their
  triangle counts, tracks with their key counts, the eases and curves used.
- :func:`explain_data` / :func:`format_explain`: for one property at one time, the two
  keys the time falls between (with the YAML lines they were written on, each
  member's own time under a stagger), the track's timing (delay, iterations,
  direction), the local and eased progress, the ease, the curve (with a Bezier key's
  handles), the noise, the value, and the camera live then. The tool to reach for
  when a motion looks wrong.
- :func:`bake` / :func:`write_bake`: every animated property at every output frame,
  as CSV or NPZ, for regression diffs and for other tools.

All values come from the compiled Timeline (`sample`, `value`, `tracks`); colors are
given as the storyboard writes them (sRGB).
"""
from __future__ import annotations

import csv
import difflib
import io
import math
import os
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from animator.errors import Location, UsageError
from animator.output.files import atomic_write
from animator.properties import TRANSPARENT
from animator.storyboard.model import Storyboard, is_empty
from animator.tweening.track import Timeline

CHANNELS = {
    "vector": ("x", "y", "z"), "euler": ("x", "y", "z"), "direction": ("x", "y", "z"),
    "target": ("x", "y", "z"), "color": ("r", "g", "b"), "quaternion": ("w", "x", "y", "z"),
}


def channel_names(kind: str, width: int) -> tuple[str, ...]:
    """The names of a value's channels, as bake's columns and the curve atlas write
    them: x, y, z (u, v for the two of a texture offset or repeat), r, g, b; w, x, y, z."""
    if width == 2 and kind == "vector":
        return ("u", "v")
    return CHANNELS.get(kind, tuple(str(i) for i in range(width)))[:width]


# ---------------------------------------------------------------- small helpers

def seconds(t: Fraction) -> str:
    """'1.5 s', '0 s', '0.3333 s'."""
    if t.denominator == 1:
        return f"{t.numerator} s"
    text = f"{float(t):.4f}".rstrip("0").rstrip(".")
    return f"{text} s"


def fps_text(fps: Fraction) -> str:
    return str(fps.numerator) if fps.denominator == 1 else f"{fps.numerator}/{fps.denominator}"


def frame_text(t: Fraction, fps: Fraction) -> str:
    f = t * fps
    if f.denominator == 1:
        return f"frame {f.numerator}"
    return f"frame {float(f):.4g}, between frames {math.floor(f)} and {math.floor(f) + 1}"


def counted(n: int, noun: str, plural: str | None = None) -> str:
    """'1 frame', '2 frames', '1 property' (plural: 'properties')."""
    return f"{n} {noun}" if n == 1 else f"{n} {plural or noun + 's'}"


def number(v: float) -> str:
    v = float(v)
    if v == 0:
        return "0"
    return f"{v:.6g}"


def show_value(kind: str, value: Any) -> str:
    """A value as a person reads it: '[-2, 0.5, 0]', '#ffc890 [1, 0.784, 0.565]', 'true'."""
    if kind == "discrete" or isinstance(value, (str, bool)):
        return str(value).lower() if isinstance(value, bool) else str(value)
    array = np.asarray(value, dtype=np.float64)
    if array.ndim == 0:
        return number(array)
    text = "[" + ", ".join(number(v) for v in array) + "]"
    if kind == "color":
        rgb = np.clip(np.round(array * 255), 0, 255).astype(int)
        text = "#" + "".join(f"{c:02x}" for c in rgb) + " " + text
    if kind == "quaternion":
        w = float(np.clip(array[0], -1, 1))
        angle = math.degrees(2 * math.acos(w))
        axis = array[1:]
        norm = float(np.linalg.norm(axis))
        if norm > 1e-12:
            text += f" ({number(angle)}° about [{', '.join(number(a) for a in axis / norm)}])"
        else:
            text += " (no rotation)"
    return text


def suggest(name: str, timeline: Timeline) -> str:
    """'; did you mean 'ball.position'?' or the list of animated properties."""
    animated = list(timeline.tracks)
    close = difflib.get_close_matches(name, animated, n=1, cutoff=0.6) or \
        difflib.get_close_matches(name, list(timeline.base), n=1, cutoff=0.6)
    if close:
        return f"; did you mean '{close[0]}'?"
    if animated:
        return f"; the animated properties are {', '.join(animated)}"
    return "; nothing in this storyboard is animated"


def check_property(timeline: Timeline, name: str, *, animated: bool = False) -> None:
    """UsageError (exit 2) for an unknown property, with a did-you-mean."""
    if name not in timeline.base:
        raise UsageError(f"no property '{name}'{suggest(name, timeline)}")
    if animated and name not in timeline.tracks:
        others = list(timeline.tracks)
        listed = (f"; the animated properties are {', '.join(others)}" if others
                  else "; nothing in this storyboard is animated")
        raise UsageError(f"'{name}' has no keys: it keeps its defined value{listed}")


def select(timeline: Timeline, patterns: Iterable[str] | None) -> list[str]:
    """The animated properties matching any of the names or shell patterns (ball.*)."""
    import fnmatch

    animated = list(timeline.tracks)
    if not patterns:
        return animated
    chosen: list[str] = []
    for pattern in patterns:
        if any(c in pattern for c in "*?["):
            matches = [n for n in animated if fnmatch.fnmatchcase(n, pattern)]
            if not matches:
                raise UsageError(f"no animated property matches '{pattern}'"
                                 f"{suggest(pattern, timeline)}")
        else:
            check_property(timeline, pattern, animated=True)
            matches = [pattern]
        chosen.extend(n for n in matches if n not in chosen)
    return chosen


def definition_path(sb: Storyboard, target: str) -> str:
    """Where a property's defined value is written: 'objects.ball.position'."""
    entity, _, prop = target.partition(".")
    if entity == "camera":
        return f"camera.{prop}"
    if entity in sb.cameras:
        return f"cameras.{entity}.{prop}"
    if entity in sb.objects:
        if prop.startswith("morph."):
            return f"objects.{entity}.morphs.{prop.split('.', 1)[1]}"
        return f"objects.{entity}.{prop}"
    if entity in sb.lights:
        return f"lights.{entity}.{prop}"
    return f"materials.{entity}.{prop}"


def keys_of(sb: Storyboard, target: str) -> list:
    return [k for k in sb.keys() if k.target == target]


@dataclass(frozen=True)
class KeyInfo:
    """One key of a track, as explain shows it."""

    index: int  # 0-based in the track
    time: Fraction
    value: Any  # as the storyboard writes it
    ease: str  # the ease arriving at this key
    implicit: bool  # the implicit key at 0 (the defined value)
    location: Location | None  # where it was written (the definition for the implicit key)
    written: bool  # False for an implicit key whose value is a default nobody wrote
    group: str | None = None  # keyed through this group
    offset: Fraction = Fraction(0)  # its member's share of the key frame's stagger
    delta: Any = None  # the {by: delta} written
    ease_location: Location | None = None  # where its ease was written (None: the default)
    ease_level: str | None = None  # on the "property", the "entity" or the "keyframe"


def _ease_origin(key: KeyInfo, target: str) -> str:
    """Where the ease arriving at `key` comes from, as explain says it: where it was
    written (on the property, on its object or group in the key frame, or on the key
    frame), or that none was: the default, linear."""
    if key.implicit or key.ease_location is None:
        return "the default: no ease is written for this key"
    on = {"property": "on the property",
          "entity": f"on {key.group or target.partition('.')[0]} in the key frame",
          "keyframe": "on the key frame"}.get(key.ease_level or "", "")
    return f"written {on}, {key.ease_location}" if on else f"written at {key.ease_location}"


def track_keys(sb: Storyboard, timeline: Timeline, target: str) -> list[KeyInfo]:
    """The keys of a track with their YAML locations (and the implicit key at 0)."""
    track = timeline.tracks[target]
    written = keys_of(sb, target)
    implicit = len(track.times) - len(written)
    result = []
    for i, t in enumerate(track.times):
        if i < implicit:
            path = definition_path(sb, target)
            loc = sb.locations.get(path)
            defined = timeline.value(target, Fraction(0)) if track.options.noise is None \
                else timeline._shown(target)  # the key itself, without the noise
            result.append(KeyInfo(i, t, defined, track.eases[i],
                                  True, loc or sb.where(path), loc is not None))
        else:
            key = written[i - implicit]
            result.append(KeyInfo(i, t, key.value, key.ease, False, key.location, True,
                                  key.group, key.offset, key.delta, key.ease_location,
                                  key.ease_level))
    return result


# ---------------------------------------------------------------- info

def _frame_count(sb: Storyboard) -> int:
    from animator.frames import frame_count

    return frame_count(sb.output.duration, sb.output.fps, sb.output.loop)


def shaping_eases(track) -> list[str]:
    """The eases that shape a segment of the track, in order of first use."""
    eases: list[str] = []
    for i in range(1, len(track.times)):
        if track.times[i] > track.times[i - 1] and track.eases[i] not in eases:
            eases.append(track.eases[i])
    return eases


def info_data(sb: Storyboard, timeline: Timeline) -> dict:
    """Everything `animator info` prints, as plain data."""
    out = sb.output
    frames = timeline.frame_count
    objects = []
    for o in sb.objects.values():
        material = sb.materials.get(o.material)
        texture = (material.texture.image.source if material is not None and
                   material.texture is not None else
                   o.mesh.texture.source if o.mesh.texture is not None else None)
        objects.append({
            "name": o.name, "mesh": o.mesh.source, "triangles": int(len(o.mesh.faces)),
            "vertices": int(len(o.mesh.vertices)), "material": o.material,
            "parent": o.parent, "visible": bool(o.visible), "texture": texture,
            "empty": is_empty(o), "aim": _aim_text(o.aim),
            "cast_shadows": bool(o.cast_shadows), "receive_shadows": bool(o.receive_shadows),
        })
    tracks = []
    eases: list[str] = []
    curves: list[str] = []
    for name, track in timeline.tracks.items():
        written = len(keys_of(sb, name))
        used = shaping_eases(track)
        for e in used:
            if e not in eases:
                eases.append(e)
        if track.options.curve not in curves:
            curves.append(track.options.curve)
        o = track.options
        tracks.append({
            "name": name, "kind": track.kind, "keys": len(track.times),
            "implicit": len(track.times) - written,
            "times": [seconds(t) for t in track.times], "eases": used,
            "curve": o.curve, "loop": o.loop, "pace": o.pace,
            "handles": o.handles if o.curve == "bezier" else None,
            "smoothing": o.smoothing if o.curve == "bezier" else None,
            "delay": seconds(o.delay) if o.delay else None,
            "iterations": _iterations_text(o.iterations) if o.iterations != 1 else None,
            "direction": o.direction if o.direction != "normal" else None,
            "noise": _noise_text(o.noise) if o.noise is not None else None,
        })
    return {
        "file": sb.path, "title": sb.title,
        "duration": seconds(out.duration), "duration_seconds": float(out.duration),
        "fps": fps_text(out.fps), "frames": frames,
        "last_frame_time": seconds(timeline.frame_time(frames - 1)),
        "size": list(out.size), "loop": bool(out.loop),
        "transparent": out.background == TRANSPARENT,
        "audio": None if out.audio is None else {
            "file": out.audio.file, "offset": seconds(out.audio.offset),
            "offset_seconds": float(out.audio.offset), "volume": out.audio.volume},
        "motion_blur": {"samples": sb.render.motion_blur.samples,
                        "shutter": float(sb.render.motion_blur.shutter)},
        "objects": objects, "triangles": sum(o["triangles"] for o in objects),
        "lights": [_light_info(light) for light in sb.lights.values()],
        "shadows": {"map_size": sb.render.shadows.map_size,
                    "softness": sb.render.shadows.softness},
        "materials": [m for m in sb.materials],
        "keyframes": len(sb.keyframes),
        "keyframe_names": {kf.name: seconds(kf.time) for kf in sb.keyframes if kf.name},
        "cameras": _cameras(sb),
        "groups": {name: list(members) for name, members in sb.groups.items()},
        "tracks": tracks, "keys": sum(t["keys"] for t in tracks),
        "eases": eases, "curves": curves,
    }


def _light_info(light) -> dict:
    info = {"name": light.name, "type": light.type, "shadows": bool(light.shadows)}
    if light.type == "spot":
        info.update(inner_angle=light.inner_angle, outer_angle=light.outer_angle)
    return info


def _light_text(light: dict) -> str:
    """'sun (directional, shadows)', 'lamp (spot 12-30°)'."""
    kind = light["type"]
    if kind == "spot":
        kind += f" {number(light['inner_angle'])}-{number(light['outer_angle'])}°"
    return f"{light['name']} ({kind}{', shadows' if light['shadows'] else ''})"


def _iterations_text(iterations) -> str:
    return "infinite" if math.isinf(iterations) else number(iterations)


def _noise_text(noise) -> str:
    same = len(set(noise.amplitude)) == 1
    text = f"amplitude {_channels(noise.amplitude[:1] if same else noise.amplitude)}"
    text += f", frequency {number(noise.frequency)}/s"
    if noise.seed:
        text += f", seed {noise.seed}"
    if noise.octaves != 1:
        text += f", {noise.octaves} octaves"
    return text


def _aim_text(aim) -> str | None:
    if aim is None:
        return None
    target = "along its path" if aim.along else \
        f"at {aim.at}" if isinstance(aim.at, str) else f"at {show_value('vector', aim.at)}"
    return f"aims {target} (axis {aim.axis}, up {aim.up})"


def _cameras(sb: Storyboard) -> list[dict]:
    """Every camera, with the times from which it is live."""
    cameras = [{"name": "camera", "live_from": ["0 s"], "lines": []}] + \
        [{"name": name, "live_from": [], "lines": []} for name in sb.cameras]
    by_name = {c["name"]: c for c in cameras}
    for time, name, loc in sb.cuts():
        if time == 0 and name != "camera":  # a cut at 0: the main camera is never live
            by_name["camera"]["live_from"] = []
        by_name[name]["live_from"].append(seconds(time))
        by_name[name]["lines"].append(loc.line)
    return cameras


def _table(rows: list[list[str]], indent: str = "    ") -> list[str]:
    if not rows:
        return []
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return [indent + "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]


def format_info(data: dict) -> str:
    lines = [f"{data['file']}" + (f": {data['title']}" if data["title"] else "")]
    w, h = data["size"]
    loop = "; loops (the last frame is left out)" if data["loop"] else ""
    lines.append(f"  duration   {data['duration']}, {counted(data['frames'], 'frame')} at "
                 f"{data['fps']} fps "
                 f"(the last shows {data['last_frame_time']}){loop}")
    lines.append(f"  size       {w}x{h}" + ("; transparent background (alpha)"
                                            if data.get("transparent") else ""))
    audio = data.get("audio")
    if audio:
        lines.append(f"  audio      {audio['file']} (offset {audio['offset']}, volume "
                     f"{number(audio['volume'])})")
    blur = data.get("motion_blur")
    if blur and blur["samples"] > 1:
        lines.append(f"  motion blur {blur['samples']} samples over {number(blur['shutter'])} "
                     f"frame intervals ({blur['samples']} renders a frame)")
    lines.append(f"  objects    {len(data['objects'])}, {counted(data['triangles'], 'triangle')}")
    rows = []
    for o in data["objects"]:
        extra = []
        if o["parent"]:
            extra.append(f"parent {o['parent']}")
        if not o["visible"]:
            extra.append("hidden")
        if not o.get("cast_shadows", True):
            extra.append("casts no shadow")
        if not o.get("receive_shadows", True):
            extra.append("receives no shadow")
        if o.get("texture"):
            extra.append(f"texture {o['texture']}")
        if o["aim"]:
            extra.append(o["aim"])
        if o["empty"]:
            rows.append([o["name"], "empty", "mesh: none", "draws nothing", ", ".join(extra)])
            continue
        rows.append([o["name"], f"{o['triangles']} triangles", o["mesh"],
                     f"material {o['material']}", ", ".join(extra)])
    lines += _table(rows)
    lights = ", ".join(_light_text(light) for light in data["lights"])
    lines.append(f"  lights     {lights or 'none'}")
    cameras = data["cameras"]
    if len(cameras) > 1 or any(c["lines"] for c in cameras):
        shown = []
        for c in cameras:
            live = (f"live from {', '.join(c['live_from'])}" if c["live_from"]
                    else "never live")
            shown.append(f"{c['name']} ({live})")
        lines.append(f"  cameras    {', '.join(shown)}")
    for name, members in data["groups"].items():
        lines.append(f"  group      {name}: {', '.join(members)}")
    if any(light["shadows"] for light in data["lights"]):
        sh = data["shadows"]
        lines.append(f"  shadows    maps of {sh['map_size']} texels a side, softness "
                     f"{number(sh['softness'])} (render.shadows)")
    named = data["keyframe_names"]
    lines.append(f"  key frames {data['keyframes']}" + (
        f" (named: {', '.join(f'{n} at {t}' for n, t in named.items())})" if named else ""))
    lines.append(f"  tracks     {len(data['tracks'])} animated properties, {data['keys']} keys")
    rows = []
    for t in data["tracks"]:
        keys = f"{t['keys']} key{'s' if t['keys'] != 1 else ''}"
        if t["implicit"]:
            keys += " (1 implicit at 0)"
        options = [f"curve {t['curve']}"]
        if t["handles"]:
            options[0] += f" ({t['handles']}, smoothing {t['smoothing']})"
        if t["loop"] != "hold":
            options.append(f"loop {t['loop']}")
        if t["pace"]:
            options.append(f"pace {t['pace']}")
        for option in ("delay", "iterations", "direction"):
            if t[option]:
                options.append(f"{option} {t[option]}")
        if t["noise"]:
            options.append(f"noise ({t['noise']})")
        rows.append([t["name"], keys, "at " + ", ".join(t["times"]),
                     "eases " + (", ".join(t["eases"]) or "none"), ", ".join(options)])
    lines += _table(rows)
    lines.append(f"  eases used  {', '.join(data['eases']) or 'none'}")
    lines.append(f"  curves used {', '.join(data['curves']) or 'none'}")
    return "\n".join(lines)


# ---------------------------------------------------------------- explain

def _local_time(track, t: Fraction) -> tuple[Fraction, int]:
    """(time on the keys' own clock, pass (iteration) number from 1)."""
    local = track.local_time(t)
    iteration, _ = track.iteration(t)
    return local, iteration + 1


def explain_data(sb: Storyboard, timeline: Timeline, name: str, t: Fraction) -> dict:
    """What `animator explain` says about one property at one time, as plain data."""
    check_property(timeline, name)
    kind = timeline.kinds[name]
    value = timeline.value(name, t)
    data: dict = {"property": name, "time": t, "kind": kind, "fps": timeline.fps,
                  "value": value, "keyed": name in timeline.tracks,
                  "live_camera": timeline.live_camera(t), "cut": _last_cut(sb, t),
                  "cameras": ["camera"] + list(sb.cameras)}
    if name not in timeline.tracks:
        path = definition_path(sb, name)
        data["definition"] = sb.locations.get(path)
        data["defined_at"] = sb.where(path)
        return data
    track = timeline.tracks[name]
    keys = track_keys(sb, timeline, name)
    k0, k1, p, u = track.segment(t)
    local, passes = _local_time(track, t)
    o = track.options
    iteration, backwards = track.iteration(t)
    noise = None
    if o.noise is not None and track.curve is not None:
        noise = track.noise_at([t])[0]
    handles = None
    if o.curve == "bezier" and k0 != k1 and hasattr(track.curve, "left"):
        kinds = track.handles or ()
        handles = {"right": track.curve.right[k0], "left": track.curve.left[k1],
                   "right_kind": kinds[k0][1] if kinds else o.handles,
                   "left_kind": kinds[k1][0] if kinds else o.handles}
    data.update({
        "keys": keys, "k0": keys[k0], "k1": keys[k1], "p": p, "u": u,
        "ease": (None if k0 == k1 else track.options.ease if track.paced else track.eases[k1]),
        "paced": track.paced, "curve": track.options.curve,
        "loop": track.options.loop, "pace": track.options.pace, "clamp": track.options.clamp,
        "local_time": local, "pass": passes, "backwards": backwards,
        "timing": track.timing, "noise": noise, "noise_options": o.noise,
        "handles": handles, "smoothing": o.smoothing,
        "where": ("between" if k0 != k1 else
                  "on" if any(k.time == local for k in keys) else
                  "before" if local < track.times[0] else "after"),
    })
    return data


def _last_cut(sb: Storyboard, t: Fraction):
    """(time, camera, location) of the last cut_to at or before t, or None."""
    cuts = [c for c in sb.cuts() if c[0] <= t]
    return cuts[-1] if cuts else None


def _key_line(label: str, key: KeyInfo, kind: str) -> str:
    if key.implicit:
        where = (f"{key.location} (the definition: the implicit key at 0)" if key.written
                 else f"the default value (not written; defined at {key.location})"
                 if key.location else "the default value (not written)")
    else:
        where = str(key.location)
    extra = ""
    if key.group is not None:
        extra += (f" (key frame at {seconds(key.time - key.offset)}, staggered "
                  f"+{seconds(key.offset)} in group {key.group})"
                  if key.offset else f" (through group {key.group})")
    if key.delta is not None:
        extra += f" (by {show_value(kind, key.delta)} from the previous key)"
    return (f"  {label} key {key.index + 1} at {seconds(key.time)}: "
            f"{show_value(kind, key.value)}{extra}    {where}")


def _channels(values) -> str:
    values = np.asarray(values, dtype=np.float64).reshape(-1)
    return show_value("number", values[0]) if len(values) == 1 else show_value("vector", values)


def _point(point) -> str:
    """A handle, (2, d): its time (the same for every channel) and its values."""
    return f"({number(point[0][0])} s, {_channels(point[1])})"


def _timing_text(timing) -> str:
    parts = []
    if timing.delay:
        parts.append(f"delay {seconds(timing.delay)}")
    if timing.iterations != 1:
        parts.append(f"iterations {_iterations_text(timing.iterations)}")
    if timing.direction != "normal":
        parts.append(f"direction {timing.direction}")
    return ", ".join(parts)


def format_explain(data: dict) -> str:
    name, t, kind, fps = data["property"], data["time"], data["kind"], data["fps"]
    lines = [f"{name} at {seconds(t)} ({frame_text(t, fps)} at {fps_text(fps)} fps)"]
    if len(data.get("cameras", ())) > 1 or data.get("cut"):
        cut = data["cut"]
        since = (f"since the cut at {seconds(cut[0])}, {cut[2]}" if cut else "from the start")
        lines.append(f"  live camera: {data['live_camera']} ({since})")
    if not data["keyed"]:
        where = data["definition"] or data["defined_at"]
        source = (f"written at {where}" if data["definition"] else
                  f"the default (not written{f'; defined at {where}' if where else ''})")
        lines.append(f"  not keyed: it keeps its defined value, {source}")
        lines.append(f"  value {show_value(kind, data['value'])}")
        return "\n".join(lines)
    if data["pass"] > 1 or data["local_time"] != t:
        how = (f"loop {data['loop']}" if data["loop"] != "hold" else
               _timing_text(data["timing"]))
        way = ", played backwards" if data["backwards"] else ""
        lines.append(f"  the track's timing ({how}): {seconds(t)} is "
                     f"{seconds(data['local_time'])} on the keys' time, pass "
                     f"{data['pass']}{way}")
    k0, k1 = data["k0"], data["k1"]
    situation = data["where"]
    if situation == "between":
        lines.append(_key_line("between", k0, kind))
        lines.append(_key_line("    and", k1, kind))
        span = k1.time - k0.time
        into = data["local_time"] - k0.time
        lines.append(f"  local progress p = {data['p']:.4f} ({seconds(into)} into the "
                     f"{seconds(span)} segment)")
        ease = data["ease"]
        ease_from = ("the track's own, over the whole path: pace uniform ignores the keys' "
                     "eases" if data["paced"] else _ease_origin(k1, data["property"]))
        lines.append(f"  ease {ease} ({ease_from}): eased progress u = {data['u']:.4f}"
                     + (" (overshoot: u is outside 0..1)" if not 0 <= data["u"] <= 1 else "")
                     + (" (clamped to 0..1)" if data["clamp"] else ""))
    elif situation == "on":
        lines.append(_key_line("on", k1, kind))
        later = [k for k in data["keys"] if k.time == k1.time and k.index != k1.index]
        if later:
            lines.append("  (a cut: several keys at this time; the last one applies)")
    elif situation == "before":
        lines.append(_key_line("before the first,", k0, kind))
    else:
        lines.append(_key_line("after the last,", k1, kind).rstrip() + " (the value holds)")
    curve = data["curve"]
    extra = f", pace {data['pace']}" if data["pace"] else ""
    if curve == "bezier":
        extra += f", smoothing {data['smoothing']}"
    lines.append(f"  curve {curve}{extra}" + ("" if data["loop"] == "hold"
                                              else f", loop {data['loop']}"))
    handles = data.get("handles")
    if handles is not None:
        lines.append(f"  handles: key {k0.index + 1} right {_point(handles['right'])} "
                     f"{handles['right_kind']}, key {k1.index + 1} left "
                     f"{_point(handles['left'])} {handles['left_kind']} (time, value in "
                     "the channel's working space)")
    if data.get("noise") is not None:
        lines.append(f"  noise adds {_channels(data['noise'])} "
                     f"({_noise_text(data['noise_options'])}, on the storyboard's clock)")
    lines.append(f"  value {show_value(kind, data['value'])}")
    return "\n".join(lines)


# ---------------------------------------------------------------- a light

def explain_light_data(sb: Storyboard, timeline: Timeline, name: str, t: Fraction) -> dict:
    """What `animator explain FILE LIGHT` says of a light at a time: its values, its
    cone (a spot), its shadow maps and their filter and bias."""
    from animator.render import shadows, visibility

    from animator import properties

    light = sb.lights[name]
    values = {p: timeline.value(f"{name}.{p}", t) for p in properties.keyable("light",
                                                                            light.type)}
    keyed = [p for p in values if f"{name}.{p}" in timeline.tracks]
    data: dict = {"light": name, "type": light.type, "time": t, "fps": timeline.fps,
                  "values": values, "keyed": keyed, "kinds": {
                      p: timeline.kinds[f"{name}.{p}"] for p in values},
                  "defined_at": sb.where(f"lights.{name}")}
    settings = sb.render.shadows
    soft = float(settings.softness)
    size = int(settings.map_size)
    if light.type == "directional":
        maps = (f"an orthographic map of {size} x {size} texels looking along the light, "
                "fitted every frame to the shadow casters as the light sees them, clipped "
                "to what the camera sees of the receivers")
    elif light.type == "spot" and float(values["outer_angle"]) <= shadows.SPOT_SINGLE_MAX:
        half = math.degrees(math.atan(math.tan(math.radians(float(values["outer_angle"])))
                                      / (1.0 - shadows._padding(size, soft))))
        maps = (f"a perspective map of {size} x {size} texels along the spot's axis over its "
                f"outer cone ({number(2 * half)}° across, the filter's margin included)")
    else:
        face = max(size // 2, 16)
        maps = (f"a cube map of six {face} x {face} faces around the light (each 90° and the "
                "filter's margin, so the faces meet without seams)")
    data["maps"] = maps
    data["filter"] = ("hard edges: the one texel under the point" if soft == 0 else
                      f"percentage-closer: the share of a box {number(2 * soft)} texels "
                      f"wide around the point that sees the light")
    data["bias"] = (f"each texel compared with the receiver's own plane there, less "
                    f"{number(visibility.BIAS_TEXELS)} + "
                    f"{number(visibility.BIAS_SLOPE * (soft + 1))} tan(theta) texels "
                    f"(theta between the face and the light; tan at most "
                    f"{number(visibility.TAN_MAX)})")
    data["settings"] = {"map_size": size, "softness": soft}
    return data


def format_explain_light(data: dict) -> str:
    v, kinds = data["values"], data["kinds"]
    name, t, fps = data["light"], data["time"], data["fps"]
    lines = [f"light {name} ({data['type']}) at {seconds(t)} ({frame_text(t, fps)} at "
             f"{fps_text(fps)} fps)" + (f", defined at {data['defined_at']}"
                                        if data["defined_at"] else "")]
    keyed = set(data["keyed"])

    def shown(prop: str) -> str:
        return show_value(kinds[prop], v[prop]) + (" (keyed)" if prop in keyed else "")

    if "position" in v:
        lines.append(f"  position  {shown('position')}, range {shown('range')}: falls off "
                     "as 1 / (1 + (d / range)^2)")
    if "direction" in v:
        lines.append(f"  direction {shown('direction')}"
                     + (" (its cone's axis)" if data["type"] == "spot" else " (the way it travels)"))
    lines.append(f"  color     {shown('color')} times intensity {shown('intensity')}")
    if data["type"] == "spot":
        inner, outer = float(v["inner_angle"]), float(v["outer_angle"])
        lines.append(f"  cone      full light within {number(inner)}° of its axis (inner_angle"
                     f"{', keyed' if 'inner_angle' in keyed else ''}), none beyond "
                     f"{number(outer)}° (outer_angle{', keyed' if 'outer_angle' in keyed else ''})"
                     "; between them s^2, s = (cos a - cos outer) / (cos inner - cos outer): "
                     "glTF's spot cone")
    if not v["shadows"]:
        lines.append(f"  shadows   off{' (keyed)' if 'shadows' in keyed else ''}")
        return "\n".join(lines)
    sh = data["settings"]
    lines.append(f"  shadows   on{' (keyed)' if 'shadows' in keyed else ''}: {data['maps']}")
    lines.append(f"  filter    {data['filter']} (render.shadows softness "
                 f"{number(sh['softness'])})")
    lines.append(f"  bias      {data['bias']}")
    return "\n".join(lines)


# ---------------------------------------------------------------- bake

def columns_of(timeline: Timeline, name: str) -> list[str]:
    """The CSV columns of one property: 'ball.position.x', ... or 'camera.fov'."""
    kind = timeline.kinds[name]
    base = timeline.base[name]
    width = 1 if kind == "discrete" else int(np.asarray(base).size) if not isinstance(base, str) \
        else 3
    if width == 1:
        return [name]
    return [f"{name}.{c}" for c in channel_names(kind, width)]


def bake(timeline: Timeline, names: list[str] | None = None,
         frames: range | None = None) -> dict[str, np.ndarray]:
    """{'frame', 'time', property...}: every chosen property at every chosen frame,
    each sampled with `Timeline.sample` at the exact frame times."""
    names = list(timeline.tracks) if names is None else list(names)
    frames = range(timeline.frame_count) if frames is None else frames
    times = [timeline.frame_time(i) for i in frames]
    result: dict[str, np.ndarray] = {
        "frame": np.array(list(frames), dtype=np.int64),
        "time": np.array([float(t) for t in times], dtype=np.float64),
    }
    for name in names:
        values = timeline.sample(name, times)
        if values.dtype == object:
            values = np.array([str(v).lower() if isinstance(v, bool) else str(v)
                               for v in values])
        result[name] = values
    return result


def _csv_cell(v: Any) -> str:
    if isinstance(v, (float, np.floating)):
        return repr(float(v))  # the shortest text that reads back to the same float
    return str(v)


def bake_csv(baked: dict[str, np.ndarray], timeline: Timeline) -> str:
    names = [k for k in baked if k not in ("frame", "time")]
    header = ["frame", "time"]
    for name in names:
        header += columns_of(timeline, name)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for i in range(len(baked["frame"])):
        row = [str(int(baked["frame"][i])), _csv_cell(baked["time"][i])]
        for name in names:
            v = baked[name][i]
            if isinstance(v, np.ndarray):
                row += [_csv_cell(x) for x in v]
            else:
                row.append(_csv_cell(v))
        writer.writerow(row)
    return buffer.getvalue()


BAKE_SUFFIXES = (".csv", ".npz")


def write_bake(baked: dict[str, np.ndarray], timeline: Timeline,
               out: str | os.PathLike) -> Path:
    """Write the samples as .csv or .npz (the file appears only when complete)."""
    path = Path(out)
    suffix = path.suffix.lower()
    if suffix not in BAKE_SUFFIXES:
        raise UsageError(f"bake writes .csv or .npz; '{path}' ends in {suffix or 'no suffix'}")
    def write(temp: Path) -> None:
        if suffix == ".csv":
            temp.write_text(bake_csv(baked, timeline), encoding="utf-8")
        else:
            with open(temp, "wb") as f:
                np.savez_compressed(f, **baked)

    return atomic_write(path, write)
