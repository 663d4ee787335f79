"""animator.easing against the published definitions.

References used here, written independently of the module:
* Robert Penner's easing equations, transcribed from his ActionScript (t, b, c, d)
  into plain scalar Python (PENNER_REFERENCE below);
* CSS Easing Functions Level 1/2: the keyword control points, the step algorithm
  and the linear() examples of https://www.w3.org/TR/css-easing-2/, with cubic
  Béziers solved exactly in rational arithmetic (Fraction bisection);
* the spring's ODE m x'' + c x' + k (x - 1) = 0 integrated numerically (scipy).
"""
from __future__ import annotations

import math
import pickle
import warnings
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from animator import easing
from animator.errors import StoryboardWarning


# --------------------------------------------------------------------------- #
# Penner's equations, as he published them (t, b, c, d [, s | a, p])
# --------------------------------------------------------------------------- #
def _out_bounce(t, b, c, d):
    t /= d
    if t < 1 / 2.75:
        return c * (7.5625 * t * t) + b
    if t < 2 / 2.75:
        t -= 1.5 / 2.75
        return c * (7.5625 * t * t + 0.75) + b
    if t < 2.5 / 2.75:
        t -= 2.25 / 2.75
        return c * (7.5625 * t * t + 0.9375) + b
    t -= 2.625 / 2.75
    return c * (7.5625 * t * t + 0.984375) + b


def _in_bounce(t, b, c, d):
    return c - _out_bounce(d - t, 0, c, d) + b


def _in_out_bounce(t, b, c, d):
    if t < d / 2:
        return _in_bounce(t * 2, 0, c, d) * 0.5 + b
    return _out_bounce(t * 2 - d, 0, c, d) * 0.5 + c * 0.5 + b


def _elastic_as(a, p, c):
    if not a or a < abs(c):
        return c, p / 4
    return a, p / (2 * math.pi) * math.asin(c / a)


def _in_elastic(t, b, c, d, a=None, p=None):
    if t == 0:
        return b
    t /= d
    if t == 1:
        return b + c
    p = p or d * 0.3
    a, s = _elastic_as(a, p, c)
    t -= 1
    return -(a * 2 ** (10 * t) * math.sin((t * d - s) * (2 * math.pi) / p)) + b


def _out_elastic(t, b, c, d, a=None, p=None):
    if t == 0:
        return b
    t /= d
    if t == 1:
        return b + c
    p = p or d * 0.3
    a, s = _elastic_as(a, p, c)
    return a * 2 ** (-10 * t) * math.sin((t * d - s) * (2 * math.pi) / p) + c + b


def _in_out_elastic(t, b, c, d, a=None, p=None):
    if t == 0:
        return b
    t /= d / 2
    if t == 2:
        return b + c
    p = p or d * (0.3 * 1.5)
    a, s = _elastic_as(a, p, c)
    if t < 1:
        t -= 1
        return -0.5 * (a * 2 ** (10 * t) * math.sin((t * d - s) * (2 * math.pi) / p)) + b
    t -= 1
    return a * 2 ** (-10 * t) * math.sin((t * d - s) * (2 * math.pi) / p) * 0.5 + c + b


def _in_out(first, second):
    """Penner's `if ((t /= d / 2) < 1) return first; return second` (t already halved)."""
    return lambda t, b, c, d: first(t / (d / 2), b, c) if t / (d / 2) < 1 else second(t / (d / 2), b, c)


