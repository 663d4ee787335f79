"""Looking a point up in its light's shadow map: the share of the light that reaches it.

The shadow pass (shadows.py) leaves, per frame, the tables the shading reads
(empty_tables says what each is):

- the map table (one float64 row per depth map, the MP_* columns): where its texels
  are in the frame's one float32 texel buffer, its size, whether it is orthographic,
  the light's view (a 3x4 matrix taking a point relative to the eye to the light's
  view space: X right, Y up, the light looking down -Z), the projection's constants,
  where its tiles' owners are;
- the slot table (one row per light with a shadow map this frame, the SL_* columns):
  the light's row in the light table, its first map and how many (1; 6 for a cube),
  whether it is directional, its position relative to the eye, its direction;
- the texels: an orthographic map holds z_ndc of the nearest caster (linear in the
  distance along the light), a perspective map -near / w, w the caster's depth along
  the map's axis (also nearer = smaller, and as precise near the light as far from
  it: float32 keeps 24 bits of 1 / w wherever it is). An empty texel is +inf;
- per tile of 8 x 8 texels, the one object that came nearest in it, TILE_EMPTY or
  TILE_MIXED (raster.depth_strip), and per object whether it can shadow itself;
- after each map's texels in the texel buffer, its tiles' farthest texels (+inf for an
  empty tile; shadows.draw_depth): a point whose threshold lies beyond the farthest
  texel of every tile under its filter's box is in shadow without the filter.

`visibility_rows` finds a point's texel coordinates (u, v: texel i covers [i, i + 1])
and its own depth s in the map, and filters: the share of the box of side 2 softness
texels around (u, v) whose texels hold nothing nearer than the point (each texel's
test weighed by the area of the box over it; softness 0: the one texel under the
point). A cube map's face is the one the point's direction from the light points
into most (its largest coordinate); each face covers a little more than its 90
degrees, so that the filter's box never leaves it and the faces meet without seams.
Where the box lies in tiles only the point's own object drew in (and it cannot shadow
itself: flat, or closed and convex), or nobody did, the point is lit at once; where
the farthest texel of every tile under it lies nearer the light than the point's
threshold can be, it is in shadow at once. Both are asked of GROUP points together
first (_lit_groups), then of each point left.

The depth bias (why a lit surface does not shadow itself): each texel's test compares
with the depth the point's own face (through it, its normal N: the plane the map
holds, not a smooth normal) has at that texel's center (a receiver-plane depth bias:
the slope of the surface as the light sees it, times the texel's offset, is taken
away exactly on planes), less a slope-scaled margin of BIAS_TEXELS + BIAS_SLOPE
(softness + 1) tan(theta) texels, theta the angle between N and the light (tan theta
at most TAN_MAX), which covers what the plane does not: curvature, rounding. A face
turned away from the light is lit (v = 1: its lighting has faded out anyway).
`shadows.py` says why these values.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from animator.render.raster import TILE_EMPTY, TILE_SHIFT
from animator.render.sampling import _bits_float, _float_bits

# the map table's columns
MP_OFFSET, MP_SIZE, MP_ORTHO = 0, 1, 2
MP_VIEW = 3  # 12: the 3x4 view matrix (rows X, Y, Z) on points relative to the eye
MP_PROJ = 15  # 8: orthographic x0, ku, y1, kv, a, b (u = (X - x0) ku, v = (y1 - Y) kv,
#               s = a (-Z) + b), a / ku (a texel's depth in s), a / kv; perspective t
#               (tan of the half field of view), near, 1 / t, 2 t / size, 0, 0, 0, 0
MP_TILES = 23  # where its tiles' owners are in the frame's owner buffer
MAP_WIDTH = 24
# the slot table's columns
SL_LIGHT, SL_MAP, SL_MAPS, SL_DIRECTIONAL = 0, 1, 2, 3
SL_POS = 4  # 3: the light's position relative to the eye
SL_DIR = 7  # 3: its unit travel direction (directional)
SLOT_WIDTH = 10

# the depth bias, in texels of the map at the point (see the module's docstring)
BIAS_TEXELS = 0.5
BIAS_SLOPE = 0.25
TAN_MAX = 12.0
GROUP = 16  # points whose tiles visibility_rows checks together (16: fewer checks, as many pass)


def empty_tables() -> tuple:
    """The shadow tables of a frame without shadow maps: the map table, the texels, the
    slot table, the softness, each raster triangle's unit face normal as seen (float32
    (R, 3); frame.py fills it in once the triangles are set up), the maps' tile owners
    (int32, raster.depth_strip), and per material row whether its object cannot shadow
    itself (int8: a plane, a convex closed mesh)."""
    return (np.zeros((0, MAP_WIDTH)), np.zeros(0, np.float32), np.zeros((0, SLOT_WIDTH)), 0.0,
            np.zeros((0, 3), np.float32), np.zeros(0, np.int32), np.zeros(0, np.int8))


@njit(inline="always")
def no_shadows():
    """empty_tables(), inside a kernel."""
    return (np.zeros((0, MAP_WIDTH)), np.zeros(0, np.float32), np.zeros((0, SLOT_WIDTH)), 0.0,
            np.zeros((0, 3), np.float32), np.zeros(0, np.int32), np.zeros(0, np.int8))


# how far outside a map a point's texel coordinates are taken as they are: beyond, as
# this far (the tiles are clamped to the map's edge anyway; and a float beyond int64's
# range has no integer floor)
_FAR_TEXELS = 1e9


@njit(inline="always")
def _group_box(px, py, pz, k0, m, ortho, rad, w0x, w0y, w0z, w0w, w1x, w1y, w1z, w1w,
               w2x, w2y, w2z, w2w, d15, d16, d17, d18, size, lo_a, lo_b):
    """The texels under the filter boxes of points k0 .. k0 + m - 1: the least and
    greatest integer floor of u - rad, u + rad, v - rad, v + rad (as visibility_rows
    takes u and v), how many points lie at or behind a perspective map's near plane,
    and the least of the points' depths in the map less a margin, each lo_a (-Z) +
    lo_b (orthographic) or lo_a kw, kw = d17 / max(-Z, near) (perspective; _below).
    In integers, so that the reductions run in vector registers (LLVM keeps a float
    minimum scalar): the least depth as its bits, flipped below zero so that their
    order as integers is the floats' (_ordered)."""
    far = _FAR_TEXELS
    ilo = jlo = np.int64(1) << 40
    ihi = jhi = -ilo
    unseen = 0
    least = _ORDER_MAG  # (any float's key is below it)
    for i in range(m):
        k = np.uint64(k0 + i)
        qx, qy, qz = np.float64(px[k]), np.float64(py[k]), np.float64(pz[k])
        X = w0x * qx + w0y * qy + w0z * qz + w0w
        Y = w1x * qx + w1y * qy + w1z * qz + w1w
        Z = w2x * qx + w2y * qy + w2z * qz + w2w
        if ortho:
            u = (X - d15) * d16
            v = (d17 - Y) * d18
            low = lo_a * (-Z) + lo_b
        else:
            unseen += 0 if -Z > d16 else 1
            kw = d17 * (1.0 / max(-Z, d16))  # (visibility_rows' kw to the bit)
            u = (X * kw + 1.0) * 0.5 * size
            v = (1.0 - Y * kw) * 0.5 * size
            low = lo_a * kw
        u = min(max(u, -far), far)
        v = min(max(v, -far), far)
        ilo = min(ilo, np.int64(np.floor(u - rad)))
        ihi = max(ihi, np.int64(np.floor(u + rad)))
        jlo = min(jlo, np.int64(np.floor(v - rad)))
        jhi = max(jhi, np.int64(np.floor(v + rad)))
        least = min(least, _ordered(low))
    return ilo, ihi, jlo, jhi, unseen, _ordered_back(least)


