"""The lighting formula and the deferred pass that shades the visible pixels.

For a surface point P with unit normal N, V the unit vector toward the eye, and each
light j with color C_j (intensity folded in) and unit travel direction L_j:

    diffuse_j  = max(0, -N.L_j)
    specular_j = max(0, R_j.V)^n,  R_j = L_j - 2 (N.L_j) N      (where diffuse_j > 0)
                 max(0, N.H_j)^n,  H_j = normalize(V - L_j)     (blinn-phong)
    I = color * kd * (ambient + (1 - ambient) sum_j k_j C_j diffuse_j)
        + ks * sum_j k_j C_j specular_j,     clamped to [0, 1] per channel

k_j = 1 for a directional light, 1 / (1 + (d / range)^2) for a point light at distance
d, and for a spot that times s^2, s = clamp((cos a - cos outer) / (cos inner - cos
outer), 0, 1), a the angle between the spot's axis and the way its light reaches the
point (glTF KHR_lights_punctual's cone). A light with shadows multiplies diffuse_j and
specular_j by v_j in [0, 1], the share of its shadow-map filter that sees the point
lit (render/shadows.py); the material's emission * emission_strength is added, unlit,
before the clamp. `flat` evaluates I once per face (face normal, V from the centroid),
`gouraud` at the vertices, `phong` / `blinn-phong` per pixel. Orthographic views use
one V. (Flat: `flat_planes`, for the raster triangles kept after culling; Gouraud:
`vertex_colors`; per pixel: the deferred pass below.) On a shadowed surface flat and
gouraud keep each shadowed light's share apart (`flat_planes`, `vertex_colors_split`:
the unshadowed part and each share unclamped), and the deferred pass adds the shares
times their per-pixel v_j, then clamps: a shadow's edge crosses a face cleanly.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange, types
from numba.extending import overload

from animator import properties
from animator.render import lean
from animator.render.callee import callee
from animator.render.encode import LUT_SIZE
from animator.render.raster import BACK, FRONT, NPLANE, UV_PLANES
from animator.render.sampling import texel_run
from animator.render.tasks import fetch_add
from animator.render.visibility import SL_LIGHT, no_shadows
from animator.render.visibility import visibility_rows as _visibility

# shading codes (MaterialState.shading: one of animator.properties.SHADINGS)
FLAT, GOURAUD, PHONG, BLINN_PHONG, HIDDEN_LINE, WIREFRAME = 0, 1, 2, 3, 4, 5
SHADING_CODES = {
    "flat": FLAT, "gouraud": GOURAUD, "phong": PHONG, "blinn-phong": BLINN_PHONG,
    "hidden-line": HIDDEN_LINE, "wireframe": WIREFRAME,
}
# light type codes (LightState.type: one of animator.properties.LIGHT_TYPES)
DIRECTIONAL, POINT, SPOT = 0, 1, 2
LIGHT_CODES = {"directional": DIRECTIONAL, "point": POINT, "spot": SPOT}
assert set(SHADING_CODES) == set(properties.SHADINGS)
assert set(LIGHT_CODES) == set(properties.LIGHT_TYPES)


def _layout(columns: tuple[tuple[str, int], ...]) -> tuple[dict[str, int], int]:
    """The first column of each (name, width) in order, and the table's width."""
    first, at = {}, 0
    for name, width in columns:
        first[name] = at
        at += width
    return first, at


# The renderer's tables: the frame's lights and materials, one float64 row each
# (pipeline.light_table, pipeline.material_table). A column named after a field of the
# frame state's LightState / MaterialState holds that field (pipeline copies it, or
# works it out where pipeline.LIGHT_VALUES / MATERIAL_VALUES say); the kernels read
# the columns by the constants below. A new light or material column is a line in its
# table here, its constant, and its use.
LIGHT_COLUMNS = (
    ("type", 1),  # the type code (DIRECTIONAL, POINT, SPOT)
    ("direction", 3),  # the unit travel direction (directional; a spot's axis)
    ("position", 3),  # (point, spot)
    ("color", 3),  # color times intensity
    ("range", 1),  # (point, spot)
    ("cone_cos", 1),  # cos outer_angle (spot)
    ("cone_scale", 1),  # 1 / (cos inner_angle - cos outer_angle) (spot)
    ("shadow", 1),  # its row of the frame's shadow slots (shadows.py), -1: none
)
MATERIAL_COLUMNS = (
    ("color", 3),
    ("diffuse", 1),
    ("specular", 1),
    ("shininess", 1),  # >= 0
    ("exponent", 1),  # the whole shininess (<= MAX_EXPONENT: repeated squaring), or -1
    ("mode", 1),  # the shading code
    ("offset", 1),  # polygon offset factor (hidden-line faces)
    ("blinn", 1),  # 1 for blinn-phong
    ("emission", 3),  # emission times emission_strength
    ("receive", 1),  # 1: the row's pixels take the shadow maps' visibility (shadows.py)
    ("texture", 1),  # the row's texture (sampling.pack_textures' index), -1: none
    ("texture_offset", 2),  # the texel at uv * texture_repeat + texture_offset
    ("texture_repeat", 2),
)
_L, LIGHT_WIDTH = _layout(LIGHT_COLUMNS)
_M, MATERIAL_WIDTH = _layout(MATERIAL_COLUMNS)
L_TYPE, L_DIR, L_POS, L_COLOR, L_RANGE, L_CONE_COS, L_CONE_SCALE, L_SHADOW = (
    _L["type"], _L["direction"], _L["position"], _L["color"], _L["range"], _L["cone_cos"],
    _L["cone_scale"], _L["shadow"])
M_COLOR, M_DIFFUSE, M_SPECULAR, M_SHININESS, M_EXPONENT, M_MODE, M_OFFSET, M_BLINN = (
    _M["color"], _M["diffuse"], _M["specular"], _M["shininess"], _M["exponent"], _M["mode"],
    _M["offset"], _M["blinn"])
M_EMISSION, M_RECEIVE = _M["emission"], _M["receive"]
M_TEXTURE, M_TEX_OFFSET, M_TEX_REPEAT = (_M["texture"], _M["texture_offset"],
                                         _M["texture_repeat"])
MAX_EXPONENT = 256  # a whole shininess up to this is raised by repeated squaring

_OPTS = dict(cache=True, error_model="numpy")
#: the kernels run as tasks (tasks.run_on_threads), as raster.py's set-up kernels
_TASK_OPTS = dict(_OPTS, nogil=True, **lean.OPTS)
# The helpers below are compiled as functions of their own, not inlined by numba
# (inline="always" copies a helper's code into each caller before typing it, which made
# shade_row the slowest kernel of the first run to compile); LLVM still inlines the
# small ones where they are called. Those only kernels call are compiled without
# numba's Python wrappers (`callee`: render/callee.py). The exceptions, inlined: a few
# lines each (_corners, face_cross, _plane_at, _fallback_normal), and those that take a
# switch or must not count references (the *_if overloads, _receiver_run). Called per
# chunk of pixels from the row shader they take borrowed arrays (borrowed.py): no
# reference counts from two threads at once.

# Lighting runs in float32 over CHUNK points at a time (pixels of a row, vertices,
# faces), light by light, in per-thread scratch rows (_light_sums):
CHUNK = 256
# rows of the per-thread float32 scratch (CHUNK wide)
_NX, _NY, _NZ, _VX, _VY, _VZ, _PX, _PY, _PZ = 0, 1, 2, 3, 4, 5, 6, 7, 8
_DR, _DG, _DB, _SR, _SG, _SB = 9, 10, 11, 12, 13, 14
_DIF, _BASE, _RES, _K = 15, 16, 17, 18
_AREA = 19  # flat_planes: 1 where the face has an area
_VIS = 20  # a shadowed light's visibility (visibility_rows)
_FNX, _FNY, _FNZ = 21, 22, 23  # the face normal of a pixel's triangle (visibility_rows)
_TR, _TG, _TB = 24, 25, 26  # the texels of textured pixels (_texels)
NSCRATCH = 27

_F0 = np.float32(0.0)
_F1 = np.float32(1.0)
_F2 = np.float32(2.0)


