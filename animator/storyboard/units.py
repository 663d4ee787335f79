"""Reading typed values from located YAML: numbers, times, colors, vectors, rotations.

Every reader takes a located node and a `what` (how the message names the value, e.g.
"output.fps" or "object 'ball' position") and either returns a plain Python value or
raises a StoryboardError at the node's location saying what would be right. NaN and
infinities are rejected everywhere. Times and frame rates are exact Fractions read
from the source text.
"""
from __future__ import annotations

import math
import re
from fractions import Fraction
from typing import Iterable

from animator.errors import Location, StoryboardError
from animator.properties import MAX_FPS, MAX_TIME, MIN_DIRECTION, MIN_FPS, TIME_PATTERN
from animator.storyboard.css_colors import CSS_COLORS
from animator.storyboard.names import one_of, suggestion
from animator.storyboard.yaml_source import MAX_DIGITS, Map, Node, Scalar, Seq, kind_name, \
    digit_count, number_from_text, render

Vec3 = tuple[float, float, float]

_TIME = re.compile(TIME_PATTERN)
_FRACTION = re.compile(r"^\s*(\d+)\s*/\s*(\d+)\s*$")
_HEX = re.compile(r"^#(?:[0-9a-fA-F]{3}|[0-9a-fA-F]{6})$")


def fail(where: Node | Location | None, message: str) -> StoryboardError:
    """A StoryboardError at a node (or location); callers `raise fail(...)`."""
    loc = where if isinstance(where, Location) or where is None else where.loc
    return StoryboardError(message, loc)


def is_null(node: Node | None) -> bool:
    return node is None or (isinstance(node, Scalar) and node.kind == "null")


def written_null(node: Node | None) -> bool:
    """`null` or `~` written out (not an empty value, which may be a lost `#...`)."""
    return isinstance(node, Scalar) and node.kind == "null" and node.text != ""


# ---------------------------------------------------------------- plain scalars

def exact(node: Node, what: str) -> Fraction:
    """A finite number, exactly as written."""
    if not isinstance(node, Scalar) or node.kind != "number":
        hint = ""
        if isinstance(node, Scalar) and node.kind == "str" and \
                number_from_text(node.text.strip()) is not None:
            hint = " (write it without quotes)"
        raise fail(node, f"{what} must be a number, got {kind_name(node)}{hint}")
    value = node.value
    if isinstance(value, float):  # only inf and nan are kept as floats
        raise fail(node, f"{what} must be a finite number, got {node.text}")
    return value


def _to_float(node: Node, value: Fraction, what: str) -> float:
    try:
        result = float(value)
    except OverflowError:
        result = math.inf
    if not math.isfinite(result):
        raise fail(node, f"{what} is too large, got {render(node)}")
    return result


def number(node: Node, what: str, *, low: float | None = None, high: float | None = None,
           low_open: bool = False, high_open: bool = False, unit: str = "") -> float:
    """A finite number as a float, optionally within [low, high] (or open ends)."""
    value = exact(node, what)
    result = _to_float(node, value, what)
    lo, hi = _as_written(low), _as_written(high)  # 0.01 is 1/100, as a number written is
    too_low = lo is not None and (value <= lo if low_open else value < lo)
    too_high = hi is not None and (value >= hi if high_open else value > hi)
    if too_low or too_high:
        raise fail(node, f"{what} must be {_range_text(low, high, low_open, high_open, unit)}"
                         f", got {node.text}")
    return result


def _as_written(bound) -> Fraction | None:
    """A bound as the exact decimal it is written as (0.01 is 1/100, not the float)."""
    if bound is None or isinstance(bound, Fraction):
        return bound
    return Fraction(repr(float(bound))) if isinstance(bound, float) else Fraction(bound)


def _fmt(x: float) -> str:
    """A bound as people write it: 180, 0.01, 1e9, 1e-6."""
    if float(x).is_integer() and abs(x) < 1e6:
        return str(int(x))
    text = f"{float(x):g}" if abs(x) >= 1e6 or abs(x) < 1e-4 else repr(float(x))
    return text.replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")


limit_text = _fmt


