"""The curve atlas: drawn from the very samples Timeline.sample gives."""
from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import animator
from animator import easing
from animator.api import timeline
from animator.cli import main
from animator.plot import curve_data, figure, sample_times
from animator.storyboard.loader import loads
from builders import small_board

pytest.importorskip("matplotlib")

ROOT = Path(__file__).resolve().parent.parent
STORYBOARDS = sorted(p.name for p in (ROOT / "storyboards").glob("*.yaml"))

MOVES = small_board(
    output={"duration": None}, camera=None,
    materials={"clay": {"color": "tomato", "shininess": 4}},
    objects={"ball": {"material": "clay", "position": [0, 0, 0]}},
    keyframes=[{"at": "2s", "ball": {"position": [4, 0, 0]}},
               {"at": "3s", "ball": {"position": {"value": [4, 2, 0], "ease": "out-back"}},
                "clay": {"shininess": {"value": 20, "ease": "hold"}}},
               {"at": "4s"}])


@pytest.fixture(scope="module")
def moves():
    return timeline(loads(MOVES, "moves.yaml"))


def test_curve_data_is_made_of_timeline_samples(moves):
    curve = curve_data(moves, "ball.position")
    np.testing.assert_array_equal(curve.values, moves.sample("ball.position", curve.times))
    np.testing.assert_array_equal(curve.frame_values,
                                  moves.sample("ball.position", curve.frame_times))
    assert list(curve.frame_times) == [moves.frame_time(i) for i in range(moves.frame_count)]
    assert set(curve.frame_times) <= set(curve.times)  # the frames are on the curve
    assert curve.key_times == (0, 2, 3)
    np.testing.assert_array_equal(curve.key_values, [[0, 0, 0], [4, 0, 0], [4, 2, 0]])
    assert curve.channels == ("x", "y", "z")


def test_the_plotted_lines_are_exactly_those_samples(moves):
    fig = figure(moves)
    lines = {line.get_gid(): line for ax in fig.axes for line in ax.get_lines()
             if line.get_gid()}
    for name in moves.tracks:
        curve = curve_data(moves, name)
        sampled = moves.sample(name, curve.times).reshape(len(curve.times), -1)
        seconds = [float(t) for t in curve.times]
        for c, channel in enumerate(curve.channels):
            line = lines.get(f"value:{name}:{channel}")
            if line is None:  # drawn once for channels equal everywhere (x = y = z)
                continue
            np.testing.assert_array_equal(line.get_xdata(), seconds)
            np.testing.assert_array_equal(line.get_ydata(), sampled[:, c])
        speed = lines[f"speed:{name}"]
        np.testing.assert_array_equal(speed.get_ydata(), curve.speed)
    # one row (value, speed) per animated property
    assert len([ax for ax in fig.axes if ax.get_title(loc="left") in moves.tracks]) == 2


def test_speed_is_distance_over_time(moves):
    curve = curve_data(moves, "ball.position")
    t = curve.seconds
    inside = (t > 0.1) & (t < 1.9)  # linear, 4 units in 2 s
    np.testing.assert_allclose(curve.speed[inside], 2.0, rtol=1e-9)
    holding = t > 3.1
    np.testing.assert_allclose(curve.speed[holding], 0.0, atol=1e-12)
    assert curve.speed_unit == "units/s"


def test_overshoot_beyond_the_keys_is_marked(moves):
    curve = curve_data(moves, "ball.position")
    t = curve.seconds
    y = curve.values[:, 1]
    over = curve.overshoot[:, 1]
    assert over.any() and (y[over] > 2).all()  # out-back passes the key at y = 2
    u = np.array([easing.get("out-back")(min(max(s - 2, 0), 1)) for s in t])
    clearly = (t > 2) & (t < 3) & (u > 1.001)  # more than 0.1 % of the move past the key
    assert over[clearly].all()
    assert not over[(t <= 2) | (t >= 3)].any()
    assert not curve.overshoot[:, 0].any()  # x does not overshoot
    fig = figure(moves, ["ball.position"])
    bands = [c for ax in fig.axes for c in ax.collections
             if (c.get_gid() or "").startswith("overshoot:ball.position")]
    assert bands


def test_a_jump_is_found_and_its_speed_left_out(moves):
    curve = curve_data(moves, "clay.shininess")
    assert curve.jumps == (Fraction(3),)
    t = curve.seconds
    assert np.isnan(curve.speed[np.argmin(abs(t - 3))]) or \
        np.nanmax(curve.speed) < 1  # no spike where the value jumps
    assert np.nanmax(curve.speed) < 1e-9  # a hold does not move, then jumps
    assert curve.channels == ("",)