@njit(inline="always")
def _group_box_of(px, py, pz, g0, g1, ortho, rad, w0x, w0y, w0z, w0w, w1x, w1y, w1z, w1w,
                  w2x, w2y, w2z, w2w, d15, d16, d17, d18, size, lo_a, lo_b):
    """_group_box of points g0 .. g1 - 1: a full group's by a loop of the fixed length
    GROUP (which runs in vector registers), a last, shorter one's by its count."""
    if g1 - g0 == GROUP:
        return _group_box(px, py, pz, g0, GROUP, ortho, rad, w0x, w0y, w0z, w0w, w1x, w1y,
                          w1z, w1w, w2x, w2y, w2z, w2w, d15, d16, d17, d18, size, lo_a, lo_b)
    return _group_box(px, py, pz, g0, g1 - g0, ortho, rad, w0x, w0y, w0z, w0w, w1x, w1y,
                      w1z, w1w, w2x, w2y, w2z, w2w, d15, d16, d17, d18, size, lo_a, lo_b)


_ORDER_MAG = np.int64((1 << 63) - 1)


@njit(inline="always")
def _ordered(x):
    """A float64 as an int64 key ordered as the floats are (a NaN aside): its bits,
    the magnitude's flipped where the sign bit is set."""
    b = _float_bits(x)
    return b ^ ((b >> 63) & _ORDER_MAG)


