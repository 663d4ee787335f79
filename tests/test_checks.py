"""Authoring warnings: legal but likely wrong, named FILE:LINE:COL: warning: ..."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

import animator
from animator.api import timeline
from animator.checks import camera_checks, check, orientation_turns, watertight
from animator.cli import main, warning_line
from animator.storyboard.loader import loads

ROOT = Path(__file__).resolve().parent.parent
STORYBOARDS = sorted(p.name for p in (ROOT / "storyboards").glob("*.yaml"))


def turning(angle: str, start: str = "") -> str:
    return f"""\
output: {{size: [32, 24], fps: 10}}
objects:
  top: {{mesh: box{start}}}
keyframes:
  - at: 1s
    top: {{orientation: {{axis: [0, 1, 0], angle: {angle}}}}}
"""


@pytest.mark.parametrize("angle,expected", [
    ("270", "turns 270° about [0, 1, 0] from its start (no rotation) to this key as written, "
            "but orientation slerps along the shortest arc: it turns 90°, the other way round"),
    ("450", "turns 450° about [0, 1, 0] from its start (no rotation) to this key as written, "
            "but orientation slerps along the shortest arc: it turns 90°, the same way"),
    ("720", "it does not turn at all"),
    ("-200", "it turns 160°, the other way round"),
    ("180.0", "turns exactly 180° about [0, 1, 0] from its start (no rotation) to this key: "
              "slerp may go either way round"),
    ("120", None),
])
def test_an_orientation_key_more_than_180_degrees_on(angle, expected):
    findings = orientation_turns(loads(turning(angle), "top.yaml"))
    if expected is None:
        assert findings == []
        return
    assert len(findings) == 1
    assert str(findings[0]).startswith("top.yaml:6:11: warning: top.orientation ")
    assert expected in findings[0].message


def test_the_turn_counts_from_the_definition_and_between_keys():
    text = turning("100", ", orientation: {axis: [0, 1, 0], angle: 30}") + \
        "  - at: 2s\n    top: {orientation: {axis: [0, 1, 0], angle: 300}}\n"
    findings = orientation_turns(loads(text, "top.yaml"))
    assert len(findings) == 1  # 30 -> 100 is fine; 100 -> 300 is 200 degrees
    assert findings[0].location.line == 8
    assert "turns 200° about [0, 1, 0] from the key at 1 s (line 6)" in findings[0].message


def test_quaternions_are_compared_as_rotations():
    text = """\
objects:
  top: {mesh: box}
keyframes:
  - at: 1s
    top: {orientation: {quaternion: [0, 0, 1, 0]}}
  - at: 2s
    top: {orientation: {quaternion: [0.5, 0.5, -0.5, 0.5]}}
"""
    findings = orientation_turns(loads(text, "q.yaml"))
    messages = [(f.location.line, f.message) for f in findings]
    assert messages[0][0] == 5 and "exactly 180°" in messages[0][1]
    assert messages[1][0] == 7 and "more than 180° round" in messages[1][1]


def test_a_cut_is_not_a_turn():
    text = turning("90") + "  - at: 1s\n    top: {orientation: {axis: [0, 1, 0], angle: 300}}\n"
    assert orientation_turns(loads(text, "cut.yaml")) == []


FLY_THROUGH = """\
output: {size: [64, 48], fps: 10}
camera: {position: [0, 0, 5.1], look_at: [0, 0, -50]}
objects:
  ball: {mesh: {icosphere: {subdivisions: 2}}}
  ground: {mesh: {plane: {size: 4}}, position: [0, -1.5, 0]}
  rod: {mesh: {cylinder: {radius: 0.02, height: 10}}, position: [0, 0, -2]}
  behind: {mesh: box, position: [0, 0, 40]}
  hidden: {mesh: box, position: [0, 0, 40], visible: false}
keyframes:
  - at: 2s
    camera: {position: [0, 0, -4.9], look_at: [0, 0, -60]}
"""


@pytest.fixture(scope="module")
def fly_through():
    sb = loads(FLY_THROUGH, "fly.yaml")
    return sb, camera_checks(sb, timeline(sb))


def test_a_camera_through_an_object_is_named_with_its_frames(fly_through):
    sb, findings = fly_through
    messages = [str(f) for f in findings]
    # the camera at z = 5.1 - 5t, its near plane (0.1 ahead) at z = 5 - 5t: it meets the
    # unit ball's surface at t = 0.8 s (frame 8) and is inside it for frames 9-11; it cuts
    # through the thin rod at z = -2 exactly at t = 1.4 s (frame 14)
    assert "fly.yaml:11:14: warning: the camera passes through the near plane of 'ball' at " \
           "0.8 s (frame 8): the object is drawn cut open there" in " ".join(messages)
    inside = [m for m in messages if "inside 'ball'" in m]
    assert inside == [
        "fly.yaml:11:14: warning: the camera is inside 'ball' at 0.9 s to 1.1 s (frames 9-11): "
        "its faces are seen from behind there (culled, or lit from inside with cull: none)"]
    cut = [m for m in messages if "near plane of 'rod'" in m]
    assert len(cut) == 1 and "at 1.4 s (frame 14)" in cut[0]
    assert not [m for m in messages if "'ground'" in m]  # seen, and never cut


def test_the_live_camera_is_the_one_named():
    """With several cameras, a warning names the camera live at those frames, at its
    own line, and its own near plane."""
    sb = loads("""objects:
  ball: {mesh: icosphere}