def test_sample_times_include_frames_keys_and_the_instant_before_each_key(moves):
    dense, frames = sample_times(moves)
    assert frames == [Fraction(i, 10) for i in range(41)]
    assert set(frames) <= set(dense) and dense == sorted(set(dense))
    for key in (2, 3):
        assert Fraction(key) in dense
        before = [t for t in dense if t < key][-1]
        assert key - before < Fraction(1, 1000)


@pytest.mark.parametrize("name", STORYBOARDS)
def test_curves_command_on_every_storyboard(name, tmp_path):
    path = ROOT / "storyboards" / name
    out = tmp_path / "curves.png"
    assert main(["curves", str(path), "-o", str(out), "-q"]) == 0
    with Image.open(out) as image:
        width, height = image.size
    tracks = len(timeline(animator.load(path)).tracks)
    assert width == 1100
    assert height >= 100 * (1.5 + 2.1 * max(tracks, 1))  # a row per property


def test_one_track_and_patterns(tmp_path, capsys):
    path = ROOT / "storyboards" / "bounce.yaml"
    assert main(["curves", str(path), "--track", "ball.position", "-o",
                 str(tmp_path / "one.png")]) == 0
    assert "(1 property)" in capsys.readouterr().out
    assert main(["curves", str(path), "--track", "ball.*", "-o", str(tmp_path / "b.png")]) == 0
    assert "(2 properties)" in capsys.readouterr().out


@pytest.mark.parametrize("track,message", [
    ("ball.postion", "no property 'ball.postion'; did you mean 'ball.position'?"),
    ("ball.scale", "'ball.scale' has no keys"),
    ("lamp.*", "no animated property matches 'lamp.*'"),
])
def test_unknown_track_exits_2_with_a_suggestion(track, message, tmp_path, capsys):
    path = ROOT / "storyboards" / "bounce.yaml"
    assert main(["curves", str(path), "--track", track, "-o", str(tmp_path / "c.png")]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "c.png").exists()


def test_wrong_suffix_exits_2(tmp_path, capsys):
    path = ROOT / "storyboards" / "bounce.yaml"
    assert main(["curves", str(path), "-o", str(tmp_path / "c.gif")]) == 2
    assert ".png, .svg or .pdf" in capsys.readouterr().err


def test_a_great_circle_is_not_overshoot_but_an_elastic_is():
    text = """\
output: {size: [32, 24], fps: 10}
lights:
  sun: {type: directional, direction: [1, -1, -1]}
objects:
  top: {mesh: box}
keyframes:
  - at: 2s
    sun: {direction: [-1, -1, -1]}
    top: {orientation: {value: {axis: [0, 1, 0], angle: 90}, ease: out-elastic}}
"""
    tl = timeline(loads(text, "arc.yaml"))
    assert not curve_data(tl, "sun.direction").overshoot.any()  # it stays on the arc
    spin = curve_data(tl, "top.orientation")
    assert spin.overshoot.any()  # past the key's orientation and back
    assert (spin.overshoot.all(axis=1) == spin.overshoot.any(axis=1)).all()


PACED = """\
objects:
  ball:
    mesh: {icosphere: {subdivisions: 1}}
    tracks: {position: {curve: smooth, pace: uniform, ease: in-out-sine}}
keyframes:
  - at: 0.1s
    ball: {position: [0, 3, 0]}
  - at: 0.2s
    ball: {position: [3, 3, 0]}
  - at: 4s
    ball: {position: [3, 0, 0]}
"""


def test_a_paced_track_marks_its_keys_where_the_motion_passes_them():
    timeline = animator.timeline(loads(PACED, "paced.yaml"))
    curve = curve_data(timeline, "ball.position")
    # the markers sit on the keys' values, at the times the paced motion reaches them
    np.testing.assert_allclose(curve.key_values, [[0, 0, 0], [0, 3, 0], [3, 3, 0], [3, 0, 0]],
                               atol=1e-6)
    assert curve.key_times[1] > Fraction(1, 10) and curve.key_times[2] > Fraction(2, 10)
    assert not curve.overshoot.any()  # a smooth paced path through its keys overshoots nothing
    from animator.plot import _describe

    assert "ease in-out-sine over the whole path" in _describe(timeline, "ball.position")
