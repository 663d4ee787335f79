"""Track timing (delay, iterations, direction) against the Web Animations model's
formulas written out here, at iteration boundaries, with fractional iterations and
delays, exact and in floats; and `loop` as their shorthand."""
from __future__ import annotations

import math
from fractions import Fraction as F

import numpy as np
import pytest

import animator
from animator.errors import StoryboardError
from animator.storyboard.loader import loads
from animator.tweening.options import TrackOptions
from animator.tweening.timing import Timing
from animator.tweening.track import Track


def web_animations(t, delay, duration, iterations, direction):
    """Web Animations Level 1, 'calculating progress', fill: both, iteration start 0,
    end delay 0: the directed progress at local time t (Fractions; inf iterations)."""
    finite = iterations != math.inf
    active_duration = duration * iterations if finite else None
    if t < delay:
        active_time = F(0)  # the before phase, filled backwards
    elif finite and t - delay >= active_duration:
        active_time = active_duration  # the after phase, filled forwards
    else:
        active_time = t - delay
    overall = active_time / duration
    simple = overall - math.floor(overall)
    if simple == 0 and finite and active_time == active_duration and active_duration > 0:
        simple = F(1)
    current = math.floor(overall) - (1 if simple == 1 else 0)
    forwards = {"normal": True, "reverse": False,
                "alternate": current % 2 == 0,
                "alternate-reverse": (current + 1) % 2 == 0}[direction]
    return simple if forwards else 1 - simple


def ramp(**timing) -> Track:
    """value = time on the keys' clock: keys 0 -> 0 and 2 s -> 2, linear."""
    return Track(target="x.v", kind="number", times=(F(0), F(2)), values=(0.0, 2.0),
                 eases=("linear", "linear"), options=TrackOptions(**timing))


CASES = [
    dict(delay=F(0), iterations=F(1), direction="normal"),
    dict(delay=F(1, 2), iterations=F(3), direction="normal"),
    dict(delay=F(0), iterations=F(5, 2), direction="alternate"),
    dict(delay=F(3, 4), iterations=F(7, 4), direction="reverse"),
    dict(delay=F(1), iterations=F(4), direction="alternate-reverse"),
    dict(delay=F(1, 4), iterations=math.inf, direction="alternate"),
]
TIMES = sorted({F(k, 8) for k in range(0, 121)} | {F(1, 2) + 2 * k for k in range(6)}
               | {F(3, 4) + F(7, 2)} | {F(1) + 2 * k for k in range(6)})


@pytest.mark.parametrize("timing", CASES, ids=lambda c: f"{c['delay']}-{c['iterations']}-"
                                                       f"{c['direction']}")
def test_exact_times_follow_web_animations(timing):
    track = ramp(**timing)
    for t in TIMES:
        want = 2 * web_animations(t, timing["delay"], F(2), timing["iterations"],
                                  timing["direction"])
        assert track.value_at(t) == float(want), f"t = {t}"


@pytest.mark.parametrize("timing", CASES, ids=lambda c: f"{c['delay']}-{c['iterations']}-"
                                                       f"{c['direction']}")
def test_floats_agree_with_exact_times(timing):
    track = ramp(**timing)
    times = [float(t) for t in TIMES]
    floats, _ = track.evaluate(np.array(times))
    exact = [track.value_at(t) for t in TIMES]
    np.testing.assert_allclose(floats[:, 0], exact, atol=1e-9)


def test_boundaries_fractions_and_delay():
    three = ramp(delay=F(1, 2), iterations=F(3))
    assert three.value_at(F(1, 4)) == 0.0  # before the delay: where iteration 1 starts
    assert three.value_at(F(5, 2)) == 0.0  # 2.5 s: iteration 2 has just begun
    assert three.value_at(F(13, 2)) == 2.0  # the end of the last: its end value
    assert three.value_at(9) == 2.0  # and it holds
    half = ramp(iterations=F(5, 2), direction="alternate")
    assert half.value_at(F(5)) == 1.0  # ends half way into iteration 3 (forwards)
    assert half.value_at(F(20)) == 1.0
    assert half.value_at(F(2)) == 2.0 and half.value_at(F(3)) == 1.0  # back on iteration 2
    backwards = ramp(delay=F(1), direction="reverse")
    assert backwards.value_at(F(1, 2)) == 2.0  # backwards fill: where it starts, the end
    assert backwards.value_at(F(3)) == 0.0


@pytest.mark.parametrize("loop,timing", [
    ("cycle", dict(iterations=math.inf)),
    ("ping-pong", dict(iterations=math.inf, direction="alternate")),
])
def test_loop_is_the_shorthand(loop, timing):
    times = np.linspace(-1, 17, 241)
    for delay in (F(0), F(3, 10)):
        a = ramp(loop=loop, delay=delay).evaluate(times)[0]
        b = ramp(**timing, delay=delay).evaluate(times)[0]
        np.testing.assert_array_equal(a, b)
    assert ramp(loop="cycle").value_at(4) == 0.0  # a seam: iteration 3 has begun
    assert ramp(loop="ping-pong").value_at(4) == 0.0 and ramp(loop="ping-pong").value_at(2) == 2.0


def test_timing_helper_reports_the_iteration():
    timing = Timing(delay=F(1), iterations=F(3), direction="alternate")
    assert timing.phase(F(7, 2), F(2)) == (F(3, 4), 1, True)
    assert timing.phase(F(7), F(2)) == (F(1), 2, False)  # the very end: iteration 3


def test_in_a_storyboard_and_its_errors():
    sb = loads("""
objects:
  ball:
    mesh: box
    tracks:
      position: {delay: 0.5s, iterations: infinite, direction: alternate-reverse}
keyframes:
  - at: 1s
    ball: {position: [1, 0, 0]}
  - at: 3s
""", "t.yaml")
    tl = animator.timeline(sb)
    assert tl.value("ball.position", 0.25)[0] == 1.0  # backwards fill of a reversed start
    assert tl.value("ball.position", 1.0)[0] == 0.5
    assert tl.value("ball.position", 2.0)[0] == 0.5  # forwards again
    for bad, col, message in [
        ("{loop: cycle, iterations: 2}", 31, "has both loop (line 5) and iterations"),
        ("{iterations: 0}", 30, "iterations must be a number greater than 0"),
        ("{iterations: forever}", 30, "or infinite, got 'forever'"),
        # a float of a 1000-digit count overflowed: OverflowError, exit 1
        ("{iterations: 1e999}", 30, "iterations must be a number greater than 0 (2.5 plays "
                                    "two and a half times) and at most 1,000,000,000, or "
                                    "infinite, got 1e999"),
        ("{direction: backwards}", 29, "must be one of 'normal', 'reverse', 'alternate' "
                                       "or 'alternate-reverse'"),
        ("{delay: -1s}", 25, "must not be negative"),
    ]:
        with pytest.raises(StoryboardError) as info:
            loads(f"objects:\n  ball:\n    mesh: box\n    tracks:\n      position: {bad}\n",
                  "t.yaml")
        assert str(info.value).startswith(f"t.yaml:5:{col}:") and message in str(info.value)
