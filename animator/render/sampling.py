"""Texture sampling: the frame's textures in one buffer, and the texel at a pixel.

`pack_textures` lays every mip level of every texture a frame samples into one float32
buffer (RGB interleaved, row 0 the image's top row, then _PAD floats: a texel is read as
four floats at once) with two small tables, so the kernels take three arrays whatever
the number of textures:

    ttab[t] = (filter code, wrap code, number of levels, first row of tlev)
    tlev[l] = (offset of the level's first float in the buffer, width, height,
               1 / width, 1 / height, width - 1, height - 1)          (float64;
               each of the last two -1 where that side is not a power of two)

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

Speed: nearest has a loop of its own; bilinear and trilinear run in passes over the
run (`_filtered_run`): each pixel's (s, t) (and, trilinear, its footprint and then its
levels), then per stretch of pixels on the same level(s) the taps' indices and weights
(a loop of arithmetic alone, the level's constants fixed: vectorised where the wrap
is repeat on power-of-two sides, the common case), then the texels. Texel indices are worked out in floating point (by a bitwise and where the
wrap is repeat and a level's side a power of two: the same indices) and loaded as
unsigned integers (numba tests a signed index for wraparound on every load, and that
test keeps LLVM from vectorising a loop), and the weights are float32 like the texels;
the logarithm is `log2_normal`. The helpers the loops call take and return scalars
only: an array handed to a helper, even an inlined one, costs a call to numba's
reference counting a use (a null test on the strip pass's borrowed arrays,
borrowed.py, but still a call, around which LLVM saves every live float register):
15 % of trilinear's time.

A note on numba's cache: shading.py's kernels link `texel_run` (and it
`_filtered_run`); after changing this module remove animator/render/__pycache__/*.nbi
(docs/rendering.md).
"""
from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from animator.render.callee import callee

NEAREST, BILINEAR, TRILINEAR = 0, 1, 2
FILTER_CODES = {"nearest": NEAREST, "bilinear": BILINEAR, "trilinear": TRILINEAR}
REPEAT, CLAMP, MIRROR = 0, 1, 2
WRAP_CODES = {"repeat": REPEAT, "clamp": CLAMP, "mirror": MIRROR}
#: floats after the last texel of the buffer: a texel is read as four floats at once
#: (its RGB and the next float, _taps), the last texel's too
_PAD = 1


