"""The API's query parameters, checked: anything else is a 400 with a message.

Times are read with the command line's time grammar (`1.5`, `1.5s`, `500ms`, `45f`),
exactly, as `animator still --at` reads them, so `/api/frame?t=1.5` is the frame
`animator still --at 1.5` writes. A time must lie in [0, duration]; a frame number in
0 .. frame_count - 1; a width in 1 .. the output's width (frames are scaled down,
never up).
"""
from __future__ import annotations

import re
from fractions import Fraction
from urllib.parse import parse_qs

from animator.inspect import seconds
from animator.preview.project import Loaded
from animator.storyboard.units import time_from_text

CLIENT = re.compile(r"^[A-Za-z0-9_-]{1,64}$")


class BadRequest(Exception):
    """A request the API cannot answer as asked: 400, with this message."""


def query(text: str, accepted: tuple[str, ...], endpoint: str) -> dict[str, str]:
    """The query string as {name: value}: each name at most once, only `accepted`."""
    try:
        pairs = parse_qs(text, keep_blank_values=True, strict_parsing=bool(text),
                         errors="strict", max_num_fields=len(accepted) + 1)
    except (ValueError, UnicodeDecodeError):
        raise BadRequest(f"{endpoint}: the query string '{text}' cannot be read; it takes "
                         f"{_names(accepted)}") from None
    for name, values in pairs.items():
        if name not in accepted:
            raise BadRequest(f"{endpoint} has no parameter '{name}'; it takes "
                             f"{_names(accepted)}")
        if len(values) > 1:
            raise BadRequest(f"{endpoint}: give {name}= once, not {len(values)} times")
    return {name: values[0] for name, values in pairs.items()}


def _names(accepted: tuple[str, ...]) -> str:
    if not accepted:
        return "no parameters"
    shown = [f"{n}=" for n in accepted]
    return ", ".join(shown[:-1]) + (" and " if len(shown) > 1 else "") + shown[-1]


def time_of(params: dict[str, str], loaded: Loaded, endpoint: str) -> Fraction:
    """The time asked for by t= (seconds, or 500ms, 45f) or frame= (a frame number)."""
    tl = loaded.timeline
    duration = loaded.storyboard.output.duration
    if "t" in params and "frame" in params:
        raise BadRequest(f"{endpoint}: give t= or frame=, not both")
    if "frame" in params:
        text = params["frame"]
        if not re.fullmatch(r"\d{1,9}", text.strip()):
            raise BadRequest(f"{endpoint}: frame= takes a frame number, got '{text}'")
        index = int(text)
        if index >= tl.frame_count:
            raise BadRequest(f"{endpoint}: frame={index} is past the last frame, "
                             f"{tl.frame_count - 1}")
        return tl.frame_time(index)
    if "t" not in params:
        raise BadRequest(f"{endpoint}: give the time as t=SECONDS (or frame=N)")
    text = params["t"]
    try:
        t = time_from_text(text, tl.fps)
    except ValueError:
        raise BadRequest(f"{endpoint}: t= takes a time like 1.5 (seconds), 1.5s, 500ms or "
                         f"45f, got '{text}'") from None
    if not 0 <= t <= duration:
        raise BadRequest(f"{endpoint}: t={text} is outside the storyboard, which runs from "
                         f"0 s to {seconds(duration)}")
    return t


def width_of(params: dict[str, str], loaded: Loaded, endpoint: str) -> int:
    """The frame width asked for by width= (default: the output's width)."""
    full = loaded.storyboard.output.size[0]
    if "width" not in params:
        return full
    text = params["width"]
    if not re.fullmatch(r"\d{1,6}", text.strip()) or not 1 <= int(text) <= full:
        raise BadRequest(f"{endpoint}: width= takes a whole number of pixels from 1 to the "
                         f"output's width, {full}; got '{text}'")
    return int(text)


def client_of(params: dict[str, str], endpoint: str) -> str | None:
    """client= names the page whose requests replace each other (None: no such page)."""
    text = params.get("client")
    if text is None:
        return None
    if not CLIENT.fullmatch(text):
        raise BadRequest(f"{endpoint}: client= takes 1 to 64 letters, digits, '-' or '_', "
                         f"got '{text}'")
    return text


def track_of(params: dict[str, str], loaded: Loaded, endpoint: str) -> str:
    """The property named by track= (an unknown name gets a did-you-mean)."""
    from animator.errors import UsageError
    from animator.inspect import check_property

    tl = loaded.timeline
    name = params.get("track")
    if not name:
        animated = ", ".join(tl.tracks) or "none"
        raise BadRequest(f"{endpoint}: give the property as track=NAME; the animated ones "
                         f"are {animated}")
    try:
        check_property(tl, name)
    except UsageError as error:
        raise BadRequest(f"{endpoint}: {error}") from None
    return name