S = 1.70158
PENNER_REFERENCE = {
    "in-quad": lambda t, b, c, d: c * (t / d) * (t / d) + b,
    "out-quad": lambda t, b, c, d: -c * (t / d) * (t / d - 2) + b,
    "in-out-quad": _in_out(lambda t, b, c: c / 2 * t * t + b,
                           lambda t, b, c: -c / 2 * ((t - 1) * (t - 1 - 2) - 1) + b),
    "in-cubic": lambda t, b, c, d: c * (t / d) ** 3 + b,
    "out-cubic": lambda t, b, c, d: c * ((t / d - 1) ** 3 + 1) + b,
    "in-out-cubic": _in_out(lambda t, b, c: c / 2 * t ** 3 + b,
                            lambda t, b, c: c / 2 * ((t - 2) ** 3 + 2) + b),
    "in-quart": lambda t, b, c, d: c * (t / d) ** 4 + b,
    "out-quart": lambda t, b, c, d: -c * ((t / d - 1) ** 4 - 1) + b,
    "in-out-quart": _in_out(lambda t, b, c: c / 2 * t ** 4 + b,
                            lambda t, b, c: -c / 2 * ((t - 2) ** 4 - 2) + b),
    "in-quint": lambda t, b, c, d: c * (t / d) ** 5 + b,
    "out-quint": lambda t, b, c, d: c * ((t / d - 1) ** 5 + 1) + b,
    "in-out-quint": _in_out(lambda t, b, c: c / 2 * t ** 5 + b,
                            lambda t, b, c: c / 2 * ((t - 2) ** 5 + 2) + b),
    "in-sine": lambda t, b, c, d: -c * math.cos(t / d * (math.pi / 2)) + c + b,
    "out-sine": lambda t, b, c, d: c * math.sin(t / d * (math.pi / 2)) + b,
    "in-out-sine": lambda t, b, c, d: -c / 2 * (math.cos(math.pi * t / d) - 1) + b,
    "in-expo": lambda t, b, c, d: b if t == 0 else c * 2 ** (10 * (t / d - 1)) + b,
    "out-expo": lambda t, b, c, d: b + c if t == d else c * (-(2 ** (-10 * t / d)) + 1) + b,
    "in-out-expo": lambda t, b, c, d: (
        b if t == 0 else b + c if t == d else
        c / 2 * 2 ** (10 * (2 * t / d - 1)) + b if 2 * t / d < 1 else
        c / 2 * (-(2 ** (-10 * (2 * t / d - 1))) + 2) + b
    ),
    "in-circ": lambda t, b, c, d: -c * (math.sqrt(1 - (t / d) ** 2) - 1) + b,
    "out-circ": lambda t, b, c, d: c * math.sqrt(1 - (t / d - 1) ** 2) + b,
    "in-out-circ": _in_out(lambda t, b, c: -c / 2 * (math.sqrt(1 - t * t) - 1) + b,
                           lambda t, b, c: c / 2 * (math.sqrt(1 - (t - 2) ** 2) + 1) + b),
    "in-back": lambda t, b, c, d, s=S: c * (t / d) ** 2 * ((s + 1) * (t / d) - s) + b,
    "out-back": lambda t, b, c, d, s=S: c * ((t / d - 1) ** 2 * ((s + 1) * (t / d - 1) + s) + 1) + b,
    "in-out-back": lambda t, b, c, d, s=S: (
        c / 2 * ((2 * t / d) ** 2 * ((s * 1.525 + 1) * (2 * t / d) - s * 1.525)) + b
        if 2 * t / d < 1 else
        c / 2 * ((2 * t / d - 2) ** 2 * ((s * 1.525 + 1) * (2 * t / d - 2) + s * 1.525) + 2) + b
    ),
    "in-elastic": _in_elastic,
    "out-elastic": _out_elastic,
    "in-out-elastic": _in_out_elastic,
    "in-bounce": _in_bounce,
    "out-bounce": _out_bounce,
    "in-out-bounce": _in_out_bounce,
}
PENNER_NAMES = sorted(PENNER_REFERENCE)
INTERIOR = [0.001, 0.05, 0.1, 0.2, 0.25, 0.3, 0.3636, 0.45, 0.4999, 0.5, 0.5001, 0.6, 0.7,
            0.75, 0.8, 0.9, 0.95, 0.999]


def test_the_contract_lists_thirty_penner_eases():
    assert len(PENNER_NAMES) == 30


@pytest.mark.parametrize("name", PENNER_NAMES)
def test_penner_equals_penners_equations(name):
    f = easing.get(name)
    for p in INTERIOR:
        assert f(p) == pytest.approx(PENNER_REFERENCE[name](p, 0.0, 1.0, 1.0), rel=1e-12, abs=1e-14)


@pytest.mark.parametrize("spec, name, params", [
    ("out-back(2.5)", "out-back", (2.5,)),
    ("in-back(0)", "in-back", (0.0,)),
    ("in-out-back(3)", "in-out-back", (3.0,)),
    ("in-elastic(1.5, 0.25)", "in-elastic", (1.5, 0.25)),
    ("out-elastic(2, 0.4)", "out-elastic", (2.0, 0.4)),
    ("out-elastic(1)", "out-elastic", (1.0, 0.3)),
    ("in-out-elastic(1.2, 0.5)", "in-out-elastic", (1.2, 0.5)),
    ("in-out-elastic( 1 ,0.45 )", "in-out-elastic", (1.0, 0.45)),
])
def test_penner_parameters(spec, name, params):
    f = easing.get(spec)
    for p in INTERIOR:
        expected = PENNER_REFERENCE[name](p, 0.0, 1.0, 1.0, *params)
        assert f(p) == pytest.approx(expected, rel=1e-12, abs=1e-14)


