"""The storyboard sheet: one rendered panel per key frame, captioned, on one picture.

An animator checks a storyboard the way a film is planned: as a contact sheet of its
key frames. Each panel is the frame at its key's time, rendered by the ordinary
renderer at the panel's size (a copy of the storyboard whose `output.size` is the
panel size, so a panel is pixel for pixel `render_frame` of that copy), captioned with
the key frame's number and label, its time in seconds and frames, and what it keys.
`between=N` adds N in-betweens per gap, evenly spaced in time and faded toward the
paper, so the spacing of the tweening shows.

Where two key frames share a time (a cut), the earlier one is shown just before the
cut (one microsecond earlier), which is the picture it describes; the last one at
that time is shown at the time itself. When no key frame is at 0 s, the first panel
shows the start. A group keyed with a stagger is one line of its key frame's caption,
with its spread ("boxes (box1..box8 over 0.7 s): scale"); with several cameras each
caption names the one live there, and a key frame's cut_to says so.

    sheet = make_sheet(storyboard, between=2, width=1280)
    sheet.image      # (H, W, 3) uint8
    sheet.panels     # where each panel is, what it shows
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from fractions import Fraction
from functools import lru_cache
from pathlib import Path

import numpy as np

from animator.storyboard.model import Storyboard

#: Sheet widths accepted by --width, in pixels.
MIN_WIDTH, MAX_WIDTH = 320, 8192
DEFAULT_WIDTH = 1280
MAX_BETWEEN = 24
#: A cut's earlier key frame is shown this long before the cut.
BEFORE_CUT = Fraction(1, 10**6)

PAPER = (244, 242, 237)
INK = (34, 34, 38)
SOFT_INK = (105, 105, 112)
FAINT_INK = (150, 150, 156)
KEY_FRAME_COLOR = (34, 34, 38)
BETWEEN_FRAME_COLOR = (196, 194, 188)
ACCENT = (214, 92, 58)
#: How far an in-between is faded toward the paper (0 none, 1 gone).
FADE = 0.5

MARGIN = 28
GAP_X = 18
GAP_Y = 14
MIN_PANEL_WIDTH = 150
MAX_COLUMNS = 8
MAX_BODY_LINES = 4  # caption lines for what a key frame keys
TARGET_ASPECT = 1.5  # the sheet's width / height we aim for when choosing columns


@dataclass(frozen=True)
class Panel:
    """One picture on the sheet."""

    time: Fraction  # the time rendered
    kind: str  # "key", "start" (t = 0 when no key frame is there) or "between"
    keyframe: int | None  # index into storyboard.keyframes (key panels), else None
    box: tuple[int, int, int, int]  # x, y, width, height of the picture on the sheet
    caption: tuple[str, ...]  # the caption's lines as drawn (the first is the heading)


@dataclass(frozen=True)
class Sheet:
    image: np.ndarray  # (H, W, 3) uint8
    panels: tuple[Panel, ...]
    panel_size: tuple[int, int]  # (width, height) of every panel's picture
    columns: int


# ---------------------------------------------------------------- what to show

@dataclass(frozen=True)
class _Shot:
    time: Fraction
    kind: str
    keyframe: int | None
    heading: str
    lines: tuple[str, ...]  # the caption after the heading


def _seconds(t: Fraction) -> str:
    """A time as people write it: '0 s', '1.5 s', '0.333 s'."""
    if t.denominator == 1:
        return f"{t.numerator} s"
    text = f"{float(t):.3f}".rstrip("0").rstrip(".")
    return f"{text} s"


def _frame(t: Fraction, fps: Fraction) -> str:
    f = t * fps
    if f.denominator == 1:
        return f"frame {f.numerator}"
    return f"frame {float(f):.1f}"


def _spread(keyframe, group: str) -> str:
    """'boxes (box1..box8 over 0.7 s)' for a staggered group, else 'boxes'."""
    keys = [k for k in keyframe.keys if k.group == group]
    members = list(dict.fromkeys(k.target.partition(".")[0] for k in keys))
    spread = max(k.offset for k in keys) - min(k.offset for k in keys)
    if spread == 0:
        return group
    return f"{group} ({members[0]}..{members[-1]} over {_seconds(spread)})"


def changes(keyframe) -> list[str]:
    """What a key frame keys, one line per entity ('ball: position, rotation'; a group
    once, with its stagger's spread), and the ease the motion arrives with: once when
    every key shares it, else per property."""
    eases = {key.ease for key in keyframe.keys}
    shared = eases.pop() if len(eases) == 1 else None
    groups: dict[str, list[str]] = {}
    for key in keyframe.keys:
        entity, _, prop = key.target.partition(".")
        if key.group is not None:
            entity = _spread(keyframe, key.group)
        shown = prop if shared is not None or key.ease == "linear" else f"{prop} ({key.ease})"
        if shown not in groups.get(entity, []):
            groups.setdefault(entity, []).append(shown)
    # entities keyed alike share a line: 'wireframe, flat, phong: rotation'
    alike: dict[tuple[str, ...], list[str]] = {}
    for entity, props in groups.items():
        alike.setdefault(tuple(props), []).append(entity)
    lines = [f"{', '.join(entities)}: {', '.join(props)}" for props, entities in alike.items()]
    if shared is not None and shared != "linear":
        lines.append(f"ease {shared}")
    if getattr(keyframe, "cut_to", None):
        lines.insert(0, f"cut to {keyframe.cut_to}")
    return lines


def shots(sb: Storyboard, between: int = 0) -> list[_Shot]:
    """The pictures of the sheet, in time order: key frames, and in-betweens per gap."""
    fps = sb.output.fps
    frames = sb.keyframes
    several = bool(getattr(sb, "cameras", None)) or any(kf.cut_to for kf in frames)

    def seen(t: Fraction, keyframe=None) -> list[str]:
        live = sb.live_camera(t)
        if not several or (keyframe is not None and keyframe.cut_to == live):
            return []  # its "cut to ..." line says it
        return [f"live camera: {live}"]  # (before a cut shown just before it: the old one)

    if not frames:
        return [_Shot(Fraction(0), "key", None, "no key frames",
                      (f"{_seconds(Fraction(0))} · {_frame(Fraction(0), fps)}",
                       "the storyboard keys nothing", *seen(Fraction(0))))]
    result: list[_Shot] = []
    def in_betweens(start: Fraction, end: Fraction) -> None:
        if between and end > start:
            for j in range(1, between + 1):
                t = start + (end - start) * Fraction(j, between + 1)
                result.append(_Shot(t, "between", None, f"in-between {j}/{between}",
                                    (f"{_seconds(t)} · {_frame(t, fps)}",)))

    if frames[0].time > 0:
        result.append(_Shot(Fraction(0), "start", None, "the start",
                            (f"{_seconds(Fraction(0))} · {_frame(Fraction(0), fps)}",
                             "before the first key frame", *seen(Fraction(0)))))
        in_betweens(Fraction(0), frames[0].time)
    for i, kf in enumerate(frames):
        time = kf.time
        cut = i + 1 < len(frames) and frames[i + 1].time == time
        shown = time - BEFORE_CUT if cut and time > 0 else time
        heading = kf.label if kf.label else kf.name if kf.name else f"key frame {i + 1}"
        what = changes(kf)
        if not what:
            what = ["the start" if time == 0 and i == 0 else
                    "keys nothing (everything tweens through)"]
        named = f" · {kf.name}" if kf.name and kf.label else ""
        lines = [f"key {i + 1} · {_seconds(time)} · {_frame(time, fps)}{named}" +
                 ("  (just before the cut)" if shown != time else "")] + seen(shown, kf) + what
        result.append(_Shot(shown, "key", i, heading, tuple(lines)))
        if i + 1 < len(frames):
            in_betweens(time, frames[i + 1].time)
    return result


# ---------------------------------------------------------------- fonts and text

def _font_files(bold: bool) -> list[str]:
    name = "DejaVuSans-Bold.ttf" if bold else "DejaVuSans.ttf"
    files = [name]  # Pillow looks in the system's font folders
    import importlib.util

    spec = importlib.util.find_spec("matplotlib")  # ships DejaVu; found without importing it
    if spec is not None and spec.submodule_search_locations:
        for folder in spec.submodule_search_locations:
            files.append(os.path.join(folder, "mpl-data", "fonts", "ttf", name))
    return files


@lru_cache(maxsize=32)
def font(size: int, bold: bool = False):
    """DejaVu Sans where it can be found, else Pillow's bundled font (Pillow >= 10.1)."""
    from PIL import ImageFont

    for file in _font_files(bold):
        try:
            return ImageFont.truetype(file, size)
        except OSError:
            continue
    return ImageFont.load_default(size=size)


def wrap(text: str, fnt, width: int, max_lines: int) -> list[str]:
    """Words of `text` in lines at most `width` pixels wide; the last one ends in '…'
    when the text does not fit in `max_lines`."""
    words = text.split()
    lines: list[str] = []
    current = ""
    for word in words:
        trial = f"{current} {word}" if current else word
        if fnt.getlength(trial) <= width or not current:
            current = trial
        else:
            lines.append(current)
            current = word
    if current:
        lines.append(current)
    lines = [_fit(line, fnt, width) for line in lines]
    if len(lines) > max_lines:
        lines = lines[:max_lines]
        lines[-1] = _fit(lines[-1] + " …", fnt, width)
    return lines or [""]


def _wrap_parts(text: str, fnt, width: int, max_lines: int) -> list[str]:
    """`text`'s parts (split at ' · ': key, time, frame, name) in lines at most `width`
    pixels wide, a part kept whole where it fits a line; the last line cut short with
    '…' when they do not fit in `max_lines`. A panel's time line: 'key 3 · 0.4 s ·
    frame 12' stays readable in a narrow panel, its frame on the next line."""
    lines: list[str] = []
    for part in text.split(" · "):
        if lines and fnt.getlength(lines[-1] + " · " + part) <= width:
            lines[-1] += " · " + part
        else:
            lines.append(part)
    if len(lines) > max_lines:
        lines = lines[:max_lines - 1] + [" · ".join(lines[max_lines - 1:])]
    return [_fit(line, fnt, width) for line in lines]


def _fit(line: str, fnt, width: int) -> str:
    """`line`, cut short with '…' if it is wider than `width` pixels."""
    if fnt.getlength(line) <= width:
        return line
    while line and fnt.getlength(line + "…") > width:
        line = line[:-1]
    return line.rstrip() + "…"


# ---------------------------------------------------------------- layout

@dataclass(frozen=True)
class _Layout:
    columns: int
    panel: tuple[int, int]
    captions: tuple[tuple[tuple[str, str], ...], ...]
    caption_height: int
    height: int


HEADING_SIZE, TEXT_SIZE = 15, 13
TITLE_SIZE, SUBTITLE_SIZE = 26, 14
LINE_GAP = 4


def _line_height(size: int) -> int:
    return size + LINE_GAP


def _captions(shots_: list[_Shot], width: int) -> tuple[tuple[tuple[str, str], ...], ...]:
    """Each panel's caption as (style, line) pairs: heading, time, text or between."""
    heading, text = font(HEADING_SIZE, True), font(TEXT_SIZE)
    result = []
    for shot in shots_:
        if shot.kind in ("key", "start"):
            lines = [("heading", line) for line in wrap(shot.heading, heading, width, 2)]
            lines += [("time", line) for line in _wrap_parts(shot.lines[0], text, width, 2)]
            body = [line for extra in shot.lines[1:] for line in wrap(extra, text, width, 2)]
            if len(body) > MAX_BODY_LINES:
                body = body[:MAX_BODY_LINES]
                body[-1] = _fit(body[-1] + " …", text, width)
            lines += [("text", line) for line in body]
        else:
            lines = [("between", _fit(line, text, width)) for line in (shot.heading,) + shot.lines]
        result.append(tuple(lines))
    return tuple(result)


def _style_height(style: str) -> int:
    return _line_height(HEADING_SIZE if style == "heading" else TEXT_SIZE)


def _caption_height(captions) -> int:
    return max(sum(_style_height(style) for style, _ in lines) for lines in captions) + 16


def _header_height() -> int:
    return _line_height(TITLE_SIZE) + _line_height(SUBTITLE_SIZE) + 18


def _layout(sb: Storyboard, shots_: list[_Shot], width: int) -> _Layout:
    w, h = sb.output.size
    n = len(shots_)
    best = None
    for columns in range(1, min(n, MAX_COLUMNS) + 1):
        pw = (width - 2 * MARGIN - (columns - 1) * GAP_X) // columns
        if pw < MIN_PANEL_WIDTH and columns > 1:
            break
        pw = max(pw, 1)
        ph = max(1, round(pw * h / w))
        captions = _captions(shots_, pw)
        caption_h = _caption_height(captions)
        rows = math.ceil(n / columns)
        height = (2 * MARGIN + _header_height() + rows * (ph + caption_h)
                  + (rows - 1) * GAP_Y)
        score = abs(math.log((width / height) / TARGET_ASPECT))
        if best is None or score < best[0] - 1e-9:
            best = (score, _Layout(columns, (pw, ph), captions, caption_h, height))
    assert best is not None
    return best[1]


# ---------------------------------------------------------------- drawing

def panel_storyboard(sb: Storyboard, size: tuple[int, int]) -> Storyboard:
    """A copy of the storyboard that renders at `size`: what each panel shows."""
    return replace(sb, output=replace(sb.output, size=tuple(size)))


def make_sheet(sb: Storyboard, between: int = 0, width: int = DEFAULT_WIDTH) -> Sheet:
    """The storyboard sheet as an image, with where each panel is."""
    from PIL import Image, ImageDraw

    from animator.api import render_frame, timeline as compile_timeline

    if not 0 <= between <= MAX_BETWEEN:
        raise ValueError(f"between must be 0..{MAX_BETWEEN}, not {between}")
    if not MIN_WIDTH <= width <= MAX_WIDTH:
        raise ValueError(f"width must be {MIN_WIDTH}..{MAX_WIDTH} pixels, not {width}")
    shots_ = shots(sb, between)
    layout = _layout(sb, shots_, width)
    pw, ph = layout.panel
    small = panel_storyboard(sb, (pw, ph))
    timeline = compile_timeline(small)

    image = Image.new("RGB", (width, layout.height), PAPER)
    draw = ImageDraw.Draw(image)
    _header(draw, sb, width)

    panels = []
    top = MARGIN + _header_height()
    paper = np.array(PAPER, dtype=np.float64)
    for index, (shot, caption) in enumerate(zip(shots_, layout.captions)):
        row, col = divmod(index, layout.columns)
        x = MARGIN + col * (pw + GAP_X)
        y = top + row * (ph + layout.caption_height + GAP_Y)
        picture = render_frame(timeline, shot.time)
        if picture.shape[2] == 4:  # a transparent background: shown over a checker
            picture = _over_checker(picture)
        if shot.kind == "between":
            picture = np.round(picture * (1 - FADE) + paper * FADE).astype(np.uint8)
        image.paste(Image.fromarray(np.ascontiguousarray(picture), "RGB"), (x, y))
        frame_color = BETWEEN_FRAME_COLOR if shot.kind == "between" else KEY_FRAME_COLOR
        width_px = 1 if shot.kind == "between" else 2
        draw.rectangle((x - width_px, y - width_px, x + pw - 1 + width_px, y + ph - 1 + width_px),
                       outline=frame_color, width=width_px)
        _time_bar(draw, sb, shot, x, y + ph + 7, pw)
        _caption(draw, caption, x, y + ph + 14)
        panels.append(Panel(time=shot.time, kind=shot.kind, keyframe=shot.keyframe,
                            box=(x, y, pw, ph),
                            caption=tuple(line for _, line in caption)))
    return Sheet(image=np.asarray(image), panels=tuple(panels), panel_size=(pw, ph),
                 columns=layout.columns)


#: The checkerboard a transparent panel is shown over (two light greys, 8 px squares).
CHECKER = ((236, 236, 236), (206, 206, 206))


def _over_checker(picture: np.ndarray) -> np.ndarray:
    """An RGBA (straight alpha) picture composited over the checkerboard, as image
    editors show transparency."""
    h, w = picture.shape[:2]
    squares = ((np.arange(h)[:, None] // 8 + np.arange(w)[None, :] // 8) % 2)[..., None]
    behind = np.where(squares == 0, np.array(CHECKER[0]), np.array(CHECKER[1]))
    alpha = picture[..., 3:4] / 255.0
    return np.round(picture[..., :3] * alpha + behind * (1 - alpha)).astype(np.uint8)


def _header(draw, sb: Storyboard, width: int) -> None:
    title = sb.title or sb.name
    draw.text((MARGIN, MARGIN), _fit(title, font(TITLE_SIZE, True), width - 2 * MARGIN),
              font=font(TITLE_SIZE, True), fill=INK)
    out = sb.output
    frames = _frame_count(sb)
    fps = out.fps if out.fps.denominator != 1 else out.fps.numerator
    count = len(sb.keyframes)
    sub = (f"{sb.path} · {_seconds(out.duration)}, {frames} frames at {fps} fps · "
           f"{out.size[0]}x{out.size[1]} · {count} key frame{'s' if count != 1 else ''}")
    draw.text((MARGIN, MARGIN + _line_height(TITLE_SIZE) + 4),
              _fit(sub, font(SUBTITLE_SIZE), width - 2 * MARGIN),
              font=font(SUBTITLE_SIZE), fill=SOFT_INK)


def _frame_count(sb: Storyboard) -> int:
    from animator.frames import frame_count

    return frame_count(sb.output.duration, sb.output.fps, sb.output.loop)


def _time_bar(draw, sb: Storyboard, shot: _Shot, x: int, y: int, width: int) -> None:
    """A thin bar under the picture: where in the storyboard's duration it is."""
    draw.line((x, y, x + width - 1, y), fill=BETWEEN_FRAME_COLOR, width=2)
    duration = sb.output.duration
    share = float(shot.time / duration) if duration > 0 else 0.0
    mx = x + round(share * (width - 1))
    color = FAINT_INK if shot.kind == "between" else ACCENT
    draw.rectangle((mx - 2, y - 2, mx + 2, y + 2), fill=color)


_STYLES = {"heading": (True, INK), "time": (False, SOFT_INK), "text": (False, INK),
           "between": (False, FAINT_INK)}


def _caption(draw, lines, x: int, y: int) -> None:
    for style, line in lines:
        bold, color = _STYLES[style]
        size = HEADING_SIZE if style == "heading" else TEXT_SIZE
        draw.text((x, y), line, font=font(size, bold), fill=color)
        y += _style_height(style)


def write_sheet(sb: Storyboard, out: str | os.PathLike, between: int = 0,
                width: int = DEFAULT_WIDTH) -> Sheet:
    """Make the sheet and write it as PNG (the file appears only when complete)."""
    from animator.output.files import write_png

    sheet = make_sheet(sb, between=between, width=width)
    write_png(sheet.image, Path(out))
    return sheet


def default_sheet_path(sb: Storyboard) -> Path:
    return Path("renders") / f"{sb.name}-sheet.png"