def _range_text(low, high, low_open, high_open, unit="") -> str:
    u = f" {unit}" if unit else ""
    if low is not None and high is not None:
        if not low_open and not high_open:
            return f"in [{_fmt(low)}, {_fmt(high)}]{u}"
        lo, hi = "(" if low_open else "[", ")" if high_open else "]"
        return f"in {lo}{_fmt(low)}, {_fmt(high)}{hi}{u}"
    if low is not None:
        return (f"greater than {_fmt(low)}" if low_open else f"at least {_fmt(low)}") + u
    return (f"less than {_fmt(high)}" if high_open else f"at most {_fmt(high)}") + u


def integer(node: Node, what: str, low: int | None = None, high: int | None = None) -> int:
    value = exact(node, what)
    if value.denominator != 1:
        raise fail(node, f"{what} must be a whole number, got {node.text}")
    result = int(value)
    if (low is not None and result < low) or (high is not None and result > high):
        raise fail(node, f"{what} must be {_range_text(low, high, False, False)}, "
                         f"got {node.text}")
    return result


def boolean(node: Node, what: str) -> bool:
    if isinstance(node, Scalar) and node.kind == "bool":
        return bool(node.value)
    raise fail(node, f"{what} must be true or false, got {kind_name(node)}")


def string(node: Node, what: str, *, allow_numbers: bool = False) -> str:
    """A string; with allow_numbers, any scalar's text (for titles and labels)."""
    if isinstance(node, Scalar) and (node.kind == "str" or
                                     (allow_numbers and node.kind in ("number", "bool"))):
        return node.text
    raise fail(node, f"{what} must be a string, got {kind_name(node)}")


def choice(node: Node, what: str, options: Iterable[str]) -> str:
    options = tuple(options)
    if not isinstance(node, Scalar) or node.kind not in ("str", "bool", "number"):
        raise fail(node, f"{what} must be one of {one_of(options)}, got {kind_name(node)}")
    if node.text not in options:
        raise fail(node, f"{what} must be one of {one_of(options)}, got '{node.text}'"
                         f"{suggestion(node.text, options)}")
    return node.text


# ---------------------------------------------------------------- vectors

def numbers(node: Node, what: str, count: int, shape: str,
            limit: float | None = None) -> list[float]:
    """A list of exactly `count` finite numbers (each within +-`limit`, if given);
    `shape` is e.g. '[x, y, z]'."""
    if not isinstance(node, Seq) or len(node.items) != count:
        raise fail(node, f"{what} must be {shape} with {count} numbers, got {render(node)}")
    result = []
    for item in node.items:
        if not isinstance(item, Scalar) or item.kind != "number":
            raise fail(item, f"{what} must be {shape} with {count} numbers, got "
                             f"{render(node)} ({kind_name(item)} is not a number)")
        if isinstance(item.value, float):
            raise fail(item, f"{what} must hold finite numbers, got {item.text}")
        if limit is not None and abs(item.value) > limit:
            raise fail(item, f"{what} must stay within -{_fmt(limit)} and {_fmt(limit)} "
                             f"(the limit of coordinates), got {item.text}")
        result.append(_to_float(item, item.value, what))
    return result


def vec3(node: Node, what: str, *, nonzero: bool = False, limit: float | None = None) -> Vec3:
    x, y, z = numbers(node, what, 3, "[x, y, z]", limit)
    if nonzero and x == 0 and y == 0 and z == 0:
        raise fail(node, f"{what} {render(node)} must not be zero")
    if nonzero and math.hypot(x, y, z) < MIN_DIRECTION:
        big = max(abs(x), abs(y), abs(z))
        same = ", ".join(f"{c / big:.6g}" for c in (x, y, z))
        raise fail(node, f"{what} {render(node)} is too short to point anywhere: its length "
                         f"must be at least {_fmt(MIN_DIRECTION)} (only its direction "
                         f"counts: [{same}] points the same way)")
    return (x, y, z)


def scale(node: Node, what: str, limit: float | None = None) -> Vec3:
    """One number (uniform) or [x, y, z] (each within +-`limit`, if given)."""
    if isinstance(node, Scalar) and node.kind == "number":
        s = number(node, what, low=None if limit is None else -limit, high=limit)
        return (s, s, s)
    if not isinstance(node, Seq):
        raise fail(node, f"{what} must be a number or [x, y, z], got {kind_name(node)}")
    return vec3(node, what, limit=limit)