@callee(**_OPTS)
def _eye_rows(n, fs, back, ortho):
    """V, the unit vector toward the eye, of the n points in the scratch rows fs (which
    hold P - eye), in float32: `back` (the reverse view direction) if ortho or P is the
    eye."""
    bx, by, bz = np.float32(back[0]), np.float32(back[1]), np.float32(back[2])
    for k in range(n):
        vx = -fs[_PX, k]
        vy = -fs[_PY, k]
        vz = -fs[_PZ, k]
        l2 = vx * vx + vy * vy + vz * vz
        inv = _F1 / np.sqrt(l2)
        far = l2 > _F0
        fs[_VX, k] = bx if ortho or not far else vx * inv
        fs[_VY, k] = by if ortho or not far else vy * inv
        fs[_VZ, k] = bz if ortho or not far else vz * inv


@callee(**_OPTS)
def _vertex_rows(n, v0, pos, nrm, eye, back, ortho, fs):
    """P - eye, N and V of vertices v0 .. v0 + n - 1 into the scratch rows fs."""
    for k in range(n):
        i = np.uint64(v0 + k)
        fs[_PX, k] = np.float32(pos[i, 0] - eye[0])  # (relative to the eye: _light_sums)
        fs[_PY, k] = np.float32(pos[i, 1] - eye[1])
        fs[_PZ, k] = np.float32(pos[i, 2] - eye[2])
        fs[_NX, k] = np.float32(nrm[i, 0])
        fs[_NY, k] = np.float32(nrm[i, 1])
        fs[_NZ, k] = np.float32(nrm[i, 2])
    _eye_rows(n, fs, back, ortho)


@callee(**_OPTS)
def _flip_normals(n, fs):
    for k in range(n):
        fs[_NX, k] = -fs[_NX, k]
        fs[_NY, k] = -fs[_NY, k]
        fs[_NZ, k] = -fs[_NZ, k]


@callee(**_OPTS)
def _colors(n, fs, mat, ambient, lights, eye, sh):
    """I (Phong's specular) of the n points in the scratch rows fs (positions relative
    to the eye) for material row `mat` (a row of the material table), left in
    _DR.._DB."""
    _light_sums(n, fs, np.bool_(False), np.int64(mat[M_EXPONENT]), mat[M_SHININESS], lights,
                eye, np.int64(ALL_LIGHTS), sh, np.int64(-3), None, True)
    cr, cg, cb, ks32, amb, ia = _lit_terms(mat[M_COLOR], mat[M_COLOR + 1], mat[M_COLOR + 2],
                                           mat[M_DIFFUSE], mat[M_SPECULAR], ambient)
    er, eg, eb = _emission_terms(mat[M_EMISSION], mat[M_EMISSION + 1], mat[M_EMISSION + 2])
    for k in range(n):
        fs[_DR, k] = _lit(cr, amb, ia, fs[_DR, k], ks32, fs[_SR, k], er)
        fs[_DG, k] = _lit(cg, amb, ia, fs[_DG, k], ks32, fs[_SG, k], eg)
        fs[_DB, k] = _lit(cb, amb, ia, fs[_DB, k], ks32, fs[_SB, k], eb)


@callee(**_OPTS)
def _share(n, fs, mat, ambient, lights, eye, sh, sel):
    """Unclamped parts of I of the n points in the scratch rows fs, into _DR.._DB: with
    sel UNSHADOWED what no shadow darkens, color kd (ambient + (1 - ambient) D) + ks S
    + emission, over the lights without shadows; with sel a light's row, that light's
    share color kd (1 - ambient) D_j + ks S_j."""
    _light_sums(n, fs, np.bool_(False), np.int64(mat[M_EXPONENT]), mat[M_SHININESS], lights,
                eye, np.int64(sel), sh, np.int64(-3), None, True)
    cr, cg, cb, ks, amb, ia = _lit_terms(mat[M_COLOR], mat[M_COLOR + 1], mat[M_COLOR + 2],
                                         mat[M_DIFFUSE], mat[M_SPECULAR], ambient)
    if sel == UNSHADOWED:
        er, eg, eb = _emission_terms(mat[M_EMISSION], mat[M_EMISSION + 1],
                                     mat[M_EMISSION + 2])
        for k in range(n):
            fs[_DR, k] = cr * (amb + ia * fs[_DR, k]) + ks * fs[_SR, k] + er
            fs[_DG, k] = cg * (amb + ia * fs[_DG, k]) + ks * fs[_SG, k] + eg
            fs[_DB, k] = cb * (amb + ia * fs[_DB, k]) + ks * fs[_SB, k] + eb
    else:
        for k in range(n):
            fs[_DR, k] = cr * ia * fs[_DR, k] + ks * fs[_SR, k]
            fs[_DG, k] = cg * ia * fs[_DG, k] + ks * fs[_SG, k]
            fs[_DB, k] = cb * ia * fs[_DB, k] + ks * fs[_SB, k]


@callee(**_OPTS)
def _split_out(n, v0, fs, mat, ambient, lights, eye, sh, out, ext, xfirst):
    """A shadow receiver's gouraud colors, split: each shadowed light's share into
    ext[:, xfirst + 3 s + channel] (s its shadow slot), the rest into out."""
    slots = sh[2]
    for s in range(slots.shape[0]):
        _share(n, fs, mat, ambient, lights, eye, sh, np.int64(slots[s, SL_LIGHT]))
        col = xfirst + 3 * s
        for k in range(n):
            i = np.uint64(v0 + k)
            ext[i, col] = fs[_DR, k]
            ext[i, col + 1] = fs[_DG, k]
            ext[i, col + 2] = fs[_DB, k]
    _share(n, fs, mat, ambient, lights, eye, sh, np.int64(UNSHADOWED))
    _vertex_out(n, v0, fs, out)


@njit(**_TASK_OPTS)
def vertex_colors_split(pos, nrm, mat, ambient, eye, back, ortho, lights, out_front,
                        out_back, ext_front, ext_back, xfirst, both, fs, sh, counter, t):
    """Gouraud on a shadow receiver: at each vertex (and, if `both`, with the flipped
    normal) the part of I no shadow darkens into out_*, and each shadowed light's share
    into ext_* from column xfirst on, three columns a shadow slot (_split_out); all
    unclamped: the deferred pass weighs the shares by their visibility and clamps.
    CHUNK vertices a task, taken from `counter` (tasks.run_on_threads; fs[t]: this
    call's scratch rows)."""
    f = fs[t]
    nchunks = (pos.shape[0] + CHUNK - 1) // CHUNK
    while True:
        c = fetch_add(counter)
        if c >= nchunks:
            break
        v0 = c * CHUNK
        n = min(CHUNK, pos.shape[0] - v0)
        _vertex_rows(n, v0, pos, nrm, eye, back, ortho, f)
        _split_out(n, v0, f, mat, ambient, lights, eye, sh, out_front, ext_front, xfirst)
        if both:
            _flip_normals(n, f)
            _split_out(n, v0, f, mat, ambient, lights, eye, sh, out_back, ext_back, xfirst)


@callee(**_OPTS)
def _vertex_out(n, v0, fs, out):
    for k in range(n):
        i = np.uint64(v0 + k)
        out[i, 0] = fs[_DR, k]
        out[i, 1] = fs[_DG, k]
        out[i, 2] = fs[_DB, k]


@njit(**_TASK_OPTS)
def vertex_colors(pos, nrm, mat, ambient, eye, back, ortho, lights, out_front, out_back,
                  both, fs, counter, t):
    """Gouraud: I at each vertex, with its normal (and, if `both`, the flipped one),
    CHUNK vertices at a time in float32 (as the deferred pass lights pixels); mat: the
    object's row of the material table; lights: the light table; fs: per-thread
    scratch (threads, NSCRATCH, CHUNK). A chunk a task, taken from `counter`
    (tasks.run_on_threads: on one thread for a small mesh, on all for a large one)."""
    sh = no_shadows()
    f = fs[t]
    nchunks = (pos.shape[0] + CHUNK - 1) // CHUNK
    while True:
        c = fetch_add(counter)
        if c >= nchunks:
            break
        v0 = c * CHUNK
        n = min(CHUNK, pos.shape[0] - v0)
        _vertex_rows(n, v0, pos, nrm, eye, back, ortho, f)
        _colors(n, f, mat, ambient, lights, eye, sh)
        _vertex_out(n, v0, f, out_front)
        if both:
            _flip_normals(n, f)
            _colors(n, f, mat, ambient, lights, eye, sh)
            _vertex_out(n, v0, f, out_back)


