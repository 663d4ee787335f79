"""The row shader (animator/render/row_shader.py): shading.shade_row handed to the strip
pass as a function value, typed exactly as the strip pass calls it."""
from __future__ import annotations

from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from numba import types, typeof

import animator
from animator.render import row_shader

BOARDS = Path(__file__).resolve().parents[1] / "storyboards"


def state_of(name: str, at: int):
    return animator.timeline(animator.load(BOARDS / f"{name}.yaml")).at(Fraction(at))


def arrays_in(sig_args) -> list:
    found = []
    for t in sig_args:
        if isinstance(t, types.BaseTuple):
            found += arrays_in(t.types)
        elif isinstance(t, types.Array):
            found.append(t)
    return found


@pytest.mark.parametrize("name, at", [("lecture", 1), ("shadows", 1), ("textures", 2)])
def test_the_row_shader_takes_the_types_the_strip_pass_hands_it(name, at, strip_call):
    args = strip_call(state_of(name, at))
    shade, rest = args[0], args[1:]
    named = dict(zip(row_shader._names(), rest))
    assert isinstance(shade, row_shader.RowShader)
    sig = shade.signature()
    assert typeof(shade) == types.FunctionType(sig)
    assert sig.return_type == types.none
    assert sig.args[:4] == (types.int64,) * 4  # row, strip row, first and last column
    # a thread's own buffers (one slice of each per-thread array), the scene's as they are
    assert sig.args[4] == typeof(named["ibuf"][0]) == types.Array(types.int32, 2, "C")
    assert sig.args[6] == typeof(named["abuf"][0]) == types.Array(types.float32, 3, "C")
    assert sig.args[8] == typeof(named["zbuf"][0]) == types.Array(types.float64, 2, "C")
    assert sig.args[17] == typeof(named["mats"])
    # the four switches: None without shadow maps / textures / point or spot lights /
    # flat or gouraud materials, else a boolean (lecture: one directional light, flat
    # and gouraud spheres; shadows: a spot; textures: a point; those two: phong alone)
    switches = sig.args[23:27]
    assert switches == (types.none if name != "shadows" else types.boolean,
                        types.none if name != "textures" else types.boolean,
                        types.none if name == "lecture" else types.boolean,
                        types.boolean if name == "lecture" else types.none)
    # every array contiguous: numba would silently pass a C array where the signature
    # said any layout (slower code), but never the other way round
    assert arrays_in(sig.args) and all(a.layout == "C" for a in arrays_in(sig.args))


def test_one_row_shader_per_kind_of_frame(strip_call, monkeypatch):
    monkeypatch.setattr(row_shader, "_made", {})  # as in a fresh process
    monkeypatch.setattr(row_shader, "_by_key", {})
    spelled, spell = [], row_shader.signature
    monkeypatch.setattr(row_shader, "signature", lambda args: spelled.append(1) or spell(args))
    lecture = strip_call(state_of("lecture", 1))[0]
    assert len(spelled) == 1
    again = strip_call(state_of("lecture", 2))[0]
    assert again is lecture  # kept: its compiled address asked for once
    assert len(spelled) == 1  # found by the arguments' fingerprints, not spelled out again
    shadowed = strip_call(state_of("shadows", 1))[0]
    assert len(spelled) == 2  # a new kind of frame: its signature spelled out, once
    assert shadowed is not lecture
    assert shadowed.signature() != lecture.signature()


SWITCHING = """
version: 1
output: {size: [64, 48], fps: 10}
render: {shading: phong, antialias: 1}
camera: {position: [0, 0, 5], look_at: [0, 0, 0]}
lights:
  sun: {type: directional, direction: [0, 0, -1]}
materials:
  plain: {color: white}
  turning: {color: white}
objects:
  ball: {mesh: {uv_sphere: {radius: 1}}, material: plain}
  box: {mesh: {box: {size: [1, 1, 1]}}, material: turning, position: [1.5, 0, 0]}
keyframes:
  - at: 1s
    turning: {shading: %s}
"""


def _flat_gouraud_switch(args):
    return row_shader.signature(args[1:]).args[26]


@pytest.mark.parametrize("later", ["flat", "gouraud"])
def test_flat_and_gouraud_are_compiled_in_for_the_whole_storyboard(
        later, strip_call, write_board):
    # the box is phong until 1 s, then flat (or gouraud): every frame's row shader
    # already has their code, so the strip pass is compiled once for the storyboard
    tl = animator.timeline(animator.load(write_board(SWITCHING % later)))
    assert tl.at(Fraction(0)).shadings == frozenset({"phong", later})
    for t in (0, 2):
        assert _flat_gouraud_switch(strip_call(tl.at(Fraction(t)))) == types.boolean


def test_a_phong_storyboard_leaves_flat_and_gouraud_out(strip_call, write_board):
    tl = animator.timeline(animator.load(write_board(SWITCHING % "blinn-phong")))
    state = tl.at(Fraction(2))
    assert state.shadings == frozenset({"phong", "blinn-phong"})
    assert _flat_gouraud_switch(strip_call(state)) == types.none
    # a frame state that does not say (made by hand) may show any: compiled in
    assert _flat_gouraud_switch(strip_call(replace(state, shadings=None))) == types.boolean


def test_a_flat_object_is_drawn_whatever_the_storyboard_claims(write_board):
    # the frame's own materials decide too: a flat box in a state whose `shadings`
    # says phong alone is still shaded flat, as with the full list
    from animator.render import render

    tl = animator.timeline(animator.load(write_board(SWITCHING % "flat")))
    state = tl.at(Fraction(2))
    claimed = replace(state, shadings=frozenset({"phong"}))
    full = render(state)
    assert np.array_equal(render(claimed), full)
    flat = (np.abs(full.astype(int) - render(replace(state, objects=state.objects[:1])).astype(int))
            .sum(axis=2) > 0)
    assert flat.sum() > 100  # the box is there, shaded
