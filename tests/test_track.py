"""The timeline's rules: implicit keys at 0, arriving eases, cuts, holds, exact time."""
import pickle
from fractions import Fraction

import numpy as np
import pytest

import animator
from animator.scene.color import srgb_to_linear
from animator.storyboard.model import Camera, Light, Object
from builders import mesh, storyboard


def test_the_defined_value_is_an_implicit_key_at_zero():
    sb = storyboard([(2, {"ball.position": (3, 0, 0)})],
                    objects={"ball": Object("ball", mesh(), "clay", position=(1, 0, 0))})
    tl = animator.timeline(sb)
    assert tl.keys("ball.position") == [0, 2]
    np.testing.assert_allclose(tl.sample("ball.position", [0, 1, 2]),
                               [[1, 0, 0], [2, 0, 0], [3, 0, 0]])


def test_a_time_on_a_key_returns_the_key_value_exactly_and_holds_after():
    sb = storyboard([(0, {"ball.position": (0.1, 0.2, 0.3)}),
                     (Fraction(1, 3), {"ball.position": (0.7, 0.11, 1 / 3)})])
    tl = animator.timeline(sb)
    assert tuple(tl.value("ball.position", Fraction(1, 3))) == (0.7, 0.11, 1 / 3)
    assert tuple(tl.value("ball.position", 1 / 3)) == (0.7, 0.11, 1 / 3)  # float within 1e-9
    assert tuple(tl.value("ball.position", 50)) == (0.7, 0.11, 1 / 3)


def test_frame_300_at_30_fps_lands_on_the_10s_key():
    sb = storyboard([(10, {"camera.fov": 90})])
    tl = animator.timeline(sb)
    assert tl.frame_count == 301
    assert tl.value("camera.fov", tl.frame_time(300)) == 90.0
    assert tl.value("camera.fov", tl.frame_time(150)) == pytest.approx(67.5)


def test_the_ease_shapes_the_motion_arriving_at_its_key():
    sb = storyboard([(1, {"camera.fov": 45}), (3, {"camera.fov": (90, "hold")})])
    tl = animator.timeline(sb)
    assert tl.value("camera.fov", 2.999) == 45.0  # hold: keep the previous value...
    assert tl.value("camera.fov", 3) == 90.0  # ...and jump on arrival


def test_two_keys_at_one_time_make_a_cut():
    sb = storyboard([(0, {"camera.fov": 30}), (2, {"camera.fov": 50}),
                     (2, {"camera.fov": 80}), (4, {"camera.fov": 40})])
    tl = animator.timeline(sb)
    assert tl.value("camera.fov", 1) == pytest.approx(40)  # tweening toward the first
    assert tl.value("camera.fov", 2) == 80.0  # at the cut: the last
    assert tl.value("camera.fov", 3) == pytest.approx(60)  # and on from there


def test_euler_angles_tween_per_channel_so_720_is_two_turns():
    sb = storyboard([(4, {"ball.rotation": (0, 720, 0)})])
    tl = animator.timeline(sb)
    np.testing.assert_allclose(tl.sample("ball.rotation", [1, 2]), [[0, 180, 0], [0, 360, 0]])


def test_orientation_slerps_along_the_shortest_arc():
    quarter = (np.cos(np.pi / 4), 0, np.sin(np.pi / 4), 0)  # 90 degrees about Y
    sb = storyboard([(2, {"ball.orientation": quarter})])
    q = animator.timeline(sb).value("ball.orientation", 1)
    np.testing.assert_allclose(q, [np.cos(np.pi / 8), 0, np.sin(np.pi / 8), 0], atol=1e-12)
    # the opposite sign of the same rotation still goes the short way
    sb = storyboard([(2, {"ball.orientation": tuple(-c for c in quarter)})])
    q = animator.timeline(sb).value("ball.orientation", 1)
    assert abs(abs(q[0]) - np.cos(np.pi / 8)) < 1e-12


