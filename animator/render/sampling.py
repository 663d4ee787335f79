"""Texture sampling: the frame's textures in one buffer, and the texel at a pixel.

`pack_textures` lays every mip level of every texture a frame samples into one float32
buffer (RGB interleaved, row 0 the image's top row) with two small tables, so the
kernels take three arrays whatever the number of textures:

    ttab[t] = (filter code, wrap code, number of levels, first row of tlev)
    tlev[l] = (offset of the level's first float in the buffer, width, height,
               1 / width, 1 / height)                                 (float64)

`texel_run` (which shading.shade_row calls once per run of pixels) finds each pixel's
UV from its raster triangle's planes of u / w, v / w and 1 / w (raster._uv_planes), perspective-correct,
and the UV's screen derivatives exactly from the same planes:

    u = U / W,  du/dx = (A_U - u A_W) / W,  du/dy = (B_U - u B_W) / W   (v alike)

then samples the texture at (s, t) = (u, v) * repeat + offset. Texel centers sit at
half-integers: UV (s, t) is at column s W_k - 1/2, row (1 - t) H_k - 1/2 of level k
(OpenGL's convention, the image's top row first). Filters: `nearest` (level 0, the
texel the point lies in), `bilinear` (level 0, the four nearest texel centers),
`trilinear` (level of detail lod = log2 rho, rho = max(|d(s,t)/dx|, |d(s,t)/dy|) in
texels of level 0, the standard isotropic footprint; lod <= 0 is bilinear on level
0, else bilinear on levels floor(lod) and floor(lod) + 1 mixed by its fraction,
clamped to the last level). Wraps, per texel index i of a level n texels wide (worked out in floating point):
`repeat` i mod n, `clamp` min(max(i, 0), n - 1), `mirror` the image and its mirror
image alternating (period 2 n).

Speed: each filter has its own loop (the filter is per texture, so per run), texel
indices are worked out in floating point and loaded as unsigned integers (numba tests
a signed index for wraparound on every load), and the weights are float32 like the
texels; only trilinear computes the derivatives and a logarithm.

A note on numba's cache: shading.py's kernels link `texel_run`; after changing this
module remove animator/render/__pycache__/*.nbi (docs/rendering.md).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

NEAREST, BILINEAR, TRILINEAR = 0, 1, 2
FILTER_CODES = {"nearest": NEAREST, "bilinear": BILINEAR, "trilinear": TRILINEAR}
REPEAT, CLAMP, MIRROR = 0, 1, 2
WRAP_CODES = {"repeat": REPEAT, "clamp": CLAMP, "mirror": MIRROR}


def no_textures() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The buffer and tables of a frame that samples no texture."""
    return (np.zeros(3, np.float32), np.zeros((1, 4), np.int64), np.ones((1, 5), np.float64))


def pack_textures(textures) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(buffer, ttab, tlev) of `textures` (scene.texture.Texture, in the order their
    indices name them). tlev is float64, its rows (offset, width, height, 1 / width,
    1 / height): the kernels' index arithmetic runs in floating point (module notes)."""
    if not textures:
        return no_textures()
    total = sum(level.size for tex in textures for level in tex.levels)
    buf = np.empty(total, np.float32)
    nlev = sum(len(tex.levels) for tex in textures)
    ttab = np.zeros((len(textures), 4), np.int64)
    tlev = np.zeros((nlev, 5), np.float64)
    at = row = 0
    for t, tex in enumerate(textures):
        ttab[t] = (FILTER_CODES[tex.filter], WRAP_CODES[tex.wrap], len(tex.levels), row)
        for level in tex.levels:
            h, w = level.shape[:2]
            buf[at:at + level.size] = level.reshape(-1)
            tlev[row] = (at, w, h, 1.0 / w, 1.0 / h)
            at += level.size
            row += 1
    return buf, ttab, tlev


_U3 = np.uint64(3)
_U1 = np.uint64(1)
_U2 = np.uint64(2)


@njit(inline="always")
def _wrap_one(xf, fn, inv, wrap):
    """The wrapped texel coordinate (a whole number, as a float) of texel xf on an axis
    of fn texels (inv = 1 / fn): floating-point floors, not integer division (an integer
    modulo costs tens of cycles); the fix-ups take back the rounding of xf * inv."""
    if wrap == REPEAT:
        m = xf - fn * np.floor(xf * inv)
        if m >= fn:
            m -= fn
        elif m < 0.0:
            m += fn
        return m
    if wrap == CLAMP:
        return min(max(xf, 0.0), fn - 1.0)
    period = 2.0 * fn
    m = xf - period * np.floor(xf * 0.5 * inv)
    if m >= period:
        m -= period
    elif m < 0.0:
        m += period
    return m if m < fn else period - 1.0 - m