@njit(inline="always")
def _corners(f, faces):
    """The vertex indices of face f, unsigned (no wraparound test where they index)."""
    return np.uint64(faces[f, 0]), np.uint64(faces[f, 1]), np.uint64(faces[f, 2])


@njit(inline="always")
def face_cross(f, faces, pos):
    """(P1 - P0) x (P2 - P0) of face f: its outward normal (counter-clockwise winding)
    times twice its area, unnormalised."""
    i0, i1, i2 = _corners(f, faces)
    ux = pos[i1, 0] - pos[i0, 0]
    uy = pos[i1, 1] - pos[i0, 1]
    uz = pos[i1, 2] - pos[i0, 2]
    wx = pos[i2, 0] - pos[i0, 0]
    wy = pos[i2, 1] - pos[i0, 1]
    wz = pos[i2, 2] - pos[i0, 2]
    nx = uy * wz - uz * wy
    ny = uz * wx - ux * wz
    nz = ux * wy - uy * wx
    return nx, ny, nz


@callee(**_OPTS)
def _drawn(flag):
    return flag == FRONT or flag == BACK


@callee(**_OPTS)
def _flat_chunk(c, ntri, tflag, tmat, tsrc, mflat, mats, faces, pos, ambient, eye, back,
                ortho, lights, tpl, fs, sel, sh, mextra):
    """Flat colors of the raster triangles drawn among c CHUNK .. (c + 1) CHUNK - 1,
    run by run of one material, lit together in the scratch rows fs (sel: the
    triangles of the run); a face of no area is black. On a shadow receiver (the
    material row's `receive`, with shadow slots in sh) the colors are split as
    _split_out splits a vertex's: the unshadowed part in the constant planes, each
    shadowed light's share in the row's extra planes (mextra)."""
    r = c * CHUNK
    r1 = min(r + CHUNK, ntri)
    while r < r1:
        if not _drawn(tflag[r]):
            r += 1
            continue
        m = tmat[r]  # (set only for triangles drawn)
        n = 0
        while r < r1:
            t = np.uint64(r)
            if _drawn(tflag[t]):
                if tmat[t] != m:
                    break
                sel[n] = r
                n += 1
            r += 1
        if not mflat[m]:
            continue
        for k in range(n):
            f = np.uint64(tsrc[np.uint64(sel[k])])
            nx, ny, nz = face_cross(f, faces, pos)
            i0, i1, i2 = _corners(f, faces)
            ln = np.sqrt(nx * nx + ny * ny + nz * nz)
            inv = 1.0 / ln if ln > 0.0 else 0.0
            fs[_NX, k] = np.float32(nx * inv)
            fs[_NY, k] = np.float32(ny * inv)
            fs[_NZ, k] = np.float32(nz * inv)
            # the centroid, relative to the eye (_light_sums)
            fs[_PX, k] = np.float32((pos[i0, 0] + pos[i1, 0] + pos[i2, 0]) / 3.0 - eye[0])
            fs[_PY, k] = np.float32((pos[i0, 1] + pos[i1, 1] + pos[i2, 1]) / 3.0 - eye[1])
            fs[_PZ, k] = np.float32((pos[i0, 2] + pos[i1, 2] + pos[i2, 2]) / 3.0 - eye[2])
            fs[_AREA, k] = _F1 if ln > 0.0 else _F0
        _eye_rows(n, fs, back, ortho)
        for k in range(n):  # the face normal turned toward the eye
            nx, ny, nz = fs[_NX, k], fs[_NY, k], fs[_NZ, k]
            s = -_F1 if nx * fs[_VX, k] + ny * fs[_VY, k] + nz * fs[_VZ, k] < _F0 else _F1
            fs[_NX, k] = nx * s
            fs[_NY, k] = ny * s
            fs[_NZ, k] = nz * s
        slots = sh[2]
        if mats[m, M_RECEIVE] != 0.0 and slots.shape[0] > 0:
            for s in range(slots.shape[0]):
                _share(n, fs, mats[m], ambient, lights, eye, sh,
                       np.int64(slots[s, SL_LIGHT]))
                col = NPLANE + 3 * (mextra[m, 0] + 3 * s)
                for k in range(n):
                    t = np.uint64(sel[k])
                    has = fs[_AREA, k] > _F0
                    for ch in range(3):
                        tpl[t, col + 3 * ch] = fs[_DR + ch, k] if has else 0.0
                        tpl[t, col + 3 * ch + 1] = 0.0
                        tpl[t, col + 3 * ch + 2] = 0.0
            _share(n, fs, mats[m], ambient, lights, eye, sh, np.int64(UNSHADOWED))
        else:
            _colors(n, fs, mats[m], ambient, lights, eye, sh)
        for k in range(n):
            t = np.uint64(sel[k])
            has = fs[_AREA, k] > _F0
            tpl[t, 0] = fs[_DR, k] if has else 0.0
            tpl[t, 3] = fs[_DG, k] if has else 0.0
            tpl[t, 6] = fs[_DB, k] if has else 0.0


@njit(**_TASK_OPTS)
def flat_planes(ntri, tflag, tmat, tsrc, mflat, mats, faces, pos, ambient, eye, back, ortho,
                lights, tpl, fs, sel, smaps, sdata, slots, soft, tnrm, owners, mself,
                mextra, counter, t):
    """Flat: the lit color of each kept raster triangle's source face (its constant
    plane, raster.py), once per triangle drawn: the face normal turned toward the eye,
    V from the centroid; a face seen from behind (cull: none) is lit as seen. CHUNK
    triangles at a time in float32, as the deferred pass lights pixels, a chunk a task
    taken from `counter` (tasks.run_on_threads); mats, lights: the material and light
    tables; fs, sel: per-thread scratch (the float32 rows; the triangles lit together;
    row t is this call's); smaps, sdata, slots, soft: the shadow tables (visibility.py),
    mextra: each material row's extra planes (raster.py)."""
    sh = (smaps, sdata, slots, soft, tnrm, owners, mself)
    nchunks = (ntri + CHUNK - 1) // CHUNK
    while True:
        c = fetch_add(counter)
        if c >= nchunks:
            break
        _flat_chunk(c, ntri, tflag, tmat, tsrc, mflat, mats, faces, pos, ambient, eye, back,
                    ortho, lights, tpl, fs[t], sel[t], sh, mextra)


# ---------------------------------------------------------------- the deferred pass
#
# The rasterizer leaves, per pixel of a strip, the raster triangle (ids) and what it shows
# (mc: its material row, -1 for the background), and for phong / blinn-phong triangles
# the float32 values of their normal planes (att: q0 / w, q1 / w, q2 / w), for gouraud
# triangles those of their color / w. A row is
# shaded run by run, a run being pixels side by side that show the same thing: a phong /
# blinn-phong run is lit in chunks of CHUNK pixels, light by light, each step a plain
# loop over contiguous arrays (they vectorise: unsigned indices or from 0, no calls;
# one function, shade_row, for the whole row, see there); a flat run is the color of its
# triangles, read back from tpl[ids] (flat_planes); a gouraud run is the color / w the
# rasterizer wrote to att over 1 / w (from the depth); a background or line run is one
# color. Lighting runs in float32 (8 lanes a vector), on positions relative to the eye:
# its rounding is some 1e-7 of a value, far below the 1 / 255 of an output level,
# wherever the scene is. Rows come out as linear colors in rowbuf (3, width), planar,
# float64.


@njit(inline="always")
def _fallback_normal(r, tflag, tsrc, faces, pos, back):
    """The face normal (outward, unit) for a pixel whose interpolated normal vanished;
    `back` if the face has no area either; turned around for a face seen from behind."""
    nx, ny, nz = face_cross(tsrc[r], faces, pos)
    n = np.sqrt(nx * nx + ny * ny + nz * nz)
    if not n > 0.0:
        nx, ny, nz, n = back[0], back[1], back[2], 1.0
    inv = -1.0 / n if tflag[r] == BACK else 1.0 / n
    return nx * inv, ny * inv, nz * inv


