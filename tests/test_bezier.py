"""curve: bezier against Blender itself: the handles Blender computes and the values
FCurve.evaluate gives, for every handle type with and without Auto Handle Smoothing,
free handles inside and overlapping their interval, and cyclic curves (a Cycles
modifier). The samples are in tests/data/blender_fcurves.json, written by
tests/data/blender_fcurves.py run in Blender; Blender computes in float32, so the
tolerance is 1e-5."""
from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import animator
from animator.errors import StoryboardError
from animator.storyboard.loader import loads
from animator.tweening import bezier
from animator.tweening.options import TrackOptions
from animator.tweening.track import Track

DATA = json.loads((Path(__file__).parent / "data" / "blender_fcurves.json").read_text())
CASES = DATA["cases"]


def _types(case) -> list[tuple[str, str]]:
    n = len(case["keys"])
    t = case["types"]
    return [(t, t)] * n if isinstance(t, str) else [tuple(pair) for pair in t]


def _handles(case) -> tuple:
    """The Track's per-key handles: (left type, right type, free left, free right)."""
    rows = []
    for i, (left, right) in enumerate(_types(case)):
        free = case["free"].get(str(i), {})
        lf = (free["left"][0], np.array([free["left"][1]])) if left == "free" else None
        rf = (free["right"][0], np.array([free["right"][1]])) if right == "free" else None
        rows.append((left, right, lf, rf))
    return tuple(rows)


def track_of(case) -> Track:
    """The case as a Track: key times are Blender's frames (the rules do not depend on
    the time unit), the keys' types and free handles, the case's smoothing."""
    times = tuple(Fraction(x).limit_denominator(1000) for x, _ in case["keys"])
    values = tuple(float(y) for _, y in case["keys"])
    options = TrackOptions(curve="bezier", smoothing=case["smoothing"],
                           loop="cycle" if case["cyclic"] else "hold")
    return Track(target="thing.value", kind="number", times=times, values=values,
                 eases=("linear",) * len(times), options=options, handles=_handles(case))


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_values_match_blender(case):
    track = track_of(case)
    values, _ = track.evaluate(np.array(case["frames"]))
    np.testing.assert_allclose(values[:, 0], case["values"], atol=1e-5, rtol=0)


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_handles_match_blender(case):
    """The handles themselves, where they shape the curve: every key's left handle but
    the first's and right handle but the last's."""
    curve = track_of(case).curve
    want = np.array(case["handles"])  # (n, 2 sides, 2: frame, value)
    n = len(want)
    got_left = curve.left[:, :, 0]
    got_right = curve.right[:, :, 0]
    np.testing.assert_allclose(got_left[1:], want[1:, 0], atol=1e-4, rtol=0)
    np.testing.assert_allclose(got_right[:n - 1], want[:n - 1, 1], atol=1e-4, rtol=0)


def test_the_samples_cover_what_the_issue_asks():
    names = {c["name"] for c in CASES}
    for kind in ("auto-clamped", "auto", "vector"):
        for smoothing in ("continuous", "none"):
            assert f"{kind}-{smoothing}" in names
    assert any(c["free"] for c in CASES if "inside" in c["name"])
    assert any("overlapping" in c["name"] for c in CASES)
    assert DATA["blender"].startswith("3.4")
    for case in CASES:  # unequally spaced keys
        gaps = np.diff([x for x, _ in case["keys"]])
        assert len(set(gaps.tolist())) > 1


def test_auto_clamped_never_overshoots_its_keys():
    case = next(c for c in CASES if c["name"] == "auto-clamped-continuous")
    track = track_of(case)
    keys = np.array(case["keys"])
    t = np.linspace(keys[0, 0], keys[-1, 0], 2001)
    v, _ = track.evaluate(t)
    for (x0, y0), (x1, y1) in zip(keys[:-1], keys[1:]):
        inside = (t >= x0) & (t <= x1)
        assert v[inside, 0].min() >= min(y0, y1) - 1e-9
        assert v[inside, 0].max() <= max(y0, y1) + 1e-9