def test_colors_tween_in_linear_light():
    sb = storyboard([(0, {"sun.color": (0, 0, 0)}), (2, {"sun.color": (1, 1, 1)})])
    mid = animator.timeline(sb).value("sun.color", 1)
    # halfway in linear light is 0.5, which sRGB writes as 0.7354, not 0.5
    np.testing.assert_allclose(mid, [0.735357] * 3, atol=1e-6)
    state = animator.timeline(sb).at(1)
    np.testing.assert_allclose(state.lights[0].color, [0.5] * 3, atol=1e-12)


def test_light_directions_tween_along_the_great_circle():
    sb = storyboard([(0, {"sun.direction": (1, 0, 0)}), (2, {"sun.direction": (0, 0, -5)})])
    d = animator.timeline(sb).at(1).lights[0].direction
    np.testing.assert_allclose(d, [np.sqrt(0.5), 0, -np.sqrt(0.5)], atol=1e-12)


def test_visibility_steps():
    sb = storyboard([(0, {"ball.visible": True}), (2, {"ball.visible": False})])
    tl = animator.timeline(sb)
    assert len(tl.at(1.9).objects) == 1
    assert len(tl.at(2).objects) == 0


def test_physics_keeps_intensity_non_negative_and_fov_inside_0_180():
    sb = storyboard([(0, {"sun.intensity": 1.0}), (1, {"sun.intensity": (0.0, "out-back")})])
    assert animator.timeline(sb).value("sun.intensity", 0.7) == 0.0  # out-back overshoots below 0
    sb = storyboard([(0, {"sun.intensity": 1.0}), (1, {"sun.intensity": (0.0, "in-back")})])
    assert animator.timeline(sb).value("sun.intensity", 0.3) > 1.0  # overshoot above is kept
    sb = storyboard([(0, {"camera.fov": 170}), (1, {"camera.fov": (10, "in-back")})])
    assert animator.timeline(sb).value("camera.fov", 0.3) < 180.0


def test_parents_carry_their_children():
    objects = {
        "arm": Object("arm", mesh(), "clay", position=(1, 0, 0)),
        "hand": Object("hand", mesh(), "clay", position=(2, 0, 0), parent="arm"),
    }
    sb = storyboard([(1, {"arm.rotation": (0, 90, 0)})], objects=objects)
    state = animator.timeline(sb).at(1)
    hand = next(o for o in state.objects if o.name == "hand")
    # the arm turned 90 degrees about Y: the hand's offset (2, 0, 0) now points along -Z
    np.testing.assert_allclose(hand.world[:3, 3], [1, 0, -2], atol=1e-12)


def test_rotation_order_xyz_turns_about_world_x_first():
    sb = storyboard([], objects={"b": Object("b", mesh(), "clay", rotation=(90, 90, 0))})
    world = animator.timeline(sb).at(0).objects[0].world[:3, :3]
    # Rx(90) takes +Y to +Z; then Ry(90) takes +Z to +X
    np.testing.assert_allclose(world @ [0, 1, 0], [1, 0, 0], atol=1e-12)


def test_camera_looks_at_an_objects_world_position():
    objects = {"ball": Object("ball", mesh(), "clay")}
    sb = storyboard([(2, {"ball.position": (4, 0, 0)})], objects=objects,
                    camera=Camera(look_at="ball"))
    np.testing.assert_allclose(animator.timeline(sb).at(1).camera.target, [2, 0, 0])


def test_unknown_property_names_suggest_the_nearest():
    tl = animator.timeline(storyboard([]))
    with pytest.raises(KeyError, match="did you mean 'ball.position'"):
        tl.sample("ball.positon", [0])


def test_a_timeline_pickles_and_gives_the_same_frames():
    sb = storyboard([(2, {"ball.position": ((1, 2, 3), "in-out-cubic")})])
    tl = animator.timeline(sb)
    again = pickle.loads(pickle.dumps(tl))
    np.testing.assert_array_equal(tl.sample("ball.position", [0.5, 1.5]),
                                  again.sample("ball.position", [0.5, 1.5]))