@callee(**_OPTS)
def _point_light(px, py, pz, qx, qy, qz, rng, nx, ny, nz):
    """A point light at (qx, qy, qz) of range rng seen from the pixel at (px, py, pz)
    with unit normal N: the unit direction L from the light, N.L, whether it lights
    (not at the pixel, range > 0) and its attenuation 1 / (1 + (d / range)^2)."""
    lx = px - qx
    ly = py - qy
    lz = pz - qz
    d = np.sqrt(lx * lx + ly * ly + lz * lz)
    ok = (d > _F0) & (rng > _F0)
    inv = _F1 / d
    lx *= inv
    ly *= inv
    lz *= inv
    q = d / rng
    return lx, ly, lz, nx * lx + ny * ly + nz * lz, ok, _F1 / (_F1 + q * q)


@callee(**_OPTS)
def _blinn_base(nx, ny, nz, vx, vy, vz, lx, ly, lz):
    """Blinn's specular base N.H, H the unit half vector of V and -L (0 if they
    cancel)."""
    hx = vx - lx
    hy = vy - ly
    hz = vz - lz
    hn = np.sqrt(hx * hx + hy * hy + hz * hz)
    c = (nx * hx + ny * hy + nz * hz) / hn
    return c if hn > _F0 else _F0


@callee(**_OPTS)
def _phong_base(nx, ny, nz, vx, vy, vz, lx, ly, lz, ndl):
    """Phong's specular base R.V, R the light's travel direction L mirrored in N."""
    return (lx - _F2 * ndl * nx) * vx + (ly - _F2 * ndl * ny) * vy + (lz - _F2 * ndl * nz) * vz


@callee
def visibility_rows(n, fs, slot, sh, every, me):
    """v_j of shadow slot `slot`'s light at the n points of the scratch rows fs (P -
    eye, the face normals _FNX.._FNZ) into _VIS (visibility.visibility_rows: not looked
    up where _DIF or _K is not above 0, unless `every`; me: the points' material row
    if their object cannot shadow itself). Called per chunk: the rows' views are made
    once for CHUNK points."""
    _visibility(n, fs[_PX], fs[_PY], fs[_PZ], fs[_FNX], fs[_FNY], fs[_FNZ], fs[_DIF],
                fs[_K], fs[_VIS], slot, sh, every, me)


def _visibility_if(shon, n, fs, slot, sh, every, me):
    """visibility_rows(n, fs, slot, sh, every, me) where shon is True, then True;
    nothing where shon is None, then False. Chosen by shon's type when the caller is
    compiled: a frame without shadow maps passes None, and the kernels it compiles
    leave the shadow lookup out (compiled on the first frame that has shadows)."""
    raise NotImplementedError("only inside a kernel")


@overload(_visibility_if)
def _visibility_if_impl(shon, n, fs, slot, sh, every, me):
    if isinstance(shon, types.NoneType):
        return lambda shon, n, fs, slot, sh, every, me: False

    def impl(shon, n, fs, slot, sh, every, me):
        visibility_rows(n, fs, slot, sh, every, me)
        return True
    return impl


def _texel_run_if(txon, n, x0, fy, idrow, tpl, col, ti, ou, ov, ru, rv, tex, ttab, tlev,
                  out):
    """sampling.texel_run(n, ...) where txon is True; nothing where it is None (a frame
    without textures: its kernels leave the sampler out, as _visibility_if the shadow
    lookup)."""
    raise NotImplementedError("only inside a kernel")


@overload(_texel_run_if)
def _texel_run_if_impl(txon, n, x0, fy, idrow, tpl, col, ti, ou, ov, ru, rv, tex, ttab,
                       tlev, out):
    if isinstance(txon, types.NoneType):
        return (lambda txon, n, x0, fy, idrow, tpl, col, ti, ou, ov, ru, rv, tex, ttab,
                tlev, out: None)

    def impl(txon, n, x0, fy, idrow, tpl, col, ti, ou, ov, ru, rv, tex, ttab, tlev, out):
        texel_run(n, x0, fy, idrow, tpl, col, ti, ou, ov, ru, rv, tex, ttab, tlev, out)
    return impl


@njit(parallel=True, **_OPTS)
def face_normals(ntri, tflag, tmat, tsrc, faces, pos, back, mats, out):
    """The unit normal of each drawn raster triangle's source face, turned around for
    one seen from behind (`back` for a face of no area): what a shadow map holds of
    it (visibility.py compares with its plane). Only for the triangles of shadow
    receivers (M_RECEIVE), the only ones whose normals the lookups read."""
    for r in prange(ntri):
        if _drawn(tflag[r]) and mats[tmat[r], M_RECEIVE] != 0.0:
            nx, ny, nz = _fallback_normal(np.int32(r), tflag, tsrc, faces, pos, back)
            out[r, 0] = np.float32(nx)
            out[r, 1] = np.float32(ny)
            out[r, 2] = np.float32(nz)


# which lights _light_sums sums (its `sel`; a light's row number picks that light alone)
ALL_LIGHTS = -1  # every light, as if none had shadows
ALL_SHADOWED = -2  # every light, a shadowed one's terms times its visibility
UNSHADOWED = -3  # the lights without shadows only


@njit(inline="always")
def _point_terms(j, n, fs, blinn, lights, origin):
    """_light_sums' diffuse factor -N.L (_DIF), specular base (_BASE) and light share
    (_K: distance falloff, times the cone for a spot) of point or spot light j at the
    n points of the scratch rows fs."""
    qx = np.float32(lights[j, L_POS] - origin[0])
    qy = np.float32(lights[j, L_POS + 1] - origin[1])
    qz = np.float32(lights[j, L_POS + 2] - origin[2])
    rng = np.float32(lights[j, L_RANGE])
    if lights[j, L_TYPE] == SPOT:
        ax = np.float32(lights[j, L_DIR])
        ay = np.float32(lights[j, L_DIR + 1])
        az = np.float32(lights[j, L_DIR + 2])
        cc = np.float32(lights[j, L_CONE_COS])
        cs = np.float32(lights[j, L_CONE_SCALE])
        for k in range(n):
            nx, ny, nz = fs[_NX, k], fs[_NY, k], fs[_NZ, k]
            lx, ly_, lz, ndl, ok, att = _point_light(
                fs[_PX, k], fs[_PY, k], fs[_PZ, k], qx, qy, qz, rng, nx, ny, nz)
            # the cone: s^2, s the cosine of the angle from the axis, rescaled
            c = min(max((lx * ax + ly_ * ay + lz * az - cc) * cs, _F0), _F1)
            fs[_DIF, k] = -ndl if ok else _F0
            fs[_K, k] = att * c * c if ok else _F0
            fs[_BASE, k] = (_blinn_base(nx, ny, nz, fs[_VX, k], fs[_VY, k], fs[_VZ, k],
                                        lx, ly_, lz) if blinn else
                            _phong_base(nx, ny, nz, fs[_VX, k], fs[_VY, k], fs[_VZ, k],
                                        lx, ly_, lz, ndl))
        return
    # (two loops, as for directional lights: each vectorises)
    if blinn:
        for k in range(n):
            nx, ny, nz = fs[_NX, k], fs[_NY, k], fs[_NZ, k]
            lx, ly_, lz, ndl, ok, att = _point_light(
                fs[_PX, k], fs[_PY, k], fs[_PZ, k], qx, qy, qz, rng, nx, ny, nz)
            fs[_DIF, k] = -ndl if ok else _F0
            fs[_K, k] = att if ok else _F0
            fs[_BASE, k] = _blinn_base(nx, ny, nz, fs[_VX, k], fs[_VY, k],
                                       fs[_VZ, k], lx, ly_, lz)
    else:
        for k in range(n):
            nx, ny, nz = fs[_NX, k], fs[_NY, k], fs[_NZ, k]
            lx, ly_, lz, ndl, ok, att = _point_light(
                fs[_PX, k], fs[_PY, k], fs[_PZ, k], qx, qy, qz, rng, nx, ny, nz)
            fs[_DIF, k] = -ndl if ok else _F0
            fs[_K, k] = att if ok else _F0
            fs[_BASE, k] = _phong_base(nx, ny, nz, fs[_VX, k], fs[_VY, k],
                                       fs[_VZ, k], lx, ly_, lz, ndl)