def angle(node: Node, what: str) -> float:
    return number(node, what)


def orientation(node: Node, what: str) -> tuple[float, float, float, float]:
    """`{axis: [x, y, z], angle: deg}` or `{quaternion: [w, x, y, z]}` -> unit (w, x, y, z)."""
    forms = "{axis: [x, y, z], angle: degrees} or {quaternion: [w, x, y, z]}"
    if not isinstance(node, Map):
        raise fail(node, f"{what} must be {forms}, got {kind_name(node)}")
    keys = set(node.keys())
    for key in node.keys():
        if key not in ("axis", "angle", "quaternion"):
            raise fail(node.key_loc(key), f"unknown key '{key}' in {what}"
                       f"{suggestion(key, ['axis', 'angle', 'quaternion']) or '; use ' + forms}")
    if "quaternion" in keys:
        if keys & {"axis", "angle"}:
            raise fail(node, f"{what} must be either {forms}, not both")
        q_node = node.get("quaternion")
        w, x, y, z = numbers(q_node, f"{what} quaternion", 4, "[w, x, y, z]")
        norm = math.hypot(w, x, y, z)  # no square under- or overflows
        if norm == 0 or not math.isfinite(norm):
            raise fail(q_node, f"{what} quaternion {render(q_node)} must not be zero")
        return (w / norm, x / norm, y / norm, z / norm)
    if keys != {"axis", "angle"}:
        missing = "axis" if "axis" not in keys else "angle"
        raise fail(node, f"{what} needs both axis and angle (missing {missing}); "
                         f"write {forms}")
    ax, ay, az = vec3(node.get("axis"), f"{what} axis", nonzero=True)
    degrees = angle(node.get("angle"), f"{what} angle")
    norm = math.hypot(ax, ay, az)
    half = math.radians(degrees) / 2
    s = math.sin(half) / norm
    return (math.cos(half), ax * s, ay * s, az * s)


# ---------------------------------------------------------------- colors

def color(node: Node | None, what: str) -> tuple[float, float, float]:
    """'#rrggbb', '#rgb', a CSS color name, or [r, g, b] in 0..1 -> sRGB floats in 0..1."""
    forms = ('a color: "#rrggbb" (quoted), a CSS color name like tomato, '
             "or [r, g, b] with numbers in 0..1")
    if is_null(node):
        hint = ("; an unquoted # starts a YAML comment, so write \"#rrggbb\" in quotes"
                if node is not None else "")
        raise fail(node, f"{what} must be {forms}, got nothing{hint}")
    if isinstance(node, Seq):
        rgb = numbers(node, what, 3, "[r, g, b]")
        for item, c in zip(node.items, rgb):
            if not 0 <= c <= 1:
                hint = " (for 0..255 values, divide by 255 or write \"#rrggbb\")" \
                    if c > 1 else ""
                raise fail(item, f"{what} components must be in 0..1, got {item.text}{hint}")
        return tuple(rgb)  # type: ignore[return-value]
    if not isinstance(node, Scalar) or node.kind != "str":
        raise fail(node, f"{what} must be {forms}, got {kind_name(node)}")
    text = node.text.strip()
    if text.startswith("#"):
        if not _HEX.match(text):
            raise fail(node, f"{what} '{node.text}' is not a hex color; "
                             "write \"#rrggbb\" or \"#rgb\" with hex digits")
        digits = text[1:]
        if len(digits) == 3:
            digits = "".join(d * 2 for d in digits)
        return tuple(int(digits[i:i + 2], 16) / 255 for i in (0, 2, 4))  # type: ignore
    hex_value = CSS_COLORS.get(text.lower())
    if hex_value is None:
        raise fail(node, f"{what} '{node.text}' is not a CSS color name"
                         f"{suggestion(text.lower(), CSS_COLORS) or '; use ' + forms}")
    return tuple(int(hex_value[i:i + 2], 16) / 255 for i in (1, 3, 5))  # type: ignore


# ---------------------------------------------------------------- times

