"""The batched sampler (animator.tweening.batch) and the frame builder
(scene.build.FrameBuilder) give, bit for bit, what sampling one track at a time and
building the frame state object by object give: on random tracks (every curve, cuts,
key times a hair apart, delays, iterations, directions, clamp, bounds, Bezier
handles, eases that overshoot), at Fraction times, times within 1e-9 s of keys and
float times; and on random storyboards of parented, turning, hiding objects."""
from __future__ import annotations

import dataclasses
import math
import pickle
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import animator
from animator.scene.build import euler_matrices, quaternion_matrices
from animator.storyboard.loader import loads
from animator.tweening.batch import Batch, batchable
from animator.tweening.options import TrackOptions
from animator.tweening.track import Track


def same(a, b) -> bool:
    """Equal to the last bit: arrays by dtype, shape and bytes; floats by value (and
    NaN is NaN); everything else by type and ==."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()
    if isinstance(a, float) and isinstance(b, float):
        return (a == b and math.copysign(1, a) == math.copysign(1, b)) or (a != a and b != b)
    return type(a) is type(b) and a == b


def same_state(a, b, path: str = "state") -> list[str]:
    """Where two frame states differ (an empty list: nowhere)."""
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        if type(a) is not type(b):
            return [f"{path}: {type(a).__name__} vs {type(b).__name__}"]
        return [d for f in dataclasses.fields(a)
                for d in same_state(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")]
    if isinstance(a, tuple):
        if len(a) != len(b):
            return [f"{path}: {len(a)} vs {len(b)} items"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in same_state(x, y, f"{path}[{i}]")]
    if a is b or same(a, b):
        return []
    return [f"{path}: {a!r} vs {b!r}"]


# ------------------------------------------------------------------- random tracks
EASES = ["linear", "in-out-cubic", "out-back", "in-elastic", "out-bounce", "ease",
         "cubic-bezier(0.3, -0.4, 0.6, 1.5)", "steps(3)", "hold", "spring(1, 120, 10)"]
CURVES = ["linear", "step", "smooth", "tcb", "bezier"]
WIDTHS = {"number": 1, "vector": 3, "euler": 3, "color": 3, "quaternion": 4}


@st.composite
def key_times(draw) -> list[Fraction]:
    """Non-decreasing times from 0: equal ones are cuts, some 1e-10 s apart."""
    count = draw(st.integers(1, 5))
    times = [Fraction(0)]
    for _ in range(count - 1):
        step = draw(st.sampled_from([Fraction(0), Fraction(1, 10**10), Fraction(1, 3),
                                     Fraction(1, 2), Fraction(7, 30), Fraction(1)]))
        times.append(times[-1] + step)
    return times


@st.composite
def tracks(draw, name: str):
    kind = draw(st.sampled_from(list(WIDTHS) + ["discrete"]))
    times = draw(key_times())
    n = len(times)
    if kind == "discrete":
        values = tuple(draw(st.lists(st.booleans(), min_size=n, max_size=n)))
        curve = "linear"
    else:
        width = WIDTHS[kind]
        raw = draw(st.lists(st.lists(st.floats(-5, 5, allow_nan=False), min_size=width,
                                     max_size=width), min_size=n, max_size=n))
        values = []
        for row in raw:
            v = np.array(row, dtype=np.float64)
            if kind == "quaternion":
                v = v / np.linalg.norm(v) if np.linalg.norm(v) > 1e-3 else np.array([1.0, 0, 0, 0])
            values.append(float(v[0]) if kind == "number" else v)
        values = tuple(values)
        curve = draw(st.sampled_from(CURVES if kind != "quaternion" else
                                     ["linear", "step", "smooth", "tcb"]))
    timing = draw(st.sampled_from(["plain", "loop", "iterations"]))
    options = {"curve": curve, "clamp": draw(st.booleans()),
               "tension": draw(st.sampled_from([0.0, 0.5, -0.5])),
               "continuity": draw(st.sampled_from([0.0, 0.3])),
               "bias": draw(st.sampled_from([0.0, -0.4]))}
    if curve == "bezier":
        options["handles"] = draw(st.sampled_from(["auto-clamped", "auto", "vector"]))
        options["smoothing"] = draw(st.sampled_from(["continuous", "none"]))
    if timing == "loop":
        options["loop"] = draw(st.sampled_from(["cycle", "ping-pong"]))
        options["delay"] = draw(st.sampled_from([Fraction(0), Fraction(1, 4)]))
    elif timing == "iterations":
        options["iterations"] = draw(st.sampled_from([Fraction(2), Fraction(5, 2),
                                                      Fraction(1, 3)]))
        options["direction"] = draw(st.sampled_from(["normal", "reverse", "alternate",
                                                     "alternate-reverse"]))
        options["delay"] = draw(st.sampled_from([Fraction(0), Fraction(2, 3)]))
    bounds = draw(st.sampled_from([(None, None), (0.0, None), (-1.0, 1.0)])) \
        if kind in ("number", "color") else (None, None)
    eases = ("linear",) + tuple(draw(st.lists(st.sampled_from(EASES), min_size=n - 1,
                                              max_size=n - 1)))
    handles = None
    if curve == "bezier":
        rows = []
        for _ in range(n):
            free = draw(st.booleans())
            if free:
                offset = (draw(st.sampled_from([-0.2, -0.05])),
                          np.full(WIDTHS[kind], draw(st.floats(-2, 2))))
                rows.append(("free", "free", offset, (-offset[0], -offset[1])))
            else:
                rows.append((options["handles"], options["handles"], None, None))
        handles = tuple(rows)
    return Track(target=name, kind=kind, times=tuple(times), values=values, eases=eases,
                 options=TrackOptions(**options), bounds=bounds, handles=handles)


@st.composite
def sample_times(draw):
    """Times on keys and between them, a hair off keys, beyond the last key, as
    Fractions (located exactly) and as floats (located in float64, as value_at
    locates them)."""
    base = draw(st.sampled_from([Fraction(0), Fraction(1, 3), Fraction(1, 2), Fraction(7, 30),
                                 Fraction(5, 6), Fraction(3, 2), Fraction(13, 4), Fraction(9)]))
    nudge = draw(st.sampled_from([Fraction(0), Fraction(1, 10**10), -Fraction(1, 10**10),
                                  Fraction(1, 10**9), Fraction(3, 10**9), Fraction(1, 90)]))
    t = base + nudge
    return float(t) if draw(st.booleans()) else t


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.integers(0, 10**6), min_size=1, max_size=6).flatmap(
    lambda seeds: st.tuples(*[tracks(f"p{i}.value") for i in range(len(seeds))])),
    st.lists(sample_times(), min_size=1, max_size=4))
def test_a_batch_samples_every_track_as_value_at_does(chosen, times):
    named = {tr.target: tr for tr in chosen}
    batch = Batch.of(named)
    assert set(batch.names) == {n for n, tr in named.items() if batchable(tr)}
    for t in times:
        got = batch.values(t)
        for name in batch.names:
            want = named[name].value_at(t)
            assert same(got[name], want), (name, t, got[name], want)


def test_the_batch_covers_the_usual_tracks_and_leaves_the_rest_to_value_at():
    times, values = (Fraction(0), Fraction(1)), (np.zeros(3), np.ones(3))
    plain = Track("a.position", "vector", times, values, ("linear", "linear"))
    noisy = Track("b.position", "vector", times, values, ("linear", "linear"),
                  options=TrackOptions(noise=__import__(
                      "animator.tweening.options", fromlist=["NoiseOptions"]).NoiseOptions(
                          amplitude=(0.1,))))
    paced = Track("c.position", "vector", times + (Fraction(2),), values + (np.array(
        [2.0, 0, 0]),), ("linear",) * 3, options=TrackOptions(curve="smooth", pace="uniform"))
    direction = Track("sun.direction", "direction", times,
                      (np.array([0.0, -1, 0]), np.array([1.0, 0, 0])), ("linear",) * 2)
    assert [batchable(tr) for tr in (plain, noisy, paced, direction)] == \
        [True, False, False, False]


def test_exact_times_far_beyond_int64_take_python_integers():
    """A time with a denominator of 2**80: the integers do not fit in 64 bits, and
    the batch still locates it exactly (it is not on the key 1e-30 s away... it is:
    within 1e-9 s, so it snaps)."""
    tr = Track("a.value", "number", (Fraction(0), Fraction(1, 3), Fraction(1)),
               (0.0, 1.0, 3.0), ("linear", "in-out-cubic", "linear"))
    batch = Batch.of({"a.value": tr})
    for t in (Fraction(1, 3) + Fraction(1, 2**80), Fraction(2**79 + 1, 2**80),
              Fraction(1, 3) + Fraction(1, 10**8)):
        assert same(batch.values(t)["a.value"], tr.value_at(t))
    assert batch.values(Fraction(1, 3) - Fraction(1, 2**80))["a.value"] == 1.0  # snapped


def test_the_sampled_tracks_do_not_change_what_a_timeline_pickles():
    tl = animator.timeline(loads(CROWD, "crowd.yaml"))
    before = pickle.dumps(tl, protocol=5)
    tl.at(Fraction(1, 2))
    assert pickle.dumps(tl, protocol=5) == before
    again = pickle.loads(before)
    assert not same_state(again.at(Fraction(1, 3)), tl.at(Fraction(1, 3)))


# ------------------------------------------------------------------- rotations
def test_rotations_are_scipys_to_the_last_bit():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(7)
    angles = rng.uniform(-720, 720, (500, 3))
    angles[:50] = np.round(angles[:50] / 45) * 45  # right angles, zeros, -0.0
    angles[50:60] = -0.0
    for order in ("xyz", "zyx", "yxz", "xzy", "yzx", "zxy"):
        want = Rotation.from_euler(order, angles[:, ["xyz".index(a) for a in order]],
                                   degrees=True).as_matrix()
        assert euler_matrices(order, angles).tobytes() == want.tobytes(), order
    q = rng.normal(size=(500, 4))
    want = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()
    assert quaternion_matrices(q).tobytes() == want.tobytes()


# ------------------------------------------------------------------- storyboards
CROWD = """
output: {fps: 30, duration: 2s}
materials:
  white: {color: white}
  glow: {color: "#ff8000"}