@callee(**_OPTS)
def _light_sums(n, fs, blinn, e, shin, lights, origin, sel, sh, me, shon, pton):
    """The light sums of n points, light by light, over the float32 scratch rows fs
    (CHUNK wide): from unit normals N (_NX.._NZ), unit V (_VX.._VZ) and, for point
    and spot lights (and shadows), positions P relative to `origin` (_PX.._PZ: P -
    origin, the eye's position, so that float32 keeps its precision however far the
    scene is from the world's origin), sum_j k_j C_j diffuse_j into _DR.._DB and
    sum_j k_j C_j specular_j into _SR.._SB. blinn: N.H, not R.V; e: the whole
    shininess shin (-1 if not whole: raised by `**`). sel: the lights summed
    (ALL_LIGHTS, ALL_SHADOWED: a shadowed light's terms times its visibility v_j,
    visibility_rows with the shadow maps `sh`, me: the points' material row if their
    object cannot shadow itself; UNSHADOWED; or one light's row). shon: None where
    nothing here is shadowed (ALL_SHADOWED is then ALL_LIGHTS, and the shadow lookup is
    not compiled: _visibility_if), else True. pton: None where the light table has no
    point or spot light (their code is then not compiled: numba drops the branch), else
    True.
    Each step is one loop over the chunk without a test inside (so it vectorises).
    lights: the light table."""
    shin32 = np.float32(shin)
    first = True
    for j in range(lights.shape[0]):
        shadowed = lights[j, L_SHADOW] >= 0.0
        if sel >= 0 and j != sel:
            continue
        if sel == UNSHADOWED and shadowed:
            continue
        # the diffuse factor -N.L and the specular base (R.V or N.H) of light j
        if lights[j, L_TYPE] == DIRECTIONAL:
            lx = np.float32(lights[j, L_DIR])
            ly_ = np.float32(lights[j, L_DIR + 1])
            lz = np.float32(lights[j, L_DIR + 2])
            # (two loops, not a test in one: each vectorises)
            if blinn:
                for k in range(n):
                    nx, ny, nz = fs[_NX, k], fs[_NY, k], fs[_NZ, k]
                    fs[_DIF, k] = -(nx * lx + ny * ly_ + nz * lz)
                    fs[_BASE, k] = _blinn_base(nx, ny, nz, fs[_VX, k], fs[_VY, k],
                                               fs[_VZ, k], lx, ly_, lz)
                    fs[_K, k] = _F1
            else:
                for k in range(n):
                    nx, ny, nz = fs[_NX, k], fs[_NY, k], fs[_NZ, k]
                    ndl = nx * lx + ny * ly_ + nz * lz
                    fs[_DIF, k] = -ndl
                    fs[_BASE, k] = _phong_base(nx, ny, nz, fs[_VX, k], fs[_VY, k],
                                               fs[_VZ, k], lx, ly_, lz, ndl)
                    fs[_K, k] = _F1
        elif pton is not None:
            # point and spot lights: compiled only for a frame that has one (pton)
            _point_terms(j, n, fs, blinn, lights, origin)
        else:  # (none in this frame's table: such a light, were there one, adds nothing)
            for k in range(n):
                fs[_DIF, k] = _F0
                fs[_K, k] = _F0
                fs[_BASE, k] = _F0
        # specular: c ** n, 0 where c <= 0 (1 if n == 0); a whole n by
        # repeated squaring, one pass over the chunk per bit
        if e >= 0:
            for k in range(n):
                c = fs[_BASE, k]
                fs[_BASE, k] = c if c > _F0 else _F0
                fs[_RES, k] = _F1
            b = e
            while b:
                if b & 1:
                    for k in range(n):
                        fs[_RES, k] *= fs[_BASE, k]
                b >>= 1
                if b:
                    for k in range(n):
                        fs[_BASE, k] *= fs[_BASE, k]
        else:
            for k in range(n):
                c = fs[_BASE, k]
                fs[_RES, k] = c ** shin32 if c > _F0 else (_F1 if shin == 0.0 else _F0)
        if sel == ALL_SHADOWED and shadowed:
            # the share of the light that reaches each point: folded into k_j
            if _visibility_if(shon, n, fs, np.int64(lights[j, L_SHADOW]), sh, False, me):
                for k in range(n):
                    fs[_K, k] *= fs[_VIS, k]
        cr = np.float32(lights[j, L_COLOR])
        cg = np.float32(lights[j, L_COLOR + 1])
        cb = np.float32(lights[j, L_COLOR + 2])
        if first:  # (two loops, not a test in one: each vectorises)
            for k in range(n):
                dif = fs[_DIF, k]
                lit = dif > _F0
                kk = fs[_K, k]
                d = dif if lit else _F0
                spec = fs[_RES, k] if lit else _F0
                fs[_DR, k] = kk * cr * d
                fs[_DG, k] = kk * cg * d
                fs[_DB, k] = kk * cb * d
                fs[_SR, k] = kk * cr * spec
                fs[_SG, k] = kk * cg * spec
                fs[_SB, k] = kk * cb * spec
            first = False
        else:
            for k in range(n):
                dif = fs[_DIF, k]
                lit = dif > _F0
                kk = fs[_K, k]
                d = dif if lit else _F0
                spec = fs[_RES, k] if lit else _F0
                fs[_DR, k] += kk * cr * d
                fs[_DG, k] += kk * cg * d
                fs[_DB, k] += kk * cb * d
                fs[_SR, k] += kk * cr * spec
                fs[_SG, k] += kk * cg * spec
                fs[_SB, k] += kk * cb * spec
    if first:
        for k in range(n):
            fs[_DR, k] = _F0
            fs[_DG, k] = _F0
            fs[_DB, k] = _F0
            fs[_SR, k] = _F0
            fs[_SG, k] = _F0
            fs[_SB, k] = _F0


@callee(**_OPTS)
def _lit_terms(r, g, b, kd, ks, ambient):
    """The float32 constants of a material's I (color r, g, b): color * kd per channel,
    ks, ambient and 1 - ambient (for _lit). Scalars, not the color row: a view made per
    run costs reference counting."""
    return (np.float32(r * kd), np.float32(g * kd), np.float32(b * kd), np.float32(ks),
            np.float32(ambient), np.float32(1.0 - ambient))


@callee(**_OPTS)
def _emission_terms(r, g, b):
    """The material's emission times its strength (the table's column), float32."""
    return np.float32(r), np.float32(g), np.float32(b)


@callee(**_OPTS)
def _lit(c, amb, ia, d, ks, s, em):
    """One channel of I: color * kd (c) lit by diffuse sum d and specular sum s, plus
    the emission em, clamped to [0, 1]."""
    return min(max(c * (amb + ia * d) + ks * s + em, _F0), _F1)


@callee(**_OPTS)
def _pixel_point(unproj, fx, fy, z, eye):
    """The world point of pixel (fx, fy) at depth z_ndc, relative to the eye."""
    hx = unproj[0, 0] + unproj[1, 0] * fx + unproj[2, 0] * fy + unproj[3, 0] * z
    hy = unproj[0, 1] + unproj[1, 1] * fx + unproj[2, 1] * fy + unproj[3, 1] * z
    hz = unproj[0, 2] + unproj[1, 2] * fx + unproj[2, 2] * fy + unproj[3, 2] * z
    hw = unproj[0, 3] + unproj[1, 3] * fx + unproj[2, 3] * fy + unproj[3, 3] * z
    iw = 1.0 / hw
    return hx * iw - eye[0], hy * iw - eye[1], hz * iw - eye[2]


@njit(inline="always")
def _plane_at(tpl, r, slot, fy, px):
    """Shading plane `slot` of raster triangle r at pixel (px, fy), as the rasterizer
    would have computed it: (C + B py) + A px."""
    return (tpl[r, slot] + tpl[r, slot + 2] * fy) + tpl[r, slot + 1] * px


@callee(**_OPTS)
def _vanished_normals(n, x0, fy, idrow, tpl, tflag, tsrc, faces, pos, back, fs):
    """Where the normal of pixels x0 .. x0 + n - 1 of the row vanished in float32 (the
    scratch rows _NX.._NZ), the face normal instead (_fallback_normal) if the normal
    planes in float64 vanish too. One kernel with its helpers inlined: a chunk with a
    vanished normal is rare, and the helpers compiled each on its own cost the first
    run some tenths of a second."""
    o = np.uint64(x0)
    for k in range(n):
        r = idrow[o + np.uint64(k)]
        nx = _plane_at(tpl, r, 0, fy, x0 + k)
        ny = _plane_at(tpl, r, 3, fy, x0 + k)
        nz = _plane_at(tpl, r, 6, fy, x0 + k)
        if not nx * nx + ny * ny + nz * nz > 0.0:
            qx, qy, qz = _fallback_normal(r, tflag, tsrc, faces, pos, back)
            fs[_NX, k] = np.float32(qx)
            fs[_NY, k] = np.float32(qy)
            fs[_NZ, k] = np.float32(qz)


