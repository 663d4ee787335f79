"""Looking a point up in its light's shadow map: the share of the light that reaches it.

The shadow pass (shadows.py) leaves, per frame, three tables the shading reads:

- the map table (one float64 row per depth map, MAP_COLUMNS): where its texels are in
  the frame's one float32 texel buffer, its size, whether it is orthographic, the
  light's view (a 3x4 matrix taking a point relative to the eye to the light's view
  space: X right, Y up, the light looking down -Z) and the projection's constants;
- the slot table (one row per light with a shadow map this frame, SLOT_COLUMNS): the
  light's row in the light table, its first map and how many (1; 6 for a cube),
  whether it is directional, its position relative to the eye, its direction;
- the texels: an orthographic map holds z_ndc of the nearest caster (linear in the
  distance along the light), a perspective map -near / w, w the caster's depth along
  the map's axis (also nearer = smaller, and as precise near the light as far from
  it: float32 keeps 24 bits of 1 / w wherever it is). An empty texel is +inf.

`visibility` finds the point's texel coordinates (u, v: texel i covers [i, i + 1]) and
its own depth s in the map, and filters: the share of the box of side 2 softness
texels around (u, v) whose texels hold nothing nearer than the point (each texel's
test weighed by the area of the box over it; softness 0: the one texel under the
point). A cube map's face is the one the point's direction from the light points
into most (its largest coordinate); each face covers a little more than its 90
degrees, so that the filter's box never leaves it and the faces meet without seams.

The depth bias (why a lit surface does not shadow itself): each texel's test compares
with the depth the point's own plane (through it, normal N) has at that texel's center
(a receiver-plane depth bias: the slope of the surface as the light sees it, times
the texel's offset, is taken away exactly on planes), less a slope-scaled margin of
BIAS_TEXELS + BIAS_SLOPE (softness + 1) tan(theta) texels, theta the angle between N
and the light (tan theta at most TAN_MAX), which covers what the plane does not: a
smooth normal on a faceted surface, curvature. `shadows.py` says why these values.
"""
from __future__ import annotations

import numpy as np
from numba import njit

# the map table's columns
MP_OFFSET, MP_SIZE, MP_ORTHO = 0, 1, 2
MP_VIEW = 3  # 12: the 3x4 view matrix (rows X, Y, Z) on points relative to the eye
MP_PROJ = 15  # 6: ortho x0, ku, y1, kv, a, b (u = (X - x0) ku, v = (y1 - Y) kv,
#               s = a (-Z) + b); perspective t (tan of the half field of view), near
MAP_WIDTH = 21
# the slot table's columns
SL_LIGHT, SL_MAP, SL_MAPS, SL_DIRECTIONAL = 0, 1, 2, 3
SL_POS = 4  # 3: the light's position relative to the eye
SL_DIR = 7  # 3: its unit travel direction (directional)
SLOT_WIDTH = 10

# the depth bias, in texels of the map at the point (see the module's docstring)
BIAS_TEXELS = 0.5
BIAS_SLOPE = 0.25
TAN_MAX = 12.0
_COS_MIN = 1.0 / np.sqrt(1.0 + TAN_MAX * TAN_MAX)


def empty_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray, float, np.ndarray]:
    """The shadow tables of a frame without shadow maps: the map table, the texels, the
    slot table, the softness, and each raster triangle's unit face normal as seen
    (float32 (R, 3); frame.py fills it in once the triangles are set up)."""
    return (np.zeros((0, MAP_WIDTH)), np.zeros(0, np.float32), np.zeros((0, SLOT_WIDTH)), 0.0,
            np.zeros((0, 3), np.float32))


@njit(inline="always")
def no_shadows():
    """empty_tables(), inside a kernel."""
    return (np.zeros((0, MAP_WIDTH)), np.zeros(0, np.float32), np.zeros((0, SLOT_WIDTH)), 0.0,
            np.zeros((0, 3), np.float32))


@njit(inline="always")
def _filtered(sdata, off, size, u, v, thr, gu, gv, rad):
    """The share of the box of half-width rad (texels) around (u, v) whose texels hold
    a depth >= the threshold there, thr + (texel center - (u, v)) . (gu, gv); texels
    outside the map are lit."""
    if rad <= 0.0:
        i = np.int64(np.floor(u))
        j = np.int64(np.floor(v))
        if i < 0 or j < 0 or i >= size or j >= size:
            return 1.0
        t = thr + ((i + 0.5) - u) * gu + ((j + 0.5) - v) * gv
        return 1.0 if sdata[np.uint64(off + j * size + i)] >= t else 0.0
    u0 = u - rad
    u1 = u + rad
    v0 = v - rad
    v1 = v + rad
    i0 = np.int64(np.floor(u0))
    i1 = np.int64(np.floor(u1))
    j0 = np.int64(np.floor(v0))
    j1 = np.int64(np.floor(v1))
    acc = 0.0
    for j in range(j0, j1 + 1):
        wy = min(j + 1.0, v1) - max(float(j), v0)
        if j < 0 or j >= size:
            acc += wy * (u1 - u0)
            continue
        row = off + j * size
        tj = thr + ((j + 0.5) - v) * gv
        for i in range(i0, i1 + 1):
            wx = min(i + 1.0, u1) - max(float(i), u0)
            if i < 0 or i >= size:
                acc += wx * wy
                continue
            if sdata[np.uint64(row + i)] >= tj + ((i + 0.5) - u) * gu:
                acc += wx * wy
    return acc / ((u1 - u0) * (v1 - v0))