cameras:
  inside: {position: [0, 0, 0.2]}
keyframes:
  - at: 0s
  - at: 1s
    cut_to: inside
  - at: 2s
""", "e1.yaml")
    (finding,) = camera_checks(sb, timeline(sb))
    assert str(finding.location) == "e1.yaml:4:3"
    assert finding.message.startswith("camera 'inside' is inside 'ball' at 1 s to 2 s")


def test_an_object_never_in_view_is_named(fly_through):
    sb, findings = fly_through
    never = [f for f in findings if "never enters" in f.message]
    assert [f.message.split("'")[1] for f in never] == ["behind"]  # not the hidden one
    assert never[0].location.line == 7
    assert "checked every frame" in never[0].message


def test_an_object_in_view_somewhere_is_not_named():
    text = FLY_THROUGH.replace("look_at: [0, 0, -60]}", "look_at: [0, 0, 60]}")
    sb = loads(text, "fly.yaml")
    assert not [f for f in camera_checks(sb, timeline(sb)) if "'behind'" in f.message]


def test_a_big_floor_under_the_camera_is_not_cut():
    text = """\
camera: {position: [0, 1.5, 6], look_at: [0, 0.5, 0]}
objects:
  floor: {mesh: {plane: {size: 40}}}
keyframes:
  - at: 1s
    camera: {position: [0, 1.5, -6]}
"""
    sb = loads(text, "floor.yaml")
    assert camera_checks(sb, timeline(sb)) == []


@pytest.mark.parametrize("name", STORYBOARDS)
def test_the_shipped_storyboards_have_no_camera_trouble(name):
    sb = animator.load(ROOT / "storyboards" / name)
    assert camera_checks(sb, timeline(sb)) == []
    check(sb)  # and the whole check runs


@pytest.mark.video
def test_validate_and_render_print_them_and_still_succeed(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "fly.yaml").write_text(FLY_THROUGH)
    assert main(["validate", "fly.yaml"]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith("fly.yaml: ok:")
    err = captured.err.splitlines()
    assert any(line.startswith("fly.yaml:11:14: warning: the camera passes through the near "
                               "plane of 'rod'") for line in err)
    assert any(line.startswith("fly.yaml:7:3: warning: object 'behind' never enters")
               for line in err)
    assert main(["render", "fly.yaml", "-o", "fly.gif", "--frames", "0:2", "-q"]) == 0
    err = capsys.readouterr().err
    assert "fly.yaml:7:3: warning: object 'behind'" in err
    assert (tmp_path / "fly.gif").exists()


def test_the_loaders_warnings_use_the_same_form(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bright.yaml").write_text("materials:\n  clay: {diffuse: 1.5}\n"
                                          "objects:\n  b: {mesh: box, material: clay}\n")
    assert main(["validate", "bright.yaml"]) == 0
    err = capsys.readouterr().err
    assert "bright.yaml:2:19: warning: material 'clay' diffuse is 1.5" in err
    assert warning_line("spring(1, 100) is not settled") == \
        "warning: spring(1, 100) is not settled"


def _meshes_for_watertight():
    box = trimesh.creation.box()
    ball = trimesh.creation.icosphere(2)
    open_box = trimesh.Trimesh(box.vertices, box.faces[2:], process=False)
    doubled = trimesh.Trimesh(box.vertices, np.vstack([box.faces, box.faces[:1]]),
                              process=False)  # one face twice: three faces on its edges
    # the same box with each face's corners of its own: closed in space, not by index
    split = trimesh.Trimesh(box.vertices[box.faces].reshape(-1, 3),
                            np.arange(36).reshape(-1, 3), process=False)
    flipped = trimesh.Trimesh(ball.vertices, ball.faces[:, ::-1], process=False)
    return {"box": box, "ball": ball, "torus": trimesh.creation.torus(1.0, 0.3),
            "open box": open_box, "doubled face": doubled, "split corners": split,
            "flipped": flipped, "one triangle": trimesh.Trimesh(
                np.eye(3), [[0, 1, 2]], process=False)}


@pytest.mark.parametrize("name", list(_meshes_for_watertight()))
def test_watertight_is_trimeshs_is_watertight(name):
    mesh = _meshes_for_watertight()[name]
    expected = {"box": True, "ball": True, "torus": True, "open box": False,
                "doubled face": False, "split corners": False, "flipped": True,
                "one triangle": False}[name]
    assert trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).is_watertight == expected
    assert watertight(mesh.faces) is expected