@njit(inline="always")
def _ordered_back(key):
    """The float64 of _ordered's key."""
    return _bits_float(key ^ ((key >> 63) & _ORDER_MAG))


@njit(inline="always")
def _free(who, me):
    """Whether a tile whose owner is `who` (raster.depth_strip) is one nobody drew in,
    or only `me` (an object that cannot shadow itself): a point of `me` there is lit.
    Scalars only: the owners are read by the caller (an array passed to a helper is
    counted in and out at every call)."""
    return (who == TILE_EMPTY) | (who == me)


@njit(inline="always")
def _group_alone(ilo, ihi, jlo, jhi, unseen, nt, tbase, owners, me):
    """Whether a group whose filter boxes cover texels ilo..ihi, jlo..jhi (_group_box)
    of a map of nt x nt tiles (its owners from tbase) lies in tiles only `me` or
    nobody drew in, all its points in front of the map (unseen 0)."""
    tx0 = min(max(ilo >> TILE_SHIFT, 0), nt - 1)
    tx1 = min(max(ihi >> TILE_SHIFT, 0), nt - 1)
    ty0 = min(max(jlo >> TILE_SHIFT, 0), nt - 1)
    ty1 = min(max(jhi >> TILE_SHIFT, 0), nt - 1)
    alone = unseen == 0
    if alone and tx1 - tx0 <= 1 and ty1 - ty0 <= 1:
        # at most 2 x 2 tiles (most groups): the four corners', without a loop
        a0 = owners[np.uint64(tbase + ty0 * nt + tx0)]
        a1 = owners[np.uint64(tbase + ty0 * nt + tx1)]
        a2 = owners[np.uint64(tbase + ty1 * nt + tx0)]
        a3 = owners[np.uint64(tbase + ty1 * nt + tx1)]
        alone = _free(a0, me) & _free(a1, me) & _free(a2, me) & _free(a3, me)
    elif alone and (tx1 - tx0 + 1) * (ty1 - ty0 + 1) <= 16:
        for ty in range(ty0, ty1 + 1):
            for tx in range(tx0, tx1 + 1):
                who = owners[np.uint64(tbase + ty * nt + tx)]
                alone &= _free(who, me)
    else:
        alone = False  # behind a perspective map's near plane, or spread over the map
    return alone


@njit(inline="always")
def _group_dark(ilo, ihi, jlo, jhi, unseen, least, size, nt, tbase, fb, owners, sdata, me):
    """Whether a group whose filter boxes cover texels ilo..ihi, jlo..jhi (_group_box)
    of a map of size^2 texels and nt x nt tiles (their owners from tbase, their
    farthest texels from sdata[fb]) is in shadow at once: all its points in front of
    the map (unseen 0), the boxes inside it over at most 16 tiles, none of them only
    `me`'s, and the farthest texel of them all nearer the light than `least`, the
    least the points' thresholds can be (_lit_groups)."""
    if unseen != 0 or ilo < 0 or jlo < 0 or ihi >= size or jhi >= size:
        return False
    tx0, tx1 = ilo >> TILE_SHIFT, ihi >> TILE_SHIFT
    ty0, ty1 = jlo >> TILE_SHIFT, jhi >> TILE_SHIFT
    if (tx1 - tx0 + 1) * (ty1 - ty0 + 1) > 16:
        return False
    deepest = -np.inf
    mine = False
    for ty in range(ty0, ty1 + 1):
        for tx in range(tx0, tx1 + 1):
            t = ty * nt + tx
            deepest = max(deepest, np.float64(sdata[np.uint64(fb + t)]))
            mine |= owners[np.uint64(tbase + t)] == me
    least -= 1e-9 * abs(least)  # (room for the rounding of the thresholds)
    return deepest < least and not mine