def test_penner_known_values():
    assert easing.get("in-out-cubic")(0.25) == 0.0625
    assert easing.get("in-quad")(0.5) == 0.25
    assert easing.get("out-quad")(0.5) == 0.75
    assert easing.get("in-expo")(0.5) == 2.0 ** -5
    assert easing.get("in-out-expo")(0.25) == 2.0 ** -6
    assert easing.get("in-sine")(0.5) == pytest.approx(1 - math.sqrt(0.5), abs=1e-15)
    assert easing.get("out-circ")(0.5) == pytest.approx(math.sqrt(0.75), abs=1e-15)
    # out-bounce by hand from Penner's parabolas (7.5625 = 2.75^2):
    bounce = easing.get("out-bounce")
    assert bounce(0.2) == pytest.approx(7.5625 * 0.04, abs=1e-15)  # first arc
    assert bounce(0.5) == pytest.approx(0.765625, abs=1e-15)  # (0.125/2.75)^2 k + 0.75
    assert bounce(0.8) == pytest.approx(0.94, abs=1e-15)  # (0.05/2.75)^2 k + 0.9375
    assert bounce(0.95) == pytest.approx(0.98453125, abs=1e-15)  # (0.0125/2.75)^2 k + 0.984375
    assert bounce(1 / 2.75) == pytest.approx(1.0, abs=1e-15)  # the first landing


def test_out_back_overshoot():
    # max of (t-1)^2 ((s+1)(t-1) + s) + 1 is at t - 1 = -2s / (3(s+1)): 1 + 4 s^3 / (27 (s+1)^2)
    s = 1.70158
    peak = easing.get("out-back")(np.linspace(0.0, 1.0, 200001)).max()
    assert peak == pytest.approx(1 + 4 * s ** 3 / (27 * (s + 1) ** 2), abs=1e-9)
    assert peak == pytest.approx(1.1, abs=1e-4)  # Penner's "10 % overshoot" (the brief's 1.0998)
    assert easing.get("in-back")(0.5) == pytest.approx(0.25 * (2.70158 * 0.5 - 1.70158), abs=1e-15)


def test_expo_ends_exact():
    for name in ("in-expo", "out-expo", "in-out-expo"):
        f = easing.get(name)
        assert f(0.0) == 0.0 and f(1.0) == 1.0
    assert easing.get("in-expo")(1e-9) == pytest.approx(2.0 ** -10, rel=1e-7)  # Penner's jump


def test_linear_and_hold():
    lin, hold = easing.get("linear"), easing.get("hold")
    p = np.array([0.0, 0.3, 0.999999, 1.0])
    assert np.array_equal(lin(p), p)
    assert np.array_equal(hold(p), [0.0, 0.0, 0.0, 1.0])
    assert hold(1.0) == 1.0 and hold(0.5) == 0.0


# --------------------------------------------------------------------------- #
# CSS cubic Béziers, against an exact rational solve
# --------------------------------------------------------------------------- #
def exact_bezier(x1, y1, x2, y2, x, bits=64):
    """y at x by bisection on t in exact rational arithmetic (t to 2**-bits)."""
    x1, y1, x2, y2, x = (Fraction(v) for v in (x1, y1, x2, y2, x))

    def bernstein(a, b, t):
        return 3 * (1 - t) ** 2 * t * a + 3 * (1 - t) * t * t * b + t ** 3

    lo, hi = Fraction(0), Fraction(1)
    for _ in range(bits):
        mid = (lo + hi) / 2
        if bernstein(x1, x2, mid) < x:
            lo = mid
        else:
            hi = mid
    return float(bernstein(y1, y2, (lo + hi) / 2))