@callee(**_OPTS)
def _texels(n, x0, fy, idrow, tpl, mats, code, tx, txon, fs):
    """The texels of material row `code`'s texture at pixels x0 .. x0 + n - 1 of the
    row (each from its raster triangle's UV planes, sampling.texel_run) into the
    scratch rows _TR.._TB, float32 (txon None: a frame without textures, nothing)."""
    tex, ttab, tlev = tx
    _texel_run_if(txon, n, x0, fy, idrow, tpl, tpl.shape[1] - UV_PLANES, np.int64(mats[code, M_TEXTURE]),
              mats[code, M_TEX_OFFSET], mats[code, M_TEX_OFFSET + 1],
              mats[code, M_TEX_REPEAT], mats[code, M_TEX_REPEAT + 1], tex, ttab, tlev,
              fs[_TR:_TB + 1])


@callee(**_OPTS)
def _times_texels(x, x1, fy, idrow, tpl, mats, code, tx, txon, fs, outr, outg, outb):
    """Pixels x .. x1 - 1 of the row (one run of a textured flat or gouraud material)
    times their texels."""
    tr, tg, tb = fs[_TR], fs[_TG], fs[_TB]
    for x0 in range(x, x1, CHUNK):
        n = min(CHUNK, x1 - x0)
        _texels(n, x0, fy, idrow, tpl, mats, code, tx, txon, fs)
        o = np.uint64(x0)
        for k in range(n):
            u = o + np.uint64(k)
            outr[u] *= tr[k]
            outg[u] *= tg[k]
            outb[u] *= tb[k]


@njit(inline="always")
def _receiver_run(x, x1, fy, ly, code, idrow, zs, arow0, arow1, arow2, att, tpl, mats, mextra,
                  unproj, eye, sh, fs, outr, outg, outb, tx, shon, txon):
    """shade_row's pixels x .. x1 - 1 of a run of a flat or gouraud material that
    receives shadows: the unshadowed part plus each shadowed light's share (flat:
    constant planes; gouraud: color / w planes) times its visibility at the pixel,
    seen with the face's own normal; CHUNK pixels at a time (their P and face normals
    in the scratch rows, like phong's). Inlined into shade_row (its arrays then cost no
    reference counts per run), and only into the row shader of a frame with shadow
    maps (shon)."""
    nslots = sh[2].shape[0]
    fpx, fpy, fpz = fs[_PX], fs[_PY], fs[_PZ]
    flat = mats[code, M_MODE] == FLAT
    me = np.int64(code) if sh[6][code] != 0 else np.int64(-3)
    xf = mextra[code, 0]
    w0 = unproj[0, 3] + unproj[2, 3] * fy
    wx, wz = unproj[1, 3], unproj[3, 3]
    tn = sh[4]
    vis = fs[_VIS]
    for x0 in range(x, x1, CHUNK):
        n = min(CHUNK, x1 - x0)
        o = np.uint64(x0)
        for k in range(n):
            u = o + np.uint64(k)
            r = np.uint64(idrow[u])
            fx = float(x0 + k)
            qx, qy, qz = _pixel_point(unproj, fx, fy, zs[u], eye)
            fpx[k] = qx
            fpy[k] = qy
            fpz[k] = qz
            fs[_FNX, k] = tn[r, 0]
            fs[_FNY, k] = tn[r, 1]
            fs[_FNZ, k] = tn[r, 2]
            if flat:
                outr[u] = tpl[r, 0]
                outg[u] = tpl[r, 3]
                outb[u] = tpl[r, 6]
            else:
                inv = 1.0 / ((w0 + wx * fx) + wz * zs[u])
                outr[u] = arow0[u] * inv
                outg[u] = arow1[u] * inv
                outb[u] = arow2[u] * inv
        for s in range(nslots):
            _visibility_if(shon, n, fs, s, sh, True, me)
            for k in range(n):
                u = o + np.uint64(k)
                if flat:
                    r = np.uint64(idrow[u])
                    col = NPLANE + 3 * (xf + 3 * s)
                    v = np.float64(vis[k])
                    outr[u] += v * tpl[r, col]
                    outg[u] += v * tpl[r, col + 3]
                    outb[u] += v * tpl[r, col + 6]
                else:
                    a = 3 + xf + 3 * s
                    v = vis[k] / ((w0 + wx * float(x0 + k)) + wz * zs[u])
                    outr[u] += v * att[a, ly, u]
                    outg[u] += v * att[a + 1, ly, u]
                    outb[u] += v * att[a + 2, ly, u]
        for k in range(n):
            u = o + np.uint64(k)
            outr[u] = min(max(outr[u], 0.0), 1.0)
            outg[u] = min(max(outg[u], 0.0), 1.0)
            outb[u] = min(max(outb[u], 0.0), 1.0)
    if mats[code, M_TEXTURE] >= 0.0:
        _times_texels_if(txon, x, x1, fy, idrow, tpl, mats, code, tx, fs, outr, outg, outb)


def _times_texels_if(txon, x, x1, fy, idrow, tpl, mats, code, tx, fs, outr, outg, outb):
    """_times_texels where txon is True; nothing where it is None (a frame without
    textures: its row shader is compiled without the texture code, as _texel_run_if
    leaves the sampler out)."""
    raise NotImplementedError("only inside a kernel")


@overload(_times_texels_if)
def _times_texels_if_impl(txon, x, x1, fy, idrow, tpl, mats, code, tx, fs, outr, outg, outb):
    if isinstance(txon, types.NoneType):
        return lambda txon, x, x1, fy, idrow, tpl, mats, code, tx, fs, outr, outg, outb: None

    def impl(txon, x, x1, fy, idrow, tpl, mats, code, tx, fs, outr, outg, outb):
        _times_texels(x, x1, fy, idrow, tpl, mats, code, tx, txon, fs, outr, outg, outb)
    return impl


