"""Eases: how time flows inside one segment between two keys.

An ease maps the segment's progress p (0 at the key the motion leaves, 1 at the
key it arrives at) to eased progress. `get(spec)` parses the storyboard's ease
spec and returns an `Ease`: a small picklable object that you call with a float
(you get a float back) or a numpy array (you get a float64 array of the same
shape). Every family evaluates a whole array at once with numpy.

The set (see STORYBOARD.md, "Eases"):

* `linear`, and `hold` (0 until p reaches 1, then 1: keep the previous value and
  jump on arrival).
* Robert Penner's equations, `in-`, `out-` and `in-out-` + `sine`, `quad`,
  `cubic`, `quart`, `quint`, `expo`, `circ`, `back`, `elastic`, `bounce`, with
  `back(s)` (the overshoot, >= 0, 1.70158) and `elastic(amplitude, period)`
  (amplitude >= 1, default 1; period > 0 as a fraction of the segment, default
  0.3, 0.45 for in-out). They return exactly
  0 at p = 0 and exactly 1 at p = 1 (Penner's own code special-cases the ends of
  expo and elastic; we do it for every one of them, so that float rounding in,
  say, 1 - cos(pi/2) cannot leave a key a hair short). Outputs are not clamped:
  back and elastic overshoot.
* CSS Easing Functions Level 1 and 2: `ease`, `ease-in`, `ease-out`,
  `ease-in-out`, `cubic-bezier(x1, y1, x2, y2)`, `steps(n[, position])`,
  `step-start`, `step-end` and `linear(stops...)`, evaluated by the algorithms
  of https://www.w3.org/TR/css-easing-2/ (with the before flag false; for
  linear(), the current draft's evaluation, see LinearStopsEase).
* `spring(mass, stiffness, damping, velocity)`: a damped harmonic oscillator
  run over the segment's real duration, in seconds.

Outside [0, 1] the CSS functions extrapolate as CSS says; Penner's equations are
evaluated as written (circ's square root is kept at >= 0 so it stays finite);
a spring keeps oscillating in real time.
"""
from __future__ import annotations

import difflib
import math
import re
import warnings
from decimal import Decimal
from functools import lru_cache
from typing import Callable, overload

import numpy as np

from animator.errors import StoryboardWarning

__all__ = [
    "Ease",
    "LinearEase",
    "HoldEase",
    "PennerEase",
    "CubicBezierEase",
    "StepsEase",
    "LinearStopsEase",
    "SpringEase",
    "get",
    "names",
]


# --------------------------------------------------------------------------- #
# The base class
# --------------------------------------------------------------------------- #
class Ease:
    """A function from progress to eased progress, vectorised with numpy.

    Subclasses hold only their parameters (so they pickle, to ship timelines to
    worker processes) and implement `_eval` on a 1-D float64 array. Instances
    are shared by get()'s cache: treat them as immutable.
    """

    __slots__ = ()

    @overload
    def __call__(self, p: float) -> float: ...

    @overload
    def __call__(self, p: np.ndarray) -> np.ndarray: ...

    def __call__(self, p):
        """Ease p: a float gives a float, an array (or list) a float64 array."""
        if isinstance(p, (int, float, np.integer, np.floating)):
            return self._eval_one(float(p))
        arr = np.asarray(p, dtype=np.float64)
        return self._eval(arr.reshape(-1)).reshape(arr.shape)

    def _eval(self, p: np.ndarray) -> np.ndarray:
        """Ease a 1-D float64 array."""
        raise NotImplementedError

    def _eval_one(self, p: float) -> float:
        """Ease one float; a subclass may do it without numpy, with identical results."""
        return float(self._eval(np.array([p]))[0])

    def _params(self) -> tuple:
        """The constructor's arguments: what pickling and equality use."""
        return ()

    @property
    def spec(self) -> str:
        """The ease written back as a spec that get() accepts."""
        raise NotImplementedError

    def __reduce__(self):
        return (type(self), self._params())

    def __eq__(self, other: object) -> bool:
        return type(other) is type(self) and other._params() == self._params()

    def __hash__(self) -> int:
        return hash((type(self).__name__, self._params()))

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.spec}>"


def _fmt(x: float) -> str:
    """A float as short as it can be written and still read back exactly."""
    text = repr(float(x))
    return text[:-2] if text.endswith(".0") else text


def _percent(x: float) -> str:
    """x as a percentage: its shortest repr with the decimal point moved two places.

    Read back with _from_percent (exact decimal arithmetic), it gives x exactly.
    """
    d = Decimal(repr(float(x))).scaleb(2).normalize()
    return (format(d, "f") if -20 < d.adjusted() < 20 else str(d)) + "%"


def _from_percent(text: str) -> float:
    """A percentage's number as a fraction, rounded once: '33.3' -> 0.333."""
    return float(Decimal(text).scaleb(-2))


class LinearEase(Ease):
    """`linear`: the identity (CSS's `linear` keyword, Penner's linearTween)."""

    __slots__ = ()

    def _eval(self, p: np.ndarray) -> np.ndarray:
        return p.copy()

    @property
    def spec(self) -> str:
        return "linear"


class HoldEase(Ease):
    """`hold`: keep the previous key's value for the whole segment, jump at p = 1."""

    __slots__ = ()

    def _eval(self, p: np.ndarray) -> np.ndarray:
        return np.where(p >= 1.0, 1.0, 0.0)

    @property
    def spec(self) -> str:
        return "hold"


