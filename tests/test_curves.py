"""Curves through keys: smooth, tcb, step, pace: uniform, loops, clamp, rotations, time.

Each test pins one rule of animator.tweening.curves / animator.tweening.track with real values at
known points (or a published formula); the hypothesis tests check the properties
for any keys.
"""
from __future__ import annotations

import math
import pickle
import re
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.interpolate import PchipInterpolator

import animator
from animator.tweening import curves, easing
from animator.storyboard.loader import loads
from animator.storyboard.model import Camera, Object, TrackOptions
from animator.tweening.track import Track
from builders import mesh, storyboard

F = Fraction
SETTINGS = settings(max_examples=40, deadline=None)


def track(times, values, kind="number", eases=None, **options) -> Track:
    """A Track made directly: times in seconds (exact), values in working space."""
    times = tuple(F(t) for t in times)
    if kind == "number":
        values = tuple(float(v) for v in values)
    else:
        values = tuple(np.asarray(v, dtype=np.float64) for v in values)
    eases = tuple(eases) if eases else ("linear",) * len(times)
    return Track("x.p", kind, times, values, eases, TrackOptions(**options))


def at(tr: Track, times) -> np.ndarray:
    """Values at times: (n,) for numbers, (n, d) otherwise."""
    values, _ = tr.evaluate(times)
    return values[:, 0] if tr.kind == "number" else values


def one(tr: Track, t) -> np.ndarray | float:
    return at(tr, [t])[0]