def test_ease_at_half():
    value = easing.get("ease")(0.5)
    assert value == pytest.approx(exact_bezier(0.25, 0.1, 0.25, 1, 0.5), abs=1e-12)
    # the brief quotes 0.8024033877399112; the exact solve gives 0.80240338758485...
    assert value == pytest.approx(0.8024033877399112, abs=1e-9)
    assert easing.get("ease-in-out")(0.5) == 0.5


@pytest.mark.parametrize("keyword, points", [
    ("ease", (0.25, 0.1, 0.25, 1)),
    ("ease-in", (0.42, 0, 1, 1)),
    ("ease-out", (0, 0, 0.58, 1)),
    ("ease-in-out", (0.42, 0, 0.58, 1)),
])
def test_css_keywords(keyword, points):
    f = easing.get(keyword)
    assert f == easing.get(f"cubic-bezier({', '.join(map(str, points))})")
    for x in (0.01, 0.1, 0.37, 0.5, 0.8, 0.99, 1 - 1e-12):
        assert f(x) == pytest.approx(exact_bezier(*points, x), abs=1e-12)


def test_bezier_with_a_vertical_end_is_still_accurate():
    # x2 = 1, y2 = 0.5: dy/dx grows without bound at the end (10^7 at 1 - 2^-52), so
    # a float x is itself uncertain in y. The answer must be the exact y of an input
    # within 16 ulps of x (a solver stopping at |x(t) - x| < 1e-14 is off by ~1e-8).
    points = (0.5, 0.0, 1.0, 0.5)
    f = easing.get("cubic-bezier(0.5, 0, 1, 0.5)")
    for x in (0.9, 1 - 1e-6, 1 - 1e-9, 1 - 1e-12, 1 - 2 ** -52):
        wiggle = 16 * float(np.spacing(x))
        low = exact_bezier(*points, x - wiggle, bits=90)
        high = exact_bezier(*points, x + wiggle, bits=90)
        assert low - 1e-16 <= f(x) <= high + 1e-16


def test_bezier_extrapolates_along_the_end_tangents():
    f = easing.get("cubic-bezier(0.5, 2, 1, 1)")
    assert f(-1.0) == pytest.approx(-4.0)  # through P0 and P1: slope 2 / 0.5
    assert f(2.0) == pytest.approx(-1.0)  # x2 = 1: through P1 and P3, slope (1-2)/(1-0.5)
    g = easing.get("cubic-bezier(0, 0, 0.5, 3)")
    assert g(-0.5) == pytest.approx(-3.0)  # x1 = 0: through P2, slope 3 / 0.5
    assert g(1.5) == pytest.approx(1 - 2.0)  # through P2 and P3: slope (1-3)/(1-0.5)
    h = easing.get("cubic-bezier(0, 0.5, 0, 0.5)")
    assert h(-1.0) == 0.0  # both x are 0: flat at 0
    k = easing.get("cubic-bezier(1, 0.5, 1, 0.5)")
    assert k(3.0) == 1.0  # both x are 1: flat at 1


# --------------------------------------------------------------------------- #
# CSS steps
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize("spec, at, expected", [
    ("steps(4, jump-end)", [0, 0.25, 0.49, 1], [0, 0.25, 0.25, 1]),
    ("steps(4)", [0, 0.25, 0.49, 0.99, 1], [0, 0.25, 0.25, 0.75, 1]),
    ("steps(4, end)", [0, 0.5, 1], [0, 0.5, 1]),
    # jump-start: the first rise is at 0, so p = 0 already shows 1/n
    ("steps(4, jump-start)", [0, 0.1, 0.5, 0.99, 1], [0.25, 0.25, 0.75, 1, 1]),
    ("steps(4, start)", [0, 0.5, 1], [0.25, 0.75, 1]),
    # jump-none: n - 1 jumps, all inside (0, 1)
    ("steps(5, jump-none)", [0, 0.19, 0.2, 0.5, 0.8, 1], [0, 0, 0.25, 0.5, 1, 1]),
    ("steps(2, jump-none)", [0, 0.49, 0.5, 1], [0, 0, 1, 1]),
    # jump-both: n + 1 levels, a rise at 0 and another at 1
    ("steps(3, jump-both)", [0, 0.3, 1 / 3, 0.5, 0.99, 1], [0.25, 0.25, 0.5, 0.5, 0.75, 1]),
    ("step-start", [0, 0.5, 1], [1, 1, 1]),
    ("step-end", [0, 0.999, 1], [0, 0, 1]),
    # outside [0, 1] the algorithm's clamps (steps 4 and 6) do not apply
    ("steps(4, jump-end)", [1.5, -0.1], [1.5, -0.25]),
    ("steps(4, jump-start)", [-0.1, -0.3], [0, -0.25]),
])
def test_steps_follow_the_css_algorithm(spec, at, expected):
    f = easing.get(spec)
    assert f(np.array(at, dtype=float)).tolist() == pytest.approx(expected, abs=1e-15)
    assert [f(float(p)) for p in at] == pytest.approx(expected, abs=1e-15)