# --------------------------------------------------------------------------- #
# Robert Penner's equations, normalised to b = 0, c = 1, d = 1
# --------------------------------------------------------------------------- #
# Each function is Penner's ActionScript with t already divided by d; the
# in-out ones branch with np.where (both sides are computed, so none may fail).
HALF_PI = math.pi / 2
TWO_PI = 2 * math.pi
BACK_OVERSHOOT = 1.70158  # Penner's s: a 10 % overshoot
BOUNCE_K = 7.5625  # Penner's bounce parabola coefficient, 2.75 ** 2
BOUNCE_D = 2.75


def _sqrt0(x: np.ndarray) -> np.ndarray:
    """sqrt(max(x, 0)): circ's root without NaN for p outside [0, 1]."""
    return np.sqrt(np.maximum(x, 0.0))


def in_sine(t):
    return 1.0 - np.cos(t * HALF_PI)


def out_sine(t):
    return np.sin(t * HALF_PI)


def in_out_sine(t):
    return -0.5 * (np.cos(math.pi * t) - 1.0)


def in_quad(t):
    return t * t


def out_quad(t):
    return -t * (t - 2.0)


def in_out_quad(t):
    u = 2.0 * t
    v = u - 1.0
    return np.where(u < 1.0, 0.5 * u * u, -0.5 * (v * (v - 2.0) - 1.0))


def in_cubic(t):
    return t * t * t


def out_cubic(t):
    u = t - 1.0
    return u * u * u + 1.0


def in_out_cubic(t):
    u = 2.0 * t
    v = u - 2.0
    return np.where(u < 1.0, 0.5 * u * u * u, 0.5 * (v * v * v + 2.0))


def in_quart(t):
    return t * t * t * t


def out_quart(t):
    u = t - 1.0
    return -(u * u * u * u - 1.0)


def in_out_quart(t):
    u = 2.0 * t
    v = u - 2.0
    return np.where(u < 1.0, 0.5 * u * u * u * u, -0.5 * (v * v * v * v - 2.0))


def in_quint(t):
    return t * t * t * t * t


def out_quint(t):
    u = t - 1.0
    return u * u * u * u * u + 1.0


def in_out_quint(t):
    u = 2.0 * t
    v = u - 2.0
    return np.where(u < 1.0, 0.5 * u * u * u * u * u, 0.5 * (v * v * v * v * v + 2.0))


def in_expo(t):
    return np.where(t == 0.0, 0.0, np.exp2(10.0 * (t - 1.0)))


def out_expo(t):
    return np.where(t == 1.0, 1.0, 1.0 - np.exp2(-10.0 * t))


def in_out_expo(t):
    u = 2.0 * t
    y = np.where(u < 1.0, 0.5 * np.exp2(10.0 * (u - 1.0)), 0.5 * (2.0 - np.exp2(-10.0 * (u - 1.0))))
    return np.where(t == 0.0, 0.0, np.where(t == 1.0, 1.0, y))


def in_circ(t):
    return -(_sqrt0(1.0 - t * t) - 1.0)


def out_circ(t):
    u = t - 1.0
    return _sqrt0(1.0 - u * u)


def in_out_circ(t):
    u = 2.0 * t
    v = u - 2.0
    return np.where(u < 1.0, -0.5 * (_sqrt0(1.0 - u * u) - 1.0), 0.5 * (_sqrt0(1.0 - v * v) + 1.0))


def in_back(t, s=BACK_OVERSHOOT):
    return t * t * ((s + 1.0) * t - s)


def out_back(t, s=BACK_OVERSHOOT):
    u = t - 1.0
    return u * u * ((s + 1.0) * u + s) + 1.0


def in_out_back(t, s=BACK_OVERSHOOT):
    s = s * 1.525  # Penner scales the overshoot for the two halves
    u = 2.0 * t
    v = u - 2.0
    return np.where(
        u < 1.0, 0.5 * (u * u * ((s + 1.0) * u - s)), 0.5 * (v * v * ((s + 1.0) * v + s) + 2.0)
    )


def _elastic_shift(amplitude: float, period: float) -> float:
    """Penner's phase shift s: the sine starts where a * sin(...) equals the distance."""
    if amplitude <= 1.0:  # Penner: if (a < |c|) { a = c; s = p / 4 }; at a = 1 both agree
        return period / 4.0
    return period / TWO_PI * math.asin(1.0 / amplitude)


def in_elastic(t, amplitude=1.0, period=0.3):
    a = max(amplitude, 1.0)
    s = _elastic_shift(amplitude, period)
    u = t - 1.0
    return -(a * np.exp2(10.0 * u) * np.sin((u - s) * TWO_PI / period))


def out_elastic(t, amplitude=1.0, period=0.3):
    a = max(amplitude, 1.0)
    s = _elastic_shift(amplitude, period)
    return a * np.exp2(-10.0 * t) * np.sin((t - s) * TWO_PI / period) + 1.0


def in_out_elastic(t, amplitude=1.0, period=0.45):
    a = max(amplitude, 1.0)
    s = _elastic_shift(amplitude, period)
    u = 2.0 * t - 1.0  # Penner's t / (d / 2) - 1, on both halves
    wave = np.sin((u - s) * TWO_PI / period)
    return np.where(
        u < 0.0,
        -0.5 * (a * np.exp2(10.0 * u) * wave),
        a * np.exp2(-10.0 * u) * wave * 0.5 + 1.0,
    )


def out_bounce(t):
    k, d = BOUNCE_K, BOUNCE_D
    return np.select(
        [t < 1.0 / d, t < 2.0 / d, t < 2.5 / d],
        [
            k * t * t,
            k * (t - 1.5 / d) * (t - 1.5 / d) + 0.75,
            k * (t - 2.25 / d) * (t - 2.25 / d) + 0.9375,
        ],
        k * (t - 2.625 / d) * (t - 2.625 / d) + 0.984375,
    )