@njit(inline="always")
def _group_mark(ilo, ihi, jlo, jhi, unseen, least, size, nt, tbase, fb, owners, sdata, me):
    """A group's mark for visibility_rows' loop (_group_box's box, _group_dark's
    arguments): 2 lit at once (_group_alone), 3 in shadow at once (_group_dark), else
    0 (point by point)."""
    if _group_alone(ilo, ihi, jlo, jhi, unseen, nt, tbase, owners, me):
        return np.float32(2.0)
    if _group_dark(ilo, ihi, jlo, jhi, unseen, least, size, nt, tbase, fb, owners, sdata, me):
        return np.float32(3.0)
    return np.float32(0.0)


@njit(inline="always")
def _below(ortho, rad, d16, d17, d18, d19, d20, d21, d22):
    """_group_box's lo_a and lo_b on a map of projection constants d16..d22 (MP_PROJ):
    a point's depth less the most the slope-scaled margin and the receiver plane can
    take from its threshold (tan theta at its limit TAN_MAX, the filter's box of
    half-width rad around the point, each texel's test at its center)."""
    slope = BIAS_SLOPE * (rad + 1.0)
    # in texel depths (and a millionth more: room for the thresholds' rounding, which
    # _group_dark's relative room does not make where the depth is near 0)
    below = BIAS_TEXELS + slope * TAN_MAX + (rad + 0.5) * np.sqrt(2.0) * TAN_MAX + 1e-6
    if ortho:  # depth d19 (-Z) + d20, a texel's depth d21 across and d22 down
        return d19, d20 - below * max(d21, d22)
    # depth -near / w, a texel's depth near / w d18, 1 / w = kw / d17 (_group_box's kw)
    return -d16 * (1.0 + d18 * below) / d17, 0.0


@njit(inline="always")
def _cube_face(lx, ly, lz):
    """The face of a cube map (0..5: +X, -X, +Y, -Y, +Z, -Z) a direction from the light
    points into most (its largest coordinate; a tie goes to X, then Y). In selects, not
    branches: a loop of it runs in vector registers (_off_face)."""
    ax, ay, az = abs(lx), abs(ly), abs(lz)
    isx = (ax >= ay) & (ax >= az)
    isy = ay >= az
    fx = 0 if lx > 0.0 else 1
    fy = 2 if ly > 0.0 else 3
    fz = 4 if lz > 0.0 else 5
    return fx if isx else (fy if isy else fz)


@njit(inline="always")
def _off_face(px, py, pz, k0, m, lpx, lpy, lpz, face):
    """How many of points k0 .. k0 + m - 1 look into another face of the cube than
    `face` (_cube_face; over a full group, a loop of fixed length that runs in vector
    registers)."""
    off = 0
    for i in range(m):
        k = np.uint64(k0 + i)
        f = _cube_face(np.float64(px[k]) - lpx, np.float64(py[k]) - lpy,
                       np.float64(pz[k]) - lpz)
        off += 1 if f != face else 0
    return off


