"""aim (Blender's Track To): the aimed axis points at a moving target at every frame,
the up axis stays as near world +Y as it can, parents apply first; along: path points
along a circle's tangent and holds where the object stops; the errors name both
lines."""
from __future__ import annotations

import numpy as np
import pytest

import animator
from animator.errors import StoryboardError
from animator.scene.build import aim_rotation
from animator.storyboard.loader import loads

TURRET = """
output: {fps: 10}
objects:
  base: {mesh: none, position: [1, 0.5, -2], rotation: [0, 30, 0]}
  turret: {mesh: {cone: {radius: 0.3, height: 1}}, parent: base, position: [0, 0.5, 0],
           scale: [1, 2, 1], aim: {at: ball, axis: AXIS, up: UP}}
  ball: {mesh: icosphere, position: [-3, 2, 1]}
keyframes:
  - at: 1s
    base: {position: [0, 0, 0]}
    ball: {position: [3, 0, -1]}
  - at: 2s
    ease: in-out-sine
    ball: {position: [0, 4, -4]}
  - at: 3s
    ball: {position: [1, 5, -2]}
"""
AXES = {"x": [1, 0, 0], "-x": [-1, 0, 0], "y": [0, 1, 0], "-y": [0, -1, 0], "z": [0, 0, 1],
        "-z": [0, 0, -1]}


def _rotation(world: np.ndarray) -> np.ndarray:
    m = world[:3, :3]
    return m / np.linalg.norm(m, axis=0)


@pytest.mark.parametrize("axis,up", [("-z", "y"), ("y", "z"), ("x", "-y"), ("-x", "z")])
def test_the_axis_points_at_a_moving_target_every_frame(axis, up):
    sb = loads(TURRET.replace("AXIS", axis).replace("UP", up), "aim.yaml")
    tl = animator.timeline(sb)
    for i in range(tl.frame_count):
        state = tl.at(tl.frame_time(i))
        turret, ball = state.object("turret").world, state.object("ball").world
        r = _rotation(turret)
        want = ball[:3, 3] - turret[:3, 3]
        want /= np.linalg.norm(want)
        np.testing.assert_allclose(r @ AXES[axis], want, atol=1e-9)
        # up: as near world +Y as it can be with the axis where it is
        best = np.sqrt(max(0.0, 1 - want[1] ** 2))
        assert (r @ AXES[up])[1] == pytest.approx(best, abs=1e-9)
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
        assert np.linalg.det(r) == pytest.approx(1, abs=1e-12)
        # parents first: the turret sits where its parent puts it, its scale kept
        base = tl.value("base.position", tl.frame_time(i))
        np.testing.assert_allclose(turret[:3, 3], np.asarray(base) + [0, 0.5, 0], atol=1e-12)
        np.testing.assert_allclose(sorted(np.linalg.norm(turret[:3, :3], axis=0)), [1, 1, 2],
                                   atol=1e-12)