def derivatives(tr: Track, t: float, h: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Left and right derivatives at t: second-order one-sided differences."""
    f = lambda x: np.atleast_1d(one(tr, x))  # noqa: E731
    left = (3 * f(t) - 4 * f(t - h) + f(t - 2 * h)) / (2 * h)
    right = (-3 * f(t) + 4 * f(t + h) - f(t + 2 * h)) / (2 * h)
    return left, right


# keys: 3..7 of them, gaps of 0.1..3 s, values on a 0.5 grid (so equal neighbours occur)
key_times = st.lists(st.integers(1, 30), min_size=2, max_size=6).map(
    lambda gaps: [F(0)] + [F(sum(gaps[:i + 1]), 10) for i in range(len(gaps))])


@st.composite
def number_keys(draw):
    times = draw(key_times)
    values = draw(st.lists(st.integers(-20, 20), min_size=len(times), max_size=len(times)))
    return times, [v / 2 for v in values]


# --------------------------------------------------------------------------- smooth
def test_smooth_through_two_keys_eases_in_and_out():
    # flat tangents at the ends (the value holds before and after): smoothstep
    tr = track([0, 2], [10, 30], curve="smooth")
    np.testing.assert_allclose(at(tr, [0.5, 1.0, 1.5]),
                               [10 + 20 * 0.15625, 20.0, 10 + 20 * 0.84375], rtol=1e-15)


def test_smooth_inner_tangents_are_pchips():
    times, values = [0, 1, 2.5, 3, 4.5, 6], [0.0, 2.0, 1.0, 1.5, 4.0, 3.0]
    tr = track(times, values, curve="smooth")
    reference = PchipInterpolator(times, values)
    # segments between inner keys use only inner tangents: identical to scipy
    inner = np.linspace(1, 4.5, 301)
    np.testing.assert_allclose(at(tr, inner), reference(inner), atol=1e-12)
    for t in times[1:-1]:
        left, right = derivatives(tr, t)
        assert left[0] == pytest.approx(reference.derivative()(t), abs=1e-5)
        assert right[0] == pytest.approx(reference.derivative()(t), abs=1e-5)
    # known points: the key at 3 s sits between 1 and 4 on a monotone run
    assert reference.derivative()(3.0) == pytest.approx(1.2)
    assert one(tr, 2.0) == pytest.approx(1.2592592592592593, abs=1e-12)


def test_smooth_gives_an_extremum_key_a_flat_tangent():
    tr = track([0, 1, 3, 4], [0, 5, -2, 1], curve="smooth")
    for t in (1, 3):  # 5 is a maximum, -2 a minimum
        left, right = derivatives(tr, t)
        assert abs(left[0]) < 1e-5 and abs(right[0]) < 1e-5
    assert one(tr, 1) == 5.0 and one(tr, 3) == -2.0


@SETTINGS
@given(number_keys())
def test_smooth_passes_through_keys_is_c1_and_stays_inside_its_keys(keys):
    times, values = keys
    tr = track(times, values, curve="smooth")
    # exact at keys, as Fractions and as floats
    assert [one(tr, t) for t in times] == values
    assert list(at(tr, [float(t) for t in times])) == values
    for i in range(1, len(times) - 1):  # C1: left and right derivatives agree
        left, right = derivatives(tr, float(times[i]))
        scale = 1 + max(abs(v) for v in values) / float(min(b - a for a, b in
                                                             zip(times, times[1:])))
        assert abs(left[0] - right[0]) <= 1e-4 * scale
    for (t0, a), (t1, b) in zip(zip(times, values), zip(times[1:], values[1:])):
        inside = at(tr, np.linspace(float(t0), float(t1), 101))
        assert inside.min() >= min(a, b) - 1e-12 and inside.max() <= max(a, b) + 1e-12


def test_smooth_next_to_a_cut_keeps_moving():
    # keys 0, 1 at 0 s, 1 s; a cut at 2 s (2 then 10); 12 at 3 s
    tr = track([0, 1, 2, 2, 3], [0, 1, 2, 10, 12], curve="smooth")
    assert one(tr, 2) == 10.0 and one(tr, F(1999, 1000)) < 2.0
    h = 1e-6  # the left derivative, toward the cut's first value (2)
    left = (3 * 2 - 4 * one(tr, 2 - h) + one(tr, 2 - 2 * h)) / (2 * h)
    reference = PchipInterpolator([0, 1, 2], [0, 1, 2]).derivative()(2.0)
    assert left == pytest.approx(reference, abs=1e-5)  # PCHIP's end rule, not flat


# --------------------------------------------------------------------------- tcb
def catmull_rom(p0, p1, p2, p3, s):
    """Catmull & Rom (1974), in its published matrix form (tau = 1/2)."""
    return 0.5 * ((2 * p1) + (-p0 + p2) * s + (2 * p0 - 5 * p1 + 4 * p2 - p3) * s ** 2 +
                  (-p0 + 3 * p1 - 3 * p2 + p3) * s ** 3)


@SETTINGS
@given(st.lists(st.floats(-10, 10), min_size=4, max_size=7), st.sampled_from([F(1, 2), 1, 3]))
def test_tcb_with_zero_parameters_is_catmull_rom_on_uniform_keys(values, spacing):
    times = [i * spacing for i in range(len(values))]
    tr = track(times, values, curve="tcb")
    s = np.linspace(0, 1, 11)
    for i in range(1, len(values) - 2):  # segments between inner keys
        got = at(tr, [float(times[i] + x * spacing) for x in s])
        want = catmull_rom(*values[i - 1:i + 3], s)
        np.testing.assert_allclose(got, want, atol=1e-9)


def test_tcb_tension_1_gives_zero_tangents():
    tr = track([0, 1, 2, 3], [0, 4, 2, 6], curve="tcb", tension=1)
    for t in (0, 1, 2, 3):
        left, right = derivatives(tr, t) if 0 < t < 3 else (np.zeros(1), np.zeros(1))
        assert abs(left[0]) < 1e-5 and abs(right[0]) < 1e-5
    # zero tangents make each segment a smoothstep between its keys
    assert one(tr, 1.25) == pytest.approx(4 + (2 - 4) * 0.15625, abs=1e-12)
    assert one(tr, 0.5) == pytest.approx(2.0, abs=1e-12)


def test_tcb_end_keys_take_1_minus_tension_times_the_end_segments_slope():
    tr = track([0, 2, 3], [0, 4, 10], curve="tcb", tension=0.25)
    _, start = derivatives(tr, 0.0)
    end, _ = derivatives(tr, 3.0)
    assert start[0] == pytest.approx(0.75 * 4 / 2, abs=1e-5)
    assert end[0] == pytest.approx(0.75 * 6 / 1, abs=1e-5)


def test_tcb_continuity_minus_1_makes_corners_and_straight_segments():
    tr = track([0, 1, 2, 3], [0, 4, 1, 5], curve="tcb", continuity=-1)
    np.testing.assert_allclose(at(tr, [0.5, 1.5, 2.25]), [2.0, 2.5, 2.0], atol=1e-12)


def test_tcb_bias_1_takes_the_incoming_slope():
    # bias 1: the tangent at key 1 is the slope arriving at it (0 -> 4 in 1 s)
    tr = track([0, 1, 2], [0, 4, 4], curve="tcb", bias=1)
    left, right = derivatives(tr, 1.0)
    assert left[0] == pytest.approx(4.0, abs=1e-4) and right[0] == pytest.approx(4.0, abs=1e-4)
    assert one(tr, 1.5) > 4.0  # so it overshoots the flat segment after it


@SETTINGS
@given(number_keys(), st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1))
def test_tcb_passes_through_keys_and_clamp_keeps_it_inside(keys, t, c, b):
    times, values = keys
    tr = track(times, values, curve="tcb", tension=t, continuity=c, bias=b, clamp=True)
    assert [one(tr, k) for k in times] == values
    for (t0, a), (t1, v) in zip(zip(times, values), zip(times[1:], values[1:])):
        inside = at(tr, np.linspace(float(t0), float(t1), 51))
        assert inside.min() >= min(a, v) and inside.max() <= max(a, v)


# --------------------------------------------------------------------------- step
def test_step_holds_each_key_until_the_next():
    tr = track([0, 1, 3], [5, 7, -1], curve="step")
    np.testing.assert_array_equal(at(tr, [0, 0.5, 0.999999, 1, 2.9, 3, 9]),
                                  [5, 5, 5, 7, 7, -1, -1])


# --------------------------------------------------------------------------- eases
def test_the_ease_retimes_the_curve_inside_each_segment():
    # u = ease(p); the curve is evaluated at its own time t0 + u (t1 - t0)
    eased = track([0, 1, 3, 4], [0, 2, 1, 5], curve="smooth",
                  eases=["linear", "linear", "in-out-cubic", "linear"])
    plain = track([0, 1, 3, 4], [0, 2, 1, 5], curve="smooth")
    for p in (0.1, 0.3, 0.5, 0.8):
        u = easing.get("in-out-cubic")(p)
        assert one(eased, 1 + 2 * p) == pytest.approx(one(plain, 1 + 2 * u), abs=1e-12)


def test_out_back_and_out_elastic_overshoot_unless_clamped():
    for ease, p in (("out-back", 0.7), ("out-elastic", 0.2)):
        u = easing.get(ease)(p)
        assert u > 1
        tr = track([0, 1], [0, 10], eases=["linear", ease])
        assert one(tr, p) == pytest.approx(10 * u, abs=1e-12) and one(tr, p) > 10
        clamped = track([0, 1], [0, 10], eases=["linear", ease], clamp=True)
        assert one(clamped, p) == 10.0
    undershoot = track([0, 1], [0, 10], eases=["linear", "in-elastic"], clamp=True)
    assert at(undershoot, np.linspace(0, 1, 201)).min() == 0.0


def test_an_overshoot_on_a_smooth_curve_runs_on_along_the_segments_chord():
    tr = track([0, 1], [0, 10], curve="smooth", eases=["linear", "out-back"])
    u = easing.get("out-back")(0.7)
    assert one(tr, 0.7) == pytest.approx(10 + (u - 1) * 10, abs=1e-12)


# --------------------------------------------------------------------------- pace
@st.composite
def paths(draw):
    times = draw(key_times)
    points = draw(st.lists(st.tuples(*[st.integers(-5, 5)] * 3), min_size=len(times),
                           max_size=len(times), unique=True))
    curve = draw(st.sampled_from(["linear", "smooth", "tcb"]))
    return times, [np.array(p, dtype=np.float64) for p in points], curve


def path_length(values: np.ndarray) -> np.ndarray:
    return np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(values, axis=0), axis=1))])


@settings(max_examples=25, deadline=None)
@given(paths())
def test_pace_uniform_moves_at_constant_speed_through_every_key(path):
    times, points, curve = path
    tr = track(times, points, kind="vector", curve=curve, pace="uniform")
    length = tr.path.length
    end = float(times[-1])
    # 40 equal time windows, each measured with 500 chords along the paced track,
    # plus the times it passes the keys (where a linear path has its corners)
    grid = np.linspace(0, end, 40 * 500 + 1)
    passing = end * tr.path.key_distance / length
    t = np.union1d(grid, passing)
    s = path_length(at(tr, t))
    windows = s[np.searchsorted(t, grid[::500])]
    assert s[-1] == pytest.approx(length, rel=1e-4)
    np.testing.assert_allclose(np.diff(windows), length / 40, atol=1e-4 * length)
    # endpoints exact; inner keys passed through, where the path length says
    np.testing.assert_array_equal(one(tr, 0), points[0])
    np.testing.assert_array_equal(one(tr, times[-1]), points[-1])
    for k in range(1, len(points) - 1):
        when = end * tr.path.key_distance[k] / length
        np.testing.assert_allclose(one(tr, when), points[k], atol=1e-9 * (1 + length))


def test_pace_uniform_on_a_straight_path_ignores_the_key_times():
    # 1 unit in the first 0.1 s, 3 more in the remaining 3.9 s: paced, 1 unit a second
    tr = track([0, F(1, 10), 4], [(0, 0, 0), (1, 0, 0), (4, 0, 0)], kind="vector",
               curve="smooth", pace="uniform", eases=["linear", "out-bounce", "in-expo"])
    np.testing.assert_allclose(at(tr, [0.1, 1, 2, 3.5]),
                               [[0.1, 0, 0], [1, 0, 0], [2, 0, 0], [3.5, 0, 0]], atol=1e-6)
    assert list(one(tr, F(1, 10))) != [1, 0, 0]  # not at the inner key's time


def test_pace_uniform_takes_the_tracks_own_ease_over_the_whole_path():
    tr = track([0, 1, 4], [(0, 0, 0), (3, 0, 0), (3, 4, 0)], kind="vector",
               pace="uniform", ease="in-out-sine")
    for p in (0.25, 0.5, 0.9):
        s = 7 * easing.get("in-out-sine")(p)  # path length 7, point s along it
        want = [s, 0, 0] if s <= 3 else [3, s - 3, 0]
        np.testing.assert_allclose(one(tr, 4 * p), want, atol=1e-9)


# --------------------------------------------------------------------------- loops
def test_cycle_repeats_exactly():
    tr = track([0, 1, 3], [0, 4, 1], curve="smooth", loop="cycle")
    first = [F(k, 7) for k in range(1, 22)]  # inside the first period (3 s)
    for n in (1, 2, 50):
        assert list(at(tr, [t + 3 * n for t in first])) == list(at(tr, first))
    # at each seam the next iteration has begun (Web Animations): the first key's value
    assert one(tr, 6) == 0.0 and one(tr, 9) == 0.0
    assert one(tr, F(599999, 100000)) == pytest.approx(1, abs=1e-3)  # just before: the last
    assert one(tr, F(600001, 100000)) == pytest.approx(0, abs=1e-3)


def test_cycle_with_smooth_is_c1_across_the_seam():
    tr = track([0, 1, 2, 4], [0, 3, -2, 0], curve="smooth", loop="cycle")
    left, right = derivatives(tr, 4.0)  # 4 s: the last key, and the seam
    assert left[0] == pytest.approx(right[0], abs=1e-4)
    assert left[0] != pytest.approx(0, abs=1e-2)  # across the seam, not flat


@pytest.mark.parametrize("curve", ["linear", "smooth", "tcb"])
def test_ping_pong_is_continuous_at_both_seams(curve):
    tr = track([0, 1, 3], [0, 4, 1], curve=curve, loop="ping-pong",
               eases=["linear", "out-cubic", "in-back"])
    eps = 1e-7
    for seam in (3, 6, 9):  # forward -> back, back -> forward, forward -> back
        before, after = one(tr, seam - eps), one(tr, seam + eps)
        assert abs(before - after) < 1e-5
    assert one(tr, 3) == 1.0 and one(tr, 6) == 0.0 and one(tr, 9) == 1.0
    for d in (F(1, 3), F(5, 4), F(29, 10)):  # the way back mirrors the way there
        assert one(tr, 3 + d) == one(tr, 3 - d)


@pytest.mark.parametrize("loop", ["cycle", "ping-pong"])
def test_looping_floats_and_fractions_agree(loop):
    tr = track([0, F(1, 3), 1], [0, 2, 1], curve="tcb", loop=loop)
    times = np.linspace(0, 1000, 997)
    exact = at(tr, [F(t) for t in times])
    np.testing.assert_allclose(at(tr, times), exact, atol=1e-9)


# --------------------------------------------------------------------------- rotations
def axis_angle(axis, degrees) -> np.ndarray:
    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    half = math.radians(degrees) / 2
    return np.concatenate([[math.cos(half)], math.sin(half) * axis])


def test_euler_smooth_tweens_each_angle_so_720_is_two_turns():
    tr = track([0, 2], [(0, 0, 0), (0, 720, 90)], kind="euler", curve="smooth")
    np.testing.assert_allclose(one(tr, 1), [0, 360, 45], atol=1e-12)


@pytest.mark.parametrize("curve", ["smooth", "tcb"])
def test_orientation_about_one_axis_turns_exactly_as_its_angle_would(curve):
    angles = [0, 80, 150, 120, 250]  # every step under 180: the short arcs
    times = [0, 1, F(5, 2), 3, 5]
    opts = dict(curve=curve, tension=0.2, continuity=0.1, bias=-0.3)
    q = at(track(times, [axis_angle((1, 2, 0), a) for a in angles], "quaternion", **opts),
           np.linspace(0, 5, 101))
    angle = at(track(times, angles, **opts), np.linspace(0, 5, 101))
    np.testing.assert_allclose(q, [axis_angle((1, 2, 0), a) for a in angle], atol=1e-12)


def test_orientation_slerps_the_short_arc_even_when_written_the_long_way():
    for curve in ("linear", "smooth"):
        tr = track([0, 2], [axis_angle((0, 1, 0), 0), axis_angle((0, 1, 0), 450)],
                   "quaternion", curve=curve)
        # 450 degrees is a quarter turn; the quaternion written is -(a quarter turn)
        np.testing.assert_allclose(one(tr, 1), axis_angle((0, 1, 0), 45), atol=1e-12)
        np.testing.assert_allclose(one(tr, 2), axis_angle((0, 1, 0), 90), atol=1e-15)


unit_quaternions = st.tuples(*[st.floats(-1, 1)] * 4).filter(
    lambda q: sum(c * c for c in q) > 0.01).map(lambda q: np.array(q) / np.linalg.norm(q))


@SETTINGS
@given(key_times.flatmap(lambda ts: st.tuples(
    st.just(ts), st.lists(unit_quaternions, min_size=len(ts), max_size=len(ts)))),
    st.sampled_from(["smooth", "tcb"]))
def test_smooth_orientation_is_unit_hits_its_keys_and_is_c1(keys, curve):
    times, quats = keys
    tr = track(times, quats, "quaternion", curve=curve)
    t = np.linspace(0, float(times[-1]), 801)
    q = at(tr, t)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1, atol=1e-12)
    for time, key in zip(times, quats):
        got = one(tr, time)
        assert np.array_equal(got, key) or np.array_equal(got, -key)
    # the samples are sign-continuous: each segment takes the short arc
    assert (np.sum(q[1:] * q[:-1], axis=1) > 0).all()
    for time in times[1:-1]:
        left, right = derivatives(tr, float(time))
        assert np.abs(left - right).max() < 1e-4 * (1 + np.abs(left).max())


def test_smooth_directions_stay_unit_and_pass_their_keys():
    dirs = [(1, -1, -1), (0, -1, -1), (-1, -1, 0), (0, -1, 1)]
    tr = track([0, 1, 2, 4], dirs, "direction", curve="smooth")
    d = at(tr, np.linspace(0, 4, 201))
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1, atol=1e-12)
    for time, key in zip([0, 1, 2, 4], dirs):
        np.testing.assert_allclose(one(tr, time), np.array(key) / np.linalg.norm(key),
                                   atol=1e-15)
    linear = track([0, 2], [(1, 0, 0), (0, 0, -5)], "direction")
    np.testing.assert_allclose(one(linear, 1), [math.sqrt(0.5), 0, -math.sqrt(0.5)],
                               atol=1e-15)


# --------------------------------------------------------------------------- time
@SETTINGS
@given(number_keys(), st.sampled_from(["linear", "smooth", "tcb", "step"]))
def test_a_time_on_a_key_returns_it_exactly_and_a_float_within_1e_9_counts(keys, curve):
    times, values = keys
    tr = track(times, values, curve=curve, eases=["linear"] + ["out-elastic"] * 10)
    for t, v in zip(times, values):
        assert one(tr, t) == v
        assert one(tr, float(t) + 9e-10) == v and one(tr, float(t) - 9e-10) == v


def test_a_float_just_outside_1e_9_is_not_on_the_key():
    tr = track([0, 1], [0, 1], curve="step")
    assert one(tr, 1 - 9e-10) == 1.0
    assert one(tr, 1 - 2e-9) == 0.0


def test_frame_300_of_30_fps_lands_on_the_10s_key_even_with_ntsc_rates():
    sb = storyboard([(10, {"camera.fov": (90, "hold")})])
    tl = animator.timeline(sb)
    assert tl.value("camera.fov", tl.frame_time(300)) == 90.0
    assert tl.value("camera.fov", tl.frame_time(299)) == 45.0
    text = """
output: {fps: 30000/1001}
keyframes:
  - at: 10.01s
    camera: {fov: {value: 90, ease: hold}}
  - at: 1001s
    camera: {fov: {value: 20, ease: hold}}
"""
    tl = animator.timeline(loads(text, "test.yaml"))
    assert tl.frame_time(300) == F(1001, 100)
    assert tl.value("camera.fov", tl.frame_time(300)) == 90.0
    assert tl.value("camera.fov", float(tl.frame_time(300))) == 90.0
    assert tl.value("camera.fov", tl.frame_time(30000)) == 20.0  # 1001 s in
    assert tl.value("camera.fov", float(tl.frame_time(30000))) == 20.0
    assert tl.value("camera.fov", tl.frame_time(29999)) == 90.0


# --------------------------------------------------------------------------- storyboards
MOTION = """
output: {fps: 30}
lights:
  sun: {type: directional, color: white, tracks: {direction: {curve: smooth}}}
materials:
  clay: {shininess: 8, tracks: {shininess: {curve: tcb, tension: 0.5, clamp: true}}}
camera:
  fov: 45
  tracks: {fov: {curve: smooth}}
objects:
  ball:
    mesh: box
    material: clay
    orientation: {axis: [0, 1, 0], angle: 0}
    tracks:
      position: {curve: smooth}
      orientation: {curve: smooth}
keyframes:
  - at: 1s
    ball: {position: [2, 0, 0], orientation: {axis: [0, 1, 0], angle: 90}}
    camera: {fov: {value: 30, ease: in-out-cubic}}
    clay: {shininess: {value: 40, ease: out-back}}
  - at: 3s
    ease: out-quad
    ball: {position: [2, 2, 0], orientation: {axis: [0, 1, 0], angle: 120}}
    sun: {color: "#ff8000", direction: [-1, -1, -1]}
"""


def test_a_storyboard_and_the_api_agree():
    tl = animator.timeline(loads(MOTION, "test.yaml"))
    # camera.fov: smooth through two keys, retimed by in-out-cubic
    for p in (0.2, 0.5, 0.9):
        u = easing.get("in-out-cubic")(p)
        assert tl.value("camera.fov", p) == pytest.approx(45 - 15 * (3 * u * u - 2 * u ** 3),
                                                          abs=1e-12)
    # clay.shininess: out-back would overshoot 40; clamp: true holds it at 40
    assert max(tl.sample("clay.shininess", np.linspace(0, 1, 101))) == 40.0
    # ball.position: x has keys 0, 2, 2 -> flat at its inner key; y is 0 until 1 s
    x = tl.sample("ball.position", [1, 2, 3])[:, 0]
    np.testing.assert_array_equal(x, [2, 2, 2])
    u = easing.get("out-quad")(0.5)
    assert tl.value("ball.position", 2)[1] == pytest.approx(2 * (3 * u * u - 2 * u ** 3))
    # ball.orientation: about Y only, so its half angle is smooth like a number
    half = np.degrees(np.arccos(tl.sample("ball.orientation", [1, 3])[:, 0])) * 2
    np.testing.assert_allclose(half, [90, 120], atol=1e-9)
    # sun.color: tweened in linear light, sampled in sRGB, exact on its keys
    np.testing.assert_array_equal(tl.value("sun.color", 3), [1.0, 128 / 255, 0.0])
    np.testing.assert_array_equal(tl.value("sun.color", 0), [1.0, 1.0, 1.0])
    mid = tl.value("sun.color", F(3, 2))  # p = 1/2 of the 0 s -> 3 s segment, out-quad
    from animator.scene.color import linear_to_srgb, srgb_to_linear

    want = linear_to_srgb(srgb_to_linear(1) + (srgb_to_linear(128 / 255) - 1) * u)
    assert mid[1] == pytest.approx(float(want), abs=1e-12)
    assert tl.sample("sun.direction", [0, 1.5, 3]).shape == (3, 3)


def test_sample_shapes_and_vectorised_equals_one_at_a_time():
    tl = animator.timeline(loads(MOTION, "test.yaml"))
    times = list(np.linspace(-1, 4, 37)) + [F(1), F(3), F(7, 3)]
    for name, shape in (("ball.position", (3,)), ("sun.color", (3,)), ("clay.shininess", ()),
                        ("camera.fov", ()), ("ball.orientation", (4,)),
                        ("sun.direction", (3,)), ("ball.scale", (3,))):
        many = tl.sample(name, times)
        assert many.shape == (len(times),) + shape
        single = np.array([tl.value(name, t) for t in times])
        np.testing.assert_allclose(many, single, atol=1e-12, rtol=0)


@pytest.mark.filterwarnings("ignore:.*pace. uniform")
def test_timelines_with_every_curve_pickle():
    tl = animator.timeline(loads(
        MOTION.replace("{curve: smooth}\n      orientation",
                       "{curve: smooth, pace: uniform, ease: in-sine}\n      orientation"),
        "test.yaml"))
    again = pickle.loads(pickle.dumps(tl))
    t = np.linspace(0, 3, 50)
    for name in ("ball.position", "ball.orientation", "sun.direction", "clay.shininess"):
        np.testing.assert_array_equal(tl.sample(name, t), again.sample(name, t))


def test_the_worked_example_in_the_docs_passes(tmp_path):
    root = Path(__file__).parent.parent
    text = (root / "docs" / "testing-curves.md").read_text()
    example = next(b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "def test_" in b)
    (tmp_path / "test_example.py").write_text(example)
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          str(tmp_path / "test_example.py")], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "6 passed" in run.stdout


def test_storyboards_made_in_code_take_track_options():
    objects = {"ball": Object("ball", mesh(), "clay",
                              tracks={"position": TrackOptions(curve="smooth")})}
    sb = storyboard([(2, {"ball.position": (4, 0, 0), "camera.fov": 90})], objects=objects,
                    camera=Camera(tracks={"fov": TrackOptions(curve="step")}))
    tl = animator.timeline(sb)
    assert tl.value("ball.position", 0.5)[0] == pytest.approx(4 * 0.15625, abs=1e-15)
    assert tl.value("camera.fov", 1.9) == 45.0 and tl.value("camera.fov", 2) == 90.0


@pytest.mark.parametrize("curve", ["smooth", "catmull-rom", "cardinal", "tcb", "bezier"])
def test_a_rise_and_fall_never_rounds_past_its_keys(curve):
    """0 -> 1 -> 0 over 0, 1, 2 s, its peak and ends flat or inward: every value in
    [0, 1], to the last bit, on a dense grid and at the times closest to each key
    (a smooth curve once came out -2.2e-16 just before its last key: 1 - h01 rounded
    past 1; the documented example in docs/testing-curves.md found it)."""
    from animator.tweening import curves

    try:
        c = curves.build("number", [0.0, 1.0, 2.0], [[0.0], [1.0], [0.0]], curve)
    except (ValueError, KeyError):
        pytest.skip(f"{curve} is not a curve name here")
    # each segment's u on a dense grid and at the 4,000 floats nearest each of its ends
    # (an ease hands the curve any u, however near 1)
    ends = np.concatenate([np.arange(1, 4000) * 2.0 ** -60, 1.0 - np.arange(1, 4000) * 2.0 ** -53])
    u = np.concatenate([np.linspace(0.0, 1.0, 200_001), ends])
    seg = np.repeat([0, 1], u.size)
    v = c.evaluate(seg, np.concatenate([u, u]))[:, 0]
    assert v.min() >= 0.0 and v.max() <= 1.0
