"""Spot lights, shadows and emission in a storyboard: read, defaulted, keyed, and every
mistake an exit 2 at its line (and column)."""
from __future__ import annotations

import numpy as np
import pytest

import animator
from animator.cli import main
from animator.errors import StoryboardError
from animator.storyboard.loader import load
from builders import Yaml as _raw
from builders import small_board


def write(tmp_path, text: str):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    return path


def fails_at(tmp_path, text: str, line: int, at: str, *fragments: str) -> None:
    """Loading `text` fails at `line`, in the column where `at` is first written on it,
    with every fragment in the message."""
    path = write(tmp_path, text)
    with pytest.raises(StoryboardError) as info:
        load(path)
    err = info.value
    col = text.splitlines()[line - 1].index(at) + 1
    assert (err.location.line, err.location.col) == (line, col), str(err)
    for fragment in fragments:
        assert fragment in err.message, f"{fragment!r} not in {err.message!r}"


SPOT = small_board(lights={"lamp": {"type": "spot", "position": [0, 3, 0],
                                    "direction": [0, -1, 0], "inner_angle": 10,
                                    "outer_angle": 25, "shadows": True}},
                   render={"shadows": {"map_size": 1024, "softness": 2}},
                   materials={"glow": {"emission": "orange", "emission_strength": 2}},
                   objects={"ball": {"cast_shadows": False, "receive_shadows": False}})


def test_the_new_keys_are_read(tmp_path):
    sb = load(write(tmp_path, SPOT))
    lamp = sb.lights["lamp"]
    assert (lamp.type, lamp.inner_angle, lamp.outer_angle, lamp.shadows) == \
        ("spot", 10.0, 25.0, True)
    assert (sb.render.shadows.map_size, sb.render.shadows.softness) == (1024, 2.0)
    glow = sb.materials["glow"]
    assert glow.emission == (1.0, 165 / 255, 0.0) and glow.emission_strength == 2.0
    ball = sb.objects["ball"]
    assert (ball.cast_shadows, ball.receive_shadows) == (False, False)


def test_defaults(tmp_path):
    sb = load(write(tmp_path, small_board(lights={"lamp": {"type": "spot"}})))
    lamp = sb.lights["lamp"]
    assert (lamp.inner_angle, lamp.outer_angle, lamp.range, lamp.shadows) == \
        (0.0, 45.0, 10.0, False)
    assert (sb.render.shadows.map_size, sb.render.shadows.softness) == (2048, 1.0)
    material = sb.materials["ball.material"]
    assert material.emission == (0.0, 0.0, 0.0) and material.emission_strength == 1.0
    assert sb.objects["ball"].cast_shadows and sb.objects["ball"].receive_shadows


def test_the_frame_state_carries_them(tmp_path):
    text = small_board(
        lights={"lamp": {"type": "spot", "outer_angle": 30, "shadows": True}},
        render={"shadows": {"map_size": 512, "softness": 0}},
        keyframes=[{"at": "0s"}, {"at": "1s", "lamp": {"outer_angle": 40, "shadows": False},
                                  "ball": {"receive_shadows": False}}])
    sb = load(write(tmp_path, text))
    tl = animator.timeline(sb)
    early, late = tl.at(0.5), tl.at(1)
    assert early.lights[0].outer_angle == 35.0 and early.lights[0].shadows
    assert not late.lights[0].shadows
    assert early.objects[0].receive_shadows and not late.objects[0].receive_shadows
    assert (early.shadow_map_size, early.shadow_softness) == (512, 0.0)


def test_emission_is_keyed_as_a_color(tmp_path):
    text = small_board(materials={"glow": {"emission": [0, 0, 0]}},
                       objects={"ball": {"material": "glow"}},
                       render={"encoding": "linear"},
                       keyframes=[{"at": "0s"}, {"at": "1s", "glow": {
                           "emission": [1, 0.5, 0], "emission_strength": 3}}])
    tl = animator.timeline(load(write(tmp_path, text)))
    state = tl.at(0.5)
    assert np.allclose(state.objects[0].material.emission, [0.5, 0.25, 0])
    assert state.objects[0].material.emission_strength == 2.0