def test_continuous_smoothing_is_c2_at_inner_keys():
    """Continuous Acceleration: the second derivative matches on both sides of a key."""
    case = next(c for c in CASES if c["name"] == "auto-continuous")
    track = track_of(case)
    h = 1e-3
    for x, _ in case["keys"][1:-1]:
        left = track.evaluate(np.array([x - 2 * h, x - h, x]))[0][:, 0]
        right = track.evaluate(np.array([x, x + h, x + 2 * h]))[0][:, 0]
        second_left = (left[2] - 2 * left[1] + left[0]) / h ** 2
        second_right = (right[2] - 2 * right[1] + right[0]) / h ** 2
        assert second_left == pytest.approx(second_right, abs=2e-2)


def test_a_free_handle_past_the_other_key_is_shortened_along_itself():
    x0, y0, x3, y3 = np.array([0.0]), np.array([0.0]), np.array([4.0]), np.array([1.0])
    x1, y1 = np.array([8.0]), np.array([2.0])  # twice the interval
    x2, y2 = np.array([3.0]), np.array([1.0])  # inside: unchanged
    a, b, c, d = bezier.shortened(x0, y0, x1, y1, x2, y2, x3, y3)
    np.testing.assert_allclose([a[0], b[0], c[0], d[0]], [4.0, 1.0, 3.0, 1.0])


def test_through_a_storyboard_per_channel_with_eases_and_frames():
    """The loader's handles reach the curve: a key's own type, free handles per
    channel (time in frames), and an ease re-timing a bezier segment."""
    sb = loads("""
output: {fps: 24}
objects:
  ball:
    mesh: box
    tracks:
      position: {curve: bezier, smoothing: none}
keyframes:
  - at: 6f
    ball: {position: {value: [3, 1, 0], handles: vector}}
  - at: 10f
    ball:
      position:
        value: [2.5, 2, 1]
        handle_left: [-2f, [-1.5, 0, 0]]
        handle_right: [1.5f, [1, 0.5, 0]]
  - at: 25f
    ball: {position: {value: [-1, 0, 0], ease: in-out-sine}}
""", "b.yaml")
    track = animator.timeline(sb).tracks["ball.position"]
    assert [k[:2] for k in track.handles] == [("auto-clamped",) * 2, ("vector",) * 2,
                                              ("free", "free"), ("auto-clamped",) * 2]
    np.testing.assert_allclose(track.curve.left[2, 0], 10 / 24 - 2 / 24)  # every channel
    np.testing.assert_allclose(track.curve.left[2, 1], [1.0, 2.0, 1.0])
    np.testing.assert_allclose(track.curve.right[2, 1], [3.5, 2.5, 1.0])
    # the ease re-times the last segment: at p the curve is at its time t0 + ease(p) h
    from animator import easing

    t0, t1 = 10 / 24, 25 / 24
    p = 0.3
    u = easing.get("in-out-sine")(p)
    eased = track.evaluate(np.array([t0 + p * (t1 - t0)]))[0][0]
    plain = Track(target="x", kind="vector", times=track.times, values=track.values,
                  eases=("linear",) * 4, options=track.options, handles=track.handles)
    np.testing.assert_allclose(eased, plain.evaluate(np.array([t0 + u * (t1 - t0)]))[0][0],
                               atol=1e-12)