@callee(no_cfunc_wrapper=False, **_OPTS)
def shade_row(py, ly, xlo, xhi, ids, mc, att, tpl, depth, rowbuf, fs, bg, linecol, tflag,
              tsrc, faces, pos, mats, view, lights, sh, mextra, tx, shon, txon, pton, fgon):
    """Linear colors of pixels xlo..xhi of supersampled row py (strip row ly) into
    rowbuf[:, xlo:xhi + 1]. mc: per pixel, the material row shown, -1 the background,
    <= -2 a line color (-2 - k). sh: the shadow tables (visibility.py); on a shadow
    receiver's pixels each shadowed light counts by its visibility there (phong /
    blinn-phong: in _light_sums; flat, gouraud: the shares in the extra planes of
    mextra, raster.py). tx: the frame's textures (sampling.pack_textures); a textured
    material's texel multiplies its diffuse color per pixel (phong, blinn-phong: the
    albedo of the diffuse and ambient terms; flat, gouraud, lit at faces or vertices:
    their lit color). shon, txon, pton, fgon: each None where the frame has no shadow
    maps, no textures, no point or spot light, or no flat or gouraud material (none in
    the whole storyboard: FrameState.shadings), else True. By their types the row
    shader compiled for a frame leaves out what it does not use: numba drops a branch
    `if ARG is not None` where the argument is None before typing it (the flat and
    gouraud runs, their shadow receivers, the texture code here), and the helpers
    that take a switch choose by its type (_visibility_if, _texel_run_if,
    _times_texels_if; _light_sums prunes on pton). As arguments of their own, not a
    tuple: a tuple's item is not pruned, and the stand-ins of a helper chosen by type
    are compiled each on its own (some tenths of a second for one of 27 arguments).

    One function for the whole row, its views of the buffers made once: a view made
    per run or per chunk (or a call taking arrays) costs two atomic reference-count
    updates for each array. Pixel indices are unsigned (no wraparound test: the loops
    vectorise)."""
    ortho, back, dray, unproj, ambient, has_point, eye = view
    fy = float(py)
    codes = mc[ly]
    idrow = ids[ly]
    zs = depth[ly]
    arow0, arow1, arow2 = att[0, ly], att[1, ly], att[2, ly]
    outr, outg, outb = rowbuf[0], rowbuf[1], rowbuf[2]
    fnx, fny, fnz = fs[_NX], fs[_NY], fs[_NZ]
    fvx, fvy, fvz = fs[_VX], fs[_VY], fs[_VZ]
    fpx, fpy, fpz = fs[_PX], fs[_PY], fs[_PZ]
    dr, dg, db = fs[_DR], fs[_DG], fs[_DB]
    sr, sg, sb = fs[_SR], fs[_SG], fs[_SB]
    nslots = sh[2].shape[0]
    x = xlo
    while x <= xhi:
        code = codes[np.uint64(x)]
        x1 = x + 1
        while x1 <= xhi and codes[np.uint64(x1)] == code:
            x1 += 1
        n = x1 - x
        o = np.uint64(x)
        if code < 0:
            if code == -1:
                qr, qg, qb = bg[0], bg[1], bg[2]
            else:
                qr, qg, qb = linecol[-2 - code, 0], linecol[-2 - code, 1], linecol[-2 - code, 2]
            for k in range(n):
                u = o + np.uint64(k)
                outr[u] = qr
                outg[u] = qg
                outb[u] = qb
        elif mats[code, M_MODE] == PHONG or mats[code, M_MODE] == BLINN_PHONG:
            textured = mats[code, M_TEXTURE] >= 0.0
            receive = nslots > 0 and mats[code, M_RECEIVE] != 0.0
            me = np.int64(code) if receive and sh[6][code] != 0 else np.int64(-3)
            # lit in chunks of CHUNK pixels, light by light (the scratch rows fs)
            for x0 in range(x, x1, CHUNK):
                n = min(CHUNK, x1 - x0)
                o = np.uint64(x0)
                # N: the interpolated normal direction (q / w planes: the 1 / w factor
                # drops out; the rasterizer wrote their float32 values to att); V: toward
                # the eye along the pixel's ray (the reverse view direction if ortho)
                bx, by, bz = np.float32(back[0]), np.float32(back[1]), np.float32(back[2])
                ex = np.float32(dray[0, 0] + dray[2, 0] * fy)
                ey = np.float32(dray[0, 1] + dray[2, 1] * fy)
                ez = np.float32(dray[0, 2] + dray[2, 2] * fy)
                gx = np.float32(dray[1, 0])
                gy = np.float32(dray[1, 1])
                gz = np.float32(dray[1, 2])
                fx0 = np.float32(x0)
                nbad = 0
                for k in range(n):
                    u = o + np.uint64(k)
                    nx, ny, nz = arow0[u], arow1[u], arow2[u]
                    l2 = nx * nx + ny * ny + nz * nz
                    nbad += 0 if l2 > _F0 else 1
                    inv = _F1 / np.sqrt(l2)
                    fnx[k] = nx * inv
                    fny[k] = ny * inv
                    fnz[k] = nz * inv
                    fx = fx0 + np.float32(k)
                    dx = ex + gx * fx
                    dy = ey + gy * fx
                    dz = ez + gz * fx
                    invd = -_F1 / np.sqrt(dx * dx + dy * dy + dz * dz)
                    fvx[k] = bx if ortho else dx * invd
                    fvy[k] = by if ortho else dy * invd
                    fvz[k] = bz if ortho else dz * invd
                if nbad:
                    _vanished_normals(n, x0, fy, idrow, tpl, tflag, tsrc, faces, pos, back, fs)
                # P, for point and spot lights and shadows: the pixel center at its depth,
                # back to world space (float64: z_ndc is steep in the view depth)
                if has_point or receive:
                    for k in range(n):
                        fx = float(x0 + k)
                        z = zs[o + np.uint64(k)]
                        hx = unproj[0, 0] + unproj[1, 0] * fx + unproj[2, 0] * fy + unproj[3, 0] * z
                        hy = unproj[0, 1] + unproj[1, 1] * fx + unproj[2, 1] * fy + unproj[3, 1] * z
                        hz = unproj[0, 2] + unproj[1, 2] * fx + unproj[2, 2] * fy + unproj[3, 2] * z
                        hw = unproj[0, 3] + unproj[1, 3] * fx + unproj[2, 3] * fy + unproj[3, 3] * z
                        iw = 1.0 / hw
                        fpx[k] = hx * iw - eye[0]  # (relative to the eye: _light_sums)
                        fpy[k] = hy * iw - eye[1]
                        fpz[k] = hz * iw - eye[2]
                if receive:
                    tn = sh[4]
                    for k in range(n):
                        rt = np.uint64(idrow[o + np.uint64(k)])
                        fs[_FNX, k] = tn[rt, 0]
                        fs[_FNY, k] = tn[rt, 1]
                        fs[_FNZ, k] = tn[rt, 2]
                blinn = mats[code, M_BLINN] != 0.0
                e = np.int64(mats[code, M_EXPONENT])
                _light_sums(n, fs, blinn, e, mats[code, M_SHININESS], lights, eye,
                            ALL_SHADOWED if receive else ALL_LIGHTS, sh, me, shon, pton)
                cr, cg, cb, ks, amb, ia = _lit_terms(
                    mats[code, M_COLOR], mats[code, M_COLOR + 1], mats[code, M_COLOR + 2],
                    mats[code, M_DIFFUSE], mats[code, M_SPECULAR], ambient)
                er, eg, eb = _emission_terms(mats[code, M_EMISSION], mats[code, M_EMISSION + 1],
                                             mats[code, M_EMISSION + 2])
                if textured:
                    if txon is not None:
                        _texels(n, x0, fy, idrow, tpl, mats, code, tx, txon, fs)
                    tr, tg, tb = fs[_TR], fs[_TG], fs[_TB]
                    for k in range(n):
                        u = o + np.uint64(k)
                        outr[u] = _lit(cr * tr[k], amb, ia, dr[k], ks, sr[k], er)
                        outg[u] = _lit(cg * tg[k], amb, ia, dg[k], ks, sg[k], eg)
                        outb[u] = _lit(cb * tb[k], amb, ia, db[k], ks, sb[k], eb)
                else:
                    for k in range(n):
                        u = o + np.uint64(k)
                        outr[u] = _lit(cr, amb, ia, dr[k], ks, sr[k], er)
                        outg[u] = _lit(cg, amb, ia, dg[k], ks, sg[k], eg)
                        outb[u] = _lit(cb, amb, ia, db[k], ks, sb[k], eb)
        elif fgon is not None:
            # flat or gouraud: compiled only for a frame that may show them (fgon)
            if nslots > 0 and mats[code, M_RECEIVE] != 0.0:
                # flat or gouraud on a shadow receiver (_receiver_run)
                if shon is not None:
                    _receiver_run(x, x1, fy, ly, code, idrow, zs, arow0, arow1, arow2, att, tpl,
                                  mats, mextra, unproj, eye, sh, fs, outr, outg, outb, tx, shon,
                                  txon)
            elif mats[code, M_MODE] == FLAT:
                # a flat triangle's planes are constant (A = B = 0, 1 / w = 1): its color
                for k in range(n):
                    u = o + np.uint64(k)
                    r = idrow[u]
                    outr[u] = tpl[r, 0]
                    outg[u] = tpl[r, 3]
                    outb[u] = tpl[r, 6]
                if txon is not None:
                    if mats[code, M_TEXTURE] >= 0.0:
                        _times_texels(x, x1, fy, idrow, tpl, mats, code, tx, txon, fs, outr,
                                      outg, outb)
            else:
                # gouraud: the color / w the rasterizer wrote, over 1 / w. That is the
                # homogeneous w of the pixel's point mapped back (unproj), a function of
                # its depth: no read of the triangle's 1 / w plane
                w0 = unproj[0, 3] + unproj[2, 3] * fy
                wx, wz = unproj[1, 3], unproj[3, 3]
                fx0 = float(x)
                for k in range(n):
                    u = o + np.uint64(k)
                    inv = 1.0 / ((w0 + wx * (fx0 + float(k))) + wz * zs[u])
                    outr[u] = arow0[u] * inv
                    outg[u] = arow1[u] * inv
                    outb[u] = arow2[u] * inv
                if txon is not None:
                    if mats[code, M_TEXTURE] >= 0.0:
                        _times_texels(x, x1, fy, idrow, tpl, mats, code, tx, txon, fs, outr,
                                      outg, outb)
        x = x1