def no_textures() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The buffer and tables of a frame that samples no texture."""
    return (np.zeros(3 + _PAD, np.float32), np.zeros((1, 4), np.int64),
            np.ones((1, 7), np.float64))


def _mask(n: int) -> float:
    """n - 1 where n is a power of two (repeat's wrap is then a bitwise and), else -1."""
    return float(n - 1) if n & (n - 1) == 0 else -1.0


def pack_textures(textures) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(buffer, ttab, tlev) of `textures` (scene.texture.Texture, in the order their
    indices name them). tlev is float64, its rows (offset, width, height, 1 / width,
    1 / height, width - 1, height - 1; each of the last two -1 where that side is not a
    power of two): the kernels' index arithmetic runs in floating point (module notes)."""
    if not textures:
        return no_textures()
    total = sum(level.size for tex in textures for level in tex.levels)
    buf = np.empty(total + _PAD, np.float32)
    buf[total:] = 0.0
    nlev = sum(len(tex.levels) for tex in textures)
    ttab = np.zeros((len(textures), 4), np.int64)
    tlev = np.zeros((nlev, 7), np.float64)
    at = row = 0
    for t, tex in enumerate(textures):
        ttab[t] = (FILTER_CODES[tex.filter], WRAP_CODES[tex.wrap], len(tex.levels), row)
        for level in tex.levels:
            h, w = level.shape[:2]
            buf[at:at + level.size] = level.reshape(-1)
            tlev[row] = (at, w, h, 1.0 / w, 1.0 / h, _mask(w), _mask(h))
            at += level.size
            row += 1
    return buf, ttab, tlev


_U3 = np.uint64(3)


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
def _wrap_pair_mask(xf, fn, inv, wrap, mask):
    """_wrap_pair, where a level's side is a power of two (mask = its size - 1 >= 0)
    and the wrap is repeat by a bitwise and: the same indices, fewer steps."""
    if wrap == REPEAT and mask >= 0:
        q = np.int64(xf)
        return np.uint64(q & mask), np.uint64((q + 1) & mask)
    return _wrap_pair(xf, fn, inv, wrap)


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
    return _index(m0), _index(m1)


@njit(inline="always")
def _corner(s, t, w, h):
    """The texel-center grid position below and left of (s, t) on a level w x h texels
    wide (its column and row, whole numbers as floats; texel centers at half-integers,
    row 0 the image's top) and the float32 fractions across and down from it: the
    weights of bilinear's four taps."""
    x = s * w - 0.5
    y = (1.0 - t) * h - 0.5
    xf = np.floor(x)
    yf = np.floor(y)
    return xf, yf, np.float32(x - xf), np.float32(y - yf)


@njit(inline="always")
def _texel_at(base, w, h, iw, ih, mw, mh, wrap, s, t):
    """The buffer index of the texel (s, t) falls in, on the level whose first float is
    `base`, w x h texels (iw = 1 / w, ih = 1 / h; mw, mh its sides less one where a
    power of two, else -1)."""
    j = _wrap_index(np.floor(s * w), w, iw, wrap, mw)
    i = _wrap_index(np.floor((1.0 - t) * h), h, ih, wrap, mh)
    return base + _U3 * (i * _index(w) + j)


@njit(inline="always")
def _wrap_index(xf, fn, inv, wrap, mask):
    """_wrap_one's coordinate as an unsigned index; by a bitwise and where the wrap is
    repeat and the side a power of two (mask = its size - 1 >= 0): the same index."""
    if wrap == REPEAT and mask >= 0:
        return np.uint64(np.int64(xf) & mask)
    return _index(_wrap_one(xf, fn, inv, wrap))


@njit(inline="always")
def _index(x):
    """A whole, non-negative float as an unsigned index, by way of int64 (one
    instruction; a float to uint64 conversion takes several on x86 without AVX-512)."""
    return np.uint64(np.int64(x))


@njit(inline="always")
def _finite_st(s, t):
    """(s, t), or (0, 0) where either is not finite or lies far beyond any texel."""
    if abs(s) < 1e9 and abs(t) < 1e9:
        return s, t
    return 0.0, 0.0


@intrinsic
def _float_bits(typingctx, x):
    """The bits of float64 x as an int64 (a bitcast: one register move)."""
    if x != types.float64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


@intrinsic
def _bits_float(typingctx, b):
    """The float64 whose bits are int64 b (_float_bits' inverse)."""
    if b != types.int64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


def _lanes(builder, vec, lanes):
    """vec's first `lanes` elements."""
    return [builder.extract_element(vec, ir.Constant(ir.IntType(32), i)) for i in range(lanes)]


def _texel_vector(context, builder, aryty, ary, index):
    """The four floats of float32 array `ary` from `index` (a uint64) on, in one load."""
    data = context.make_array(aryty)(context, builder, value=ary).data
    ptr = builder.gep(data, [index])
    vec4 = ir.VectorType(ir.FloatType(), 4)
    return builder.load(builder.bitcast(ptr, vec4.as_pointer()), align=4)


@intrinsic
def _texel(typingctx, tex, i):
    """(tex[i], tex[i + 1], tex[i + 2]): one texel's RGB in one four-float load (the
    fourth float, the next texel's or the buffer's padding, is not used)."""
    if not (isinstance(tex, types.Array) and tex.dtype == types.float32 and tex.ndim == 1
            and tex.layout == "C" and i == types.uint64):
        return None
    ret = types.UniTuple(types.float32, 3)

    def codegen(context, builder, signature, args):
        vec = _texel_vector(context, builder, signature.args[0], args[0], args[1])
        return context.make_tuple(builder, ret, _lanes(builder, vec, 3))

    return ret(tex, i), codegen


@intrinsic
def _taps(typingctx, tex, a, b, c, d, wa, wb, wc, wd):
    """wa tex[a] + wb tex[b] + wc tex[c] + wd tex[d] for each of the three channels
    (a texel's RGB at a, a + 1, a + 2): bilinear's four taps. Each tap is one
    four-float load and the sums run in vector registers, the three channels at once;
    per channel the same float32 products and sums, in the same order, as written out
    in scalars (12 loads and 21 operations where this has 4 loads and 7)."""
    if not (isinstance(tex, types.Array) and tex.dtype == types.float32 and tex.ndim == 1
            and tex.layout == "C" and all(x == types.uint64 for x in (a, b, c, d))
            and all(w == types.float32 for w in (wa, wb, wc, wd))):
        return None
    ret = types.UniTuple(types.float32, 3)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        vec4 = ir.VectorType(ir.FloatType(), 4)
        zeros = ir.Constant(ir.VectorType(ir.IntType(32), 4), [0, 0, 0, 0])

        def splat(x):
            one = builder.insert_element(ir.Constant(vec4, ir.Undefined), x,
                                         ir.Constant(ir.IntType(32), 0))
            return builder.shuffle_vector(one, ir.Constant(vec4, ir.Undefined), zeros)

        texels = [_texel_vector(context, builder, aryty, args[0], x) for x in args[1:5]]
        weights = [splat(w) for w in args[5:9]]
        acc = builder.fmul(weights[0], texels[0])
        for w, t in zip(weights[1:], texels[1:]):
            acc = builder.fadd(acc, builder.fmul(w, t))
        return context.make_tuple(builder, ret, _lanes(builder, acc, 3))

    return ret(tex, a, b, c, d, wa, wb, wc, wd), codegen


_MANTISSA = (1 << 52) - 1
_ONE_BITS = 1023 << 52
_SQRT2 = math.sqrt(2.0)
# log2(m) = 2 / ln 2 * atanh(s), s = (m - 1) / (m + 1): the odd series' coefficients
# 2 / (ln 2 (2 i + 1)), i = 0 .. 10; for m in [sqrt(1/2), sqrt(2)), s^2 <= 0.0295 and the
# first term left out is below 1e-18 of the sum
_LOG2_SERIES = tuple(2.0 / (math.log(2.0) * (2 * i + 1)) for i in range(11))
_C0, _C1, _C2, _C3, _C4, _C5, _C6, _C7, _C8, _C9, _C10 = _LOG2_SERIES


@njit(inline="always")
def log2_normal(x):
    """log2 x of a positive, finite, normal float64, within 4 units in the last place
    of math.log2 (exact at powers of two): its exponent from the bits, and log2 of its
    mantissa (folded into [sqrt(1/2), sqrt(2))) by the atanh series in Horner form.
    math.log2 is a call into the C library, which LLVM neither inlines nor vectorises;
    this is plain arithmetic, and a loop of it vectorises (1.7 times as fast in a loop
    of 256; trilinear's level of detail takes one per pixel)."""
    b = _float_bits(x)
    e = float((b >> 52) - 1023)
    m = _bits_float((b & _MANTISSA) | _ONE_BITS)
    if m > _SQRT2:
        m *= 0.5
        e += 1.0
    s = (m - 1.0) / (m + 1.0)
    z = s * s
    p = _C10
    p = p * z + _C9
    p = p * z + _C8
    p = p * z + _C7
    p = p * z + _C6
    p = p * z + _C5
    p = p * z + _C4
    p = p * z + _C3
    p = p * z + _C2
    p = p * z + _C1
    p = p * z + _C0
    return e + s * p


@njit(inline="always")
def _rho2(w0, h0, sx, tx, sy, ty):
    """The square of trilinear's footprint rho at a pixel whose (s, t) has the screen
    derivatives (sx, tx) = d(s, t)/dx and (sy, ty) = d(s, t)/dy, on a pyramid whose
    finest level is w0 x h0 texels."""
    rx = (sx * w0) ** 2 + (tx * h0) ** 2
    ry = (sy * w0) ** 2 + (ty * h0) ** 2
    return max(rx, ry)


@njit(inline="always")
def _perspective(U, V, W):
    """(u, v, 1 / w) from a pixel's u / w, v / w and 1 / w (raster._uv_planes)."""
    if not W > 0.0:  # (not inside a triangle in front of the eye: rounding)
        W = 1e-300
    iw = 1.0 / W
    return U * iw, V * iw, iw


@njit(cache=True, error_model="numpy")
def texel_run(n, x0, fy, idrow, tpl, col, ti, ou, ov, ru, rv, tex, ttab, tlev, out):
    """The texels of texture ti at pixels x0 .. x0 + n - 1 of a row into out[0..2, :n],
    float32; each pixel's UV from its raster triangle's UV planes (which start at tpl
    column col), times the repeat (ru, rv) plus the offset (ou, ov).

    One call per run of pixels (the filter is the texture's, the same for the whole
    run; bilinear and trilinear in a kernel of their own, _filtered_run): a call per
    pixel would pay the arrays' reference counts every time, and inlining the sampling
    into each of shade_row's call sites multiplies its compile time."""
    filt, wrap, nlev, first = ttab[ti, 0], ttab[ti, 1], ttab[ti, 2], ttab[ti, 3]
    if filt != NEAREST:
        _filtered_run(n, x0, fy, idrow, tpl, col, ou, ov, ru, rv, tex, tlev, first, nlev,
                      wrap, filt == TRILINEAR, out)
        return
    outr, outg, outb = out[0], out[1], out[2]
    # level 0's constants: nearest samples only it
    base = _index(tlev[first, 0])
    w0, h0, iw0, ih0 = tlev[first, 1], tlev[first, 2], tlev[first, 3], tlev[first, 4]
    mw0, mh0 = np.int64(tlev[first, 5]), np.int64(tlev[first, 6])
    for k in range(n):
        r = np.uint64(idrow[np.uint64(x0 + k)])
        fx = float(x0 + k)
        # the UV planes' values at the pixel (raster._uv_planes), perspective-correct
        u, v, iw = _perspective((tpl[r, col] + tpl[r, col + 2] * fy) + tpl[r, col + 1] * fx,
                                (tpl[r, col + 3] + tpl[r, col + 5] * fy) + tpl[r, col + 4] * fx,
                                (tpl[r, col + 6] + tpl[r, col + 8] * fy) + tpl[r, col + 7] * fx)
        s, t = _finite_st(u * ru + ou, v * rv + ov)
        i = _texel_at(base, w0, h0, iw0, ih0, mw0, mh0, wrap, s, t)
        outr[k], outg[k], outb[k] = _texel(tex, i)


@callee(cache=True, error_model="numpy")
def _filtered_run(n, x0, fy, idrow, tpl, col, ou, ov, ru, rv, tex, tlev, first, nlev, wrap,
                  trilinear, out):
    """texel_run's bilinear and trilinear pixels, in passes over the run: each pixel's
    (s, t) (and under trilinear its footprint), then (trilinear) its levels, then, for
    each stretch of pixels on the same level or pair of levels and for each of those
    levels, the taps' indices and weights of all its pixels, then their texels.

    A pixel's steps form one long chain (UV planes, division, derivatives, logarithm,
    level, the level's table row, indices, texels); cut in pieces the processor
    overlaps more pixels, and the pieces that are arithmetic alone, the levels and the
    indices (a level's constants loop-invariant over its stretch; repeat on
    power-of-two sides), run in vector registers. Their loops index by unsigned integers: a signed index that may be
    negative (a loop from k0, not 0) gets numba's wraparound test, which keeps LLVM from
    vectorising them. Pass two keeps a pixel's first level as its tlev row, negated
    less one where a second level is mixed in by the fraction f; the second level's
    texels are mixed into the first's in `out` (the same float32 steps as mixing two
    pixel values held apart)."""
    outr, outg, outb = out[0], out[1], out[2]
    scratch = np.empty((4, n))
    ss, ts, ls, fs = scratch[0], scratch[1], scratch[2], scratch[3]
    taps = np.empty((4, n), np.uint64)  # per pixel: its two rows' and two columns' offsets
    frac = np.empty((2, n), np.float32)  # its fractions across and down
    w0, h0 = tlev[first, 1], tlev[first, 2]
    top = float(nlev - 1)
    last2 = 4.0 ** (nlev - 1)
    for k in range(n):
        r = np.uint64(idrow[np.uint64(x0 + k)])
        fx = float(x0 + k)
        u, v, iw = _perspective((tpl[r, col] + tpl[r, col + 2] * fy) + tpl[r, col + 1] * fx,
                                (tpl[r, col + 3] + tpl[r, col + 5] * fy) + tpl[r, col + 4] * fx,
                                (tpl[r, col + 6] + tpl[r, col + 8] * fy) + tpl[r, col + 7] * fx)
        s, t = _finite_st(u * ru + ou, v * rv + ov)
        ss[k] = s
        ts[k] = t
        if trilinear:
            ux = (tpl[r, col + 1] - u * tpl[r, col + 7]) * iw
            uy = (tpl[r, col + 2] - u * tpl[r, col + 8]) * iw
            vx = (tpl[r, col + 4] - v * tpl[r, col + 7]) * iw
            vy = (tpl[r, col + 5] - v * tpl[r, col + 8]) * iw
            ls[k] = _rho2(w0, h0, ux * ru, vx * rv, uy * ru, vy * rv)
    if trilinear:
        # the levels, lod = log2 rho = log2(rho^2) / 2, without a branch (LLVM
        # vectorises this loop): lod <= 0 (NaN too), the finest level alone; lod >= the
        # last level (infinity too), the last alone; else levels floor(lod) and
        # floor(lod) + 1
        for k in range(n):
            q = ls[k]
            q = q if q > 1.0 else 1.0
            q = q if q < last2 else last2
            lod = 0.5 * log2_normal(q)
            kf = np.floor(lod)
            one = lod <= 0.0 or lod >= top
            lf = float(first) + kf
            ls[k] = lf if one else -1.0 - lf
            fs[k] = lod - kf
    k0 = 0
    while k0 < n:
        # a stretch k0 .. k1 - 1 of pixels on the same level(s): all the run (bilinear)
        k1 = n
        lv0 = first
        levels = 1
        if trilinear:
            lf = ls[k0]
            k1 = k0 + 1
            while k1 < n and ls[k1] == lf:
                k1 += 1
            lv0 = np.int64(lf) if lf >= 0.0 else np.int64(-1.0 - lf)
            levels = 1 if lf >= 0.0 else 2
        for lv in range(lv0, lv0 + levels):
            base = _index(tlev[lv, 0])
            w, h, iw, ih = tlev[lv, 1], tlev[lv, 2], tlev[lv, 3], tlev[lv, 4]
            row = _U3 * _index(w)
            mw, mh = np.int64(tlev[lv, 5]), np.int64(tlev[lv, 6])
            # the four texel centers nearest (s, t) on the level: their rows' and
            # columns' offsets, and the fractions across and down (a b / c d: the upper
            # row, then the lower); floors in floating point
            if wrap == REPEAT and mw >= 0 and mh >= 0:  # by bitwise ands (_wrap_pair_mask)
                for kq in range(k0, k1):
                    k = np.uint64(kq)
                    xf, yf, frac[0, k], frac[1, k] = _corner(ss[k], ts[k], w, h)
                    q = np.int64(xf)
                    p = np.int64(yf)
                    taps[0, k] = base + np.uint64(p & mh) * row
                    taps[1, k] = base + np.uint64((p + 1) & mh) * row
                    taps[2, k] = _U3 * np.uint64(q & mw)
                    taps[3, k] = _U3 * np.uint64((q + 1) & mw)
            else:
                for kq in range(k0, k1):
                    k = np.uint64(kq)
                    xf, yf, frac[0, k], frac[1, k] = _corner(ss[k], ts[k], w, h)
                    j0, j1 = _wrap_pair_mask(xf, w, iw, wrap, mw)
                    i0, i1 = _wrap_pair_mask(yf, h, ih, wrap, mh)
                    taps[0, k] = base + i0 * row
                    taps[1, k] = base + i1 * row
                    taps[2, k] = _U3 * j0
                    taps[3, k] = _U3 * j1
            second = lv != lv0
            for kq in range(k0, k1):
                k = np.uint64(kq)
                fx, fy_ = frac[0, k], frac[1, k]
                gx = np.float32(1.0) - fx
                gy = np.float32(1.0) - fy_
                wa, wb, wc, wd = gy * gx, gy * fx, fy_ * gx, fy_ * fx
                r0, r1, c0, c1 = taps[0, k], taps[1, k], taps[2, k], taps[3, k]
                tr, tg, tb = _taps(tex, r0 + c0, r0 + c1, r1 + c0, r1 + c1, wa, wb, wc, wd)
                if second:  # the finer level's texels are in out: mixed by the fraction
                    f = np.float32(fs[k])
                    e = np.float32(1.0) - f
                    outr[k] = e * outr[k] + f * tr
                    outg[k] = e * outg[k] + f * tg
                    outb[k] = e * outb[k] + f * tb
                else:
                    outr[k], outg[k], outb[k] = tr, tg, tb
        k0 = k1