def test_linear_encoding_takes_colors_as_they_are():
    from animator.storyboard.model import RenderSettings

    sb = storyboard([(0, {"sun.color": (0, 0, 0)}), (2, {"sun.color": (1, 1, 1)})],
                    render=RenderSettings(encoding="linear"))
    np.testing.assert_allclose(animator.timeline(sb).value("sun.color", 1), [0.5] * 3)
    assert srgb_to_linear(0.5) != 0.5


# --- curves, loops and sampling through the timeline --------------------------------
from animator.storyboard.model import Material, TrackOptions  # noqa: E402


def test_a_cycled_spin_repeats_and_each_seam_starts_the_next_turn():
    objects = {"ball": Object("ball", mesh(), "clay",
                              tracks={"rotation": TrackOptions(loop="cycle")})}
    sb = storyboard([(2, {"ball.rotation": (0, 360, 0)})], objects=objects)
    tl = animator.timeline(sb)
    y = tl.sample("ball.rotation", [0.5, 2, 2.5, 4, Fraction(9, 2), 100, 1.999])[:, 1]
    # at each seam (2 s, 4 s, ...) the next iteration has begun: 0 degrees (Web
    # Animations' iteration boundaries; before December 2026 the seam showed 360)
    np.testing.assert_allclose(y, [90, 0, 90, 0, 90, 0, 359.82], atol=1e-9)


def test_sample_is_vectorised_and_agrees_with_value_for_every_kind():
    objects = {
        "ball": Object("ball", mesh(), "clay", tracks={"position": TrackOptions(curve="tcb")}),
        "box": Object("box", mesh(), "clay", position=(3, 0, 0)),
    }
    sb = storyboard([(1, {"ball.position": (1, 2, 0), "ball.visible": False,
                          "clay.shading": "flat", "camera.look_at": "box"}),
                     (3, {"ball.position": ((0, 0, 4), "out-back"), "ball.visible": True,
                          "sun.color": (1, 0.5, 0), "camera.look_at": (0, 1, 0)})],
                    objects=objects)
    tl = animator.timeline(sb)
    times = np.linspace(-0.5, 3.5, 41)
    for name in ("ball.position", "ball.visible", "clay.shading", "sun.color",
                 "camera.look_at", "camera.fov", "box.position"):
        many = tl.sample(name, times)
        assert len(many) == len(times)
        for t, row in zip(times, many):
            one = tl.value(name, t)
            if tl.kinds[name] == "discrete":
                assert row == one
            else:
                np.testing.assert_allclose(row, one, atol=1e-12, rtol=0)
    assert tl.sample("box.position", [0, 1]).shape == (2, 3)
    assert list(tl.sample("ball.visible", [0, 0.999, 1, 3])) == [True, True, False, True]


def test_camera_look_at_between_object_names_follows_the_objects():
    objects = {"a": Object("a", mesh(), "clay", position=(0, 0, 0)),
               "b": Object("b", mesh(), "clay", position=(4, 0, 0))}
    sb = storyboard([(0, {"camera.look_at": "a"}), (2, {"camera.look_at": "b",
                                                       "b.position": (4, 2, 0)})],
                    objects=objects)
    np.testing.assert_allclose(animator.timeline(sb).value("camera.look_at", 1), [2, 0.5, 0])


def test_colors_on_keys_come_back_exactly_as_written():
    mats = {"clay": Material("clay", color=(0.1, 0.2, 0.3))}
    sb = storyboard([(1, {"clay.color": (0.7, 0.11, 1 / 3)})], materials=mats)
    tl = animator.timeline(sb)
    assert tuple(tl.value("clay.color", 0)) == (0.1, 0.2, 0.3)
    assert tuple(tl.value("clay.color", 1)) == (0.7, 0.11, 1 / 3)
    assert tuple(tl.sample("clay.color", [5])[0]) == (0.7, 0.11, 1 / 3)


def test_discrete_values_switch_at_the_keys_time_whatever_its_ease():
    sb = storyboard([(0, {"ball.visible": True}), (2, {"ball.visible": (False, "out-back")})])
    tl = animator.timeline(sb)
    assert len(tl.at(1.0).objects) == 1  # out-back passes u = 1 before p = 1: no matter
    assert len(tl.at(1.99).objects) == 1
    assert len(tl.at(2).objects) == 0