def in_bounce(t):
    return 1.0 - out_bounce(1.0 - t)


def in_out_bounce(t):
    return np.where(t < 0.5, in_bounce(2.0 * t) * 0.5, out_bounce(2.0 * t - 1.0) * 0.5 + 0.5)


PENNER_FAMILIES = (
    "sine", "quad", "cubic", "quart", "quint", "expo", "circ", "back", "elastic", "bounce",
)
PENNER_DIRECTIONS = ("in", "out", "in-out")

#: name -> the normalised equation
PENNER: dict[str, Callable[..., np.ndarray]] = {
    f"{direction}-{family}": globals()[f"{direction.replace('-', '_')}_{family}"]
    for family in PENNER_FAMILIES
    for direction in PENNER_DIRECTIONS
}


class PennerEase(Ease):
    """One of Penner's equations, by name, with its (complete) parameter tuple.

    `params` is () for most; (s,) for back; (amplitude, period) for elastic.
    """

    __slots__ = ("name", "params")

    def __init__(self, name: str, params: tuple[float, ...] = ()):
        if name not in PENNER:
            raise ValueError(f"unknown Penner ease {name!r}")
        defaults = _penner_defaults(name)
        if len(params) > len(defaults):
            raise ValueError(f"{name} takes {len(defaults)} parameters at most, got {len(params)}")
        self.name = name
        self.params = tuple(float(x) for x in params) + defaults[len(params):]

    def _params(self) -> tuple:
        return (self.name, self.params)

    def _eval(self, p: np.ndarray) -> np.ndarray:
        y = PENNER[self.name](p, *self.params)
        # Exact ends, as every key must be reached exactly.
        return np.where(p == 0.0, 0.0, np.where(p == 1.0, 1.0, y))

    @property
    def spec(self) -> str:
        if self.params == _penner_defaults(self.name):
            return self.name
        return f"{self.name}({', '.join(_fmt(x) for x in self.params)})"


def _penner_defaults(name: str) -> tuple[float, ...]:
    if name.endswith("-back"):
        return (BACK_OVERSHOOT,)
    if name.endswith("-elastic"):
        return (1.0, 0.45 if name.startswith("in-out") else 0.3)
    return ()


# --------------------------------------------------------------------------- #
# CSS cubic Bézier easing functions
# --------------------------------------------------------------------------- #
class CubicBezierEase(Ease):
    """`cubic-bezier(x1, y1, x2, y2)` and the keywords `ease`, `ease-in`, ... (CSS).

    The curve runs from P0 = (0, 0) through P1, P2 to P3 = (1, 1); x1 and x2 are in
    [0, 1], so x(t) never decreases and each input x has one t. That t is found by
    Newton's method kept inside a bisection bracket (vectorised, to float
    resolution: |x(t) - x| is about 1e-16, far inside the 1e-7 asked for),
    and the output is y(t). Outside [0, 1] the curve continues along the end
    tangents, as the CSS spec's list of cases says.
    """

    __slots__ = ("x1", "y1", "x2", "y2")

    RESOLUTION = 2e-16  # a Newton step this small: t is as good as a float gets
    MAX_ITERATIONS = 100  # Newton usually needs < 8; bisection alone needs ~55

    def __init__(self, x1: float, y1: float, x2: float, y2: float):
        for label, value in (("x1", x1), ("x2", x2)):
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"cubic-bezier {label} must be in [0, 1], got {_fmt(value)}")
        self.x1, self.y1, self.x2, self.y2 = float(x1), float(y1), float(x2), float(y2)

    def _params(self) -> tuple:
        return (self.x1, self.y1, self.x2, self.y2)

    @property
    def spec(self) -> str:
        return f"cubic-bezier({', '.join(_fmt(v) for v in self._params())})"

    @staticmethod
    def _poly(c1: float, c2: float) -> tuple[float, float, float]:
        """Coefficients (a, b, c) of a t^3 + b t^2 + c t for control values 0, c1, c2, 1."""
        c = 3.0 * c1
        b = 3.0 * (c2 - c1) - c
        return 1.0 - c - b, b, c

    def _y(self, t: np.ndarray) -> np.ndarray:
        a, b, c = self._poly(self.y1, self.y2)
        return ((a * t + b) * t + c) * t

    def solve_t(self, x: np.ndarray) -> np.ndarray:
        """The curve parameter t in [0, 1] at which x(t) = x, for x in [0, 1].

        Newton's method from t = x, kept inside the bracket [lo, hi] that holds the
        root (x(t) increases); a step leaving it bisects instead. It stops when t
        is known to float resolution (a step under RESOLUTION, or x(t) = x), not
        at a tolerance in x: where the curve is vertical (x2 = 1 with y2 != 1) a
        tiny error in x is a large one in y, while y'(t) is always bounded.
        """
        x = np.asarray(x, dtype=np.float64)
        a, b, c = self._poly(self.x1, self.x2)
        t = np.clip(x, 0.0, 1.0)  # x(t) is close to t: a good first guess
        lo, hi = np.zeros_like(t), np.ones_like(t)
        active = np.ones(t.shape, dtype=bool)
        with np.errstate(divide="ignore", invalid="ignore"):
            for _ in range(self.MAX_ITERATIONS):
                err = ((a * t + b) * t + c) * t - x
                lo = np.where(err < 0.0, t, lo)
                hi = np.where(err > 0.0, t, hi)
                active &= np.abs(err) > 0.0  # (False for nan: left alone)
                if not active.any():
                    break
                newton = t - err / ((3.0 * a * t + 2.0 * b) * t + c)
                inside = ((newton > lo) & (newton < hi)) | (newton == t)
                step = np.where(active, np.where(inside, newton, 0.5 * (lo + hi)), t)
                active &= np.abs(step - t) > self.RESOLUTION
                t = step
        return t

    def _solve_t_one(self, x: float) -> float:
        """solve_t for one float in plain Python: the same IEEE steps, 20 times faster."""
        a, b, c = self._poly(self.x1, self.x2)
        t = min(max(x, 0.0), 1.0)
        lo, hi = 0.0, 1.0
        for _ in range(self.MAX_ITERATIONS):
            err = ((a * t + b) * t + c) * t - x
            lo = t if err < 0.0 else lo
            hi = t if err > 0.0 else hi
            if not abs(err) > 0.0:
                break
            slope = (3.0 * a * t + 2.0 * b) * t + c
            newton = t - err / slope if slope != 0.0 else math.nan
            step = newton if lo < newton < hi or newton == t else 0.5 * (lo + hi)
            done = not abs(step - t) > self.RESOLUTION
            t = step
            if done:
                break
        return t

    def _eval_one(self, p: float) -> float:
        if p == 0.0 or p == 1.0:
            return p + 0.0  # exactly 0.0 or 1.0 (and never -0.0)
        if 0.0 < p < 1.0 or p != p:  # (p != p: nan goes through and comes out nan)
            return self._y(self._solve_t_one(p))
        return float(self._eval(np.array([p]))[0])  # the tangent lines: rare, keep one copy

    def _eval(self, p: np.ndarray) -> np.ndarray:
        y = self._y(self.solve_t(np.clip(p, 0.0, 1.0)))
        y = np.where(p == 0.0, 0.0, np.where(p == 1.0, 1.0, y))
        below, above = p < 0.0, p > 1.0
        if below.any() or above.any():
            x1, y1, x2, y2 = self._params()
            # the tangent at P0: through P1, else through P2, else flat at 0
            start = y1 / x1 if x1 > 0.0 else (y2 / x2 if x2 > 0.0 else 0.0)
            # the tangent at P3: through P2, else through P1, else flat at 1
            end = (1.0 - y2) / (1.0 - x2) if x2 < 1.0 else (
                (1.0 - y1) / (1.0 - x1) if x1 < 1.0 else 0.0
            )
            with np.errstate(invalid="ignore", over="ignore"):  # inf slopes, x1 ~ 1e-310
                y = np.where(below, start * p, np.where(above, 1.0 + end * (p - 1.0), y))
        return y