@njit(inline="always")
def _wrap_pair(xf, fn, inv, wrap):
    """The wrapped coordinates of texels xf and xf + 1 (_wrap_one), as uint64 indices
    (unsigned: numba checks a signed index for wraparound on every load)."""
    m0 = _wrap_one(xf, fn, inv, wrap)
    if wrap == REPEAT:
        m1 = m0 + 1.0
        if m1 >= fn:
            m1 -= fn
    else:
        m1 = _wrap_one(xf + 1.0, fn, inv, wrap)
    return np.uint64(m0), np.uint64(m1)


@njit(inline="always")
def _bilinear(tex, tlev, level, wrap, s, t):
    """Level `level` (a row of tlev) at (s, t), the four nearest texel centers mixed
    (weights in float32, as the texels are)."""
    w = tlev[level, 1]
    return _bilinear_at(tex, np.uint64(tlev[level, 0]), _U3 * np.uint64(w), w,
                        tlev[level, 2], tlev[level, 3], tlev[level, 4], wrap, s, t)


@njit(inline="always")
def _bilinear_at(tex, base, row, w, h, iw, ih, wrap, s, t):
    """_bilinear on the level whose first float is `base`, `row` floats a row, w x h
    texels (iw = 1 / w, ih = 1 / h): a run's constants, read once (texel_run).
    Floors stay floating point (np.floor): no round trip through an integer."""
    x = s * w - 0.5
    y = (1.0 - t) * h - 0.5
    xf = np.floor(x)
    yf = np.floor(y)
    fx = np.float32(x - xf)
    fy = np.float32(y - yf)
    j0, j1 = _wrap_pair(xf, w, iw, wrap)
    i0, i1 = _wrap_pair(yf, h, ih, wrap)
    r0 = base + i0 * row
    r1 = base + i1 * row
    a = r0 + _U3 * j0
    b = r0 + _U3 * j1
    c = r1 + _U3 * j0
    d = r1 + _U3 * j1
    gx = np.float32(1.0) - fx
    gy = np.float32(1.0) - fy
    wa, wb, wc, wd = gy * gx, gy * fx, fy * gx, fy * fx
    return (wa * tex[a] + wb * tex[b] + wc * tex[c] + wd * tex[d],
            wa * tex[a + _U1] + wb * tex[b + _U1] + wc * tex[c + _U1] + wd * tex[d + _U1],
            wa * tex[a + _U2] + wb * tex[b + _U2] + wc * tex[c + _U2] + wd * tex[d + _U2])


@njit(inline="always")
def _nearest_at(tex, base, w, h, iw, ih, wrap, s, t):
    """The texel (s, t) falls in, on the level of _bilinear_at's constants."""
    j = np.uint64(_wrap_one(np.floor(s * w), w, iw, wrap))
    i = np.uint64(_wrap_one(np.floor((1.0 - t) * h), h, ih, wrap))
    k = base + _U3 * (i * np.uint64(w) + j)
    return tex[k], tex[k + _U1], tex[k + _U2]


@njit(inline="always")
def _finite_st(s, t):
    """(s, t), or (0, 0) where either is not finite or lies far beyond any texel."""
    if abs(s) < 1e9 and abs(t) < 1e9:
        return s, t
    return 0.0, 0.0