@njit(error_model="numpy")
def _lit_cube_groups(n, px, py, pz, out, owners, me, smaps, first, lpx, lpy, lpz, rad,
                     sdata):
    """_lit_groups over a cube of six maps: a group whose points all look into one face
    of the cube is tested on that face's map (a group across two faces goes point by
    point). A full group's loops have a fixed length (GROUP), so that they vectorise."""
    for g0 in range(0, n, GROUP):
        g1 = min(g0 + GROUP, n)
        full = g1 - g0 == GROUP
        face = _cube_face(np.float64(px[np.uint64(g0)]) - lpx,
                          np.float64(py[np.uint64(g0)]) - lpy,
                          np.float64(pz[np.uint64(g0)]) - lpz)
        if full:
            same = _off_face(px, py, pz, g0, GROUP, lpx, lpy, lpz, face) == 0
        else:
            same = _off_face(px, py, pz, g0, g1 - g0, lpx, lpy, lpz, face) == 0
        mark = np.float32(0.0)
        if same:
            r = np.uint64(first + face)
            size = np.int64(smaps[r, MP_SIZE])
            nt = (size + (1 << TILE_SHIFT) - 1) >> TILE_SHIFT
            tbase = np.int64(smaps[r, MP_TILES])
            lo_a, lo_b = _below(False, rad, smaps[r, 16], smaps[r, 17], smaps[r, 18],
                                smaps[r, 19], smaps[r, 20], smaps[r, 21], smaps[r, 22])
            ilo, ihi, jlo, jhi, unseen, least = _group_box_of(
                px, py, pz, g0, g1, False, rad, smaps[r, 3], smaps[r, 4], smaps[r, 5],
                smaps[r, 6], smaps[r, 7], smaps[r, 8], smaps[r, 9], smaps[r, 10],
                smaps[r, 11], smaps[r, 12], smaps[r, 13], smaps[r, 14], smaps[r, 15],
                smaps[r, 16], smaps[r, 17], smaps[r, 18], size, lo_a, lo_b)
            mark = _group_mark(ilo, ihi, jlo, jhi, unseen, least, size, nt, tbase,
                               np.int64(smaps[r, MP_OFFSET]) + size * size, owners, sdata,
                               me)
        for k in range(g0, g1):
            out[np.uint64(k)] = mark


@njit(error_model="numpy")
def _lit_groups(n, px, py, pz, out, owners, me, ortho, size, tbase, rad, w0x, w0y, w0z,
                w0w, w1x, w1y, w1z, w1w, w2x, w2y, w2z, w2w, d15, d16, d17, d18, sdata, fb,
                d19, d20, d21, d22):
    """visibility_rows' first pass over a single map, GROUP points at a time. Where the
    filter boxes of all of them lie in tiles that nobody or only `me` drew in, they are
    lit (most of a scene) and are marked so (out = 2). Where, instead, every texel
    under their boxes lies nearer the light than any of their thresholds can be, they
    are in shadow, and are marked 3: visibility_rows' loop then only asks whether each
    faces the light (a face turned away is lit). That test: the farthest texel of every
    tile under the group's boxes (the tiles' far values from sdata[fb], written by
    shadows.draw_depth) before the least lower bound of the points' thresholds (its
    own depth less the most the slope-scaled margin and the receiver plane can take
    away, tan theta at its limit TAN_MAX), the boxes inside the map, no point at or
    behind a perspective map's near plane, and none of those tiles the points' own
    object's alone: what the filter would find (every texel's test fails: 0), without
    it. Every other point's out is 0.

    A kernel of its own, called once per chunk of points (its arrays counted in and
    out once a chunk), whose groups of GROUP points (_group_box: loops of fixed length,
    integer reductions) run in vector registers."""
    nt = (size + (1 << TILE_SHIFT) - 1) >> TILE_SHIFT
    lo_a, lo_b = _below(ortho, rad, d16, d17, d18, d19, d20, d21, d22)
    for g0 in range(0, n, GROUP):
        g1 = min(g0 + GROUP, n)
        ilo, ihi, jlo, jhi, unseen, least = _group_box_of(
            px, py, pz, g0, g1, ortho, rad, w0x, w0y, w0z, w0w, w1x, w1y, w1z, w1w, w2x,
            w2y, w2z, w2w, d15, d16, d17, d18, size, lo_a, lo_b)
        mark = _group_mark(ilo, ihi, jlo, jhi, unseen, least, size, nt, tbase, fb, owners,
                           sdata, me)
        for k in range(g0, g1):
            out[np.uint64(k)] = mark