CSS_KEYWORDS = {
    "ease": (0.25, 0.1, 0.25, 1.0),
    "ease-in": (0.42, 0.0, 1.0, 1.0),
    "ease-out": (0.0, 0.0, 0.58, 1.0),
    "ease-in-out": (0.42, 0.0, 0.58, 1.0),
}


# --------------------------------------------------------------------------- #
# CSS step easing functions
# --------------------------------------------------------------------------- #
STEP_POSITIONS = ("jump-start", "jump-end", "jump-none", "jump-both", "start", "end")


class StepsEase(Ease):
    """`steps(n, position)`, `step-start`, `step-end`: the CSS step algorithm.

    Followed literally with the before flag false (an animator segment is never
    in a "before" phase): current step = floor(p n), +1 for jump-start and
    jump-both, kept >= 0 for p >= 0 and <= jumps for p <= 1, divided by jumps
    (n, n - 1 for jump-none, n + 1 for jump-both). `start` and `end` are stored
    as `jump-start` and `jump-end`, which they behave as.
    """

    __slots__ = ("steps", "position")

    def __init__(self, steps: int, position: str = "jump-end"):
        position = {"start": "jump-start", "end": "jump-end"}.get(position, position)
        if position not in STEP_POSITIONS:
            raise ValueError(f"steps() position must be one of {', '.join(STEP_POSITIONS)}, got {position!r}")
        minimum = 2 if position == "jump-none" else 1
        if int(steps) != steps or steps < minimum:
            raise ValueError(
                f"steps() needs a positive integer step count, got {steps}"
                if minimum == 1
                else f"steps(n, jump-none) needs a step count of at least 2, got {steps}"
            )
        self.steps, self.position = int(steps), position

    def _params(self) -> tuple:
        return (self.steps, self.position)

    @property
    def spec(self) -> str:
        return f"steps({self.steps}, {self.position})"

    def _eval(self, p: np.ndarray) -> np.ndarray:
        n = self.steps
        current = np.floor(p * n)
        if self.position in ("jump-start", "jump-both"):
            current = current + 1.0
        # (step 3, the before flag, never applies here)
        current = np.where((p >= 0.0) & (current < 0.0), 0.0, current)
        jumps = {"jump-none": n - 1, "jump-both": n + 1}.get(self.position, n)
        current = np.where((p <= 1.0) & (current > jumps), float(jumps), current)
        return current / jumps