def test_step_keywords_are_steps():
    assert easing.get("step-start") == easing.get("steps(1, jump-start)") == easing.get("steps(1, start)")
    assert easing.get("step-end") == easing.get("steps(1)") == easing.get("steps(1, end)")


# --------------------------------------------------------------------------- #
# CSS linear()
# --------------------------------------------------------------------------- #
def test_linear_function_spec_examples():
    f = easing.get("linear(0, 0.25 75%, 1)")  # 75 % of the time to reach 0.25
    assert f(0.5) == pytest.approx(0.25 * 0.5 / 0.75, abs=1e-15)
    assert f(0.875) == pytest.approx(0.625, abs=1e-15)
    assert f(0.75) == 0.25 and f(0.0) == 0.0 and f(1.0) == 1.0

    # two percentages make two points with one output
    double = easing.get("linear(0, 0.25 25% 75%, 1)")
    assert double == easing.get("linear(0, 0.25 25%, 0.25 75%, 1)")
    assert double(0.5) == 0.25
    # outside the points the nearest two keep their line
    assert double(-0.1) == pytest.approx(-0.1)  # (0, 0)-(0.25, 0.25)
    assert double(1.1) == pytest.approx(1.3)  # (0.75, 0.25)-(1, 1)
    # ... unless they share an input: "1 100% 100%" outputs 1 from there on
    assert easing.get("linear(0, 0.5, 1 100% 100%)")(1.5) == 1.0

    # the serialisation examples of the spec: positions filled in and never decreasing
    assert easing.get("linear(0, 0.25, 1)").inputs == (0.0, 0.5, 1.0)
    assert easing.get("linear(0 20%, 0.5 10%, 1)").inputs == (0.2, 0.2, 1.0)
    assert easing.get("linear(0, 0.25 25% 75%, 1)").inputs == (0.0, 0.25, 0.75, 1.0)
    # runs without positions are spaced evenly between their neighbours
    run = easing.get("linear(0, 0.25, 0.5, 0.75 80%, 1)").inputs
    assert run == pytest.approx((0.0, 0.8 / 3, 1.6 / 3, 0.8, 1.0))
    # percentages may come first
    assert easing.get("linear(0, 75% 0.25, 1)") == f


def test_linear_function_equal_positions():
    f = easing.get("linear(0, 0.6 50%, 0.4 50%, 1)")  # a jump at 50 %
    assert f(0.5) == 0.4  # the last point with that input
    assert f(0.49) == pytest.approx(0.6 * 0.98)
    assert f(0.51) == pytest.approx(0.4 + 0.01 * (1 - 0.4) / 0.5)
    start = easing.get("linear(0 0%, 1 0%, 1)")
    assert start(0.0) == 1.0 and start(-0.5) == 0.0  # below a jump at the start: its first output
    late = easing.get("linear(0 20%, 1 20%, 1)")  # the same inside [0, 1] (current draft's text;
    assert late(0.1) == 0.0 and late(0.2) == 1.0  # the text before #8933 gave 1 at 0.1)
    assert easing.get("linear(0.5 50%)")(np.array([0.0, 1.0])).tolist() == [0.5, 0.5]  # one stop


# --------------------------------------------------------------------------- #
# Springs, against the ODE
# --------------------------------------------------------------------------- #
def ode_spring(m, k, c, v, times):
    sol = solve_ivp(lambda t, s: [s[1], (-k * (s[0] - 1) - c * s[1]) / m], (0, max(times)),
                    [0.0, v], method="DOP853", rtol=1e-12, atol=1e-13, dense_output=True)
    return sol.sol(times)[0]