def test_a_free_handle_has_as_many_channels_as_its_property(tmp_path):
    """texture.offset is [u, v]: its free handles' value offsets have two channels
    (the loader gives them as the property's shape; the timeline takes that width)."""
    from dataclasses import replace

    from PIL import Image

    Image.new("RGB", (2, 2), "white").save(tmp_path / "checker.png")
    sb = loads("""
materials:
  tiles: {texture: checker.png, tracks: {texture.offset: {curve: bezier}}}
objects:
  floor: {mesh: plane, material: tiles}
keyframes:
  - at: 1s
    tiles: {texture: {offset: [0.5, 0]}}
  - at: 2s
    tiles: {texture: {offset: [1, 1]}}
""", str(tmp_path / "t.yaml"))
    first = sb.keyframes[0]
    key = replace(first.keys[0], handle_left=(Fraction(-1, 5), (0.1, -0.25)))
    sb = replace(sb, keyframes=(replace(first, keys=(key,)),) + sb.keyframes[1:])
    track = animator.timeline(sb).tracks["tiles.texture.offset"]
    assert [k[:2] for k in track.handles] == [("auto-clamped",) * 2, ("free", "auto-clamped"),
                                              ("auto-clamped",) * 2]
    np.testing.assert_allclose(track.curve.left[1, 0], [0.8, 0.8])
    np.testing.assert_allclose(track.curve.left[1, 1], [0.6, -0.25])
    np.testing.assert_allclose(track.evaluate(np.array([1.0]))[0][0], [0.5, 0.0])
    # the loader reads such a handle as [u, v], the property's shape
    written = loads("""
materials:
  tiles: {texture: checker.png, tracks: {texture.offset: {curve: bezier}}}
objects:
  floor: {mesh: plane, material: tiles}
keyframes:
  - at: 1s
    tiles: {texture: {offset: {value: [0.5, 0], handle_left: [-0.2s, [0.1, -0.25]]}}}
  - at: 2s
    tiles: {texture: {offset: [1, 1]}}
""", str(tmp_path / "t.yaml"))
    assert written.keyframes[0].keys[0].handle_left == (Fraction(-1, 5), (0.1, -0.25))
    np.testing.assert_allclose(animator.timeline(written).tracks["tiles.texture.offset"]
                               .curve.left[1, 1], [0.6, -0.25])
    with pytest.raises(StoryboardError, match=r"t.yaml:8:.*handle_left value offset of "
                                              r"tiles.texture.offset.*\[u, v\] with 2 numbers"):
        loads("""
materials:
  tiles: {texture: checker.png, tracks: {texture.offset: {curve: bezier}}}
objects:
  floor: {mesh: plane, material: tiles}
keyframes:
  - at: 1s
    tiles: {texture: {offset: {value: [0.5, 0], handle_left: [-0.2s, [0.1, -0.25, 7]]}}}
""", str(tmp_path / "t.yaml"))


def test_bezier_on_a_direction_is_an_error_on_lights_too():
    with pytest.raises(StoryboardError, match=r"t.yaml:2:56: light 'sun' tracks.direction "
                                              r"curve: bezier .* use linear, smooth"):
        loads("""lights:
  sun: {type: directional, tracks: {direction: {curve: bezier}}}
objects:
  ball: {mesh: icosphere}
keyframes:
  - at: 1s
    sun: {direction: [0, -1, 0]}
""", "t.yaml")


@pytest.mark.parametrize("handle, col", [("[-1e999s, [0, 0, 0]]", 55), ("[1e400, [0, 0, 0]]", 56)])
def test_a_handle_time_past_the_limit_of_times_is_refused_at_its_line(handle, col):
    side = "handle_left" if handle.startswith("[-") else "handle_right"
    with pytest.raises(StoryboardError) as info:  # OverflowError in the timeline before
        loads(f"""objects:
  ball: {{mesh: icosphere, tracks: {{position: {{curve: bezier}}}}}}
keyframes:
  - at: 1s
    ball: {{position: {{value: [1, 0, 0], {side}: {handle}}}}}
""", "t.yaml")
    written = handle[1:handle.index(",")]
    assert str(info.value) == (
        f"t.yaml:5:{col}: {side} time of ball.position in key frame at 1s must be within "
        f"-86400 s and 86400 s (24 hours either way, the limit of times), got "
        f"{written if written.endswith('s') else written + 's'}")