# --------------------------------------------------------------------------- #
# CSS linear() easing function
# --------------------------------------------------------------------------- #
class LinearStopsEase(Ease):
    """`linear(0, 0.25 75%, 1)`: CSS Easing Level 2's piecewise-linear function.

    Holds the canonical control points (input positions already filled in and
    non-decreasing). Evaluation follows the spec: a single point is a constant;
    at an input equal to one or more points' inputs, the last such point's
    output; otherwise interpolate between the neighbouring points, or
    extrapolate along the first or last two (flat if those two share an input).

    That is the current Editor's Draft's text, which fixed discontinuities and
    allows a single stop (w3c/csswg-drafts#8933, #10580). The older text it
    replaced differs in two places only: it rejected a single stop, and below a
    jump at the first input (linear(0 20%, 1 20%, 1) at 0.1) it gave the jump's
    top (1) where the draft gives its bottom (0).
    """

    __slots__ = ("inputs", "outputs")

    def __init__(self, inputs: tuple[float, ...], outputs: tuple[float, ...]):
        if len(inputs) != len(outputs) or not inputs:
            raise ValueError("linear() needs as many inputs as outputs, at least one")
        if any(b < a for a, b in zip(inputs, inputs[1:])):
            raise ValueError("linear() inputs must not decrease")
        self.inputs = tuple(float(x) for x in inputs)
        self.outputs = tuple(float(y) for y in outputs)

    @classmethod
    def from_stops(cls, stops: list[tuple[float, list[float]]]) -> LinearStopsEase:
        """Canonicalise stops (output, [0-2 input positions as fractions]) per the spec."""
        points: list[list[float | None]] = []  # [input or None, output]
        for output, positions in stops:
            if positions:
                points.extend([position, output] for position in positions)
            else:
                points.append([None, output])
        if points[0][0] is None:
            points[0][0] = 0.0
        if points[-1][0] is None:
            points[-1][0] = 1.0
        largest = -math.inf
        for point in points:  # an input less than an earlier one takes the earlier's
            if point[0] is not None:
                point[0] = largest = max(point[0], largest)
        i = 0
        while i < len(points):  # runs without input: evenly spaced between neighbours
            if points[i][0] is None:
                j = i
                while points[j][0] is None:
                    j += 1
                start, end = points[i - 1][0], points[j][0]
                for k in range(i, j):
                    points[k][0] = start + (end - start) * (k - i + 1) / (j - i + 1)
                i = j
            i += 1
        return cls(tuple(p[0] for p in points), tuple(p[1] for p in points))

    def _params(self) -> tuple:
        return (self.inputs, self.outputs)

    @property
    def spec(self) -> str:
        stops = (f"{_fmt(y)} {_percent(x)}" for x, y in zip(self.inputs, self.outputs))
        return f"linear({', '.join(stops)})"

    def _eval(self, p: np.ndarray) -> np.ndarray:
        xs, ys = np.array(self.inputs), np.array(self.outputs)
        if len(xs) == 1:
            return np.full_like(p, ys[0])
        last = len(xs) - 1
        # index of the last point with input <= p (-1 when p is below them all)
        k = np.searchsorted(xs, p, side="right") - 1
        a = np.clip(k, 0, last - 1)  # the segment's first point: A; B is a + 1
        xa, xb, ya, yb = xs[a], xs[a + 1], ys[a], ys[a + 1]
        # (0/0 where A and B share an input: replaced below; overflow only when
        # extrapolating past two inputs a subnormal apart, where inf is the answer)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            out = ya + (p - xa) / (xb - xa) * (yb - ya)
        degenerate = xa == xb  # only possible below the first or above the last input
        out = np.where(degenerate & (p < xs[0]), ya, out)
        out = np.where(degenerate & (p > xs[last]), yb, out)
        exact = (k >= 0) & (xs[np.clip(k, 0, last)] == p)
        return np.where(exact, ys[np.clip(k, 0, last)], out)


# --------------------------------------------------------------------------- #
# Springs
# --------------------------------------------------------------------------- #
SPRING_DEFAULTS = (1.0, 100.0, 10.0, 0.0)  # mass, stiffness, damping, velocity
SPRING_PARAMETERS = ("mass", "stiffness", "damping", "velocity")
#: The spring's parameters' range: mass and stiffness from SPRING_LEAST to SPRING_MOST,
#: damping to SPRING_MOST, velocity within +-SPRING_MOST. Inside it every spring over a
#: segment of up to a day stays finite; far outside, its exponentials overflowed (a
#: damping of 1e300 gave NaN, a velocity of 1e308 values that overflowed the property).
SPRING_LEAST, SPRING_MOST = 1e-6, 1e6
SETTLE_TOLERANCE = 0.01  # "settled": within 1 % of the distance
NEVER = 1e9  # seconds (30 years): a spring settling later than this never does