@pytest.mark.parametrize("m, k, c, v", [
    (1, 100, 10, 0),  # under-damped (the default)
    (1, 100, 20, 0),  # critically damped
    (1, 100, 30, 0),  # over-damped
    (2, 300, 4, -3),  # light damping, starting away from the target
    (1, 100, 19.9999, 5),  # next to critical, both sides
    (1, 100, 20.0001, 5),
    (0.5, 50, 40, 2),  # heavily over-damped
])
def test_spring_is_the_damped_oscillator(m, k, c, v):
    duration = 1.7
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StoryboardWarning)
        f = easing.get(f"spring({m}, {k}, {c}, {v})", duration)
    p = np.linspace(0.0, 0.999, 300)
    np.testing.assert_allclose(f(p), ode_spring(m, k, c, v, p * duration), atol=2e-9)
    assert f(0.0) == 0.0 and f(1.0) == 1.0


def test_spring_defaults_and_prefixes():
    assert easing.get("spring") == easing.get("spring()") == easing.get("spring(1, 100, 10, 0)")
    assert easing.get("spring(1, 100)") == easing.get("spring(1, 100, 10, 0)")
    with pytest.warns(StoryboardWarning):  # heavier: it takes 1.6 s to settle
        assert easing.get("spring(2)") == easing.get("spring(2, 100, 10, 0)")


def test_spring_runs_in_real_time():
    p = np.linspace(0.0, 0.99, 100)
    with pytest.warns(StoryboardWarning):
        short = easing.get("spring", 0.5)
    long = easing.get("spring", 1.0)
    assert np.array_equal(short(p), long(p * 0.5))  # tau = p * 0.5 s in both
    assert short(1.0) == 1.0 and long(1.0) == 1.0  # snapped on arrival


def test_spring_warns_when_unsettled():
    with pytest.warns(StoryboardWarning) as record:
        f = easing.get("spring(1, 100, 10, 0)", 0.5)
    assert len(record) == 1
    message = str(record[0].message)
    assert "spring(1, 100, 10, 0)" in message and "0.5 s" in message
    # the settling time it names: last time |x - 1| > 1 %, read off the ODE
    tau = np.linspace(0.0, 3.0, 300001)
    settle = tau[np.flatnonzero(np.abs(ode_spring(1, 100, 10, 0, tau) - 1) > 0.01)[-1]]
    assert f.settling_time() == pytest.approx(settle, abs=1e-4)
    assert f"needs {f.settling_time():.3g} s to settle" in message
    with pytest.warns(StoryboardWarning):  # once per get(), every get()
        easing.get("spring(1, 100, 10, 0)", 0.5)
    with pytest.warns(StoryboardWarning, match="never settles"):
        easing.get("spring(1, 100, 0)", 1.0)


def test_spring_settled_does_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        easing.get("spring", 1.0)  # |x(1 s) - 1| is about 0.002
        easing.get("spring(1, 100, 20)", 0.7)
        easing.get("spring", 0.0)  # a cut: nothing moves


def test_critical_spring_settling_time():
    # x = 1 - (1 + 10 tau) e^(-10 tau); settled when (1 + u) e^(-u) = 0.01, u = 10 tau
    lo, hi = 1.0, 20.0
    for _ in range(100):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if (1 + mid) * math.exp(-mid) > 0.01 else (lo, mid)
    assert easing.get("spring(1, 100, 20)").settling_time() == pytest.approx(lo / 10, rel=1e-9)


