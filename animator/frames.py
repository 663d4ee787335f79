"""Which frames a storyboard has, and when each one is.

Frame i shows time t = i / fps exactly (Fractions, no float drift), for
i = 0 .. floor(duration * fps): a 10 s storyboard at 30 fps has 301 frames and its
last frame shows the 10 s key; at 30000/1001 fps it has floor(10 * 30000/1001) + 1 =
300 frames. With `output.loop: true` the video must loop seamlessly, so a frame at
t = duration (which equals the frame at 0 again) is left out: the frames are those
with t < duration (at least one).
"""
from __future__ import annotations

import math
from fractions import Fraction

MAX_FRAMES = 100_000  # about 55 minutes at 30 fps

#: Frames per chunk of a farmed render (output/farm.py) unless told otherwise: 2 s at
#: 24 fps, 1.6 s at 30 fps. Short enough that an interruption loses little and two
#: workers share a 10 s render evenly; long enough that each segment's first (IDR)
#: frame costs little. Here, not in farm, so the argument parser need not import farm.
CHUNK_FRAMES = 48


def frame_count(duration: Fraction, fps: Fraction, loop: bool = False) -> int:
    """How many frames a storyboard of this duration has at this rate."""
    span = Fraction(duration) * Fraction(fps)
    if loop:
        return max(1, math.ceil(span))
    return math.floor(span) + 1


def frame_time(index: int, fps: Fraction) -> Fraction:
    """The exact time of frame `index`."""
    return Fraction(index) / Fraction(fps)


def parse_frame_range(text: str, count: int) -> range:
    """`A:B` (half-open, as in Python slices; either side may be empty) -> frame range.

    Raises ValueError with a one-line message when the range is malformed or empty.
    """
    start_text, sep, stop_text = text.partition(":")
    if not sep:
        raise ValueError(f"--frames takes A:B (frames A up to, not including, B), got '{text}'")
    try:
        start = int(start_text) if start_text.strip() else 0
        stop = int(stop_text) if stop_text.strip() else count
    except ValueError:
        raise ValueError(f"--frames takes whole frame numbers A:B, got '{text}'") from None
    if start >= stop:
        raise ValueError(f"--frames {text} is empty: A:B renders frames A up to, not "
                         f"including, B, so B must be greater than A")
    if start < 0 or stop > count:
        raise ValueError(f"--frames {text} is outside the storyboard's frames 0:{count}")
    return range(start, stop)
