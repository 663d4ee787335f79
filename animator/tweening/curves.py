"""Curves through keys: the path values take from key to key.

An ease says how time flows inside one segment (animator.easing); a curve says the
path through all the keys. The timeline finds the segment around a time, eases its
progress p to u = ease(p), and asks the curve for the value at u: the curve is
evaluated at the segment's time t0 + u * (t1 - t0), so an ease re-times the motion
along the path without changing the path.

Every curve here is plain data (numpy arrays, no closures), built once per track by
`build(...)` and evaluated, vectorised, by `curve.evaluate(seg, u)`: `seg` holds the
index of each sample's left key, `u` its eased progress in that segment.

The rules (see docs/testing-curves.md for the tests that pin each one):

* `linear`: per channel a + (b - a) u. Orientations slerp along the shortest arc;
  directions move along the great circle.
* `step`: the left key's value until u reaches 1, then the right key's.
* `smooth`: a cubic Hermite per channel. The tangent at an inner key is PCHIP's
  (Fritsch-Carlson, as scipy.interpolate.PchipInterpolator): the weighted harmonic
  mean of the two neighbouring slopes, weights from the time spacing, and 0 where
  the slopes differ in sign or one is 0 (a local extremum gets a flat tangent). So it
  is C1 in time, exact at keys, and monotone inside every segment: it never leaves
  the range of its two keys. The first and last key get a flat tangent, since the
  value holds before and after them (Blender's auto-clamped handles with constant
  extrapolation); with `loop: cycle` they take their tangent from the other end of
  the loop instead (Blender's cycle-aware handles), so the loop is C1 at its seam.
  Next to a cut (two keys at one time) the tangent is PCHIP's one-sided end rule.
* `tcb`: Kochanek-Bartels (1984) with tension t, continuity c and bias b, with the
  paper's adjustment for unequal key spacing (so c = 0 is C1 in time). With
  t = c = b = 0 and equal spacing it is Catmull-Rom. At the first and last key
  (and next to a cut), which have a neighbour on one side only, the tangent is
  (1 - t) times the slope of the one segment there: tension still applies,
  continuity and bias shape only inner keys. `loop: cycle` wraps the neighbours.
* Orientations (unit quaternions w, x, y, z; signs aligned so every segment takes
  the short arc): `smooth` and `tcb` are a C1 cumulative cubic Bezier on the unit
  sphere (Kim, Kim & Shin 1995): q(u) = q0 exp(w1 B1(u)) exp(w2 B2(u)) exp(w3 B3(u)),
  unit length by construction and exact at keys. Its angular velocities at the keys
  follow the same rules as the channels above, applied to the body-frame angular
  velocities of the slerps into and out of each key; so a turn about one fixed axis
  moves exactly as the smooth curve of its angle would.
* `bezier`: per channel, Blender's F-curve with Bezier interpolation: each segment a
  cubic Bezier in (time, value) through its two keys and their handles
  (animator.tweening.bezier computes the handles as Blender does: auto-clamped,
  auto, vector or free, with or without Continuous Acceleration smoothing), a handle
  reaching past the other key in time shortened along itself, and the time cubic
  solved for the curve parameter (Newton's method kept inside a bracket). Each run
  of keys between cuts is one F-curve, constant before and after it.
* Directions: great circles (`linear`); with `smooth` or `tcb`, the minimal
  rotations that carry each key's direction to the next are chained into
  orientations and splined as above, so the path stays on the unit sphere.

Outside 0 <= u <= 1 (a back or elastic ease overshooting), every curve continues
along its segment's chord from the end it passed: value(u) = value(1) +
(u - 1) (b - a) beyond the right key (slerp's extrapolation for rotations), so an
overshoot is the same share of the move whatever the curve.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

KINDS = ("number", "vector", "euler", "color", "quaternion", "direction", "discrete")
CURVES = ("linear", "step", "smooth", "tcb", "bezier")
PER_CHANNEL = ("number", "vector", "euler", "color")


# --------------------------------------------------------------------------- #
# Per-segment building blocks
# --------------------------------------------------------------------------- #
def lerp(a: np.ndarray, b: np.ndarray, u: float) -> np.ndarray:
    """Per-channel linear interpolation; u outside [0, 1] extrapolates (overshoot)."""
    return a + (b - a) * u


def slerp(q0: np.ndarray, q1: np.ndarray, u: float) -> np.ndarray:
    """Unit quaternions (w, x, y, z): constant-speed rotation along the shortest arc."""
    q0 = np.asarray(q0, dtype=np.float64)
    q1 = np.asarray(q1, dtype=np.float64)
    if np.dot(q0, q1) < 0.0:  # q and -q are the same rotation: take the short way
        q1 = -q1
    d = qlog(qmul(qconj(q0), q1))
    return qnormalize(qmul(q0, qexp(d * u)))


def great_circle(d0: np.ndarray, d1: np.ndarray, u: float) -> np.ndarray:
    """Unit directions along the great circle from d0 to d1."""
    r = rotation_between(np.asarray(d0, dtype=np.float64), np.asarray(d1, dtype=np.float64))
    return qrotate(qexp(qlog(r) * u), unit(d0))


def interpolate(kind: str, a, b, u: float):
    """The `linear` value at eased progress u between key values a (u = 0) and b (u = 1)."""
    if kind == "discrete":
        return a if u < 1.0 else b
    if kind == "quaternion":
        return slerp(a, b, u)
    if kind == "direction":
        return great_circle(a, b, u)
    return lerp(a, b, u)


# --------------------------------------------------------------------------- #
# Quaternions (w, x, y, z), vectorised over leading axes
# --------------------------------------------------------------------------- #
def qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=np.float64), -1, 0)
    return np.stack([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ], axis=-1)


def qconj(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def qnormalize(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def qexp(r: np.ndarray) -> np.ndarray:
    """exp of a pure quaternion (0, r): the unit quaternion turning 2|r| about r."""
    r = np.asarray(r, dtype=np.float64)
    angle = np.linalg.norm(r, axis=-1, keepdims=True)
    # sin(x)/x, exact to rounding for small x (np.sinc(x / pi) == sin(x) / x)
    scale = np.sinc(angle / np.pi)
    return np.concatenate([np.cos(angle), r * scale], axis=-1)


def qlog(q: np.ndarray) -> np.ndarray:
    """The principal log of a unit quaternion: a 3-vector r with exp(r) == q."""
    q = np.asarray(q, dtype=np.float64)
    w = q[..., :1]
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = np.arctan2(s, w)  # half the rotation angle, in [0, pi]
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(s > 1e-300, angle / np.where(s > 1e-300, s, 1.0), 1.0 / w)
    return v * scale


def qrotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate 3-vectors v by unit quaternions q."""
    q = np.asarray(q, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    pure = np.concatenate([np.zeros(v.shape[:-1] + (1,)), v], axis=-1)
    return qmul(qmul(q, pure), qconj(q))[..., 1:]


def unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def rotation_between(d0: np.ndarray, d1: np.ndarray) -> np.ndarray:
    """The smallest rotation taking direction d0 to direction d1, as a quaternion.

    Opposite directions have no smallest rotation: they turn half way round an axis
    perpendicular to d0 and to Y (to X when d0 is nearly along Y).
    """
    a, b = unit(d0), unit(d1)
    dot = float(np.clip(np.dot(a, b), -1.0, 1.0))
    if dot < -1.0 + 1e-12:
        helper = np.array([0.0, 1.0, 0.0]) if abs(a[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
        axis = unit(np.cross(a, helper))
        return np.concatenate([[0.0], axis])
    q = np.concatenate([[1.0 + dot], np.cross(a, b)])  # half-way quaternion, normalised
    return q / np.linalg.norm(q)


def align_signs(quats: np.ndarray) -> np.ndarray:
    """q and -q are one rotation: flip each so it is in the same hemisphere as the last."""
    q = np.array(quats, dtype=np.float64, copy=True)
    for i in range(1, len(q)):
        if np.dot(q[i - 1], q[i]) < 0.0:
            q[i] = -q[i]
    return q


# --------------------------------------------------------------------------- #
# Tangents at keys
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class Neighbours:
    """For each key, the slopes of the segments on either side (per second).

    slope[j] is segment j's chord per second (j = 0 .. n-2); a segment of zero
    length (a cut) has no slope. For key i, `left`/`right` index its segments, -1
    when there is none; `left2`/`right2` the next ones out (PCHIP's end rule);
    `end[i]` is True where the missing side is the track's end, not a cut.
    """

    h: np.ndarray  # (n-1,) segment lengths in seconds
    slope: np.ndarray  # (n-1, d)
    left: np.ndarray
    right: np.ndarray
    left2: np.ndarray
    right2: np.ndarray
    end: np.ndarray  # (n,) bool


def neighbours(times: np.ndarray, slope: np.ndarray, cyclic: bool) -> Neighbours:
    n = len(times)
    h = np.diff(times)
    valid = h > 0
    left = np.full(n, -1)
    right = np.full(n, -1)
    for i in range(n):
        if i >= 1 and valid[i - 1]:
            left[i] = i - 1
        if i <= n - 2 and valid[i]:
            right[i] = i
    end = np.zeros(n, dtype=bool)
    end[0] = end[-1] = True
    if cyclic and n >= 2 and valid[0] and valid[-1]:
        # the loop repeats: the key before the first is the one before the last
        left[0], right[-1] = n - 2, 0
    left2 = np.array([left[s] if s >= 0 else -1 for s in left])
    right2 = np.array([right[s + 1] if s >= 0 and s + 1 < n else -1 for s in right])
    return Neighbours(h=h, slope=slope, left=left, right=right, left2=left2, right2=right2,
                      end=end)


def _pick(values: np.ndarray, index: np.ndarray, width: int) -> np.ndarray:
    """values[index] with rows of zeros where index is -1."""
    if len(values) == 0:
        return np.zeros((len(index), width))
    out = values[np.maximum(index, 0)]
    return np.where((index >= 0)[:, None], out, 0.0)


def _pchip_end(h0, h1, m0, m1) -> np.ndarray:
    """scipy's PCHIP end rule: a one-sided three-point slope, kept shape-preserving."""
    d = ((2 * h0 + h1)[:, None] * m0 - h0[:, None] * m1) / (h0 + h1)[:, None]
    d = np.where(np.sign(d) != np.sign(m0), 0.0, d)
    too_big = (np.sign(m0) != np.sign(m1)) & (np.abs(d) > 3 * np.abs(m0))
    return np.where(too_big, 3 * m0, d)


def smooth_tangents(nb: Neighbours) -> tuple[np.ndarray, np.ndarray]:
    """(arriving, leaving) tangents per second at each key, for `curve: smooth`."""
    n, d = len(nb.left), nb.slope.shape[1] if nb.slope.ndim == 2 else 0
    hz = np.append(nb.h, 0.0)
    dl, dr = _pick(nb.slope, nb.left, d), _pick(nb.slope, nb.right, d)
    hl, hr = hz[nb.left], hz[nb.right]
    has_l, has_r = nb.left >= 0, nb.right >= 0
    # inner keys: the weighted harmonic mean (PCHIP), 0 at an extremum
    w1 = (2 * hr + hl)[:, None]
    w2 = (hr + 2 * hl)[:, None]
    same = (np.sign(dl) * np.sign(dr)) > 0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inner = np.where(same, (w1 + w2) / (w1 / np.where(same, dl, 1) +
                                            w2 / np.where(same, dr, 1)), 0.0)
    tangent = np.where((has_l & has_r)[:, None], inner, 0.0)
    # one side only: flat at the track's ends (it holds), PCHIP's end rule at a cut
    for i in range(n):
        if has_l[i] == has_r[i] or nb.end[i]:
            continue
        if has_r[i]:
            near, far = nb.right[i], nb.right2[i]
        else:
            near, far = nb.left[i], nb.left2[i]
        if far < 0:
            tangent[i] = nb.slope[near]
        else:
            tangent[i] = _pchip_end(nb.h[[near]], nb.h[[far]], nb.slope[[near]],
                                    nb.slope[[far]])[0]
    return tangent, tangent


def tcb_tangents(nb: Neighbours, tension: float, continuity: float,
                 bias: float) -> tuple[np.ndarray, np.ndarray]:
    """(arriving, leaving) tangents per second at each key, Kochanek-Bartels."""
    d = nb.slope.shape[1]
    hz = np.append(nb.h, 0.0)
    hl, hr = hz[nb.left][:, None], hz[nb.right][:, None]
    chord_l = _pick(nb.slope, nb.left, d) * hl  # p_i - p_{i-1}
    chord_r = _pick(nb.slope, nb.right, d) * hr  # p_{i+1} - p_i
    t, c, b = tension, continuity, bias
    # (where a key has no neighbour on one side the scale is infinite and the products
    # not numbers: those keys take `one` below)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = 2.0 / (hl + hr)  # the paper's adjustment for unequal spacing, per second
        arriving = ((1 - t) * (1 + b) * (1 - c) / 2 * chord_l +
                    (1 - t) * (1 - b) * (1 + c) / 2 * chord_r) * scale
        leaving = ((1 - t) * (1 + b) * (1 + c) / 2 * chord_l +
                   (1 - t) * (1 - b) * (1 - c) / 2 * chord_r) * scale
    both = ((nb.left >= 0) & (nb.right >= 0))[:, None]
    one = _pick(nb.slope, np.where(nb.right >= 0, nb.right, nb.left), d) * (1 - t)
    arriving = np.where(both, arriving, one)
    leaving = np.where(both, leaving, one)
    return arriving, leaving


def key_tangents(times: np.ndarray, slope: np.ndarray, curve: str, cyclic: bool,
                 tension: float = 0.0, continuity: float = 0.0,
                 bias: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(arriving, leaving) tangents per second at every key, for `smooth` or `tcb`."""
    nb = neighbours(times, slope, cyclic)
    if curve == "smooth":
        return smooth_tangents(nb)
    return tcb_tangents(nb, tension, continuity, bias)


# --------------------------------------------------------------------------- #
# The curves
# --------------------------------------------------------------------------- #
def _split(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """u clipped to the segment, and what lies beyond it (an ease's overshoot)."""
    inside = np.clip(u, 0.0, 1.0)
    return inside, u - inside


@dataclass(frozen=True, eq=False)
class Curve:
    """Keys as a curve uses them: `values` (n, d), evaluated per segment."""

    values: np.ndarray

    def evaluate(self, seg: np.ndarray, u: np.ndarray) -> np.ndarray:
        raise NotImplementedError


@dataclass(frozen=True, eq=False)
class LinearCurve(Curve):
    def evaluate(self, seg, u):
        a, b = self.values[seg], self.values[seg + 1]
        u = u[:, None]
        return np.where(u == 1.0, b, a + (b - a) * u)  # u = 1 gives b exactly


@dataclass(frozen=True, eq=False)
class StepCurve(Curve):
    def evaluate(self, seg, u):
        return np.where((u >= 1.0)[:, None], self.values[seg + 1], self.values[seg])


@dataclass(frozen=True, eq=False)
class HermiteCurve(Curve):
    """Cubic Hermite per channel; m0, m1: each segment's end tangents times its length."""

    m0: np.ndarray  # (n-1, d)
    m1: np.ndarray

    def evaluate(self, seg, u):
        s, beyond = _split(u)
        s = s[:, None]
        a, b = self.values[seg], self.values[seg + 1]
        s2, s3 = s * s, s * s * s
        h10 = s3 - 2 * s2 + s
        h11 = s3 - s2
        # h00 a + h01 b written as a lerp from the nearer key, by the smaller weight (at
        # most 1/2): it cannot round past either key (1 - h01 near the right key could:
        # a fall from 1 to 0 came out -2.2e-16 just before it), and equal keys stay exact
        t = 1.0 - s
        near_a = a + (b - a) * (s2 * (3.0 - 2.0 * s))  # h01 = 3 s^2 - 2 s^3
        near_b = b + (a - b) * (t * t * (1.0 + 2.0 * s))  # h00 = (1 - s)^2 (1 + 2 s)
        value = np.where(s < 0.5, near_a, near_b) + h10 * self.m0[seg] + h11 * self.m1[seg]
        value = np.where(s == 1.0, b, value)  # the right key exactly
        return value + (b - a) * beyond[:, None]


@dataclass(frozen=True, eq=False)
class BezierCurve(Curve):
    """Per channel, a cubic Bezier in (time, value) per segment (Blender's F-curve).

    `tx` (n-1, 2, d): each segment's two handle times as shares of the segment (0 at
    its left key, 1 at its right), after shortening; `ty` (n-1, 2, d): their values.
    `left` / `right` (n, 2, d): every key's handles as computed, absolute (seconds,
    value), before shortening: what explain and the curve atlas show."""

    tx: np.ndarray
    ty: np.ndarray
    left: np.ndarray
    right: np.ndarray

    def evaluate(self, seg, u):
        s, beyond = _split(u)
        x1, x2 = self.tx[seg, 0], self.tx[seg, 1]  # (m, d)
        a, b = self.values[seg], self.values[seg + 1]
        target = np.broadcast_to(s[:, None], x1.shape)
        r = solve_time(x1, x2, target)
        q = 1.0 - r
        y1, y2 = self.ty[seg, 0], self.ty[seg, 1]
        value = q * q * q * a + 3 * q * q * r * y1 + 3 * q * r * r * y2 + r * r * r * b
        # inside its control values' range, as the curve is (a Bezier lies in their hull):
        # the sum can round past it (1 + 2.2e-16 at a peak of 1)
        value = np.clip(value, np.minimum(np.minimum(a, b), np.minimum(y1, y2)),
                        np.maximum(np.maximum(a, b), np.maximum(y1, y2)))
        value = np.where(target == 1.0, b, np.where(target == 0.0, a, value))
        return value + (b - a) * beyond[:, None]


def solve_time(x1: np.ndarray, x2: np.ndarray, target: np.ndarray,
               iterations: int = 60) -> np.ndarray:
    """The parameter r in [0, 1] at which 3 q^2 r x1 + 3 q r^2 x2 + r^3 (q = 1 - r)
    equals `target`: the time cubic of a Bezier segment from 0 to 1 whose handle times
    x1, x2 lie in [0, 1] (so it never decreases). Newton's method, falling back to
    bisection whenever a step would leave the bracket; vectorised. Each row (the last
    axis: one sample's channels) stops once all its channels are solved, so a row's
    result does not depend on the rows solved beside it."""
    r = np.array(target, dtype=np.float64, copy=True)
    lo = np.zeros_like(r)
    hi = np.ones_like(r)
    for _ in range(iterations):
        q = 1.0 - r
        x = 3 * q * q * r * x1 + 3 * q * r * r * x2 + r * r * r
        f = x - target
        busy = np.abs(f) > 1e-15
        if r.ndim:
            busy = np.broadcast_to(busy.any(axis=-1, keepdims=True), r.shape)
        if not busy.any():
            break
        hi = np.where(busy & (f > 0), r, hi)
        lo = np.where(busy & (f <= 0), r, lo)
        slope = 3 * q * q * x1 + 6 * q * r * (x2 - x1) + 3 * r * r * (1 - x2)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = r - f / slope
        inside = (slope > 0) & (step > lo) & (step < hi)
        r = np.where(busy, np.where(inside, step, 0.5 * (lo + hi)), r)
    return r


def _bezier(times: np.ndarray, v: np.ndarray, handles, smoothing: str,
            cyclic: bool) -> BezierCurve:
    """Handles per channel for each run of keys between cuts, then each segment's
    control points, shortened as Blender shortens them."""
    from animator.tweening import bezier

    n, d = v.shape
    types = handles or [(bezier.CLAMPED, bezier.CLAMPED, None, None)] * n
    left = np.empty((n, 2, d))
    right = np.empty((n, 2, d))
    breaks = [0] + [i + 1 for i in range(n - 1) if times[i + 1] <= times[i]] + [n]
    whole = len(breaks) == 2
    for start, stop in zip(breaks[:-1], breaks[1:]):
        for c in range(d):
            lt, rt, lf, rf = [], [], np.zeros((stop - start, 2)), np.zeros((stop - start, 2))
            for j, i in enumerate(range(start, stop)):
                kind_l, kind_r, free_l, free_r = types[i]
                lt.append(kind_l)
                rt.append(kind_r)
                if free_l is not None:
                    lf[j] = (times[i] + free_l[0], v[i, c] + free_l[1][c])
                if free_r is not None:
                    rf[j] = (times[i] + free_r[0], v[i, c] + free_r[1][c])
            hl, hr = bezier.handles(times[start:stop], v[start:stop, c], lt, rt, lf, rf,
                                    smoothing=smoothing, cyclic=cyclic and whole)
            left[start:stop, :, c] = hl
            right[start:stop, :, c] = hr
    h = np.diff(times)
    tx = np.zeros((max(n - 1, 0), 2, d))
    ty = np.zeros((max(n - 1, 0), 2, d))
    for j in np.flatnonzero(h > 0):
        x0, x3 = np.full(d, times[j]), np.full(d, times[j + 1])
        x1, y1, x2, y2 = bezier.shortened(x0, v[j], right[j, 0], right[j, 1],
                                          left[j + 1, 0], left[j + 1, 1], x3, v[j + 1])
        tx[j, 0], tx[j, 1] = (x1 - x0) / h[j], (x2 - x0) / h[j]
        ty[j, 0], ty[j, 1] = y1, y2
    return BezierCurve(values=v, tx=np.clip(tx, 0.0, 1.0), ty=ty, left=left, right=right)


@dataclass(frozen=True, eq=False)
class SlerpCurve(Curve):
    """Orientations: slerp along the shortest arc (values sign-aligned)."""

    chord: np.ndarray  # (n-1, 3): log(q_i^-1 q_{i+1})

    def evaluate(self, seg, u):
        return qnormalize(qmul(self.values[seg], qexp(self.chord[seg] * u[:, None])))


@dataclass(frozen=True, eq=False)
class QuaternionSpline(Curve):
    """The cumulative cubic Bezier on the unit sphere (C1, unit, exact at keys)."""

    chord: np.ndarray  # (n-1, 3): log(q_i^-1 q_{i+1})
    w1: np.ndarray  # (n-1, 3) the cumulative form's three logs per segment
    w2: np.ndarray
    w3: np.ndarray

    def evaluate(self, seg, u):
        s, beyond = _split(u)
        s = s[:, None]
        b1 = 1 - (1 - s) ** 3
        b2 = 3 * s * s - 2 * s ** 3
        b3 = s ** 3
        q = qmul(qexp(self.w1[seg] * b1), qmul(qexp(self.w2[seg] * b2),
                                               qexp(self.w3[seg] * b3)))
        q = qmul(self.values[seg], qmul(q, qexp(self.chord[seg] * beyond[:, None])))
        return qnormalize(q)


@dataclass(frozen=True, eq=False)
class DirectionCurve(Curve):
    """Directions: `rotations` (a slerp or spline of the chained minimal rotations)
    applied to the first key's unit direction."""

    first: np.ndarray  # (3,) unit
    rotations: Curve

    def evaluate(self, seg, u):
        q = self.rotations.evaluate(seg, u)
        return unit(qrotate(q, np.broadcast_to(self.first, q.shape[:-1] + (3,))))


def _quaternion_spline(times, q, curve, cyclic, tension, continuity, bias) -> Curve:
    chord = qlog(qmul(qconj(q[:-1]), q[1:])) if len(q) > 1 else np.zeros((0, 3))
    if curve == "linear" or len(q) < 2:
        return SlerpCurve(values=q, chord=chord)
    h = np.diff(times)
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.where((h > 0)[:, None], chord / np.where(h > 0, h, 1)[:, None], 0.0)
    arriving, leaving = key_tangents(times, slope, curve, cyclic, tension, continuity, bias)
    w1 = leaving[:-1] * h[:, None] / 3
    w3 = arriving[1:] * h[:, None] / 3
    middle = qmul(qmul(qexp(-w1), qmul(qconj(q[:-1]), q[1:])), qexp(-w3))
    return QuaternionSpline(values=q, chord=chord, w1=w1, w2=qlog(middle), w3=w3)


def build(kind: str, times, values, curve: str = "linear", *, cyclic: bool = False,
          tension: float = 0.0, continuity: float = 0.0, bias: float = 0.0,
          handles=None, smoothing: str = "continuous") -> Curve:
    """The curve through keys (times in seconds, values in the timeline's working space).

    kind: a continuous kind of KINDS ("discrete" always steps). cyclic: the track
    repeats (loop: cycle, iterations above 1), so its end keys take their tangents
    across the seam. handles (bezier): per key (left type, right type, free left,
    free right), a free handle as (time offset, value offsets), else None; None for
    every key of the track's default type.
    """
    times = np.asarray(times, dtype=np.float64)
    if kind == "discrete":  # the timeline maps these indices back to the keys' values
        return StepCurve(values=np.arange(len(times)).reshape(-1, 1))
    if curve == "step":
        return StepCurve(values=np.asarray(values, dtype=np.float64).reshape(len(times), -1))
    if kind == "quaternion":
        q = align_signs(qnormalize(np.asarray(values, dtype=np.float64)))
        return _quaternion_spline(times, q, curve, cyclic, tension, continuity, bias)
    if kind == "direction":
        dirs = unit(np.asarray(values, dtype=np.float64))
        chain = [np.array([1.0, 0.0, 0.0, 0.0])]
        for a, b in zip(dirs[:-1], dirs[1:]):
            chain.append(qnormalize(qmul(rotation_between(a, b), chain[-1])))
        rotations = _quaternion_spline(times, align_signs(np.array(chain)), curve, cyclic,
                                       tension, continuity, bias)
        return DirectionCurve(values=dirs, first=dirs[0], rotations=rotations)
    v = np.asarray(values, dtype=np.float64).reshape(len(times), -1)
    if curve == "bezier":
        return _bezier(times, v, handles, smoothing, cyclic)
    if curve == "linear" or len(times) < 2:
        return LinearCurve(values=v)
    h = np.diff(times)
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.where((h > 0)[:, None], np.diff(v, axis=0) / np.where(h > 0, h, 1)[:, None],
                         0.0)
    arriving, leaving = key_tangents(times, slope, curve, cyclic, tension, continuity, bias)
    return HermiteCurve(values=v, m0=leaving[:-1] * h[:, None], m1=arriving[1:] * h[:, None])


# --------------------------------------------------------------------------- #
# Arc length, for `pace: uniform`
# --------------------------------------------------------------------------- #
@dataclass(frozen=True, eq=False)
class ArcLength:
    """A curve sampled densely: where each sample is and how far along the path.

    seg[k], u[k], points[k]: sample k's segment, progress in it, and value;
    distance[k]: the path length from the first key to it, as the sum of the chords
    between samples (within about (curvature * spacing)^2 / 24 of the true length,
    relatively: 1e-6 or better for 256 samples a segment unless the path turns
    sharply inside one); segment_length[j]: segment j's path length (0 for a cut);
    key_distance[i]: the path length up to key i.
    """

    seg: np.ndarray
    u: np.ndarray
    points: np.ndarray
    distance: np.ndarray
    segment_length: np.ndarray
    key_distance: np.ndarray

    @property
    def length(self) -> float:
        return float(self.distance[-1]) if len(self.distance) else 0.0

    def locate(self, s: np.ndarray, curve: Curve | None = None,
               iterations: int = 3) -> tuple[np.ndarray, np.ndarray]:
        """(segment, progress) of the points at path lengths s.

        Between two samples the progress is first interpolated linearly, then, given
        the `curve`, refined so that the chord from the sample before is exactly the
        length still to go. Beyond the ends (an ease overshooting) the progress runs
        past 0 or 1 on the first or last segment, at the speed of its chord.
        """
        s = np.asarray(s, dtype=np.float64)
        total = self.length
        k = np.clip(np.searchsorted(self.distance, s, side="right") - 1, 0,
                    len(self.distance) - 2)
        d0, d1 = self.distance[k], self.distance[k + 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            f = np.where(d1 > d0, (s - d0) / (d1 - d0), 0.0)
        f = np.clip(f, 0.0, 1.0)
        seg = self.seg[k].copy()
        u0, u1 = self.u[k], self.u[k + 1]
        # a sample pair straddling a segment boundary: the second is that segment's u = 1
        u1 = np.where(self.seg[k + 1] != seg, 1.0, u1)
        u = u0 + (u1 - u0) * f
        before, after = s < 0, s > total
        refine = ~(before | after) & (d1 > d0) & (f > 0) & (f < 1)
        if curve is not None and refine.any():
            r = s[refine] - d0[refine]  # the length still to go from sample k
            lo, hi = u0[refine], u1[refine]
            rate = (d1 - d0)[refine] / (hi - lo)
            start = self.points[k[refine]]
            x = u[refine]
            for _ in range(iterations):
                gap = np.linalg.norm(curve.evaluate(seg[refine], x) - start, axis=1) - r
                x = np.clip(x - gap / rate, lo, hi)
            u[refine] = x
        first, last = self.seg[0], self.seg[-1]
        if before.any():
            seg[before] = first
            u[before] = s[before] / max(self.segment_length[first], 1e-300)
        if after.any():
            seg[after] = last
            u[after] = 1.0 + (s[after] - total) / max(self.segment_length[last], 1e-300)
        return seg, u


def arc_length(curve: Curve, times: np.ndarray, samples: int = 256) -> ArcLength:
    """Sample every segment of positive length `samples` times (plus its end)."""
    times = np.asarray(times, dtype=np.float64)
    h = np.diff(times)
    segs = np.flatnonzero(h > 0)
    grid = np.linspace(0.0, 1.0, samples + 1)
    seg = np.repeat(segs, samples + 1)
    u = np.tile(grid, len(segs))
    points = curve.evaluate(seg, u)
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    steps[(np.arange(len(steps)) + 1) % (samples + 1) == 0] = 0.0  # a cut is no path
    distance = np.concatenate([[0.0], np.cumsum(steps)])
    segment_length = np.zeros(len(h))
    ends = distance[samples::samples + 1]
    starts = distance[0::samples + 1]
    segment_length[segs] = ends - starts
    key_distance = np.zeros(len(times))
    key_distance[1:] = np.cumsum(segment_length)
    return ArcLength(seg=seg, u=u, points=points, distance=distance,
                     segment_length=segment_length, key_distance=key_distance)