def fps(node: Node, what: str = "output.fps") -> Fraction:
    """A frame rate: a number or a fraction string like '30000/1001'; > 0."""
    value: Fraction | None = None
    if isinstance(node, Scalar) and node.kind == "number":
        value = exact(node, what)
    elif isinstance(node, Scalar) and node.kind == "str":
        m = _FRACTION.match(node.text)
        if m and len(m.group(1)) + len(m.group(2)) > MAX_DIGITS:
            m = None
        if m and int(m.group(2)) != 0:
            value = Fraction(int(m.group(1)), int(m.group(2)))
        elif number_from_text(node.text.strip()) is not None:
            parsed = number_from_text(node.text.strip())
            value = parsed if isinstance(parsed, Fraction) else None
    if value is None:
        raise fail(node, f"{what} must be a number of frames per second like 30 or a "
                         f"fraction like 30000/1001, got {render(node)}")
    if not MIN_FPS <= value <= MAX_FPS:
        raise fail(node, f"{what} must be from {MIN_FPS} (one frame every "
                         f"{1 / MIN_FPS} s) to {MAX_FPS} frames per second, "
                         f"got {render(node)}")
    return value


TIME_FORMS = "a number of seconds or a string like '1.5s', '500ms' or '45f' (frames)"


def time_from_text(text: str, frame_rate: Fraction) -> Fraction:
    """A time written as text ('1.5s', '500ms', '45f', '2'), in exact seconds.

    The one time grammar (animator.properties.TIME_PATTERN), for storyboards and the
    command line. Raises ValueError('form') when the text is not a time, and
    ValueError('too large') for an exponent beyond +-1000 or more than MAX_DIGITS digits;
    the sign is kept."""
    m = _TIME.match(text)
    if not m:
        raise ValueError("form")
    if digit_count(m.group("num")) > MAX_DIGITS or \
            abs(int(re.split(r"[eE]", m.group("num") + "e0")[1])) > 1000:
        raise ValueError("too large")
    value = Fraction(m.group("num"))
    unit = m.group("unit") or "s"
    if unit == "ms":
        value /= 1000
    elif unit == "f":
        value /= frame_rate
    return value


def time(node: Node, what: str, frame_rate: Fraction) -> Fraction:
    """A time in exact seconds: a bare number is seconds; '1.5s', '500ms', '45f'."""
    if isinstance(node, Scalar) and node.kind == "number":
        value = exact(node, what)
    elif isinstance(node, Scalar) and node.kind == "str":
        try:
            value = time_from_text(node.text, frame_rate)
        except ValueError as error:
            if str(error) == "too large":
                raise fail(node, f"{what} is too large, got {render(node)}") from None
            raise fail(node, f"{what} must be a time: {TIME_FORMS}; got '{node.text}'") \
                from None
    else:
        raise fail(node, f"{what} must be a time: {TIME_FORMS}; got {kind_name(node)}")
    if value < 0:
        raise fail(node, f"{what} must not be negative, got {time_text(node)}")
    if value > MAX_TIME:
        raise fail(node, f"{what} must be at most {MAX_TIME} s ({MAX_TIME // 3600} hours, "
                         f"the limit of times), got {time_text(node)}")
    return value


def within_time_limit(node: Node, value: Fraction, what: str) -> Fraction:
    """A time that may be negative (a handle's offset, the audio's), within a day of 0."""
    if abs(value) > MAX_TIME:
        raise fail(node, f"{what} must be within -{MAX_TIME} s and {MAX_TIME} s "
                         f"({MAX_TIME // 3600} hours either way, the limit of times), got "
                         f"{time_text(node)}")
    return value


def bare_seconds(node: Node) -> bool:
    """True if the time `node` is a number written without a unit (seconds)."""
    if isinstance(node, Scalar) and node.kind == "number":
        return True
    return isinstance(node, Scalar) and node.kind == "str" and bool(_TIME.match(node.text)) \
        and not _TIME.match(node.text).group("unit")


def time_text(node: Node) -> str:
    """A time as written, with its unit ('2s' for a bare 2)."""
    if isinstance(node, Scalar):
        text = node.text.strip()
        return text if node.kind == "str" else f"{text}s"
    return render(node)
