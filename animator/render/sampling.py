"""Texture sampling: the frame's textures in one buffer, and the texel at a pixel.

`pack_textures` lays every mip level of every texture a frame samples into one float32
buffer (RGB interleaved, row 0 the image's top row) with two small tables, so the
kernels take three arrays whatever the number of textures:

    ttab[t] = (filter code, wrap code, number of levels, first row of tlev)
    tlev[l] = (offset of the level's first float in the buffer, width, height)

`pixel_texel` (inlined into shading.shade_row) finds a pixel's UV from its raster
triangle's planes of u / w, v / w and 1 / w (raster._uv_planes), perspective-correct,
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

A note on numba's cache: this module is inlined into shading.py's kernels; after
changing it remove animator/render/__pycache__/*.nbi (docs/rendering.md).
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
    return (np.zeros(3, np.float32), np.zeros((1, 4), np.int64), np.zeros((1, 3), np.int64))


def pack_textures(textures) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(buffer, ttab, tlev) of `textures` (scene.texture.Texture, in the order their
    indices name them)."""
    if not textures:
        return no_textures()
    total = sum(level.size for tex in textures for level in tex.levels)
    buf = np.empty(total, np.float32)
    nlev = sum(len(tex.levels) for tex in textures)
    ttab = np.zeros((len(textures), 4), np.int64)
    tlev = np.zeros((nlev, 3), np.int64)
    at = row = 0
    for t, tex in enumerate(textures):
        ttab[t] = (FILTER_CODES[tex.filter], WRAP_CODES[tex.wrap], len(tex.levels), row)
        for level in tex.levels:
            h, w = level.shape[:2]
            buf[at:at + level.size] = level.reshape(-1)
            tlev[row] = (at, w, h)
            at += level.size
            row += 1
    return buf, ttab, tlev


@njit
def _wrap2(xf, n, wrap):
    """The wrapped texel indices of texel xf (a whole number, as a float) and of the
    next one, xf + 1, on an axis of n texels (floating-point floors, not integer
    division: an integer modulo costs tens of cycles)."""
    fn = float(n)
    if wrap == REPEAT:
        j0 = np.int64(xf - fn * math.floor(xf / fn))
        j1 = j0 + 1
        return j0, (j1 if j1 < n else j1 - n)
    if wrap == CLAMP:
        j0 = np.int64(min(max(xf, 0.0), fn - 1.0))
        j1 = np.int64(min(max(xf + 1.0, 0.0), fn - 1.0))
        return j0, j1
    period = 2 * n
    m0 = np.int64(xf - 2.0 * fn * math.floor(xf / (2.0 * fn)))
    m1 = m0 + 1
    m1 = m1 if m1 < period else m1 - period
    return (m0 if m0 < n else period - 1 - m0), (m1 if m1 < n else period - 1 - m1)


@njit
def _fetch(tex, off, w, i, j):
    k = np.uint64(off + 3 * (i * w + j))
    return tex[k], tex[k + np.uint64(1)], tex[k + np.uint64(2)]


@njit
def _bilinear(tex, tlev, level, wrap, s, t):
    """Level `level` (a row of tlev) at (s, t), the four nearest texel centers mixed."""
    off, w, h = tlev[level, 0], tlev[level, 1], tlev[level, 2]
    x = s * w - 0.5
    y = (1.0 - t) * h - 0.5
    xf = math.floor(x)
    yf = math.floor(y)
    fx = x - xf
    fy = y - yf
    j0, j1 = _wrap2(xf, w, wrap)
    i0, i1 = _wrap2(yf, h, wrap)
    a0, a1, a2 = _fetch(tex, off, w, i0, j0)
    b0, b1, b2 = _fetch(tex, off, w, i0, j1)
    c0, c1, c2 = _fetch(tex, off, w, i1, j0)
    d0, d1, d2 = _fetch(tex, off, w, i1, j1)
    gx = 1.0 - fx
    gy = 1.0 - fy
    return (gy * (gx * a0 + fx * b0) + fy * (gx * c0 + fx * d0),
            gy * (gx * a1 + fx * b1) + fy * (gx * c1 + fx * d1),
            gy * (gx * a2 + fx * b2) + fy * (gx * c2 + fx * d2))


@njit
def sample(tex, ttab, tlev, ti, s, t, sx, tx, sy, ty):
    """Texture ti at (s, t), its screen derivatives (sx, tx) = d(s, t)/dx and (sy, ty)
    = d(s, t)/dy: the texel's RGB (working space)."""
    filt, wrap, nlev, first = ttab[ti, 0], ttab[ti, 1], ttab[ti, 2], ttab[ti, 3]
    if not (abs(s) < 1e9 and abs(t) < 1e9):  # not finite, or far beyond any texel
        s = 0.0
        t = 0.0
    if filt == NEAREST:
        off, w, h = tlev[first, 0], tlev[first, 1], tlev[first, 2]
        j = _wrap2(math.floor(s * w), w, wrap)[0]
        i = _wrap2(math.floor((1.0 - t) * h), h, wrap)[0]
        r, g, b = _fetch(tex, off, w, i, j)
        return np.float64(r), np.float64(g), np.float64(b)
    if filt == BILINEAR:
        return _bilinear(tex, tlev, first, wrap, s, t)
    w0 = float(tlev[first, 1])
    h0 = float(tlev[first, 2])
    rx = (sx * w0) ** 2 + (tx * h0) ** 2
    ry = (sy * w0) ** 2 + (ty * h0) ** 2
    rho2 = max(rx, ry)
    # lod = log2 rho = log2(rho^2) / 2 (NaN: the finest level)
    lod = 0.5 * math.log2(rho2) if rho2 > 1.0 else 0.0
    top = float(nlev - 1)
    if not lod < top:
        return _bilinear(tex, tlev, first + nlev - 1, wrap, s, t)
    if lod <= 0.0:
        return _bilinear(tex, tlev, first, wrap, s, t)
    k = math.floor(lod)
    f = lod - k
    ki = first + np.int64(k)
    r0, g0, b0 = _bilinear(tex, tlev, ki, wrap, s, t)
    r1, g1, b1 = _bilinear(tex, tlev, ki + 1, wrap, s, t)
    e = 1.0 - f
    return e * r0 + f * r1, e * g0 + f * g1, e * b0 + f * b1


@njit
def pixel_texel(tpl, r, col, fx, fy, ti, ou, ov, ru, rv, tex, ttab, tlev):
    """The texel of texture ti seen at pixel (fx, fy) of raster triangle r, whose UV
    planes start at tpl column col; (ou, ov) the offset and (ru, rv) the repeat."""
    U = (tpl[r, col] + tpl[r, col + 2] * fy) + tpl[r, col + 1] * fx
    V = (tpl[r, col + 3] + tpl[r, col + 5] * fy) + tpl[r, col + 4] * fx
    W = (tpl[r, col + 6] + tpl[r, col + 8] * fy) + tpl[r, col + 7] * fx
    if not W > 0.0:  # (not inside a triangle in front of the eye: rounding)
        W = 1e-300
    iw = 1.0 / W
    u = U * iw
    v = V * iw
    ux = (tpl[r, col + 1] - u * tpl[r, col + 7]) * iw
    uy = (tpl[r, col + 2] - u * tpl[r, col + 8]) * iw
    vx = (tpl[r, col + 4] - v * tpl[r, col + 7]) * iw
    vy = (tpl[r, col + 5] - v * tpl[r, col + 8]) * iw
    return sample(tex, ttab, tlev, ti, u * ru + ou, v * rv + ov, ux * ru, vx * rv,
                  uy * ru, vy * rv)