# --------------------------------------------------------------------------- #
# Bad specs
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize("spec, message", [
    ("in-out-cubc", "unknown ease 'in-out-cubc'; did you mean 'in-out-cubic'?"),
    ("out-bouncy", "did you mean 'out-bounce'?"),
    ("cubic-bezer(0, 0, 1, 1)", "unknown ease 'cubic-bezer'; did you mean 'cubic-bezier'?"),
    ("In-Out-Cubic", "names are lowercase: did you mean 'in-out-cubic'?"),
    ("easeInOutCubic", "did you mean 'in-out-cubic'?"),
    ("cubic", "needs a direction: 'in-cubic', 'out-cubic' or 'in-out-cubic'"),
    ("", "empty ease"),
    ("cubic-bezier(1.5, 0, 1, 1)", "cubic-bezier x1 must be in [0, 1], got 1.5"),
    ("cubic-bezier(0, 0, -0.1, 1)", "cubic-bezier x2 must be in [0, 1], got -0.1"),
    ("cubic-bezier(0, 0, 1)", "cubic-bezier() needs 4 numbers (x1, y1, x2, y2), got 3"),
    ("cubic-bezier", "cubic-bezier() needs 4 numbers (x1, y1, x2, y2), got none"),
    ("cubic-bezier(0, a, 1, 1)", "cubic-bezier y1 must be a number, got 'a'"),
    ("cubic-bezier(0, 0, 1, 1", "missing its closing ')'"),
    ("steps(0)", "steps() needs a positive integer step count, got 0"),
    ("steps(2.5)", "steps() needs a positive integer step count, got 2.5"),
    ("steps(1, jump-none)", "steps(n, jump-none) needs a step count of at least 2, got 1"),
    ("steps(3, jump-ends)", "did you mean 'jump-end'?"),
    ("steps", "steps() needs a step count"),
    ("out-back(1, 2)", "out-back takes at most 1 parameter (the overshoot), got 2"),
    ("out-back(-1)", "out-back overshoot must be >= 0"),
    ("out-elastic(1, 2, 3)", "out-elastic takes at most 2 parameters (amplitude, period), got 3"),
    ("out-elastic(0.5)", "out-elastic amplitude must be >= 1"),
    ("in-elastic(1, 0)", "in-elastic period must be > 0"),
    ("in-quad(2)", "in-quad takes no parameters, got 1"),
    ("ease(1)", "ease takes no parameters, got 1"),
    ("linear()", "linear() needs at least one stop"),
    ("linear(0, 25% 50% 75% 1)", "must be an output number with up to two input percentages"),
    ("linear(0, 1 2)", "must be an output number with up to two input percentages"),
    ("spring(1, 2, 3, 4, 5)", "spring takes at most 4 parameters (mass, stiffness, damping, velocity), got 5"),
    ("spring(0)", "spring mass must be > 0, got 0"),
    ("spring(1, 100, -1)", "spring damping must be >= 0, got -1"),
    # past these its exponentials overflowed: NaN, or values that overflowed the property
    ("spring(1, 100, 10, 1e308)",
     "spring velocity must be within -1e6 to 1e6 (beyond it the spring's arithmetic "
     "overflows), got 1e+308"),
    ("spring(1, 1, 1e300)", "spring damping must be within 0 to 1e6"),
    ("spring(1e-9)", "spring mass must be within 1e-6 to 1e6"),
    ("spring(1, 1e7)", "spring stiffness must be within 1e-6 to 1e6"),
    ("out-back(inf)", "out-back overshoot must be a number, got 'inf'"),
])
def test_bad_specs_say_what_is_wrong(spec, message):
    with pytest.raises(ValueError) as error:
        easing.get(spec)
    assert message in str(error.value)
    assert "\n" not in str(error.value)


def test_bad_arguments():
    with pytest.raises(ValueError, match="written as text"):
        easing.get(1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="duration"):
        easing.get("spring", -1.0)


def test_whitespace_inside_parentheses():
    assert easing.get("cubic-bezier( 0.25 ,0.1,  0.25 , 1 )") == easing.get("ease")
    assert easing.get("steps( 4 , jump-start )") == easing.get("steps(4, jump-start)")
    assert easing.get("  in-out-cubic ") == easing.get("in-out-cubic")


# --------------------------------------------------------------------------- #
# names()
# --------------------------------------------------------------------------- #
CONTRACT = [
    *PENNER_NAMES, "linear", "hold", "ease", "ease-in", "ease-out", "ease-in-out",
    "cubic-bezier(x1, y1, x2, y2)", "steps(n)", "steps(n, jump-start)", "steps(n, jump-end)",
    "steps(n, jump-none)", "steps(n, jump-both)", "step-start", "step-end", "linear(...)",
    "spring(mass, stiffness, damping, velocity)", "out-back(s)", "out-elastic(amplitude, period)",
]


def test_names_has_the_contract():
    listed = easing.names()
    assert set(CONTRACT) <= set(listed)
    assert len(listed) == len(set(listed))
    for name in listed:
        if "(" not in name:
            easing.get(name)  # every bare name parses