objects:
  group: {mesh: none}
""" + "".join(
    f"  b{i}: {{mesh: box, material: {'glow' if i % 3 == 0 else 'white'}, parent: group, "
    f"position: [{i % 5 - 2}, {i // 5 - 2}, 0]}}\n" for i in range(25)) + """
keyframes:
  - at: 1s
    ease: in-out-cubic
    group: {rotation: [0, 0, 90]}
    glow: {color: "#0080ff"}
""" + "".join(f"    b{i}: {{position: [{i % 5 - 2}, {i // 5 - 2}, {0.1 * i}], "
              f"scale: {1 + 0.01 * i}}}\n" for i in range(25)) + """
  - at: 1.5s
    b3: {visible: false}
    b4: {scale: 0}
"""


#: track options on a position: loops, iterations, directions, delays, noise
TRACK_TIMING = ["", ", loop: cycle", ", loop: ping-pong, delay: 0.25s",
                ", iterations: 2.5, direction: alternate-reverse",
                ", iterations: 2, direction: reverse, delay: 0.4s",
                ", noise: {amplitude: [0.3, 0.2, 0.1], frequency: 2, seed: 5}",
                ", loop: cycle, noise: {amplitude: 0.2, octaves: 2}"]


@st.composite
def storyboards(draw) -> str:
    """Objects under parents (some empties), turning in their own rotation orders or by
    quaternions, scaled, hidden, aimed at each other or along their paths, looping,
    delayed, shaking, staggered, with keyed materials and lights and a camera that
    follows an object, on every curve."""
    count = draw(st.integers(1, 6))
    lines = ["output: {fps: 24, duration: 3s}", "lights:",
             "  sun: {type: directional, direction: [1, -1, -1]}",
             "materials:", "  m: {color: white}", "  n: {color: '#336699', specular: 0.4}",
             "objects:"]
    keyed: list[list[str]] = [[], [], []]
    for i in range(count):
        parts = [f"mesh: {draw(st.sampled_from(['box', 'icosphere', 'none']))}"]
        if parts[0] != "mesh: none":
            parts.append(f"material: {draw(st.sampled_from(['m', 'n']))}")
        if i and draw(st.booleans()):
            parts.append(f"parent: o{draw(st.integers(0, i - 1))}")
        oriented = draw(st.booleans())
        if oriented:
            parts.append("orientation: {quaternion: [1, 0, 0, 0]}")
        else:
            parts.append(f"rotation_order: {draw(st.sampled_from(['xyz', 'zyx', 'yxz']))}")
        aimed = not oriented and draw(st.integers(0, 3)) == 0
        if aimed and i and draw(st.booleans()):
            parts.append(f"aim: {{at: o{draw(st.integers(0, i - 1))}}}")
        elif aimed:
            parts.append(f"aim: {{along: path, axis: {draw(st.sampled_from(['-z', 'x']))}}}")
        curve = draw(st.sampled_from(CURVES))
        option = draw(st.sampled_from(TRACK_TIMING))
        parts.append(f"tracks: {{position: {{curve: {curve}{option}}}}}")
        lines.append(f"  o{i}: {{{', '.join(parts)}}}")
        for k in range(3):
            props = [f"position: [{draw(st.integers(-3, 3))}, {draw(st.integers(-3, 3))}, "
                     f"{draw(st.integers(-3, 3))}]"]
            if not aimed:
                if oriented:
                    props.append(f"orientation: {{axis: [{draw(st.integers(-2, 2))}, 1, "
                                 f"{draw(st.integers(-2, 2))}], angle: "
                                 f"{draw(st.integers(-170, 170))}}}")
                else:
                    props.append(f"rotation: [{draw(st.integers(-180, 180))}, "
                                 f"{draw(st.integers(-180, 180))}, 0]")
            if draw(st.booleans()):
                props.append(f"scale: {draw(st.sampled_from(['0.5', '2', '[1, 0, 1]']))}")
            if draw(st.integers(0, 4)) == 0:
                props.append(f"visible: {draw(st.sampled_from(['true', 'false']))}")
            ease = draw(st.sampled_from(EASES[:6]))
            keyed[k].append(f"    o{i}: {{{', '.join(props)}, ease: {ease}}}")
    if draw(st.booleans()):  # the camera follows an object, or shakes
        lines.append(f"camera: {{position: [0, 2, 12], look_at: o{draw(st.integers(0, count - 1))}}}")
    elif draw(st.booleans()):
        lines.append("camera: {position: [0, 2, 12], tracks: {position: {noise: "
                     "{amplitude: [0.2, 0.1, 0], frequency: 1.5, seed: 3, octaves: 2}}}}")
    staggered = draw(st.booleans())
    if staggered:
        lines.append(f"groups: {{all: [{', '.join(f'o{i}' for i in range(count))}]}}")
    lines.append("keyframes:")
    for k, at in enumerate(("0.5s", "1.25s", "2.5s")):
        lines.append(f"  - at: {at}")
        lines.extend(keyed[k])
        if staggered and k == 1:
            stagger = draw(st.sampled_from(["0.1s", "{amount: 0.6s, from: center}",
                                            "{each: 0.05s, from: random, seed: 4}"]))
            lines.append(f"    all: {{scale: 1.5, ease: out-back, stagger: {stagger}}}")
        if draw(st.booleans()):
            lines.append(f"    n: {{color: '#{draw(st.integers(0, 0xffffff)):06x}'}}")
        if draw(st.booleans()):
            lines.append(f"    sun: {{intensity: {draw(st.integers(0, 3))}}}")
    return "\n".join(lines) + "\n"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(storyboards(), st.lists(st.sampled_from(
    [0, Fraction(1, 24), Fraction(1, 2), Fraction(5, 6), Fraction(5, 4), 1.3, 2.5, 3,
     1.25 + 1e-10, Fraction(1, 2) - Fraction(1, 10**10), 2.9]),
    min_size=1, max_size=3))
def test_a_frame_state_is_what_the_one_by_one_path_builds(text, times):
    tl = animator.timeline(loads(text, "random.yaml"))
    reference = every_transform_track_moves_everything(animator.timeline(loads(text, "random.yaml")))
    for t in times:
        assert not same_state(tl.at(t), reference.at_one_by_one(t)), text


def every_transform_track_moves_everything(tl):
    """The timeline with its aims along paths sampling every object's transform tracks,
    as they did before they sampled only those that move the aimed object."""
    every = tuple(tl.scene.transform_tracks)
    tl.__dict__["_moved_by"] = {name: every for name in
                                {n.partition(".")[0] for n in tl.base}}
    return tl


def test_the_crowd_frame_state_is_what_the_one_by_one_path_builds():
    tl = animator.timeline(loads(CROWD, "crowd.yaml"))
    for i in range(tl.frame_count):
        t = tl.frame_time(i)
        assert not same_state(tl.at(t), tl.at_one_by_one(t)), t
    # and the comparison sees a difference where there is one
    assert same_state(tl.at(Fraction(1, 2)), tl.at_one_by_one(Fraction(16, 30)))
    hidden = tl.at(Fraction(3, 2))
    assert "b3" not in [o.name for o in hidden.objects]
    assert "b4" not in [o.name for o in hidden.objects]


@pytest.mark.parametrize("name", ["stagger", "bounce", "motion", "orbit", "lecture",
                                  "shadows"])
def test_the_shipped_storyboards_sample_as_the_one_by_one_path(name):
    from pathlib import Path

    sb = animator.load(Path(__file__).resolve().parents[1] / "storyboards" / f"{name}.yaml")
    tl = animator.timeline(sb)
    for i in range(0, tl.frame_count, 7):
        t = tl.frame_time(i)
        assert not same_state(tl.at(t), tl.at_one_by_one(t)), (name, t)


SWITCHES = """\
render: {shadows: {map_size: 512, softness: 3}}
lights:
  sun: {direction: [0, -1, 0], shadows: true}
materials:
  clay: {color: white}
objects:
  ball: {mesh: uv_sphere, material: clay}
  floor: {mesh: plane, material: clay, position: [0, -1, 0]}
keyframes:
  - at: 0s
  - at: 1s
    ball: {cast_shadows: false}
    floor: {receive_shadows: false}
"""


def test_keyed_shadow_switches_and_the_shadow_settings_reach_every_frame():
    tl = animator.timeline(loads(SWITCHES, "switches.yaml"))
    first, last = tl.at(0), tl.at(1)
    assert (first.shadow_map_size, first.shadow_softness) == (512, 3.0)
    assert (first.object("ball").cast_shadows, first.object("floor").receive_shadows) == \
        (True, True)
    assert (last.object("ball").cast_shadows, last.object("floor").receive_shadows) == \
        (False, False)
    for t in (Fraction(0), Fraction(1, 2), Fraction(1)):
        assert not same_state(tl.at(t), tl.at_one_by_one(t)), t
