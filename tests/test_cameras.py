"""Several cameras and empties: a cut shows the new camera's picture from exactly its
key frame's frame (pixel for pixel the picture of a storyboard with that camera
alone), each camera keyed under its own name; an empty parent moves its children and
draws nothing; FrameState.object finds objects by name."""
from __future__ import annotations

import numpy as np
import pytest

import animator
from animator.errors import StoryboardError
from animator.storyboard.loader import loads

SCENE = """
output: {size: [64, 48], fps: 10, duration: 2s}
render: {shading: flat}
lights: {sun: {type: directional, direction: [0.3, -1, -0.6]}}
"""
OBJECTS = """objects:
  ground: {mesh: {plane: {size: [6, 6]}}, material: {color: "#557799"}}
  ball: {mesh: {icosphere: {subdivisions: 2, radius: 0.6}}, position: [0, 0.6, 0],
         material: {color: tomato}}
"""
MAIN = "camera: {position: [0, 2, 6], look_at: [0, 0.5, 0]}\n"
CLOSEUP = "{position: [2, 1.5, 2], look_at: ball, fov: 35}"


def board(text: str, objects: str = ""):
    """SCENE, then `text` (from line 5), then the objects and any more of them."""
    return loads(SCENE + text + OBJECTS + objects, "cams.yaml")


def test_a_cut_shows_the_new_camera_from_exactly_its_frame():
    cut = board(MAIN + f"cameras:\n  closeup: {CLOSEUP}\nkeyframes:\n  - at: 1s\n"
                       "    cut_to: closeup\n")
    alone_main = board(MAIN)
    alone_closeup = board(f"camera: {CLOSEUP}\n")
    tl = animator.timeline(cut)
    assert [tl.live_camera(tl.frame_time(i)) for i in (0, 9, 10, 11)] == \
        ["camera", "camera", "closeup", "closeup"]
    for frame, alone in ((9, alone_main), (10, alone_closeup), (11, alone_closeup),
                         (0, alone_main)):
        t = tl.frame_time(frame)
        picture = animator.render_frame(cut, t)
        np.testing.assert_array_equal(picture, animator.render_frame(alone, t))
    assert not np.array_equal(animator.render_frame(cut, tl.frame_time(9)),
                              animator.render_frame(cut, tl.frame_time(10)))


def test_each_camera_is_keyed_under_its_own_name_and_cuts_back():
    sb = board(MAIN + f"cameras:\n  closeup: {CLOSEUP}\nkeyframes:\n"
                      "  - at: 0.5s\n    cut_to: closeup\n"
                      "  - at: 1s\n    closeup: {fov: 20}\n    camera: {fov: 60}\n"
                      "  - at: 1.5s\n    cut_to: camera\n")
    tl = animator.timeline(sb)
    assert tl.value("closeup.fov", 0.75) == pytest.approx(35 - 15 * 0.75)
    assert tl.value("camera.fov", 0.5) == pytest.approx(45 + 15 * 0.5)
    assert tl.at(0.75).camera.fov == pytest.approx(35 - 15 * 0.75)  # the live one's
    assert tl.at(1.75).camera.fov == 60
    np.testing.assert_allclose(tl.at(0.75).camera.target, [0, 0.6, 0])  # look_at: ball


def test_an_empty_parent_moves_its_children_and_draws_nothing():
    rig = board(MAIN, """  pivot: {mesh: none, position: [1, 0, 0], rotation: [0, 90, 0]}
  moon: {mesh: {icosphere: {subdivisions: 1, radius: 0.3}}, parent: pivot,
         position: [0, 1.5, 1], material: {color: white}}
""")
    state = animator.timeline(rig).at(0)
    assert [o.name for o in state.objects] == ["ground", "ball", "moon"]
    # R_y(90) takes [0, 1.5, 1] to [1, 1.5, 0]; then the pivot's [1, 0, 0]
    np.testing.assert_allclose(state.object("moon").world[:3, 3], [2, 1.5, 0], atol=1e-12)
    with pytest.raises(KeyError, match="'pivot' is not drawn at this time"):
        state.object("pivot")
    placed = board(MAIN, """  moon: {mesh: {icosphere: {subdivisions: 1, radius: 0.3}}, position: [2, 1.5, 0],
         rotation: [0, 90, 0], material: {color: white}}
""")
    np.testing.assert_array_equal(animator.render_frame(rig, 0),
                                  animator.render_frame(placed, 0))


def test_frame_state_finds_objects_by_name_when_others_hide():
    sb = board(MAIN + "keyframes:\n  - at: 1s\n    ground: {visible: false}\n")
    tl = animator.timeline(sb)
    assert tl.at(0).objects[1].name == "ball" and tl.at(1).objects[0].name == "ball"
    state = tl.at(1)
    assert state.object("ball") is state.objects[0]
    assert tl.at(0).object("ground").name == "ground"


@pytest.mark.parametrize("text,line,col,fragment", [
    (f"cameras:\n  closeup: {CLOSEUP}\nkeyframes:\n  - at: 1s\n    cut_to: closup\n",
     9, 13, "which is not a camera; did you mean 'closeup'?"),
    ("keyframes:\n  - at: 1s\n    cut_to: ball\n", 7, 13, "'ball' is an object"),
    (f"cameras:\n  camera: {CLOSEUP}\n", 6, 3, "is the top-level camera"),
    (f"cameras:\n  ball: {CLOSEUP}\n", 9, 3, "used by both a camera (line 6) and an object"),
    ("cameras:\n  far: {fov: 200}\n", 6, 14, "far.fov must be in [0.01, 180) degrees"),
    (f"cameras:\n  closeup: {CLOSEUP}\nkeyframes:\n  - at: 1s\n    closeup: {{fav: 3}}\n",
     9, 15, "did you mean 'fov'?"),
])
def test_camera_errors(text, line, col, fragment):
    with pytest.raises(StoryboardError) as info:
        board(text)
    err = info.value
    assert (err.location.line, err.location.col) == (line, col), str(err)
    assert fragment in err.message