class SpringEase(Ease):
    """`spring(mass, stiffness, damping, velocity)` over `duration` seconds.

    x(tau) solves m x'' + c x' + k (x - 1) = 0 with x(0) = 0, x'(0) = velocity
    (distances per second), in closed form. The segment shows tau = p * duration
    seconds of real time, so a spring looks the same in a short or a long
    segment; p = 1 is snapped to exactly 1. With y = x - 1, alpha = -c / 2m:

    * under-damped (c^2 < 4km), w = sqrt(4km - c^2) / 2m:
      y = e^(alpha tau) (-cos(w tau) + (v + alpha) sin(w tau) / w)
    * critically damped: y = e^(alpha tau) (-1 + (v + alpha) tau)
    * over-damped, b = sqrt(c^2 - 4km) / 2m:
      y = e^(alpha tau) (-cosh(b tau) + (v + alpha) sinh(b tau) / b)

    sin(w tau)/w is computed as tau * sinc and sinh via expm1, so the formulas
    stay accurate as the damping approaches critical from either side.
    """

    __slots__ = ("mass", "stiffness", "damping", "velocity", "duration")

    def __init__(
        self,
        mass: float = 1.0,
        stiffness: float = 100.0,
        damping: float = 10.0,
        velocity: float = 0.0,
        duration: float = 1.0,
    ):
        checks = (
            ("mass", mass, mass > 0, "> 0"),
            ("stiffness", stiffness, stiffness > 0, "> 0"),
            ("damping", damping, damping >= 0, ">= 0"),
            ("velocity", velocity, math.isfinite(velocity), "finite"),
            ("duration", duration, duration >= 0, ">= 0 seconds"),
        )
        for label, value, ok, rule in checks:
            if not (ok and math.isfinite(value)):
                raise ValueError(f"spring {label} must be {rule}, got {_fmt(value)}")
        limits = (
            ("mass", mass, SPRING_LEAST <= mass <= SPRING_MOST, "1e-6 to 1e6"),
            ("stiffness", stiffness, SPRING_LEAST <= stiffness <= SPRING_MOST, "1e-6 to 1e6"),
            ("damping", damping, damping <= SPRING_MOST, "0 to 1e6"),
            ("velocity", velocity, abs(velocity) <= SPRING_MOST, "-1e6 to 1e6"),
        )
        for label, value, ok, span in limits:
            if not ok:
                raise ValueError(f"spring {label} must be within {span} (beyond it the "
                                 f"spring's arithmetic overflows), got {_fmt(value)}")
        self.mass, self.stiffness = float(mass), float(stiffness)
        self.damping, self.velocity = float(damping), float(velocity)
        self.duration = float(duration)

    def _params(self) -> tuple:
        return (self.mass, self.stiffness, self.damping, self.velocity, self.duration)

    @property
    def spec(self) -> str:
        return f"spring({', '.join(_fmt(v) for v in self._params()[:4])})"

    def offset(self, tau: np.ndarray) -> np.ndarray:
        """y(tau) = x(tau) - 1, the distance still to go after tau seconds."""
        tau = np.asarray(tau, dtype=np.float64)
        m, k, c, v = self.mass, self.stiffness, self.damping, self.velocity
        alpha = -c / (2.0 * m)
        disc = c * c - 4.0 * k * m
        if disc < 0.0:
            w = math.sqrt(-disc) / (2.0 * m)
            sin_over_w = tau * np.sinc(w * tau / math.pi)
            return np.exp(alpha * tau) * (-np.cos(w * tau) + (v + alpha) * sin_over_w)
        if disc == 0.0:
            return np.exp(alpha * tau) * (-1.0 + (v + alpha) * tau)
        b = math.sqrt(disc) / (2.0 * m)
        slow, fast = np.exp((alpha + b) * tau), np.exp((alpha - b) * tau)
        two_bt = 2.0 * b * tau
        # e^(alpha tau) * 2 sinh(b tau) = slow - fast, without cancellation for small b tau
        twice_sinh = np.where(two_bt < 1.0, fast * np.expm1(np.minimum(two_bt, 1.0)), slow - fast)
        return -0.5 * (slow + fast) + (v + alpha) * twice_sinh / (2.0 * b)

    def _eval(self, p: np.ndarray) -> np.ndarray:
        x = 1.0 + self.offset(p * self.duration)
        return np.where(p == 1.0, 1.0, x)

    def settling_time(self) -> float:
        """Seconds until the spring stays within 1 % of its target (inf if undamped)."""
        m, k, c, v = self.mass, self.stiffness, self.damping, self.velocity
        alpha = -c / (2.0 * m)
        if alpha == 0.0:  # no damping (or so little that it underflows)
            return math.inf
        disc = c * c - 4.0 * k * m
        tol = SETTLE_TOLERANCE
        if disc < 0.0:
            # |y| <= R e^(alpha tau); its last exceedance lies within a period of
            # the time the envelope itself drops to tol.
            w = math.sqrt(-disc) / (2.0 * m)
            reach = math.hypot(1.0, (v + alpha) / w)
            t_env = max(0.0, math.log(reach / tol) / -alpha)
            window = (max(0.0, t_env - TWO_PI / w), t_env)
        else:
            # no oscillation: double a horizon until a decaying bound on |y| is below tol
            t_env = 1.0 / -alpha
            while self._envelope(t_env) > tol:
                t_env *= 2.0
            window = (0.0, t_env)
        if not window[1] < NEVER:
            return math.inf  # so little damping that it outlasts any segment
        found = self._last_exceedance(*window)
        if found is None and window[0] > 0.0:
            found = self._last_exceedance(0.0, window[1])
        return 0.0 if found is None else found

    def _envelope(self, tau: float) -> float:
        """A bound on |y(tau)| for critical and over-damped springs, decreasing after 1/|alpha|."""
        m, k, c, v = self.mass, self.stiffness, self.damping, self.velocity
        alpha = -c / (2.0 * m)
        disc = c * c - 4.0 * k * m
        if disc == 0.0:  # y = (-1 + (v + alpha) tau) e^(alpha tau)
            return (1.0 + abs(v + alpha) * tau) * math.exp(alpha * tau)
        b = math.sqrt(disc) / (2.0 * m)
        c_slow = (v + alpha - b) / (2.0 * b)  # y = c_slow e^((alpha+b) tau) + c_fast e^((alpha-b) tau)
        c_fast = -1.0 - c_slow
        return (abs(c_slow) + abs(c_fast)) * math.exp((alpha + b) * tau)

    def _last_exceedance(self, lo: float, hi: float, samples: int = 4097) -> float | None:
        """The last tau in [lo, hi] with |y(tau)| = tol, refined by bisection."""
        tau = np.linspace(lo, hi, samples)
        over = np.abs(self.offset(tau)) > SETTLE_TOLERANCE
        if not over.any():
            return None
        i = int(np.flatnonzero(over)[-1])
        if i == samples - 1:
            return float(hi)
        a, b = float(tau[i]), float(tau[i + 1])
        for _ in range(80):
            mid = 0.5 * (a + b)
            if abs(float(self.offset(mid))) > SETTLE_TOLERANCE:
                a = mid
            else:
                b = mid
        return b

    def unsettled_warning(self) -> str | None:
        """The warning for a spring still more than 1 % away at the segment's end."""
        if self.duration == 0.0:
            return None  # a zero-length segment is a cut: there is no motion to see
        end = 1.0 + float(self.offset(self.duration))
        if abs(1.0 - end) <= SETTLE_TOLERANCE:
            return None
        settle = self.settling_time()
        if math.isinf(settle):
            need = f"it never settles (damping {_fmt(self.damping)}): raise the damping"
        else:
            need = (
                f"it needs {settle:.3g} s to settle within 1 %: lengthen the segment "
                f"to {settle:.3g} s or more, or raise the damping"
            )
        return (
            f"{self.spec} is not settled at the end of its {_fmt(self.duration)} s segment "
            f"(x = {end:.4g} instead of 1, then it jumps to 1); {need}"
        )