@njit(inline="always")
def _trilinear(tex, tlev, first, nlev, wrap, s, t, sx, tx, sy, ty):
    """The pyramid from row `first` (nlev levels) at (s, t), its level of detail from
    the screen derivatives (sx, tx) = d(s, t)/dx and (sy, ty) = d(s, t)/dy: the two
    nearest levels' bilinear samples mixed."""
    w0 = tlev[first, 1]
    h0 = tlev[first, 2]
    rx = (sx * w0) ** 2 + (tx * h0) ** 2
    ry = (sy * w0) ** 2 + (ty * h0) ** 2
    rho2 = max(rx, ry)
    # lod = log2 rho = log2(rho^2) / 2 (NaN: the finest level)
    lod = 0.5 * math.log2(rho2) if rho2 > 1.0 else 0.0
    top = float(nlev - 1)
    # one level (the last, or the finest) or two (ki and ki + 1, mixed by f): two sites
    # of _bilinear's inlined code, not three
    one = True
    f = np.float32(0.0)
    if not lod < top:
        ki = first + nlev - 1
    elif lod <= 0.0:
        ki = first
    else:
        one = False
        k = math.floor(lod)
        f = np.float32(lod - k)
        ki = first + np.int64(k)
    r0, g0, b0 = _bilinear(tex, tlev, ki, wrap, s, t)
    if one:
        return r0, g0, b0
    r1, g1, b1 = _bilinear(tex, tlev, ki + 1, wrap, s, t)
    e = np.float32(1.0) - f
    return e * r0 + f * r1, e * g0 + f * g1, e * b0 + f * b1


@njit(inline="always")
def _uv(tpl, r, col, fx, fy):
    """(u, v, 1 / w) at pixel (fx, fy) of raster triangle r from its UV planes (tpl
    columns col ..): perspective-correct."""
    U = (tpl[r, col] + tpl[r, col + 2] * fy) + tpl[r, col + 1] * fx
    V = (tpl[r, col + 3] + tpl[r, col + 5] * fy) + tpl[r, col + 4] * fx
    W = (tpl[r, col + 6] + tpl[r, col + 8] * fy) + tpl[r, col + 7] * fx
    if not W > 0.0:  # (not inside a triangle in front of the eye: rounding)
        W = 1e-300
    iw = 1.0 / W
    return U * iw, V * iw, iw


@njit(cache=True, error_model="numpy")
def texel_run(n, x0, fy, idrow, tpl, col, ti, ou, ov, ru, rv, tex, ttab, tlev, out):
    """The texels of texture ti at pixels x0 .. x0 + n - 1 of a row into out[0..2, :n],
    float32; each pixel's UV from its raster triangle's UV planes (which start at tpl
    column col), times the repeat (ru, rv) plus the offset (ou, ov).

    One call per run of pixels, with a loop of its own per filter (the filter is the
    texture's, the same for the whole run; only trilinear needs the derivatives): a
    call per pixel would pay the arrays' reference counts every time, and inlining the
    sampling into each of shade_row's call sites multiplies its compile time."""
    outr, outg, outb = out[0], out[1], out[2]
    filt, wrap, nlev, first = ttab[ti, 0], ttab[ti, 1], ttab[ti, 2], ttab[ti, 3]
    # level 0's constants, for the filters that sample only it
    base = np.uint64(tlev[first, 0])
    w0, h0, iw0, ih0 = tlev[first, 1], tlev[first, 2], tlev[first, 3], tlev[first, 4]
    row0 = _U3 * np.uint64(w0)
    if filt == NEAREST:
        for k in range(n):
            r = np.uint64(idrow[np.uint64(x0 + k)])
            u, v, iw = _uv(tpl, r, col, float(x0 + k), fy)
            s, t = _finite_st(u * ru + ou, v * rv + ov)
            outr[k], outg[k], outb[k] = _nearest_at(tex, base, w0, h0, iw0, ih0, wrap, s, t)
    elif filt == BILINEAR:
        for k in range(n):
            r = np.uint64(idrow[np.uint64(x0 + k)])
            u, v, iw = _uv(tpl, r, col, float(x0 + k), fy)
            s, t = _finite_st(u * ru + ou, v * rv + ov)
            outr[k], outg[k], outb[k] = _bilinear_at(tex, base, row0, w0, h0, iw0, ih0, wrap,
                                                     s, t)
    else:
        for k in range(n):
            r = np.uint64(idrow[np.uint64(x0 + k)])
            u, v, iw = _uv(tpl, r, col, float(x0 + k), fy)
            # the UV's screen derivatives, exactly from the same planes
            ux = (tpl[r, col + 1] - u * tpl[r, col + 7]) * iw
            uy = (tpl[r, col + 2] - u * tpl[r, col + 8]) * iw
            vx = (tpl[r, col + 4] - v * tpl[r, col + 7]) * iw
            vy = (tpl[r, col + 5] - v * tpl[r, col + 8]) * iw
            s, t = _finite_st(u * ru + ou, v * rv + ov)
            outr[k], outg[k], outb[k] = _trilinear(tex, tlev, first, nlev, wrap, s, t,
                                                   ux * ru, vx * rv, uy * ru, vy * rv)
