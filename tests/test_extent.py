"""What the renderer will draw stays finite: objects past properties.MAX_WORLD, once
scales, parents and morphs are applied, are refused at their definition."""
from __future__ import annotations

import pytest

import animator
from animator.api import check_scene
from animator.cli import main
from animator.errors import StoryboardError
from builders import Yaml, small_board

# three boxes, each the parent of the next, each scaled a million times
NESTED = Yaml("""\
a: {mesh: box, scale: 1e6}
b: {mesh: box, parent: a, scale: 1e6}
c: {mesh: box, parent: b, scale: 1e6, position: [0, 1e9, 0]}
""")


def test_scales_multiplied_down_a_chain_of_parents_are_refused_at_the_object(write_board):
    board = write_board(small_board(objects=NESTED, keyframes=None))
    sb = animator.load(board)  # every number is within its own limit
    with pytest.raises(StoryboardError) as info:
        check_scene(sb)
    assert str(info.value) == (  # b reaches 5e11: within; c 1e12 * (5e5 + 1e9)
        f"{board}:7:3: object 'c' reaches 1e21 units from the origin at 0 s (frame 0); "
        "the limit is 1e12 (its scale, its parents' scales and its morphs multiply its "
        "mesh): make it smaller")


def test_validate_still_and_render_refuse_it_with_its_line(write_board, capsys):
    board = write_board(small_board(objects=NESTED, keyframes=None))
    for command in (["validate", str(board)], ["render", str(board), "-q"],
                    ["still", str(board), "-o", "x.png"]):
        assert main(command) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"{board}:7:3: object 'c' reaches"), err


def test_a_morph_weight_that_throws_the_vertices_past_the_limit(write_board, tmp_path):
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "far.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 20000001 0\nf 1 2 3\n")
    board = write_board(small_board(
        objects={"ball": {"mesh": {"icosphere": None, "file": "tri.obj"},
                          "morphs": {"far": {"file": "far.obj"}}}},
        keyframes=[{"at": "0s"}, {"at": "1s", "ball": {"morph": {"far": Yaml("1e6")}}}]))
    # the weight (at most 1e6) times the target's offset (2e7) is 2e12 after a tenth
    # of the second
    with pytest.raises(StoryboardError, match=r":5:3: object 'ball' reaches 2e12 units "
                                              r"from the origin at 0.1 s \(frame 1\)"):
        check_scene(animator.load(board))


def test_an_overshooting_ease_is_caught_between_the_keys(write_board):
    # out-back overshoots 9.5e8 by about 10 % between the keys, inside a parent scaled
    # a thousand times: within the limit at both keys, past it between them
    board = write_board(small_board(
        objects=Yaml("big: {mesh: box, scale: 1000}\nsmall: {mesh: box, parent: big}"),
        keyframes=[{"at": "0s"}, {"at": "1s", "small": {"position": {
            "value": [Yaml("9.5e8"), 0, 0], "ease": "out-back"}}}]))
    sb = animator.load(board)
    with pytest.raises(StoryboardError, match=r":6:3: object 'small' reaches 1e12 units "
                                              r"from the origin at 0\.[1-9] s"):
        check_scene(sb)


def test_a_scene_within_the_limits_passes(write_board):
    board = write_board(small_board(objects={"ball": {"scale": 1e5,
                                                      "position": [Yaml("1e9"), 0, 0]}}))
    check_scene(animator.load(board))
