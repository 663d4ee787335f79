"""Key-frame times as the format writes them: absolute, relative, or from a name.

`at` is a time (`1.5s`, `500ms`, `45f`, a bare number of seconds), or
  `"+0.5s"`          that long after the previous key frame (after 0 for the first),
  `drop`             the time of the key frame named `drop`, listed earlier,
  `"drop + 0.5s"`, `"drop - 200ms"`   that long after or before it.
A leading `+` always means "after the previous key frame", quoted or not.

`signed_time` reads a time that may be negative (a handle's time offset).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from fractions import Fraction

from animator.errors import Location
from animator.properties import MAX_TIME
from animator.storyboard.names import suggestion
from animator.storyboard.units import (
    TIME_FORMS, exact, fail, time_from_text, time_text, within_time_limit,
)
from animator.storyboard.yaml_source import Node, Scalar, kind_name, render

_NAMED = re.compile(r"^\s*(?P<name>[A-Za-z][A-Za-z0-9_-]*?)\s*"
                    r"(?:(?P<sign>[-+])\s*(?P<offset>[0-9.].*?))?\s*$")

AT_FORMS = (f"a time: {TIME_FORMS}; '+0.5s' (that long after the previous key frame); or "
            "a key frame's name, 'drop', 'drop + 0.5s' or 'drop - 200ms'")


@dataclass(frozen=True)
class Named:
    """A key frame's name and where it is written."""

    name: str
    location: Location
    index: int  # its place in the list


def _duration(node: Node, text: str, what: str, fps: Fraction) -> Fraction:
    """A non-negative time written as `text` (part of the node's text)."""
    try:
        value = time_from_text(text, fps)
    except ValueError as error:
        if str(error) == "too large":
            raise fail(node, f"{what} is too large, got {render(node)}") from None
        raise fail(node, f"{what} must be {AT_FORMS}; got '{node.text}'") from None
    if value < 0:
        raise fail(node, f"{what} must be {AT_FORMS}; got '{node.text}'")
    return value


def at_time(node: Node | None, what: str, fps: Fraction, previous: Fraction | None,
            names: dict[str, Named], index: int, times: dict[str, Fraction]) -> Fraction:
    """The time a key frame's `at` resolves to, at most MAX_TIME.

    `previous`: the previous key frame's time (None for the first); `names`: every
    key frame's name in the storyboard; `times`: the names resolved so far (those
    listed before this key frame)."""
    value = _resolve_at(node, what, fps, previous, names, index, times)
    if value > MAX_TIME:
        raise fail(node, f"{what} must be at most {MAX_TIME} s ({MAX_TIME // 3600} hours, "
                         f"the limit of times), got {time_text(node)}")  # type: ignore[arg-type]
    return value


def _resolve_at(node: Node | None, what: str, fps: Fraction, previous: Fraction | None,
                names: dict[str, Named], index: int, times: dict[str, Fraction]) -> Fraction:
    if not isinstance(node, Scalar) or node.kind not in ("number", "str"):
        raise fail(node, f"{what} must be {AT_FORMS}; got {kind_name(node)}")
    text = node.text.strip()
    if text.startswith("+"):
        return (previous or Fraction(0)) + _duration(node, text[1:], what, fps)
    if node.kind == "number":
        value = exact(node, what)
        if value < 0:
            raise fail(node, f"{what} must not be negative, got {time_text(node)}")
        return value
    if text[:1].isalpha():
        name, sign, offset = _split(text, names)
        if sign is not None and not names:  # 'pop + 1s': a name's form, and none has one
            raise fail(node, f"{what} '{node.text}' counts from key frame '{name}', but no "
                             f"key frame has a name (write name: {name} on the one it means)")
        base = _named(node, name, what, names, index, times)
        if sign is None:
            return base
        shift = _duration(node, offset, what, fps)
        value = base + shift if sign == "+" else base - shift
        if value < 0:
            raise fail(node, f"{what} '{node.text}' is {float(value):g} s: before the "
                             f"start of the storyboard (key frame '{name}' is at "
                             f"{float(base):g} s)")
        return value
    return _duration(node, text, what, fps)


def _split(text: str, names: dict[str, Named]) -> tuple[str, str | None, str | None]:
    """(name, sign, offset) of 'drop', 'drop + 0.5s', 'drop-200ms'. Names may hold '-'
    ('a-1'), so the longest known name before a '+' or '-' wins."""
    if text in names:
        return text, None, None
    for i in range(len(text) - 1, 0, -1):
        if text[i] in "+-" and text[:i].strip() in names:
            return text[:i].strip(), text[i], text[i + 1:].strip()
    m = _NAMED.match(text)
    if m is None:
        return text, None, None
    return m.group("name"), m.group("sign"), m.group("offset")


def _named(node: Node, name: str, what: str, names: dict[str, Named], index: int,
           times: dict[str, Fraction]) -> Fraction:
    if name in times:
        return times[name]
    if not names:  # no key frame has a name: it was meant as a time
        raise fail(node, f"{what} must be {AT_FORMS}; got '{node.text}'")
    if name in names:
        later = names[name]
        if later.index == index:
            raise fail(node, f"{what} names its own key frame '{name}'; at names a key "
                             "frame listed before this one")
        raise fail(node, f"{what} names key frame '{name}', which is listed later (line "
                         f"{later.location.line}); at can only name a key frame listed "
                         "before it")
    hint = suggestion(name, list(times)) or (
        f"; the key frames named so far are {', '.join(repr(n) for n in times)}" if times
        else "; no key frame before this one has a name")
    raise fail(node, f"{what} '{node.text}' names no key frame{hint} (or, for a time, "
                     "write a number with a unit: 1.5s, 500ms, 45f)")


def signed_time(node: Node | None, what: str, fps: Fraction, meaning: str = "") -> Fraction:
    """A time that may be negative: -0.3s, 0.25s, -12f, 0 (within a day of 0). meaning:
    what the time is, for the error (" (the audio's time at frame 0)")."""
    if isinstance(node, Scalar) and node.kind == "number":
        return within_time_limit(node, exact(node, what), what)
    if isinstance(node, Scalar) and node.kind == "str":
        try:
            return within_time_limit(node, time_from_text(node.text, fps), what)
        except ValueError as error:
            if str(error) == "too large":
                raise fail(node, f"{what} is too large, got {render(node)}") from None
    raise fail(node, f"{what} must be a time such as -0.3s, 250ms or 6f{meaning}; got "
                     f"{kind_name(node) if not isinstance(node, Scalar) else repr(node.text)}")