# --------------------------------------------------------------------------- #
# Parsing
# --------------------------------------------------------------------------- #
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_INTEGER = re.compile(r"[+-]?\d+")

_BARE = ("linear", "hold", *PENNER, *CSS_KEYWORDS, "step-start", "step-end", "spring")
_FUNCTIONS = ("cubic-bezier", "steps", "linear", "spring")
_PARAM_HINT = {
    "back": "1 parameter (the overshoot)",
    "elastic": "2 parameters (amplitude, period)",
}


def names() -> list[str]:
    """Every ease name: the bare names, then the function forms with their parameters."""
    forms = [
        "cubic-bezier(x1, y1, x2, y2)",
        "steps(n)",
        *(f"steps(n, {position})" for position in STEP_POSITIONS),
        "linear(...)",
        "spring(mass, stiffness, damping, velocity)",
        *(f"{direction}-back(s)" for direction in PENNER_DIRECTIONS),
        *(f"{direction}-elastic(amplitude, period)" for direction in PENNER_DIRECTIONS),
    ]
    return [*_BARE, *forms]


def get(spec: str, duration: float = 1.0) -> Ease:
    """The ease a spec names, such as "in-out-cubic", "steps(4)" or "spring(1, 180, 12)".

    `duration` is the segment's real length in seconds; only `spring` uses it (a
    spring runs in real time). A spring that has not settled within 1 % at the
    segment's end gets a StoryboardWarning, once per call. A bad spec raises
    ValueError with a one-line message saying what is wrong and what is right.
    """
    if not isinstance(spec, str):
        raise ValueError(
            f"an ease is written as text like 'in-out-cubic', got {spec!r} ({type(spec).__name__})"
        )
    try:
        duration = float(duration)
    except (TypeError, ValueError):
        raise ValueError(f"ease duration must be a number of seconds, got {duration!r}") from None
    if not (math.isfinite(duration) and duration >= 0.0):
        raise ValueError(f"ease duration must be a finite number of seconds >= 0, got {duration!r}")
    ease = _parse(spec.strip())
    if isinstance(ease, SpringEase):
        ease = SpringEase(*ease._params()[:4], duration=duration)
        message = ease.unsettled_warning()
        if message:
            warnings.warn(message, StoryboardWarning, stacklevel=2)
    return ease


@lru_cache(maxsize=256)
def _parse(text: str) -> Ease:
    """Parse a stripped spec (springs come back with the default duration)."""
    if not text:
        raise ValueError("empty ease; write a name like 'linear' or 'in-out-cubic'")
    if "(" in text:
        head, _, rest = text.partition("(")
        name = head.strip()
        if not rest.endswith(")"):
            raise ValueError(f"ease {text!r} is missing its closing ')'")
        inner = rest[:-1]
        if "(" in inner or ")" in inner:
            raise ValueError(f"ease {text!r} has unbalanced parentheses")
        args: list[str] | None = [] if not inner.strip() else [a.strip() for a in inner.split(",")]
        if any(a == "" for a in args):
            raise ValueError(f"{name}() has an empty parameter in {text!r}")
    elif ")" in text:
        raise ValueError(f"ease {text!r} has a ')' without its '('")
    else:
        name, args = text, None

    if name in PENNER:
        return _penner(name, args)
    if name == "linear":
        return LinearEase() if args is None else _linear_stops(args)
    if name in ("hold", "step-start", "step-end", *CSS_KEYWORDS):
        if args is not None:
            raise ValueError(_no_parameters(name, args))
        if name == "hold":
            return HoldEase()
        if name in CSS_KEYWORDS:
            return CubicBezierEase(*CSS_KEYWORDS[name])
        return StepsEase(1, "jump-start" if name == "step-start" else "jump-end")
    if name == "cubic-bezier":
        return _cubic_bezier(args)
    if name == "steps":
        return _steps(args)
    if name == "spring":
        return _spring(args or [])
    raise ValueError(f"unknown ease {name!r}; {_suggest(name)}")