@callee(**_OPTS)
def _level(v, srgb, lut, thresholds):
    """output.encode without its branches: the value is clamped to [0, 1] first (NaN
    to 0: max(0, NaN) is 0), then looked up (an unsigned index: no wraparound test).
    lut, thresholds: output.SRGB_CELL_LEVEL and SRGB_CELL_THRESHOLD (the last cell,
    v = 1, is level 255 with threshold +inf)."""
    v = min(1.0, max(0.0, v))
    if srgb:
        i = np.uint64(v * LUT_SIZE)
        return lut[i] + np.int32(v >= thresholds[i])
    return np.int32(v * 255.0 + 0.5)


@callee(**_OPTS)
def _copy_outside(o, a, b, brow):
    """o[:a] and o[b:] = brow's (a background row of 8-bit values, flat as o). (Loops
    from index 0, so that they vectorise; not slice assignments: those check for
    overlap and cost more than the copy.)"""
    for i in range(a):
        o[i] = brow[i]
    tail = o[b:]
    btail = brow[b:]
    for i in range(tail.shape[0]):
        tail[i] = btail[i]


@callee(**_OPTS)
def _interleave(dst, levels, n):
    """dst[C k + c] = levels[c, k] for k < n, C = levels' rows (3, or 4 with alpha):
    planar levels into pixels (a loop for each C, every channel stored in it)."""
    l0, l1, l2 = levels[0], levels[1], levels[2]
    if levels.shape[0] == 3:
        for k in range(n):
            dst[3 * k] = l0[k]
            dst[3 * k + 1] = l1[k]
            dst[3 * k + 2] = l2[k]
        return
    l3 = levels[3]
    for k in range(n):
        dst[4 * k] = l0[k]
        dst[4 * k + 1] = l1[k]
        dst[4 * k + 2] = l2[k]
        dst[4 * k + 3] = l3[k]


@callee(**_OPTS)
def _level_run(q, value, n, srgb, lut, thresholds, flip, cell):
    """q[k] = _level(value[k]) ^ flip for k < n, in passes, so that all but the table
    reads vectorise: the clamped values and their cells (an int32 conversion, which AVX2
    makes four at a time; the uint64 one of _level is made one value at a time), then
    the two table reads per value. value (clamped in place), cell: scratch rows."""
    if srgb:
        for k in range(n):
            v = min(1.0, max(0.0, value[k]))
            value[k] = v
            cell[k] = np.int32(v * LUT_SIZE)
        for k in range(n):
            i = np.uint64(cell[k])
            q[k] = np.uint8((lut[i] + np.int32(value[k] >= thresholds[i])) ^ flip)
    else:
        for k in range(n):
            v = min(1.0, max(0.0, value[k]))
            q[k] = np.uint8(np.int32(v * 255.0 + 0.5) ^ flip)


@callee(**_OPTS)
def _dithered_run(q, value, n, srgb, etab, drow, flip, cell):
    """q[k] = _dithered(value[k], drow[k]) ^ flip for k < n, in passes as _level_run:
    the cells and fractions; the table's levels interpolated (the two reads per value);
    the offset, floor and clamp."""
    if srgb:
        for k in range(n):
            x = min(1.0, max(0.0, value[k])) * LUT_SIZE
            i = min(np.int32(x), np.int32(LUT_SIZE - 1))
            cell[k] = i
            value[k] = x - i
        for k in range(n):
            i = np.uint64(cell[k])
            value[k] = etab[i] + value[k] * (etab[i + np.uint64(1)] - etab[i])
    else:
        for k in range(n):
            value[k] = min(1.0, max(0.0, value[k])) * 255.0
    for k in range(n):
        e = np.floor(value[k] + 0.5 + drow[k])
        q[k] = np.uint8(np.int32(min(max(e, 0.0), 255.0)) ^ flip)


@callee(**_OPTS)
def _columns(xlo, xhi, width):
    """The drawn columns [a, b) of a row: xlo..xhi within the image."""
    a = max(min(xlo, width), 0)
    b = max(min(xhi + 1, width), 0)
    return a, max(a, b)


@callee(**_OPTS)
def _dithered(v, d, srgb, etab):
    """The 8-bit level of linear v with the dither offset d (|d| < 1/2) added before
    rounding: floor(e + 1/2 + d), e = 255 v (linear) or 255 srgb(v), read from etab
    (encode.ENCODED_LEVELS: e at LUT_SIZE + 1 points, interpolated linearly)."""
    v = min(1.0, max(0.0, v))
    if srgb:
        x = v * LUT_SIZE
        i = min(np.int64(x), LUT_SIZE - 1)
        f = x - i
        e = etab[np.uint64(i)] + f * (etab[np.uint64(i + 1)] - etab[np.uint64(i)])
    else:
        e = v * 255.0
    return np.int32(min(max(np.floor(e + 0.5 + d), 0.0), 255.0))


@callee(**_OPTS)
def encode_row(out, oy, xlo, xhi, src, scale, srgb, printer, lut, thresholds, bgrows, dither,
               etab, drows, levels, cell, value):
    """out[oy, xlo:xhi + 1] = the 8-bit encoding of the planar linear row src (times
    scale), as _level gives it, or with dither as _dithered does with drows[oy % P, x]
    added before rounding (drows: the dither pattern, encode.DITHER, P x P with P a power
    of two, repeated along whole rows: P x W). The rest of the row is copied from the
    background's levels, bgrows[oy % R] (R rows: P where dithered, the background being
    one color whose dithered levels repeat with the pattern, else 1; strips.draw_strips
    makes them once a frame). levels (3 or 4, W) uint8, cell (W,) int32 and value (W,)
    float64: a thread's scratch rows. Channel by channel in passes (_level_run,
    _dithered_run): the levels are the per-value encoders', in half their time (6.5
    against 12.5 ns a pixel plain, 7.0 against 12.4 dithered: rows of 601 pixels in a
    loop, one thread). (Transparent frames: encode_row_alpha.)"""
    o = out[oy].reshape(-1)
    a, b = _columns(xlo, xhi, out.shape[1])
    _copy_outside(o, 3 * a, 3 * b, bgrows[oy & (bgrows.shape[0] - 1)])
    n = b - a
    drow = drows[oy & (drows.shape[0] - 1), a:b]
    flip = np.int32(255 if printer else 0)
    for c in range(3):
        s = src[c, a:b]
        for k in range(n):
            value[k] = s[k] * scale
        if dither:
            _dithered_run(levels[c], value, n, srgb, etab, drow, flip, cell)
        else:
            _level_run(levels[c], value, n, srgb, lut, thresholds, flip, cell)
    _interleave(o[3 * a:3 * b], levels[:3], n)


@callee(**_OPTS)
def encode_row_alpha(out, oy, xlo, xhi, src, scale, cov, srgb, printer, lut, thresholds,
                     bgrows, dither, etab, drows, levels, cell, value, weight):
    """encode_row for a transparent frame (out has 4 channels): src holds the sums of
    the pixel's samples with the background at 0, cov the number of covered ones; the
    color is their mean (src / cov), the alpha round(255 cov scale) (scale 1 /
    antialias^2), straight. Outside xlo..xhi, the background's levels with alpha 0,
    copied from bgrows[oy % R] (as for encode_row, 4 bytes a pixel). dither:
    drows[oy % P, x] (as for encode_row) is added to each color's level before rounding
    (_dithered). levels (4, W), cell, value, weight (W,) float64: scratch rows; in
    passes, as encode_row's (_level_run, _dithered_run). (Opaque frames: encode_row.)"""
    o = out[oy].reshape(-1)
    a, b = _columns(xlo, xhi, out.shape[1])
    _copy_outside(o, 4 * a, 4 * b, bgrows[oy & (bgrows.shape[0] - 1)])
    n = b - a
    drow = drows[oy & (drows.shape[0] - 1), a:b]
    c = cov[a:b]
    alpha = levels[3]
    for k in range(n):
        weight[k] = 1.0 / c[k] if c[k] > 0.0 else 0.0
        alpha[k] = np.uint8(np.int32(c[k] * scale * 255.0 + 0.5))
    flip = np.int32(255 if printer else 0)
    for ch in range(3):
        s = src[ch, a:b]
        for k in range(n):
            value[k] = s[k] * weight[k]
        if dither:
            _dithered_run(levels[ch], value, n, srgb, etab, drow, flip, cell)
        else:
            _level_run(levels[ch], value, n, srgb, lut, thresholds, flip, cell)
    _interleave(o[4 * a:4 * b], levels, n)