@njit(inline="always")
def _clamped(gx, gy, limit):
    """(gx, gy) scaled down to length `limit` if longer."""
    g = np.sqrt(gx * gx + gy * gy)
    if g > limit:
        f = limit / g
        return gx * f, gy * f
    return gx, gy


@njit(inline="always")
def visibility(slot, px, py, pz, nx, ny, nz, sh):
    """The share in [0, 1] of shadow slot `slot`'s light that reaches the point P
    (px, py, pz: relative to the eye) on a face of unit normal N (the face's own, as
    the map holds it, not a smooth normal), through its map (sh: the map table, the
    texels, the slot table, the softness, ...). 1 on a face turned away from the light:
    no face shadows itself, and its smooth lighting fades out there."""
    smaps, sdata, slots, rad = sh[0], sh[1], sh[2], sh[3]
    if slots[slot, SL_DIRECTIONAL] != 0.0:
        lx, ly, lz = slots[slot, SL_DIR], slots[slot, SL_DIR + 1], slots[slot, SL_DIR + 2]
    else:
        lx = px - slots[slot, SL_POS]
        ly = py - slots[slot, SL_POS + 1]
        lz = pz - slots[slot, SL_POS + 2]
        d = np.sqrt(lx * lx + ly * ly + lz * lz)
        if not d > 0.0:
            return 1.0
        lx /= d
        ly /= d
        lz /= d
    c = -(nx * lx + ny * ly + nz * lz)
    if not c > 0.0:
        return 1.0
    c = max(c, _COS_MIN)
    tan = np.sqrt(max(1.0 - c * c, 0.0)) / c
    row = np.int64(slots[slot, SL_MAP])
    if slots[slot, SL_MAPS] == 6.0:  # a cube: the face the direction points into most
        ax, ay, az = abs(lx), abs(ly), abs(lz)
        if ax >= ay and ax >= az:
            row += 0 if lx > 0.0 else 1
        elif ay >= az:
            row += 2 if ly > 0.0 else 3
        else:
            row += 4 if lz > 0.0 else 5
    r = np.uint64(row)
    X = smaps[r, 3] * px + smaps[r, 4] * py + smaps[r, 5] * pz + smaps[r, 6]
    Y = smaps[r, 7] * px + smaps[r, 8] * py + smaps[r, 9] * pz + smaps[r, 10]
    Z = smaps[r, 11] * px + smaps[r, 12] * py + smaps[r, 13] * pz + smaps[r, 14]
    NX = smaps[r, 3] * nx + smaps[r, 4] * ny + smaps[r, 5] * nz
    NY = smaps[r, 7] * nx + smaps[r, 8] * ny + smaps[r, 9] * nz
    NZ = smaps[r, 11] * nx + smaps[r, 12] * ny + smaps[r, 13] * nz
    size = np.int64(smaps[r, MP_SIZE])
    off = np.int64(smaps[r, MP_OFFSET])
    margin = BIAS_TEXELS + BIAS_SLOPE * (rad + 1.0) * tan
    if smaps[r, MP_ORTHO] != 0.0:
        x0, ku, y1, kv = smaps[r, 15], smaps[r, 16], smaps[r, 17], smaps[r, 18]
        a, b = smaps[r, 19], smaps[r, 20]
        u = (X - x0) * ku
        v = (y1 - Y) * kv
        s = a * (-Z) + b
        # the plane's depth per unit of light-space X and Y, at most TAN_MAX
        gx, gy = 0.0, 0.0
        if NZ > 0.0:
            gx, gy = _clamped(NX / NZ, NY / NZ, TAN_MAX)
        texel = max(1.0 / ku, 1.0 / kv)
        return _filtered(sdata, off, size, u, v, s - a * texel * margin, a * gx / ku,
                         -a * gy / kv, rad)
    w = -Z
    t, near = smaps[r, 15], smaps[r, 16]
    if not w > near:
        return 1.0
    iwt = 1.0 / (w * t)
    u = (X * iwt + 1.0) * 0.5 * size
    v = (1.0 - Y * iwt) * 0.5 * size
    s = -near / w
    texel = 2.0 * t * w / size
    ds = near / (w * w)  # ds / dw
    # s is affine in (u, v) over the plane N . Q = N . P: its slope per texel
    cq = NX * X + NY * Y + NZ * Z
    gu, gv = 0.0, 0.0
    if cq < 0.0:
        k = near * t * (2.0 / size) / cq
        gu, gv = _clamped(-NX * k, NY * k, ds * texel * TAN_MAX)
    return _filtered(sdata, off, size, u, v, s - ds * texel * margin, gu, gv, rad)