@njit
def visibility_rows(n, px, py, pz, nx, ny, nz, dif, kk, out, slot, sh, every, me):
    """The share in [0, 1] of shadow slot `slot`'s light that reaches each of n points
    P (px, py, pz: float32 rows, relative to the eye) on a face of unit normal N (nx,
    ny, nz: the face's own, as the map holds it, not a smooth normal), through its
    map (sh: the map table, the texels, the slot table, the softness, ...), into out.
    Where the light does not reach anyway (dif or kk not above 0: facing away, outside
    a spot's cone) it is not looked up, unless `every`; on a face turned away from the
    light it is 1 (no face shadows itself, and its smooth lighting fades out there).
    `me`: the points' material row if their object cannot shadow itself (else -3):
    where the filter's box lies in tiles of the map only `me` drew in, or nothing did
    (raster.depth_strip's owners), the point is lit without looking at a texel.

    One loop, every array access inline in it: a helper taking the arrays would count
    their references at each point, atomically, from every thread."""
    smaps = sh[0]
    sdata = sh[1]
    slots = sh[2]
    rad = sh[3]
    owners = sh[5]
    first = np.int64(slots[slot, SL_MAP])
    cube = slots[slot, SL_MAPS] == 6.0
    lpx, lpy, lpz = slots[slot, SL_POS], slots[slot, SL_POS + 1], slots[slot, SL_POS + 2]
    slope = BIAS_SLOPE * (rad + 1.0)
    area = 1.0 / (4.0 * rad * rad) if rad > 0.0 else 1.0
    small = 2.0 * rad < (1 << TILE_SHIFT) - 1  # the filter's box spans at most 2 tiles
    # first, GROUP points at a time: those lit at once are marked 2, those in shadow at
    # once 3
    if cube:
        _lit_cube_groups(n, px, py, pz, out, owners, me, smaps, first, lpx, lpy, lpz, rad,
                         sdata)
    else:
        r = np.uint64(first)
        size0 = np.int64(smaps[r, MP_SIZE])
        _lit_groups(n, px, py, pz, out, owners, me, smaps[r, MP_ORTHO] != 0.0,
                    size0, np.int64(smaps[r, MP_TILES]), rad,
                    smaps[r, 3], smaps[r, 4], smaps[r, 5], smaps[r, 6],
                    smaps[r, 7], smaps[r, 8], smaps[r, 9], smaps[r, 10],
                    smaps[r, 11], smaps[r, 12], smaps[r, 13], smaps[r, 14],
                    smaps[r, 15], smaps[r, 16], smaps[r, 17], smaps[r, 18],
                    sdata, np.int64(smaps[r, MP_OFFSET]) + size0 * size0,
                    smaps[r, 19], smaps[r, 20], smaps[r, 21], smaps[r, 22])
    # the map's constants, read into locals for the row in use (one row but for a cube:
    # read again only where a point's face differs from the last point's)
    cur = np.int64(-1)
    v0x = v0y = v0z = v0w = v1x = v1y = v1z = v1w = v2x = v2y = v2z = v2w = 0.0
    c15 = c16 = c17 = c18 = c19 = c20 = c21 = c22 = 0.0
    size = np.int64(0)
    off = np.int64(0)
    nt = np.int64(0)
    tbase = np.int64(0)
    ortho = False
    for k in range(n):
        mark = out[k]
        if mark == np.float32(2.0):
            out[k] = np.float32(1.0)
            continue
        out[k] = np.float32(1.0)
        dark = mark == np.float32(3.0)  # in shadow if it faces the light (_group_dark)
        if not every and not (dif[k] > 0.0 and kk[k] > 0.0):
            continue
        qx, qy, qz = np.float64(px[k]), np.float64(py[k]), np.float64(pz[k])
        mx, my, mz = np.float64(nx[k]), np.float64(ny[k]), np.float64(nz[k])
        row = first
        if cube:  # the face the direction from the light points into most
            row += _cube_face(qx - lpx, qy - lpy, qz - lpz)
        if row != cur:
            cur = row
            r = np.uint64(row)
            v0x, v0y, v0z, v0w = smaps[r, 3], smaps[r, 4], smaps[r, 5], smaps[r, 6]
            v1x, v1y, v1z, v1w = smaps[r, 7], smaps[r, 8], smaps[r, 9], smaps[r, 10]
            v2x, v2y, v2z, v2w = smaps[r, 11], smaps[r, 12], smaps[r, 13], smaps[r, 14]
            c15, c16, c17, c18 = smaps[r, 15], smaps[r, 16], smaps[r, 17], smaps[r, 18]
            c19, c20, c21, c22 = smaps[r, 19], smaps[r, 20], smaps[r, 21], smaps[r, 22]
            size = np.int64(smaps[r, MP_SIZE])
            off = np.int64(smaps[r, MP_OFFSET])
            ortho = smaps[r, MP_ORTHO] != 0.0
            nt = (size + (1 << TILE_SHIFT) - 1) >> TILE_SHIFT
            tbase = np.int64(smaps[r, MP_TILES])
        X = v0x * qx + v0y * qy + v0z * qz + v0w
        Y = v1x * qx + v1y * qy + v1z * qz + v1w
        Z = v2x * qx + v2y * qy + v2z * qz + v2w
        iw = 1.0
        if ortho:
            u = (X - c15) * c16
            v = (c17 - Y) * c18
        else:
            if not -Z > c16:  # at or behind the near plane: nothing casts there
                continue
            iw = -1.0 / Z
            kw = c17 * iw
            u = (X * kw + 1.0) * 0.5 * size
            v = (1.0 - Y * kw) * 0.5 * size
        # the tiles under the filter's box: drawn by nobody, or by the point's own object
        # (which cannot shadow itself): lit (not so for a point marked dark)
        # (truncation is the floor above 0, and below it the tile is clamped to 0 anyway)
        alone = False  # (a point marked dark: its group's tiles were tested)
        if not dark:
            tx0 = min(max(np.int64(u - rad) >> TILE_SHIFT, 0), nt - 1)
            tx1 = min(max(np.int64(u + rad) >> TILE_SHIFT, 0), nt - 1)
            ty0 = min(max(np.int64(v - rad) >> TILE_SHIFT, 0), nt - 1)
            ty1 = min(max(np.int64(v + rad) >> TILE_SHIFT, 0), nt - 1)
            if small:  # at most 2 x 2 tiles: the four corners' (no loop, no branch)
                a0 = owners[np.uint64(tbase + ty0 * nt + tx0)]
                a1 = owners[np.uint64(tbase + ty0 * nt + tx1)]
                a2 = owners[np.uint64(tbase + ty1 * nt + tx0)]
                a3 = owners[np.uint64(tbase + ty1 * nt + tx1)]
                alone = _free(a0, me) & _free(a1, me) & _free(a2, me) & _free(a3, me)
            else:
                alone = True
                for ty in range(ty0, ty1 + 1):
                    for tx in range(tx0, tx1 + 1):
                        who = owners[np.uint64(tbase + ty * nt + tx)]
                        alone &= _free(who, me)
        if alone:
            continue
        NX = v0x * mx + v0y * my + v0z * mz
        NY = v1x * mx + v1y * my + v1z * mz
        NZ = v2x * mx + v2y * my + v2z * mz
        if ortho:
            # the light travels along -Z: N's Z is cos theta; the plane's depth per unit
            # of X and Y is (NX, NY) / NZ, of length tan theta (at most TAN_MAX)
            if not NZ > 0.0:
                continue
            if dark:
                out[k] = np.float32(0.0)
                continue
            inv = 1.0 / NZ
            gx = NX * inv
            gy = NY * inv
            tan = np.sqrt(gx * gx + gy * gy)
            if tan > TAN_MAX:
                f = TAN_MAX / tan
                gx *= f
                gy *= f
                tan = TAN_MAX
            dt = c21  # a texel's depth, in s
            thr = c19 * (-Z) + c20 - dt * (BIAS_TEXELS + slope * tan)
            gu = gx * dt
            gv = -gy * c22
        else:
            # perspective: the light at the view's origin, looking down -Z
            cq = NX * X + NY * Y + NZ * Z  # N . Q, < 0 where the face turns to the light
            near = c16
            if not cq < 0.0:
                continue
            if dark:
                out[k] = np.float32(0.0)
                continue
            icq = 1.0 / cq
            # tan theta, from cos theta = -N.Q / |Q|
            tan = min(np.sqrt(max((X * X + Y * Y + Z * Z) * icq * icq - 1.0, 0.0)), TAN_MAX)
            dt = near * iw * c18  # a texel's depth at the point, in s = -near / w
            # s is affine in (u, v) over the plane N . X = N . Q: its slope per texel
            g = near * c18 * icq
            gu = -NX * g
            gv = NY * g
            limit = dt * TAN_MAX
            g2 = gu * gu + gv * gv
            if g2 > limit * limit:
                f = limit / np.sqrt(g2)
                gu *= f
                gv *= f
            thr = -near * iw - dt * (BIAS_TEXELS + slope * tan)
        # the filter: the share of the box of half-width rad around (u, v) whose texels
        # hold a depth >= the threshold at their centers, thr + (center - (u, v)).(gu, gv)
        if rad <= 0.0:
            i = np.int64(np.floor(u))
            j = np.int64(np.floor(v))
            if i >= 0 and j >= 0 and i < size and j < size:
                t = thr + ((i + 0.5) - u) * gu + ((j + 0.5) - v) * gv
                if not sdata[np.uint64(off + j * size + i)] >= t:
                    out[k] = np.float32(0.0)
            continue
        u0, u1, v0, v1 = u - rad, u + rad, v - rad, v + rad
        i0 = np.int64(np.floor(u0))
        i1 = np.int64(np.floor(u1))
        j0 = np.int64(np.floor(v0))
        j1 = np.int64(np.floor(v1))
        fi0 = float(i0)
        fj0 = float(j0)
        t00 = thr + ((fi0 + 0.5) - u) * gu + ((fj0 + 0.5) - v) * gv
        acc = 0.0
        if i0 >= 0 and j0 >= 0 and i1 < size and j1 < size:  # inside: no test per texel
            if small:
                # behind the farthest texel of every tile under the box (the threshold's
                # least over the box, less a margin for its rounding): in shadow
                tmin = t00 + min((i1 - i0) * gu, 0.0) + min((j1 - j0) * gv, 0.0)
                tmin -= 1e-9 * (abs(t00) + abs(gu) * (i1 - i0) + abs(gv) * (j1 - j0))
                fb = off + size * size
                ta, tb = i0 >> TILE_SHIFT, i1 >> TILE_SHIFT
                tc, td = (j0 >> TILE_SHIFT) * nt, (j1 >> TILE_SHIFT) * nt
                far = max(max(sdata[np.uint64(fb + tc + ta)], sdata[np.uint64(fb + tc + tb)]),
                          max(sdata[np.uint64(fb + td + ta)], sdata[np.uint64(fb + td + tb)]))
                if far < tmin:
                    out[k] = np.float32(0.0)
                    continue
            fj = fj0
            tj = t00
            for j in range(j0, j1 + 1):
                wy = min(fj + 1.0, v1) - max(fj, v0)
                base = np.uint64(off + j * size)
                fi = fi0
                t = tj
                racc = 0.0
                for i in range(i0, i1 + 1):
                    wx = min(fi + 1.0, u1) - max(fi, u0)
                    racc += wx if sdata[base + np.uint64(i)] >= t else 0.0
                    fi += 1.0
                    t += gu
                acc += wy * racc
                fj += 1.0
                tj += gv
        else:  # by the map's edge: texels outside it are lit
            for j in range(j0, j1 + 1):
                fj = float(j)
                wy = min(fj + 1.0, v1) - max(fj, v0)
                if j < 0 or j >= size:
                    acc += wy * (u1 - u0)
                    continue
                tj = t00 + (fj - fj0) * gv
                for i in range(i0, i1 + 1):
                    fi = float(i)
                    wx = min(fi + 1.0, u1) - max(fi, u0)
                    if i < 0 or i >= size or sdata[np.uint64(off + j * size + i)] >= \
                            tj + (fi - fi0) * gu:
                        acc += wx * wy
        out[k] = np.float32(acc * area)
