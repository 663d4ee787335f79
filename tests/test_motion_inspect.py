"""The December 2026 additions where people look: explain (each member's own key time,
by, Bezier handles, timing, noise, the live camera), info (cameras, groups, empties,
aims, track options), the sheet (a staggered key frame once with its spread, the
start as its first panel, the live camera) and the curve atlas (handles, noise, the
live camera); and the ease warnings a trial user needed."""
from __future__ import annotations

import warnings
from fractions import Fraction as F
from pathlib import Path

import numpy as np
import pytest

import animator
from animator.cli import main
from animator.errors import StoryboardWarning
from animator.inspect import explain_data, format_explain, format_info, info_data
from animator.sheet import shots
from animator.storyboard.loader import loads

ROOT = Path(__file__).resolve().parent.parent
STAGGER = ROOT / "storyboards" / "stagger.yaml"

BOARD = """
output: {size: [64, 48], fps: 10}
cameras:
  side: {position: [4, 1, 0], look_at: b2}
objects:
  pivot: {mesh: none}
  b1: {mesh: box, parent: pivot}
  b2: {mesh: box, position: [1, 0, 0], tracks: {position: {curve: bezier}}}
  b3: {mesh: box, position: [2, 0, 0], tracks: {scale: {delay: 0.5s, iterations: 2}}}
  gun: {mesh: box, aim: {at: b2, axis: x}}
  wobble: {mesh: box, tracks: {rotation: {noise: {amplitude: 5, seed: 2}}}}
groups:
  row: [b1, b2, b3]
keyframes:
  - at: 0.5s
    name: go
    row: {scale: 2, stagger: 0.2s}
  - at: go + 1s
    cut_to: side
    b2: {position: {by: [0, 1, 0], handles: vector}}
"""


@pytest.fixture(scope="module")
def board():
    sb = loads(BOARD, "m.yaml")
    return sb, animator.timeline(sb)


def test_explain_shows_each_members_own_key_time(board):
    sb, tl = board
    data = explain_data(sb, tl, "b3.scale", F(1))
    assert data["k1"].time == F(9, 10) and data["k1"].offset == F(2, 5)
    text = format_explain(data)
    assert "key 2 at 0.9 s: [2, 2, 2] (key frame at 0.5 s, staggered +0.4 s in group row)" \
        in text
    assert "the track's timing (delay 0.5 s, iterations 2)" in text
    assert "live camera: camera (from the start)" in text


def test_explain_shows_by_handles_noise_and_the_cut(board):
    sb, tl = board
    text = format_explain(explain_data(sb, tl, "b2.position", F(6, 5)))
    assert "(by [0, 1, 0] from the previous key)" in text
    assert "curve bezier, smoothing continuous" in text
    assert "handles: key 1 right (0.5 s, [1, 0, 0]) auto-clamped, key 2 left " in text
    assert ") vector (time" in text
    noisy = format_explain(explain_data(sb, tl, "wobble.rotation", F(1)))
    assert "noise adds [" in noisy and "amplitude 5, frequency 1/s, seed 2" in noisy
    late = format_explain(explain_data(sb, tl, "b1.scale", F(2)))
    assert "live camera: side (since the cut at 1.5 s, m.yaml:18:5)" in late


def test_info_names_cameras_groups_empties_and_aims(board):
    sb, tl = board
    data = info_data(sb, tl)
    assert data["cameras"] == [
        {"name": "camera", "live_from": ["0 s"], "lines": []},
        {"name": "side", "live_from": ["1.5 s"], "lines": [18]}]
    assert data["groups"] == {"row": ["b1", "b2", "b3"]}
    assert data["keyframe_names"] == {"go": "0.5 s"}
    text = format_info(data)
    assert "cameras    camera (live from 0 s), side (live from 1.5 s)" in text
    assert "group      row: b1, b2, b3" in text
    assert "pivot   empty" in text and "aims at b2 (axis x, up y)" in text
    tracks = {t["name"]: t for t in data["tracks"]}
    assert tracks["b3.scale"]["delay"] == "0.5 s" and tracks["b3.scale"]["iterations"] == "2"
    assert tracks["b2.position"]["handles"] == "auto-clamped"
    assert tracks["wobble.rotation"]["noise"].startswith("amplitude 5")


def test_the_sheet_shows_a_stagger_once_with_its_spread_and_the_start(board):
    sb, _ = board
    planned = shots(sb)
    assert [s.kind for s in planned] == ["start", "key", "key"]  # no key frame at 0 s
    assert planned[0].time == 0 and planned[0].heading == "the start"
    assert "row (b1..b3 over 0.4 s): scale" in planned[1].lines
    assert "live camera: camera" in planned[1].lines
    assert "cut to side" in planned[2].lines