def test_straight_up_takes_the_cameras_fallback():
    r = aim_rotation(np.array([0.0, 5.0, 0.0]), np.array([0.0, 0.0, -1.0]),
                     np.array([0.0, 1.0, 0.0]))
    np.testing.assert_allclose(r @ [0, 0, -1], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(r @ [0, 1, 0], [0, 0, -1], atol=1e-15)


CIRCLE = """
output: {fps: 10, duration: 6s}
objects:
  arm: {mesh: none}
  plane: {mesh: box, parent: arm, position: [2, 0, 0], aim: {along: path}}
  late: {mesh: box, position: [0, 0, 0], aim: {along: path, axis: x, up: y}}
keyframes:
  - at: 4s
    arm: {rotation: [0, 360, 0]}
  - at: 5s
    late: {position: [0, 0, 3]}
"""


def test_along_a_circle_it_points_along_the_tangent_and_holds_at_rest():
    tl = animator.timeline(loads(CIRCLE, "fly.yaml"))
    for i in range(0, 41):
        t = tl.frame_time(i)
        theta = np.radians(90 * float(t))  # 360 degrees in 4 s
        state = tl.at(t)
        nose = _rotation(state.object("plane").world) @ [0, 0, -1]
        tangent = [-np.sin(theta), 0, -np.cos(theta)]  # d/dt of 2 (cos, 0, -sin)
        np.testing.assert_allclose(nose, tangent, atol=1e-8)
    for t in (4.5, 6):  # stopped at 4 s: the direction it arrived with holds
        nose = _rotation(tl.at(t).object("plane").world) @ [0, 0, -1]
        np.testing.assert_allclose(nose, [0, 0, -1], atol=1e-6)
    # before it first moves (it sets off at 0 s toward +z): that way already
    x_axis = _rotation(tl.at(0).object("late").world) @ [1, 0, 0]
    np.testing.assert_allclose(x_axis, [0, 0, 1], atol=1e-6)
    np.testing.assert_allclose(_rotation(tl.at(5.5).object("late").world) @ [1, 0, 0],
                               [0, 0, 1], atol=1e-6)


def test_an_object_that_never_moves_keeps_its_rotation():
    tl = animator.timeline(loads("""
objects:
  still: {mesh: box, rotation: [0, 45, 0], aim: {along: path}}
keyframes:
  - at: 1s
""", "still.yaml"))
    r = _rotation(tl.at(0.5).object("still").world)
    c = np.cos(np.radians(45))
    np.testing.assert_allclose(r @ [1, 0, 0], [c, 0, -c], atol=1e-12)


@pytest.mark.parametrize("objects,line,col,fragments", [
    ("  a: {mesh: box, aim: {at: a}}\n", 2, 28, ["cannot aim at itself"]),
    ("  a: {mesh: box, aim: {at: b}}\n  b: {mesh: box, aim: {at: a}}\n", 2, 28,
     ["aim cycle", "'a' aims at 'b' (line 2)", "'b' aims at 'a' (line 3)"]),
    ("  a: {mesh: box, aim: {at: c}}\n  c: {mesh: box, parent: a}\n", 2, 28,
     ["aim cycle", "'a' aims at 'c' (line 2)", "'c' is a child of 'a' (line 3)"]),
    ("  a: {mesh: box, aim: {at: sun}}\n", 2, 28, ["'sun' is a light"]),
    ("  a: {mesh: box, aim: {at: bal}}\n  ball: {mesh: box}\n", 2, 28,
     ["not an object; did you mean 'ball'?"]),
    ("  a: {mesh: box, aim: {at: [0, 1, 0], axis: y, up: -y}}\n", 2, 48,
     ["must not lie along its axis"]),
    ("  a: {mesh: box, aim: {at: [0, 1, 0], axis: w}}\n", 2, 45, ["must be one of 'x'"]),
    ("  a: {mesh: box, aim: {along: road}}\n", 2, 31, ["along must be path"]),
    ("  a: {mesh: box, aim: {}}\n", 2, 23, ["needs either at"]),
])
def test_aim_errors(objects, line, col, fragments):
    lights = "lights: {sun: {type: directional}}\n" if "sun" in objects else ""
    with pytest.raises(StoryboardError) as info:
        loads(lights + "objects:\n" + objects, "aim.yaml")
    err = info.value
    assert (err.location.line, err.location.col) == (line + bool(lights), col), str(err)
    for fragment in fragments:
        assert fragment in err.message


def test_an_aimed_objects_rotation_may_not_be_keyed():
    with pytest.raises(StoryboardError) as info:
        loads("""objects:
  t: {mesh: box, aim: {at: [0, 0, 1]}}
keyframes:
  - at: 1s
    t: {rotation: [0, 90, 0]}
""", "aim.yaml")
    assert str(info.value).startswith("aim.yaml:5:9:")
    assert "which is aimed (aim, line 2)" in str(info.value)


@pytest.mark.parametrize("key", ["aim", "parent"])
def test_a_cycle_of_thousands_of_objects_is_named_by_its_first_few(key):
    n = 3000
    value = "{{at: o{}}}" if key == "aim" else "o{}"
    objects = "".join(f"  o{i}: {{mesh: box, {key}: {value.format((i + 1) % n)}}}\n"
                      for i in range(n))
    with pytest.raises(StoryboardError) as info:
        loads("objects:\n" + objects, "ring.yaml")
    message = info.value.message
    assert len(message) < 400 and "\n" not in str(info.value), message
    if key == "aim":
        assert message.startswith("aim cycle: 'o0' aims at 'o1' (line 2), 'o1' aims at 'o2' "
                                  "(line 3), 'o2' aims at 'o3' (line 4), … (3,000 objects), "
                                  "'o2999' aims at 'o0' (line 3001); an aim needs"), message
    else:
        assert message.startswith("parent cycle: o0 -> o1 -> o2 -> … (3,000 objects) -> o0;")