# each light below is line 5 of its storyboard (small_board's lights section); the
# error points at the first place the second item is written on it
@pytest.mark.parametrize("light, at, fragment", [
    ("{type: spot, outer_angle: 0}", "0}", "outer_angle must be in (0, 90] degrees, got 0"),
    ("{type: spot, outer_angle: 91}", "91", "in (0, 90] degrees"),
    ("{type: spot, inner_angle: -1}", "-1", "inner_angle must be in [0, 90) degrees"),
    ("{type: spot, inner_angle: 90}", "90", "in [0, 90) degrees"),
    ("{type: spot, inner_angle: 30, outer_angle: 20}", "20",
     "outer_angle (20) must be above its inner_angle (30)"),
    ("{type: spot, inner_angle: 50}", "50",
     "outer_angle (45) must be above its inner_angle (50)"),
    ("{type: spot, outer_angle: wide}", "wide", "must be a number"),
    ("{type: spot, outer_angel: 30}", "outer_angel", "did you mean 'outer_angle'"),
    ("{type: spot, range: 0}", "0}", "range must be in (0, 1e9]"),
    ("{type: point, inner_angle: 10}", "inner_angle", "a point light, so it has no inner_angle"),
    ("{type: directional, outer_angle: 10}", "outer_angle",
     "is directional, so it has no outer_angle"),
    ("{type: spot, shadows: yes please}", "yes", "shadows must be true or false"),
    ("{type: spot, shadow: true}", "shadow", "did you mean 'shadows'"),
    ("{type: laser}", "laser", "'directional', 'point' or 'spot'"),
])
def test_light_mistakes(tmp_path, light, at, fragment):
    fails_at(tmp_path, small_board(lights={"lamp": _raw(light)}), 5, at, fragment)


@pytest.mark.parametrize("render, at, fragment", [
    ("{shadows: {map_size: 32}}", "32", "render.shadows.map_size must be in [64, 8192]"),
    ("{shadows: {map_size: 1000.5}}", "1000.5", "whole number"),
    ("{shadows: {softness: -1}}", "-1", "render.shadows.softness must be in [0, 8]"),
    ("{shadows: {softness: 9}}", "9", "in [0, 8]"),
    ("{shadows: {softnes: 1}}", "softnes", "did you mean 'softness'"),
    ("{shadows: true}", "true", "render.shadows must be a mapping like {map_size: 2048"),
    ("{shadow: {softness: 1}}", "shadow", "did you mean 'shadows'"),
])
def test_render_shadow_mistakes(tmp_path, render, at, fragment):
    fails_at(tmp_path, small_board(render=_raw(render)), 3, at, fragment)


@pytest.mark.parametrize("material, at, fragment", [
    ("{emission: tomatoe}", "tomatoe", "did you mean 'tomato'"),
    ("{emission: [2, 0, 0]}", "2", "components must be in 0..1"),
    ("{emission_strength: -1}", "-1", "emission_strength must be at least 0"),
    ("{emmission: red}", "emmission", "did you mean 'emission'"),
])
def test_material_mistakes(tmp_path, material, at, fragment):
    fails_at(tmp_path, small_board(materials={"glow": _raw(material)}), 5, at, fragment)


@pytest.mark.parametrize("ball, at, fragment", [
    ("cast_shadows: no thanks", "no thanks", "cast_shadows must be true or false"),
    ("receive_shadows: 2", "2}", "receive_shadows must be true or false"),
    ("cast_shadow: false", "cast_shadow", "did you mean 'cast_shadows'"),
])
def test_object_mistakes(tmp_path, ball, at, fragment):
    entry = "{mesh: {icosphere: {subdivisions: 1}}, material: {color: tomato}, " + ball + "}"
    fails_at(tmp_path, small_board(objects={"ball": _raw(entry)}), 5, at, fragment)


def test_a_key_frame_that_closes_the_cone_fails_at_its_key(tmp_path):
    text = small_board(lights={"lamp": {"type": "spot", "inner_angle": 10, "outer_angle": 30}},
                       keyframes=[{"at": "0s"}, {"at": "1s", "lamp": {"inner_angle": 35}}])
    fails_at(tmp_path, text, 11, "inner_angle", "light 'lamp' in key frame at 1s:",
             "outer_angle (30) must be above its inner_angle (35)")


def test_keying_out_of_range_fails_at_the_key(tmp_path):
    text = small_board(lights={"lamp": {"type": "spot"}},
                       keyframes=[{"at": "0s"}, {"at": "1s", "lamp": {"outer_angle": 120}}])
    fails_at(tmp_path, text, 11, "120", "in (0, 90] degrees, got 120")


def test_the_command_line_exits_2_with_the_line(tmp_path, capsys):
    path = write(tmp_path, small_board(lights={"lamp": _raw("{type: spot, outer_angle: 0}")}))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"{path}:5:35: ") and "outer_angle" in err
    assert len(err.splitlines()) == 1