def test_a_cut_shown_just_before_it_names_the_camera_its_picture_is_from():
    """Two key frames at one time, the first with the cut_to: the first panel is the
    moment before the cut, so its picture is the old camera's, and its caption says so
    beside the cut it makes."""
    sb = loads("""cameras:
  closeup: {position: [2, 1, 3]}
objects:
  a: {mesh: box}
keyframes:
  - at: 1s
    cut_to: closeup
    a: {position: [1, 0, 0]}
  - at: 1s
    a: {position: [0, 1, 0]}
""", "c.yaml")
    before, after = shots(sb)[1:]
    assert before.time < 1 and sb.live_camera(before.time) == "camera"
    assert "live camera: camera" in before.lines and "cut to closeup" in before.lines
    assert after.time == 1 and "live camera: closeup" in after.lines


def test_the_sheet_of_a_storyboard_starting_at_0_has_no_extra_panel():
    sb = loads("objects: {b: {mesh: box}}\nkeyframes:\n  - at: 0s\n  - at: 1s\n"
               "    b: {position: [1, 0, 0]}\n", "s.yaml")
    assert [s.kind for s in shots(sb, between=1)] == ["key", "between", "key"]
    later = loads("objects: {b: {mesh: box}}\nkeyframes:\n  - at: 1s\n"
                  "    b: {position: [1, 0, 0]}\n", "s.yaml")
    kinds = [(s.kind, s.time) for s in shots(later, between=1)]
    assert kinds == [("start", 0), ("between", F(1, 2)), ("key", 1)]


def test_the_curve_atlas_draws_handles_noise_and_the_live_camera(board):
    pytest.importorskip("matplotlib")
    from animator.plot import camera_spans, figure, handle_lines

    _, tl = board
    fig = figure(tl)
    gids = {a.get_gid() for a in fig.axes} | \
        {line.get_gid() for a in fig.axes for line in a.get_lines()}
    assert "cameras" in gids
    assert "handles:b2.position:y" in gids
    assert "noise:wobble.rotation:x" in gids
    assert camera_spans(tl) == [(0.0, 1.5, "camera"), (1.5, 1.5, "side")]
    points = dict(handle_lines(tl, "b2.position"))  # the y channel's, last key
    track = tl.tracks["b2.position"]
    np.testing.assert_allclose(points[1][1], [float(track.times[1]), 1.0])
    noise_line = next(line for a in fig.axes for line in a.get_lines()
                      if line.get_gid() == "noise:wobble.rotation:x")
    np.testing.assert_allclose(noise_line.get_ydata(),
                               tl.tracks["wobble.rotation"].noise_at(noise_line.get_xdata())[:, 0])


def test_a_key_frame_ease_on_a_smooth_curve_warns_once_with_both_lines():
    text = """objects:
  ball:
    mesh: box
    tracks:
      position: {curve: smooth}
keyframes:
  - at: 1s
    ball: {position: [1, 0, 0]}
  - at: 2s
    ease: in-out-cubic
    ball: {position: [2, 1, 0]}
  - at: 3s
    ball: {position: [3, 0, 0]}
  - at: 4s
    ease: in-out-cubic
    ball: {position: [4, 1, 0]}
"""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        loads(text, "w.yaml")
    found = [str(w.message) for w in caught if issubclass(w.category, StoryboardWarning)]
    assert len(found) == 1, found  # once per track
    message = found[0]
    assert message.startswith("w.yaml:11:12: ")  # at the key the ease shapes
    assert "curve: smooth (line 5)" in message and "written on the key frame (line 10)" in message
    assert "slows it to a stop at its inner key at 2 s" in message
    assert "({value: ..., ease: linear}) or" in message  # how to get the other behaviour
    # written on the property itself, the stop is deliberate: no warning
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        loads(text.replace("    ease: in-out-cubic\n    ball: {position: [2, 1, 0]}",
                           "    ball: {position: {value: [2, 1, 0], ease: in-out-cubic}}")
              .replace("  - at: 4s\n    ease: in-out-cubic\n", "  - at: 4s\n"), "w.yaml")
    assert not [w for w in caught if issubclass(w.category, StoryboardWarning)]


def test_an_ease_on_a_smooth_curves_end_double_eases():
    with pytest.warns(StoryboardWarning, match="already eases in and out of its first and "
                                               "last keys.*a second time"):
        loads("""objects:
  ball: {mesh: box, tracks: {position: {curve: bezier}}}
keyframes:
  - at: 1s
    ease: in-out-sine
    ball: {position: [1, 0, 0]}
""", "w.yaml")


def test_pace_uniform_warns_with_both_lines_and_the_way_out():
    with pytest.warns(StoryboardWarning, match=r"has pace: uniform \(line 3\), so the eases "
                                               r"on its keys are ignored.*remove pace"):
        loads("""objects:
  ball: {mesh: box, tracks:
    {position: {curve: smooth, pace: uniform}}}
keyframes:
  - at: 1s
    ball: {position: {value: [1, 0, 0], ease: in-quad}}
""", "w.yaml")


def test_stagger_storyboard_explain_and_curves_commands(tmp_path, capsys):
    assert main(["explain", str(STAGGER), "c2.scale", "--at", "0.6s"]) == 0
    out = capsys.readouterr().out
    assert "staggered +0.3733 s in group crates" in out
    assert main(["info", str(STAGGER)]) == 0
    assert "closeup (live from 3.1 s)" in capsys.readouterr().out
