"""Key-frame names, relative times (`"+0.5s"`, `drop`, `"drop - 200ms"`) and
`{by: delta}` values: what they resolve to, and each of their errors at its line and
column with what would be right."""
from __future__ import annotations

from fractions import Fraction as F

import numpy as np
import pytest

import animator
from animator.errors import StoryboardError
from animator.storyboard.loader import loads


def load(text: str):
    return loads(text, "times.yaml")


def error(text: str, line: int, col: int, *fragments: str) -> StoryboardError:
    with pytest.raises(StoryboardError) as info:
        load(text)
    err = info.value
    assert (err.location.line, err.location.col) == (line, col), str(err)
    assert str(err).startswith(f"times.yaml:{line}:{col}: ")
    for fragment in fragments:
        assert fragment in err.message, (fragment, err.message)
    return err


HEAD = """objects:
  ball: {mesh: box, position: [0, 1, 0], scale: 2}
lights:
  sun: {type: directional, intensity: 1}
keyframes:
"""


def test_relative_and_named_times_resolve_exactly():
    sb = load(HEAD + """  - at: "+0.5s"
    ball: {position: [1, 1, 0]}
  - at: 1s
    name: drop
  - at: "+250ms"
  - at: +0.1
  - at: drop + 2s
    name: rest
  - at: rest
  - at: "rest - 0ms"
  - at: "rest+15f"
""")
    assert [kf.time for kf in sb.keyframes] == [F(1, 2), 1, F(5, 4), F(27, 20), 3, 3, 3,
                                               F(7, 2)]
    assert [kf.name for kf in sb.keyframes][:5] == [None, "drop", None, None, "rest"]
    assert sb.output.duration == F(7, 2)


def test_a_name_with_a_dash_is_read_whole():
    sb = load(HEAD + """  - at: 2s
    name: a-1
  - at: a-1
  - at: a-1 + 1s
""")
    assert [kf.time for kf in sb.keyframes] == [2, 2, 3]


def test_without_names_a_word_is_a_bad_time():
    error(HEAD + "  - at: soon\n", 6, 9, "must be a time: a number of seconds",
          "or a key frame's name")


def test_without_names_a_name_and_an_offset_say_that_no_key_frame_has_a_name():
    error(HEAD + "  - at: pop + 1s\n", 6, 9, "'pop + 1s' counts from key frame 'pop', but no "
          "key frame has a name (write name: pop on the one it means)")


def test_by_adds_to_the_previous_key():
    sb = load(HEAD + """  - at: 1s
    ball: {position: {by: [1, 0, 0]}, scale: {by: 0.5}}
    sun: {intensity: {by: 0.25, ease: in-quad}}
  - at: 2s
    ball: {position: {by: [0, -1, 2]}, scale: {by: [1, 0, -1]}}
    sun: {intensity: {by: -1}}
""")
    keys = {(k.target, k.time): k for k in sb.keys()}
    assert keys[("ball.position", 1)].value == (1, 1, 0)  # from the definition
    assert keys[("ball.position", 1)].delta == (1, 0, 0)
    assert keys[("ball.position", 2)].value == (1, 0, 2)  # from the previous key
    assert keys[("ball.scale", 1)].value == (2.5, 2.5, 2.5)
    assert keys[("ball.scale", 2)].value == (3.5, 2.5, 1.5)
    assert keys[("sun.intensity", 1)].value == 1.25 and keys[("sun.intensity", 1)].ease == "in-quad"
    assert keys[("sun.intensity", 2)].value == 0.25
    tl = animator.timeline(sb)
    np.testing.assert_allclose(tl.value("ball.position", 1.5), [1, 0.5, 1])


@pytest.mark.parametrize("frames,line,col,fragments", [
    ("  - at: 1s\n    name: drop\n  - at: 2s\n    name: drop\n", 9, 11,
     ["two key frames are named 'drop' (lines 7 and 9)"]),
    ("  - at: drop\n  - at: 2s\n    name: drop\n", 6, 9,
     ["names key frame 'drop', which is listed later (line 8)"]),
    ("  - at: 1s\n    name: drop\n  - at: dorp + 1s\n", 8, 9,
     ["names no key frame; did you mean 'drop'?"]),
    ("  - at: 3s\n    name: drop\n  - at: drop - 200ms\n", 8, 9,
     ["key frame at drop - 200ms (2.8 s) comes before the previous one at 3s"]),
    ("  - at: 1s\n    name: drop\n  - at: drop - 2s\n", 8, 9,
     ["is -1 s: before the start"]),
    ("  - at: 1s\n    name: camera\n", 7, 11, ["reserved"]),
    ("  - at: 1s\n    name: 2nd\n", 7, 11, ["not a valid name"]),
    ("  - at: 1s\n    ball: {rotation: {by: [0, 90, 0]}, position: {bi: [1, 0, 0]}}\n",
     7, 51, ["unknown key 'bi'", "did you mean 'by'?"]),
    ("  - at: 1s\n    sun: {color: {by: [0.1, 0, 0]}}\n", 7, 19,
     ["sun.color in key frame at 1s: by adds to the previous key's value",
      "here: 'intensity'"]),
    ("  - at: 1s\n    sun: {intensity: {by: -2}}\n", 7, 27,
     ["by -2 takes intensity from 1 to -1, but it must be at least 0"]),
    ("  - at: 1s\n    ball: {position: {value: [1, 0, 0], by: [1, 0, 0]}}\n", 7, 41,
     ["has both value and by"]),
    ("  - at: 1s\n    ball: {position: {by: 2}}\n", 7, 27, ["must be [x, y, z]"]),
    ("  - at: 1s\n    ball: {position: {ease: in-quad}}\n", 7, 22, ["but no value"]),
])
def test_errors(frames, line, col, fragments):
    error(HEAD + frames, line, col, *fragments)