# --------------------------------------------------------------------------- #
# Properties
# --------------------------------------------------------------------------- #
unit = st.floats(0.0, 1.0, allow_nan=False)
penner = st.one_of(
    st.sampled_from([n for n in PENNER_NAMES if not n.endswith(("back", "elastic"))]),
    st.builds(lambda d, s: f"{d}-back({s!r})", st.sampled_from(["in", "out", "in-out"]),
              st.floats(0.0, 5.0)),
    st.builds(lambda d, a, p: f"{d}-elastic({a!r}, {p!r})", st.sampled_from(["in", "out", "in-out"]),
              st.floats(1.0, 3.0), st.floats(0.05, 1.0)),
)
y_any = st.floats(-3.0, 3.0, allow_nan=False)
bezier = st.builds(lambda x1, y1, x2, y2: f"cubic-bezier({x1!r}, {y1!r}, {x2!r}, {y2!r})",
                   unit, y_any, unit, y_any)
bezier01 = st.builds(lambda x1, y1, x2, y2: f"cubic-bezier({x1!r}, {y1!r}, {x2!r}, {y2!r})",
                     unit, unit, unit, unit)
steps = st.builds(lambda n, pos: f"steps({n}, {pos})", st.integers(2, 12),
                  st.sampled_from(["jump-start", "jump-end", "jump-none", "jump-both"]))
linear_fn = st.lists(st.tuples(y_any, st.one_of(st.none(), st.floats(-0.2, 1.2))), min_size=1,
                     max_size=6).map(lambda stops: "linear(" + ", ".join(
                         f"{y!r}" if x is None else f"{y!r} {x * 100!r}%" for y, x in stops) + ")")
spring = st.builds(lambda m, k, c, v: f"spring({m!r}, {k!r}, {c!r}, {v!r})", st.floats(0.1, 5),
                   st.floats(1, 500), st.floats(0, 60), st.floats(-10, 10))
any_ease = st.one_of(st.sampled_from([n for n in easing.names() if "(" not in n]),
                     penner, bezier, steps, linear_fn, spring)

MONOTONE = [f"{d}-{f}" for d in ("in", "out", "in-out")
            for f in ("sine", "quad", "cubic", "quart", "quint", "expo", "circ")]


def quiet_get(spec: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StoryboardWarning)
        return easing.get(spec, 0.8)


@given(st.one_of(penner, bezier, st.just("linear")))
def test_exact_endpoints(spec):
    f = easing.get(spec)
    assert f(0.0) == 0.0 and f(1.0) == 1.0
    assert type(f(0.0)) is float and type(f(1.0)) is float
    assert f(np.array([0.0, 1.0])).tolist() == [0.0, 1.0]


@given(st.one_of(st.sampled_from(MONOTONE), bezier01), st.lists(unit, min_size=2, max_size=60))
def test_monotone_eases_never_go_back(spec, ps):
    f = easing.get(spec)
    y = f(np.sort(np.array(ps)))
    # non-decreasing up to float rounding (a few units in the last place)
    assert np.all(np.diff(y) >= -4e-16)


@given(unit, y_any, unit, y_any, st.lists(unit, min_size=1, max_size=40))
def test_bezier_solver_error(x1, y1, x2, y2, xs):
    f = easing.CubicBezierEase(x1, y1, x2, y2)
    x = np.array(xs)
    t = f.solve_t(x)
    bx = 3 * (1 - t) ** 2 * t * x1 + 3 * (1 - t) * t ** 2 * x2 + t ** 3
    assert np.all((t >= 0) & (t <= 1))
    assert np.max(np.abs(bx - x)) <= 1e-7  # (in fact about 1e-16)


@settings(max_examples=150)
@given(any_ease, st.lists(st.floats(-0.5, 1.5, allow_nan=False), min_size=1, max_size=30))
def test_vectorised_equals_elementwise(spec, ps):
    f = quiet_get(spec)
    p = np.array(ps)
    together = f(p)
    assert together.dtype == np.float64 and together.shape == p.shape
    alone = [f(float(v)) for v in ps]
    assert all(type(v) is float for v in alone)
    np.testing.assert_array_equal(together, np.array(alone))
    np.testing.assert_array_equal(f(p.reshape(1, -1)), together.reshape(1, -1))  # any shape


@given(any_ease)
def test_pickle_round_trip(spec):
    f = quiet_get(spec)
    g = pickle.loads(pickle.dumps(f))
    assert g == f and type(g) is type(f) and g.spec == f.spec
    p = np.linspace(-0.25, 1.25, 41)
    np.testing.assert_array_equal(g(p), f(p))
    assert quiet_get(f.spec) == f  # the spec reads back as the same ease
