"""Bezier handles of one channel, computed as Blender 3.4 computes an F-curve's.

`curve: bezier` evaluates each channel as Blender evaluates an F-curve whose keys use
Bezier interpolation and whose extrapolation is constant. This module computes the
handles: where the two control points between keys lie, in (time, value).

The rules, following Blender's source (blenkernel's curve.cc and fcurve.cc):

1. Every key is first given handles on its own (`_key_handles`, Blender's
   calchandleNurb_intern for F-curves): `auto` and `auto-clamped` handles point along
   the average of the slopes to the neighbouring keys (a missing neighbour is the
   other one mirrored), reaching a third of the interval in time when smoothing is
   `continuous`, or 1/2.5614 of it when it is `none` (then each side is also kept
   within 5 times the other). `auto-clamped` handles are flat at a key that is a
   local extreme, and never reach past the value of the neighbouring key (the other
   handle is then turned to stay in line). `vector` handles point a third of the way
   to the neighbouring key. Free handles stay where they are written, their times
   kept on their own side of the key.
2. The first and last key, when both their handles are automatic, get flat handles,
   since the value holds before and after them (constant extrapolation); unless the
   track repeats (`cyclic`: Blender's Cycles modifier), when the keys before the first
   and after the last are the other end's neighbours, shifted by one cycle.
3. With `smoothing: continuous` (Blender's Continuous Acceleration) each run of keys
   whose handles are both automatic and not locked flat by rule 1 or 2 has its handle
   values solved together so the curve's acceleration is continuous at every inner
   key (a tridiagonal system, cyclic when the whole track repeats), with the
   `auto-clamped` limits enforced by locking handles that overshoot and releasing them
   when they pull back (Blender's bezier_handle_calc_smooth_fcurve and
   tridiagonal_solve_with_limits).

Evaluation (animator.tweening.curves.BezierCurve) shortens a handle that reaches past
the other key of its segment in time, keeping its direction (Blender's
BKE_fcurve_correct_bezpart), and solves the time cubic for the curve parameter.

This runs once per track when the timeline is compiled: plain Python over the keys,
numpy arrays out.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

FREE = "free"
AUTO = "auto"
CLAMPED = "auto-clamped"
VECTOR = "vector"
AUTOMATIC = (AUTO, CLAMPED)
COMPUTED = (AUTO, CLAMPED, VECTOR)
#: Blender's auto handle length constant: a handle reaches 1/2.5614 of its interval
#: in time without smoothing.
_AUTO_LENGTH = 2.5614


class _Key:
    """One key of one channel while its handles are worked out."""

    __slots__ = ("x", "y", "h1", "h2", "left", "right", "locked")

    def __init__(self, x: float, y: float, h1: str, h2: str, left, right):
        self.x, self.y = float(x), float(y)
        self.h1, self.h2 = h1, h2
        self.left = [float(left[0]), float(left[1])]
        self.right = [float(right[0]), float(right[1])]
        self.locked = False  # Blender's HD_AUTOTYPE_LOCKED_FINAL

    def shifted(self, dx: float, dy: float) -> "_Key":
        return _Key(self.x + dx, self.y + dy, self.h1, self.h2,
                    (self.left[0] + dx, self.left[1] + dy),
                    (self.right[0] + dx, self.right[1] + dy))

    @property
    def automatic(self) -> bool:
        """Both handles automatic (Blender's BEZT_IS_AUTOH)."""
        return self.h1 in AUTOMATIC and self.h2 in AUTOMATIC

    @property
    def clamped(self) -> bool:
        return CLAMPED in (self.h1, self.h2)

    @property
    def free_auto(self) -> bool:
        return self.automatic and not self.locked


# --------------------------------------------------------------------------- pass 1
def _key_handles(k: _Key, prev: _Key | None, nxt: _Key | None, smoothing: bool) -> None:
    """One key's handles from its neighbours (rule 1)."""
    k.locked = False
    if k.h1 == FREE and k.h2 == FREE:
        return
    x, y = k.x, k.y
    p1 = (prev.x, prev.y) if prev is not None else (2 * x - nxt.x, 2 * y - nxt.y)
    p3 = (nxt.x, nxt.y) if nxt is not None else (2 * x - p1[0], 2 * y - p1[1])
    ax, ay = x - p1[0], y - p1[1]
    bx, by = p3[0] - x, p3[1] - y
    len_a = ax if ax != 0 else 1.0
    len_b = bx if bx != 0 else 1.0
    if k.h1 in AUTOMATIC or k.h2 in AUTOMATIC:
        tx = bx / len_b + ax / len_a
        ty = by / len_b + ay / len_a
        length = (6.0 / _AUTO_LENGTH if smoothing else tx) * _AUTO_LENGTH
        if length != 0:
            left_clipped = right_clipped = False
            if not smoothing:
                len_a = min(len_a, 5 * len_b)
                len_b = min(len_b, 5 * len_a)
            both = prev is not None and nxt is not None
            if k.h1 in AUTOMATIC:
                share = len_a / length
                k.left = [x - tx * share, y - ty * share]
                if k.h1 == CLAMPED and both:
                    d1, d2 = prev.y - y, nxt.y - y
                    if (d1 <= 0 and d2 <= 0) or (d1 >= 0 and d2 >= 0):
                        k.left[1] = y  # a local extreme: flat
                        k.locked = True
                    elif (d1 <= 0 and prev.y > k.left[1]) or (d1 > 0 and prev.y < k.left[1]):
                        k.left[1] = prev.y  # not past the neighbour's value
                        left_clipped = True
            if k.h2 in AUTOMATIC:
                share = len_b / length
                k.right = [x + tx * share, y + ty * share]
                if k.h2 == CLAMPED and both:
                    d1, d2 = prev.y - y, nxt.y - y
                    if (d1 <= 0 and d2 <= 0) or (d1 >= 0 and d2 >= 0):
                        k.right[1] = y
                        k.locked = True
                    elif (d1 <= 0 and nxt.y < k.right[1]) or (d1 > 0 and nxt.y > k.right[1]):
                        k.right[1] = nxt.y
                        right_clipped = True
            if left_clipped or right_clipped:  # keep the two handles in line
                left_x, right_x = k.left[0] - x, x - k.right[0]
                if left_clipped:
                    k.right[1] = y + ((y - k.left[1]) / left_x) * right_x
                else:
                    k.left[1] = y + ((y - k.right[1]) / right_x) * left_x
    if k.h1 == VECTOR:
        k.left = [x - ax / 3, y - ay / 3]
    if k.h2 == VECTOR:
        k.right = [x + bx / 3, y + by / 3]


def _first_pass(keys: list[_Key], smoothing: bool, cyclic: bool) -> bool:
    """Rules 1 and 2 over every key; True when the curve is treated as a cycle."""
    n = len(keys)
    first, last = keys[0], keys[-1]
    cycle = cyclic and first.automatic and last.automatic
    prev = keys[n - 2].shifted(first.x - last.x, first.y - last.y) if cycle else None
    for i, k in enumerate(keys):
        k.left[0] = min(k.left[0], k.x)  # a handle's time stays on its own side
        k.right[0] = max(k.right[0], k.x)
        if i + 1 < n:
            nxt = keys[i + 1]
        else:
            nxt = keys[1].shifted(last.x - first.x, last.y - first.y) if cycle else None
        _key_handles(k, prev, nxt, smoothing)
        if k.automatic and not cycle and i in (0, n - 1):  # constant extrapolation
            k.left[1] = k.right[1] = k.y
            k.locked = True
        prev = k
    if cycle and (first.locked or last.locked):
        for k in (first, last):
            k.left[1] = k.right[1] = k.y
            k.locked = True
    return cycle


# --------------------------------------------------------------------------- pass 2
def _thomas(a, b, c, d, count: int) -> list[float] | None:
    """A tridiagonal system, forward and back (Blender's BLI_tridiagonal_solve)."""
    cp = [0.0] * count
    dp = [0.0] * count
    try:
        cp[0] = c[0] / b[0]
        dp[0] = d[0] / b[0]
        for i in range(1, count):
            denominator = b[i] - a[i] * cp[i - 1]
            cp[i] = c[i] / denominator
            dp[i] = (d[i] - a[i] * dp[i - 1]) / denominator
    except ZeroDivisionError:
        return None
    x = [0.0] * count
    x[count - 1] = dp[count - 1]
    for i in range(count - 2, -1, -1):
        x[i] = dp[i] - cp[i] * x[i + 1]
    return x if all(math.isfinite(v) for v in x) else None


def _cyclic_solve(a, b, c, d, count: int) -> list[float] | None:
    """A cyclic tridiagonal system: a[0] couples to the last unknown, c[-1] to the
    first (Blender's BLI_tridiagonal_solve_cyclic)."""
    if count == 1:
        total = a[0] + b[0] + c[0]
        return [d[0] / total] if total != 0 and math.isfinite(d[0] / total) else None
    if count == 2:
        return _thomas([0.0, a[1] + c[1]], b, [a[0] + c[0], 0.0], d, 2)
    a0, cn = a[0], c[count - 1]
    if a0 == 0 and cn == 0:
        return _thomas(a, b, c, d, count)
    b2 = list(b[:count])
    b2[0] -= a0
    b2[count - 1] -= cn
    u = [0.0] * count
    u[0], u[count - 1] = a0, cn
    z = _thomas(a, b2, c, u, count)
    x = _thomas(a, b2, c, d, count)
    if z is None or x is None:
        return None
    coeff = (x[0] + x[count - 1]) / (1.0 + z[0] + z[count - 1])
    result = [x[i] - coeff * z[i] for i in range(count)]
    return result if math.isfinite(coeff) else None


def _solve_within(a, b, c, d, low, high, count: int) -> list[float] | None:
    """Solve, locking unknowns that leave [low, high] at the bound they passed and
    releasing a locked one (twice at most) when its equation pulls it back inside
    (Blender's tridiagonal_solve_with_limits)."""
    a0, b0, c0, d0 = list(a), list(b), list(c), list(d)
    locked = [False] * count
    unlocks = [0] * count
    for _ in range(64 * count + 64):  # it ends much sooner; this only guards
        h = _cyclic_solve(a, b, c, d, count)
        if h is None:
            return None
        overshoot = unlocked = locked_now = False
        every = False
        while True:
            for i in range(count):
                if low[i] <= h[i] <= high[i]:
                    continue
                overshoot = True
                target = high[i] if h[i] > high[i] else low[i]
                # first lock only the handles whose bound is not 0, if there are any
                if target != 0 or every:
                    locked[i] = True
                    a[i], b[i], c[i], d[i] = 0.0, 1.0, 0.0, target
                    locked_now = True
            every = True
            if not (overshoot and not locked_now):
                break
        if not locked_now:
            for i in range(count):
                if not locked[i] or unlocks[i] >= 2:
                    continue
                state = (a0[i] * h[(i + count - 1) % count] + b0[i] * h[i]
                         + c0[i] * h[(i + 1) % count] - d0[i])
                relax = -state * b0[i]
                if (relax > 0 and h[i] < high[i]) or (relax < 0 and h[i] > low[i]):
                    a[i], b[i], c[i], d[i] = a0[i], b0[i], c0[i], d0[i]
                    locked[i] = False
                    unlocks[i] += 1
                    unlocked = True
        if not (overshoot or unlocked):
            return h
    return h


def _limit(high, low, i: int, dy: float, clamped: bool) -> None:
    """auto-clamped: the handle may neither reverse nor pass its neighbour's value."""
    if not clamped:
        return
    if dy > 0:
        high[i] = min(high[i], dy)
        low[i] = 0.0
    elif dy < 0:
        high[i] = 0.0
        low[i] = max(low[i], dy)
    else:
        high[i] = low[i] = 0.0


def _output(k: _Key, right: bool, dy: float, endpoint: bool) -> None:
    """Set a computed handle's value offset (its time stays); at the ends of the
    curve the other handle mirrors it."""
    own, other = (k.h2, k.h1) if right else (k.h1, k.h2)
    if own not in COMPUTED:
        return
    handle = k.right if right else k.left
    handle[1] = k.y + dy
    if endpoint and other in COMPUTED:
        mirrored = [2 * k.x - handle[0], 2 * k.y - handle[1]]
        if right:
            k.left = mirrored
        else:
            k.right = mirrored


def _solve_end(k: _Key, kind: str, end: bool) -> bool:
    return kind == VECTOR or (end and kind in AUTOMATIC and not k.locked)


def _adjust(size: list[float], dx: float) -> float:
    """A fixed handle whose time is not a third of its interval changes the
    equation next to it; a handle reaching past the interval is first scaled in."""
    fac = dx / (size[0] + dx / 3)
    if fac < 1:
        size[0] *= fac
        size[1] *= fac
    return 1 - 3 * size[0] / dx


def _smooth_run(keys: list[_Key], start: int, count: int, cycle: bool) -> None:
    """Continuous acceleration over keys start .. start + count - 1 (rule 3)."""
    total = len(keys)
    if count < 2:
        return
    full = start == 0 and count == total and cycle
    first = keys[start]
    last = keys[start + count - total if start + count > total else start + count - 1]
    solve_first = _solve_end(first, first.h2, start == 0)
    solve_last = _solve_end(last, last.h1, start + count == total)
    if count == 2 and not full and solve_first == solve_last:
        return
    dx, dy = [math.nan] * count, [math.nan] * count
    j = start + 1
    for i in range(1, count):
        dx[i] = keys[j].x - keys[j - 1].x
        dy[i] = keys[j].y - keys[j - 1].y
        if cycle and j == total - 1:
            j = 0
        j += 1
    ratio = [1.0] * count
    if full:
        dx[0], dy[0] = dx[count - 1], dy[count - 1]
        ratio[0] = ratio[count - 1] = dx[1] / dx[0]
    for i in range(1, count - 1):
        ratio[i] = dx[i + 1] / dx[i]
    high, low = [math.inf] * count, [-math.inf] * count
    clamped = first.clamped
    j = start + 1
    for i in range(1, count):
        before, clamped = clamped, keys[j].clamped
        if cycle and j == total - 1:
            j = 0
            clamped = clamped or keys[0].clamped
        _limit(high, low, i - 1, dy[i], before)
        _limit(high, low, i, dy[i] * ratio[i], clamped)
        j += 1
    a, b, c, d = [0.0] * count, [0.0] * count, [0.0] * count, [0.0] * count

    def continuous(i: int) -> None:
        a[i] = ratio[i] * ratio[i]
        b[i] = 2.0 * (ratio[i] + 1)
        c[i] = 1.0 / ratio[i + 1]
        d[i] = dy[i] * ratio[i] * ratio[i] + dy[i + 1]

    def fixed(i: int, value: float) -> None:
        a[i], b[i], c[i], d[i] = 0.0, 1.0, 0.0, value

    solve_count = count
    first_adjust = last_adjust = 0.0
    if full:
        solve_count = count - 1
        low[0] = max(low[0], low[count - 1])
        high[0] = min(high[0], high[count - 1])
        solve_first = solve_last = True
        continuous(0)
    else:
        if not solve_first:
            size = [first.right[0] - first.x, first.right[1] - first.y]
            first_adjust = _adjust(size, dx[1])
            fixed(0, size[1])
        else:  # no acceleration at the start
            a[0], b[0], c[0], d[0] = 0.0, 2.0, 1.0 / ratio[1], dy[1]
        if not solve_last:
            size = [last.x - last.left[0], last.y - last.left[1]]
            last_adjust = _adjust(size, dx[count - 1])
            fixed(count - 1, size[1])
        else:  # no acceleration at the end
            n = count - 1
            a[n], b[n], c[n], d[n] = ratio[n] ** 2, 2.0 * ratio[n], 0.0, dy[n] * ratio[n] ** 2
    for i in range(1, count - 1):
        continuous(i)
    if not full:
        if count > 2 or solve_last:
            b[1] += ratio[1] * first_adjust
        if count > 2 or solve_first:
            b[count - 2] += last_adjust
    h = _solve_within(a[:solve_count], b[:solve_count], c[:solve_count], d[:solve_count],
                      low[:solve_count], high[:solve_count], solve_count)
    if h is None:
        return
    h = h + [h[0]] if full else h
    j = start + 1
    for i in range(1, count - 1):
        end = j == total - 1
        _output(keys[j], False, -h[i] / ratio[i], end)
        if end:
            j = 0
        _output(keys[j], True, h[i], end)
        j += 1
    if solve_first:
        _output(first, True, h[0], start == 0)
    if solve_last:
        _output(last, False, -h[count - 1] / ratio[count - 1], start + count == total)


def _smooth(keys: list[_Key], cycle: bool) -> None:
    """Rule 3 over every run of freely automatic keys (Blender's
    BKE_nurb_handle_smooth_fcurve)."""
    total = len(keys)
    cycle = cycle and keys[0].free_auto and keys[-1].free_auto
    base = 0
    if cycle:
        base = next((i for i in range(1, total - 1) if not keys[i].free_auto), 0)
        if base == 0:
            _smooth_run(keys, 0, total, cycle)
            return
    start, count = base, 1
    j = start + 1
    for _ in range(1, total):
        if j == total - 1 and cycle:
            j = 0
        if not keys[j].free_auto:
            _smooth_run(keys, start, count + 1, cycle)
            start, count = j, 1
        else:
            count += 1
        j += 1
    if count > 1:
        _smooth_run(keys, start, count, cycle)


# --------------------------------------------------------------------------- API
def handles(times: Sequence[float], values: Sequence[float], left_types: Sequence[str],
            right_types: Sequence[str], left_free=None, right_free=None, *,
            smoothing: str = "continuous", cyclic: bool = False
            ) -> tuple[np.ndarray, np.ndarray]:
    """(left, right): each key's handles as (n, 2) arrays of absolute (time, value).

    `left_types` / `right_types`: per key, a handle type or FREE; `left_free` /
    `right_free`: (n, 2) absolute positions used where the side is FREE. `cyclic`:
    the curve repeats (rule 2). Keys must be at increasing times; fewer than two keys
    have nothing to shape (their handles sit on the keys).
    """
    n = len(times)
    left_free = np.asarray(left_free if left_free is not None else np.zeros((n, 2)), float)
    right_free = np.asarray(right_free if right_free is not None else np.zeros((n, 2)),
                            float)
    keys = []
    for i in range(n):
        at = (times[i], values[i])
        keys.append(_Key(times[i], values[i], left_types[i], right_types[i],
                         left_free[i] if left_types[i] == FREE else at,
                         right_free[i] if right_types[i] == FREE else at))
    if n >= 2:
        on = smoothing != "none"
        cycle = _first_pass(keys, on, cyclic)
        if on:
            _smooth(keys, cycle)
    left = np.array([k.left for k in keys], dtype=np.float64).reshape(n, 2)
    right = np.array([k.right for k in keys], dtype=np.float64).reshape(n, 2)
    return left, right


def shortened(x0: np.ndarray, y0: np.ndarray, x1: np.ndarray, y1: np.ndarray,
              x2: np.ndarray, y2: np.ndarray, x3: np.ndarray, y3: np.ndarray):
    """A segment's control points with each handle that reaches past the other key in
    time scaled back along itself to reach it exactly (Blender's
    BKE_fcurve_correct_bezpart), vectorised over segments."""
    span = x3 - x0
    reach1, reach2 = np.abs(x0 - x1), np.abs(x3 - x2)
    with np.errstate(divide="ignore", invalid="ignore"):
        f1 = np.where(reach1 > span, span / reach1, 1.0)
        f2 = np.where(reach2 > span, span / reach2, 1.0)
    return (x0 + f1 * (x1 - x0), y0 + f1 * (y1 - y0),
            x3 + f2 * (x2 - x3), y3 + f2 * (y2 - y3))