def _suggest(name: str) -> str:
    """The did-you-mean half of an unknown-ease message."""
    if name.lower() in _BARE or name.lower() in _FUNCTIONS:
        return f"names are lowercase: did you mean {name.lower()!r}?"
    dashed = re.sub(r"(?<=[a-z])(?=[A-Z])", "-", name).lower().replace("_", "-")  # easeInOut
    if dashed.startswith("ease-") and dashed[5:] in PENNER:
        return f"Penner names have no 'ease-' prefix: did you mean {dashed[5:]!r}?"
    if dashed in _BARE:
        return f"did you mean {dashed!r}?"
    if name in PENNER_FAMILIES:
        return f"a Penner ease needs a direction: 'in-{name}', 'out-{name}' or 'in-out-{name}'"
    close = difflib.get_close_matches(name, _BARE + _FUNCTIONS[:2], n=1)
    if close:
        return f"did you mean {close[0]!r}?"
    return (
        "write a Penner name like 'in-out-cubic', a CSS easing like 'ease' or "
        "'cubic-bezier(x1, y1, x2, y2)', or 'spring(mass, stiffness, damping, velocity)' "
        "(animator.easing.names() lists them all)"
    )


def _no_parameters(name: str, args: list[str]) -> str:
    got = f", got {len(args)}" if args else ""
    return f"{name} takes no parameters{got}; write '{name}' without parentheses"


def _number(text: str, what: str) -> float:
    """A CSS-style number (no inf, nan or underscores) or a ValueError naming `what`."""
    if not _NUMBER.fullmatch(text):
        raise ValueError(f"{what} must be a number, got {text!r}")
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"{what} must be a finite number, got {text}")
    return value


def _penner(name: str, args: list[str] | None) -> PennerEase:
    family = name.rsplit("-", 1)[1]
    defaults = _penner_defaults(name)
    if not defaults and args is not None:
        raise ValueError(_no_parameters(name, args))
    args = args or []
    if len(args) > len(defaults):
        raise ValueError(f"{name} takes at most {_PARAM_HINT[family]}, got {len(args)}")
    if family == "back":
        s = _number(args[0], f"{name} overshoot") if args else BACK_OVERSHOOT
        if s < 0.0:
            raise ValueError(f"{name} overshoot must be >= 0 (0 means none), got {args[0]}")
        return PennerEase(name, (s,))
    if family == "elastic":
        amplitude = _number(args[0], f"{name} amplitude") if args else defaults[0]
        period = _number(args[1], f"{name} period") if len(args) > 1 else defaults[1]
        if amplitude < 1.0:
            raise ValueError(
                f"{name} amplitude must be >= 1 (Penner's amplitude is at least the distance), "
                f"got {args[0]}"
            )
        if period <= 0.0:
            raise ValueError(
                f"{name} period must be > 0 (a fraction of the segment, like 0.3), got {args[1]}"
            )
        return PennerEase(name, (amplitude, period))
    return PennerEase(name)


def _cubic_bezier(args: list[str] | None) -> CubicBezierEase:
    if args is None or len(args) != 4:
        got = "none" if not args else str(len(args))
        raise ValueError(f"cubic-bezier() needs 4 numbers (x1, y1, x2, y2), got {got}")
    labels = ("x1", "y1", "x2", "y2")
    values = [_number(a, f"cubic-bezier {label}") for a, label in zip(args, labels)]
    for label, text, value in zip(labels, args, values):
        if label.startswith("x") and not 0.0 <= value <= 1.0:
            raise ValueError(f"cubic-bezier {label} must be in [0, 1], got {text}")
    return CubicBezierEase(*values)


def _steps(args: list[str] | None) -> StepsEase:
    if not args:
        raise ValueError("steps() needs a step count, like steps(4) or steps(4, jump-start)")
    if len(args) > 2:
        raise ValueError(f"steps() takes a step count and a position, got {len(args)} parameters")
    position = args[1] if len(args) == 2 else "jump-end"
    if position not in STEP_POSITIONS:
        close = difflib.get_close_matches(position, STEP_POSITIONS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ValueError(
            f"steps() position must be one of {', '.join(STEP_POSITIONS)}, got {position!r}{hint}"
        )
    count = args[0]
    if not _INTEGER.fullmatch(count) or int(count) < 1:
        raise ValueError(f"steps() needs a positive integer step count, got {count}")
    if position == "jump-none" and int(count) < 2:
        raise ValueError(f"steps(n, jump-none) needs a step count of at least 2, got {count}")
    return StepsEase(int(count), position)


def _linear_stops(args: list[str]) -> LinearStopsEase:
    if not args:
        raise ValueError("linear() needs at least one stop, like linear(0, 0.25 75%, 1)")
    stops: list[tuple[float, list[float]]] = []
    for stop in args:
        tokens = stop.split()
        kinds = ["%" if token.endswith("%") else "n" for token in tokens]
        pattern = "".join(kinds)
        if pattern not in ("n", "n%", "n%%", "%n", "%%n"):
            raise ValueError(
                f"linear() stop {stop!r} must be an output number with up to two input "
                f"percentages, like '0.5' or '0.5 25%' or '0.5 25% 75%'"
            )
        output = _number(tokens[kinds.index("n")], f"linear() stop {stop!r} output")
        positions = []
        for token in tokens:
            if token.endswith("%"):
                _number(token[:-1], f"linear() stop {stop!r} percentage")  # validates it
                positions.append(_from_percent(token[:-1]))
        stops.append((output, positions))
    return LinearStopsEase.from_stops(stops)


def _spring(args: list[str]) -> SpringEase:
    if len(args) > 4:
        raise ValueError(
            f"spring takes at most 4 parameters (mass, stiffness, damping, velocity), got {len(args)}"
        )
    values = list(SPRING_DEFAULTS)
    for i, text in enumerate(args):
        values[i] = _number(text, f"spring {SPRING_PARAMETERS[i]}")
    return SpringEase(*values)
