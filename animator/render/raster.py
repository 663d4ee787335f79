"""Triangles in clip space -> raster triangles, bins of row strips, depth + visibility.

Steps, each a numba kernel:
- `project_vertices` (with the vertex transform, pipeline.py): each vertex's outcode
  against the view frustum and the guard band, and, where it lies inside the guard band
  in front of the near plane, its fixed-point screen position (1/256 pixel), z_ndc and
  1 / w. A face then needs only integer work to be rejected, culled or kept.
- `setup_faces` (chunks of faces, each a task taken by whichever thread is free:
  tasks.run_on_threads, as the strip pass's strips): trivially reject what lies outside the
  view frustum, mark what needs clipping, cull the rest by the sign of the exact
  integer area, and for each kept raster triangle store what the later passes need:
  its corners, its depth plane, its rows, and the screen-space planes of its shading
  attributes (see below); it counts the triangles of each row strip as it goes.
- `clip_faces` (serial, over the few marked faces): Sutherland-Hodgman in homogeneous
  clip space against the near plane and a guard band, the polygon re-triangulated as a
  fan. Every clipped corner keeps its barycentric coordinates in the source face, so
  its attributes are those of the source face at that point.
- `fill_bins` (the same chunks as tasks): the raster triangles of each strip of STRIP
  rows, in drawing order (faces, then clipped pieces).
- `raster_strip` (called per strip by strips.draw_strips): coverage is exact: integer
  edge functions at pixel centers with the top-left fill rule, each row's span of
  covered pixels found by testing every column of the bounding box (narrow triangles,
  under SMALL columns) or solved from the edge functions. Depth is z_ndc interpolated
  linearly in screen space; nearest wins, strictly less. Each strip is one task,
  taken by whichever thread is free (strips.draw_strips), drawn into
  that thread's own buffers: no two threads write one pixel, and a strip's buffers
  stay in the thread's cache.

Shading planes: attribute q / w and 1 / w are affine in screen space over a triangle, so
each is stored as q(px, py) = C + A px + B py over pixel (px, py)'s center (12 values a
triangle: three attributes, then 1 / w). The attributes are the vertex normal, turned
around for a face seen from behind (phong / blinn-phong: only its direction is used,
so q / w needs no division), the vertex color (gouraud, front or back as seen), or the
face color with A = B = 0 and 1 / w = 1 (flat: shading.flat_planes fills in the color,
lit only for the triangles kept). Interpolation is perspective-correct:
q = (q / w) / (1 / w); for gouraud, shading.shade_row takes a pixel's 1 / w from its
depth (1 / w is affine in z_ndc), so that plane is not stored.

Extra planes: a frame may carry more per-vertex attributes than those three (today:
each shadowed light's share of a shadow receiver's gouraud color, shading.py; the
same mechanism serves any other attribute a material needs per pixel). They are the
columns of a per-vertex array `vext` (`vextb`: as seen from behind), and a material
row m's triangles carry attributes mextra[m, 0] .. mextra[m, 0] + mextra[m, 1] - 1 of
them: extra attribute a is the plane tpl[r, NPLANE + 3 a : NPLANE + 3 a + 3] (q / w,
set up like the color planes; flat's constant shares are filled in by
shading.flat_planes instead), and the rasterizer writes its float32 value per pixel to
att[3 + a] for the materials whose planes it writes. A frame without extra attributes
has tpl rows of NPLANE and att rows of 3, as it always had.

`depth_strip` is the depth-only pass of the shadow maps (shadows.py): the same
triangles, coverage and depth planes, nearest depth kept, nothing else.

Raster triangle r < F is source face r itself; clipped pieces follow, each knowing its
source face (`tsrc`).
"""
from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.extending import overload

from animator.render import lean
from animator.render.callee import callee
from animator.render.tasks import fetch_add

SUBPIXEL = 256  # fixed-point steps per pixel (8 bits)
HALF = 128  # a pixel center, in fixed-point steps from the pixel's corner
STRIP = 16  # supersampled rows per strip of the screen owned by one thread (see strip_rows)
MAX_SCREEN = 2**20  # |screen coordinate| bound, in pixels, so int64 edge math is safe

# raster triangle flags
SKIP, FRONT, BACK, NEEDS_CLIP = 0, 1, 2, 3

# A clipped triangle has at most 3 + 5 corners (5 clip planes): at most 6 fan triangles.
MAX_PIECES = 6

# vertex codes: bits 0-5 the view frustum planes outside of, bit 6 outside the guard
# band or behind the near plane (the face must be clipped)
OUT_GUARD = 64

# shading plane kinds (the `kind` argument of the emit, by material shading mode)
PLANE_NORMAL, PLANE_COLOR, PLANE_CONST, PLANE_NONE = 0, 1, 2, 3
PAD = 32  # extra columns of the strip buffers, for fixed-width writes past the edge
NPLANE = 12  # floats per raster triangle: three attributes, then 1 / w, each (C, A, B)
UV_PLANES = 9  # a textured triangle's last floats: the planes of u / w, v / w and 1 / w

_OPTS = dict(cache=True, error_model="numpy")
#: the kernels run as tasks on every thread (tasks.run_on_threads): released from the
#: GIL, compiled through numba's parallel pipeline with nothing made parallel (lean.py)
_TASK_OPTS = dict(_OPTS, nogil=True, **lean.OPTS)


def guard_band(width: int, height: int) -> float:
    """G for the guard-band planes |x|, |y| <= G w: screen coords stay within 2^19 px."""
    return float(2**19) / max(width, height)


def strip_rows(aa: int) -> int:
    """Supersampled rows per strip: a whole number of output rows, about STRIP rows of
    the raster (16 at antialias 1, 8 output rows at 2, 5 at 3, 4 at 4), so a strip's
    buffers stay in a core's cache."""
    return aa * max(4, STRIP // aa)


@njit(inline="always")
def snap(v):
    return np.int64(np.floor(v * SUBPIXEL + 0.5))


@njit(inline="always")
def _outcode(x, y, z, w):
    """Bits of the view-frustum planes the clip-space point is outside of."""
    c = 0
    if x < -w:
        c |= 1
    if x > w:
        c |= 2
    if y < -w:
        c |= 4
    if y > w:
        c |= 8
    if z < -w:
        c |= 16
    if z > w:
        c |= 32
    return c


@njit(inline="always")
def _inside_clip(x, y, z, w, G):
    """In front of the near plane and inside the guard band: safe to project (never
    for a coordinate that is not finite: such a vertex's faces go to clip_faces, which
    drops them)."""
    gw = G * w
    return z >= -w and x <= gw and x >= -gw and y <= gw and y >= -gw and \
        np.isfinite(gw) and np.isfinite(x) and np.isfinite(y) and np.isfinite(z)


@njit(inline="always")
def project_vertex(i, clip, G, hw, hh, vx, vy, vz, viw, vcode):
    """Outcode of vertex i, and its screen position where it is safe to project."""
    x, y, z, w = clip[i, 0], clip[i, 1], clip[i, 2], clip[i, 3]
    c = _outcode(x, y, z, w)
    if _inside_clip(x, y, z, w, G):
        iw = 1.0 / w
        vx[i] = snap((x * iw + 1.0) * hw)
        vy[i] = snap((1.0 - y * iw) * hh)
        vz[i] = z * iw
        viw[i] = iw
    else:
        c |= OUT_GUARD
        vx[i] = 0
        vy[i] = 0
        vz[i] = 0.0
        viw[i] = 0.0
    vcode[i] = c


@njit(inline="always")
def _row_range(Y0, Y1, Y2, height):
    """Rows whose pixel centers lie within the triangle's vertical extent."""
    ymin = min(Y0, min(Y1, Y2))
    ymax = max(Y0, max(Y1, Y2))
    r0 = -((HALF - ymin) // SUBPIXEL)
    r1 = (ymax - HALF) // SUBPIXEL
    return max(r0, 0), min(r1, height - 1)


@njit(inline="always")
def _plane(r, slot, q0, q1, q2, X0, Y0, X1, Y1, X2, Y2, inv_area, tpl):
    """Store q's screen plane over pixel centers: q = C + A px + B py."""
    a_sub = (q0 * float(Y2 - Y1) + q1 * float(Y0 - Y2) + q2 * float(Y1 - Y0)) * inv_area
    b_sub = -(q0 * float(X2 - X1) + q1 * float(X0 - X2) + q2 * float(X1 - X0)) * inv_area
    tpl[r, slot] = q0 + a_sub * float(HALF - X0) + b_sub * float(HALF - Y0)
    tpl[r, slot + 1] = a_sub * SUBPIXEL
    tpl[r, slot + 2] = b_sub * SUBPIXEL


@njit(inline="always")
def _emit(r, X0, Y0, z0, iw0, X1, Y1, z1, iw1, X2, Y2, z2, iw2, height, S, cull_back,
          offset_factor, kind, a0, a1, a2, tX, tY, tzp, trow, tpl):
    """Store raster triangle r (corners already projected); a0..a2 its corners'
    attribute triples. Returns its flag: SKIP (zero area, or a back face when
    culling), FRONT or BACK."""
    # edge function of v1 -> v2 at v0; positive for a counter-clockwise (front) face
    area = (Y2 - Y1) * (X0 - X1) - (X2 - X1) * (Y0 - Y1)
    if area == 0:
        return SKIP
    if area < 0 and cull_back:
        return SKIP
    zn0, zn1, zn2 = z0, z1, z2
    if offset_factor > 0.0:
        # polygon offset: push the face back by its largest depth slope per pixel
        inv = SUBPIXEL / float(area)
        dzx = ((Y2 - Y1) * zn0 + (Y0 - Y2) * zn1 + (Y1 - Y0) * zn2) * inv
        dzy = ((X1 - X2) * zn0 + (X2 - X0) * zn1 + (X0 - X1) * zn2) * inv
        off = offset_factor * max(abs(dzx), abs(dzy))
        zn0 += off
        zn1 += off
        zn2 += off
    tX[r, 0] = X0
    tX[r, 1] = X1
    tX[r, 2] = X2
    tY[r, 0] = Y0
    tY[r, 1] = Y1
    tY[r, 2] = Y2
    # depth plane z = zc + dzx * px + dzy * py over pixel centers (the edge functions,
    # scaled to whole pixels, over the doubled area)
    inv = 1.0 / float(area)
    dzx = (float((Y2 - Y1) * SUBPIXEL) * zn0 + float((Y0 - Y2) * SUBPIXEL) * zn1
           + float((Y1 - Y0) * SUBPIXEL) * zn2) * inv
    dzy = (float((X1 - X2) * SUBPIXEL) * zn0 + float((X2 - X0) * SUBPIXEL) * zn1
           + float((X0 - X1) * SUBPIXEL) * zn2) * inv
    cx0 = (X0 - HALF) / SUBPIXEL
    cy0 = (Y0 - HALF) / SUBPIXEL
    tzp[r, 0] = zn0 - dzx * cx0 - dzy * cy0
    tzp[r, 1] = dzx
    tzp[r, 2] = dzy
    ylo, yhi = _row_range(Y0, Y1, Y2, height)
    trow[r, 0] = ylo
    trow[r, 1] = yhi
    # shading planes
    if kind == PLANE_CONST:
        for k in range(3):
            tpl[r, 3 * k] = a0[k]
            tpl[r, 3 * k + 1] = 0.0
            tpl[r, 3 * k + 2] = 0.0
        tpl[r, 9] = 1.0
        tpl[r, 10] = 0.0
        tpl[r, 11] = 0.0
    elif kind != PLANE_NONE:
        sgn = -1.0 if (kind == PLANE_NORMAL and area < 0) else 1.0
        for k in range(3):
            _plane(r, 3 * k, sgn * a0[k] * iw0, sgn * a1[k] * iw1, sgn * a2[k] * iw2,
                   X0, Y0, X1, Y1, X2, Y2, inv, tpl)
    return FRONT if area > 0 else BACK


@njit(inline="always")
def _attrs(kind, f, i, nrm, vcol, vcolb, fcol, back):
    """Attribute triple of corner vertex i of face f for a plane of this kind."""
    if kind == PLANE_NORMAL:
        return nrm[i, 0], nrm[i, 1], nrm[i, 2]
    if kind == PLANE_COLOR:
        if back:
            return vcolb[i, 0], vcolb[i, 1], vcolb[i, 2]
        return vcol[i, 0], vcol[i, 1], vcol[i, 2]
    return 0.0, 0.0, 0.0  # PLANE_CONST: shading.flat_planes sets the color


@njit(inline="always")
def _is_back(X0, Y0, X1, Y1, X2, Y2):
    return (Y2 - Y1) * (X0 - X1) - (X2 - X1) * (Y0 - Y1) < 0


@njit(inline="always")
def _extra_planes(r, first, count, X0, Y0, X1, Y1, X2, Y2, iw0, iw1, iw2, e0, e1, e2,
                  tpl):
    """The planes of extra attributes first .. first + count - 1 of raster triangle r,
    from its corners' values e0..e2 (rows of vext, or their mixes) over w."""
    area = (Y2 - Y1) * (X0 - X1) - (X2 - X1) * (Y0 - Y1)
    inv = 1.0 / float(area)
    for k in range(count):
        a = first + k
        _plane(r, NPLANE + 3 * a, e0[a] * iw0, e1[a] * iw1, e2[a] * iw2,
               X0, Y0, X1, Y1, X2, Y2, inv, tpl)


@njit(inline="always")
def _uv_planes(r, X0, Y0, X1, Y1, X2, Y2, iw0, iw1, iw2, u0, v0, u1, v1, u2, v2, tpl):
    """The texture planes of raster triangle r, its last UV_PLANES columns: u / w,
    v / w and 1 / w over pixel centers (from its corners' UVs and 1 / w), so that the
    shading finds u, v and their exact screen derivatives at any pixel."""
    area = (Y2 - Y1) * (X0 - X1) - (X2 - X1) * (Y0 - Y1)
    inv = 1.0 / float(area)
    col = tpl.shape[1] - UV_PLANES
    _plane(r, col, u0 * iw0, u1 * iw1, u2 * iw2, X0, Y0, X1, Y1, X2, Y2, inv, tpl)
    _plane(r, col + 3, v0 * iw0, v1 * iw1, v2 * iw2, X0, Y0, X1, Y1, X2, Y2, inv, tpl)
    _plane(r, col + 6, iw0, iw1, iw2, X0, Y0, X1, Y1, X2, Y2, inv, tpl)


def _extra_if(exon, r, first, count, X0, Y0, X1, Y1, X2, Y2, iw0, iw1, iw2, ext, i0, i1, i2,
              tpl):
    """_extra_planes of raster triangle r from rows i0, i1, i2 of ext where exon is
    True; nothing where it is None (a frame without extra planes: setup_faces is
    compiled without them). In a kernel, the overload below decides by exon's type;
    this body is the same in Python (the prewarm helper runs setup_faces' Python
    function)."""
    if exon is not None:
        _extra_planes(r, first, count, X0, Y0, X1, Y1, X2, Y2, iw0, iw1, iw2, ext[i0],
                      ext[i1], ext[i2], tpl)


@overload(_extra_if, inline="always")
def _extra_if_impl(exon, r, first, count, X0, Y0, X1, Y1, X2, Y2, iw0, iw1, iw2, ext, i0, i1,
                   i2, tpl):
    if isinstance(exon, types.NoneType):
        return (lambda exon, r, first, count, X0, Y0, X1, Y1, X2, Y2, iw0, iw1, iw2, ext, i0,
                i1, i2, tpl: None)

    def impl(exon, r, first, count, X0, Y0, X1, Y1, X2, Y2, iw0, iw1, iw2, ext, i0, i1, i2,
             tpl):
        _extra_planes(r, first, count, X0, Y0, X1, Y1, X2, Y2, iw0, iw1, iw2, ext[i0],
                      ext[i1], ext[i2], tpl)
    return impl


def _uv_if(uvon, r, X0, Y0, X1, Y1, X2, Y2, iw0, iw1, iw2, u0, v0, u1, v1, u2, v2, tpl):
    """_uv_planes where uvon is True; nothing where it is None (a frame without
    textures: setup_faces is compiled without them). In Python as _extra_if."""
    if uvon is not None:
        _uv_planes(r, X0, Y0, X1, Y1, X2, Y2, iw0, iw1, iw2, u0, v0, u1, v1, u2, v2, tpl)


@overload(_uv_if, inline="always")
def _uv_if_impl(uvon, r, X0, Y0, X1, Y1, X2, Y2, iw0, iw1, iw2, u0, v0, u1, v1, u2, v2, tpl):
    if isinstance(uvon, types.NoneType):
        return (lambda uvon, r, X0, Y0, X1, Y1, X2, Y2, iw0, iw1, iw2, u0, v0, u1, v1, u2, v2,
                tpl: None)

    def impl(uvon, r, X0, Y0, X1, Y1, X2, Y2, iw0, iw1, iw2, u0, v0, u1, v1, u2, v2, tpl):
        _uv_planes(r, X0, Y0, X1, Y1, X2, Y2, iw0, iw1, iw2, u0, v0, u1, v1, u2, v2, tpl)
    return impl


@njit(**_TASK_OPTS)
def setup_faces(faces, fmat, mkind, moffset, vx, vy, vz, viw, vcode, nrm, vcol, vcolb,
                fcol, height, S, cull_back, tflag, tX, tY, tzp, trow, tpl, tmat, tsrc,
                counts, mextra, vext, vextb, uvs, exon, uvon, counter, t):
    """Flag every face (SKIP / FRONT / BACK / NEEDS_CLIP), set up the kept ones, and
    count per chunk of faces (counts' rows) the kept ones of each strip (its columns).
    mextra, vext, vextb: the extra planes (see the module's docstring); mextra[m, 2]
    set: material row m is textured, its triangles get the UV planes (_uv_planes)
    from the vertices' uvs. exon, uvon: None where no material row has extra planes /
    UV planes this frame, else True: by their types the kernel is compiled with or
    without that code (_extra_if, _uv_if), as the strip pass is for shadows and
    textures. Each call takes the next chunk from `counter`
    (tasks.fetch_add) until none is left: tasks.run_on_threads runs it on every thread
    at once, or on one for a small frame (one kernel either way, and no parallel
    loop, which costs the first run some seconds to compile: tasks.py)."""
    nchunks = counts.shape[0] - 1  # the last row is the clipped pieces'
    nf = faces.shape[0]
    # a chunk's counts, kept here and stored once it is done: two threads counting in
    # neighbouring rows of `counts` would share their cache lines
    mine = np.empty(counts.shape[1], np.int64)
    while True:
        c = fetch_add(counter)
        if c >= nchunks:
            break
        for s in range(counts.shape[1]):
            mine[s] = 0
        f0 = nf * c // nchunks
        f1 = nf * (c + 1) // nchunks
        # unsigned indices: vertex numbers read from `faces` are not known to be >= 0,
        # and numba would test each access for wraparound
        for f in range(np.uint64(f0), np.uint64(f1)):
            i0 = np.uint64(faces[f, 0])
            i1 = np.uint64(faces[f, 1])
            i2 = np.uint64(faces[f, 2])
            c0, c1, c2 = vcode[i0], vcode[i1], vcode[i2]
            if c0 & c1 & c2 & 63:
                tflag[f] = SKIP
                continue
            if (c0 | c1 | c2) & OUT_GUARD:
                tflag[f] = NEEDS_CLIP
                continue
            X0, X1, X2 = np.int64(vx[i0]), np.int64(vx[i1]), np.int64(vx[i2])
            Y0, Y1, Y2 = np.int64(vy[i0]), np.int64(vy[i1]), np.int64(vy[i2])
            # culled and degenerate faces leave before anything else is read
            area = (Y2 - Y1) * (X0 - X1) - (X2 - X1) * (Y0 - Y1)
            if area == 0 or (area < 0 and cull_back):
                tflag[f] = SKIP
                continue
            back = area < 0
            m = fmat[f]
            kind = mkind[m]
            fl = _emit(f, X0, Y0, vz[i0], viw[i0], X1, Y1, vz[i1], viw[i1],
                       X2, Y2, vz[i2], viw[i2], height, S, cull_back, moffset[m], kind,
                       _attrs(kind, f, i0, nrm, vcol, vcolb, fcol, back),
                       _attrs(kind, f, i1, nrm, vcol, vcolb, fcol, back),
                       _attrs(kind, f, i2, nrm, vcol, vcolb, fcol, back),
                       tX, tY, tzp, trow, tpl)
            tflag[f] = fl
            if fl != SKIP:
                tmat[f] = m
                tsrc[f] = f
                if mextra[m, 1] > 0 and kind == PLANE_COLOR:
                    _extra_if(exon, f, mextra[m, 0], mextra[m, 1], X0, Y0, X1, Y1, X2, Y2,
                              viw[i0], viw[i1], viw[i2], vextb if back else vext, i0, i1, i2,
                              tpl)
                if mextra[m, 2] != 0:
                    _uv_if(uvon, f, X0, Y0, X1, Y1, X2, Y2, viw[i0], viw[i1], viw[i2],
                           uvs[i0, 0], uvs[i0, 1], uvs[i1, 0], uvs[i1, 1], uvs[i2, 0],
                           uvs[i2, 1], tpl)
                if trow[f, 0] <= trow[f, 1]:
                    for s in range(trow[f, 0] // S, trow[f, 1] // S + 1):
                        mine[s] += 1
        for s in range(counts.shape[1]):
            counts[c, s] = mine[s]


@njit(**_TASK_OPTS)
def setup_depth(faces, fmat, mcull, vx, vy, vz, vcode, height, S, tflag, tX, tY, tzp,
                trow, tmat, counts, counter, t):
    """setup_faces for a depth-only pass (the shadow maps): each face flagged, and the
    kept ones' corners, depth plane, rows and material row stored (nothing else: no
    shading planes). mcull[m], per material row: 0 keeps both sides, 1 drops the faces
    seen from behind (area < 0), -1 those seen from the front (shadows.py: the side of
    a closed mesh that can never be nearest to the light). Its chunks taken from
    `counter` as setup_faces takes them (tasks.run_on_threads)."""
    nchunks = counts.shape[0] - 1  # the last row is the clipped pieces'
    nf = faces.shape[0]
    dummy = (0.0, 0.0, 0.0)
    tpl = np.zeros((1, 1))
    mine = np.empty(counts.shape[1], np.int64)  # a chunk's counts (as setup_faces)
    while True:
        c = fetch_add(counter)
        if c >= nchunks:
            break
        for s in range(counts.shape[1]):
            mine[s] = 0
        f0 = nf * c // nchunks
        f1 = nf * (c + 1) // nchunks
        for f in range(np.uint64(f0), np.uint64(f1)):
            i0 = np.uint64(faces[f, 0])
            i1 = np.uint64(faces[f, 1])
            i2 = np.uint64(faces[f, 2])
            c0, c1, c2 = vcode[i0], vcode[i1], vcode[i2]
            if c0 & c1 & c2 & 63:
                tflag[f] = SKIP
                continue
            if (c0 | c1 | c2) & OUT_GUARD:
                tflag[f] = NEEDS_CLIP
                continue
            X0, X1, X2 = np.int64(vx[i0]), np.int64(vx[i1]), np.int64(vx[i2])
            Y0, Y1, Y2 = np.int64(vy[i0]), np.int64(vy[i1]), np.int64(vy[i2])
            area = (Y2 - Y1) * (X0 - X1) - (X2 - X1) * (Y0 - Y1)
            m = fmat[f]
            cull = mcull[m]
            if area == 0 or (cull > 0 and area < 0) or (cull < 0 and area > 0):
                tflag[f] = SKIP
                continue
            fl = _emit(f, X0, Y0, vz[i0], 0.0, X1, Y1, vz[i1], 0.0, X2, Y2, vz[i2], 0.0,
                       height, S, False, 0.0, PLANE_NONE, dummy, dummy, dummy,
                       tX, tY, tzp, trow, tpl)
            tflag[f] = fl
            tmat[f] = m
            if trow[f, 0] <= trow[f, 1]:
                for s in range(trow[f, 0] // S, trow[f, 1] // S + 1):
                    mine[s] += 1
        for s in range(counts.shape[1]):
            counts[c, s] = mine[s]


@njit(inline="always")
def _plane_dist(p, x, y, z, w, G):
    if p == 0:
        return z + w  # near plane
    if p == 1:
        return G * w - x
    if p == 2:
        return G * w + x
    if p == 3:
        return G * w - y
    return G * w + y


@njit(inline="always")
def _mixed(kind, f, cb, c, faces, nrm, vcol, vcolb, fcol, back):
    """Attributes of clipped corner c (barycentrics cb[c, 4:7] in face f)."""
    b0, b1, b2 = cb[c, 4], cb[c, 5], cb[c, 6]
    p0 = _attrs(kind, f, faces[f, 0], nrm, vcol, vcolb, fcol, back)
    p1 = _attrs(kind, f, faces[f, 1], nrm, vcol, vcolb, fcol, back)
    p2 = _attrs(kind, f, faces[f, 2], nrm, vcol, vcolb, fcol, back)
    return (b0 * p0[0] + b1 * p1[0] + b2 * p2[0],
            b0 * p0[1] + b1 * p1[1] + b2 * p2[1],
            b0 * p0[2] + b1 * p1[2] + b2 * p2[2])


@njit(inline="always")
def _mixed_extra(f, cb, c, faces, ext, out):
    """The extra attributes of clipped corner c (barycentrics cb[c, 4:7] in face f)."""
    b0, b1, b2 = cb[c, 4], cb[c, 5], cb[c, 6]
    i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
    for a in range(ext.shape[1]):
        out[a] = b0 * ext[i0, a] + b1 * ext[i1, a] + b2 * ext[i2, a]


@njit(inline="always")
def _mixed_uv(f, cb, c, faces, uvs):
    """The UV of clipped corner c (barycentrics cb[c, 4:7] in face f: UVs are affine in
    clip space, as every attribute before the division by w)."""
    b0, b1, b2 = cb[c, 4], cb[c, 5], cb[c, 6]
    i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
    return (b0 * uvs[i0, 0] + b1 * uvs[i1, 0] + b2 * uvs[i2, 0],
            b0 * uvs[i0, 1] + b1 * uvs[i1, 1] + b2 * uvs[i2, 1])


@njit(**_OPTS)
def clip_faces(todo, faces, fmat, mkind, moffset, clip, G, width, height, S, cull_back,
               nrm, vcol, vcolb, fcol, first, tflag, tX, tY, tzp, trow, tpl, tmat, tsrc,
               counts, mextra, vext, vextb, uvs):
    """Clip the faces listed in `todo`; append the pieces as raster triangles first...

    Returns the number of pieces written; counts' last row gets their strips.
    """
    nmax = 3 + 5 + 1
    pv = np.empty((nmax, 7))  # x, y, z, w, b0, b1, b2
    qv = np.empty((nmax, 7))
    e0 = np.empty(vext.shape[1])
    e1 = np.empty(vext.shape[1])
    e2 = np.empty(vext.shape[1])
    last = counts.shape[0] - 1
    for s in range(counts.shape[1]):
        counts[last, s] = 0
    hw = 0.5 * width
    hh = 0.5 * height
    n = 0
    for k in range(todo.shape[0]):
        f = todo[k]
        finite = True
        for c in range(3):
            i = faces[f, c]
            for j in range(4):
                pv[c, j] = clip[i, j]
                finite = finite and np.isfinite(pv[c, j])
            for j in range(3):
                pv[c, 4 + j] = 1.0 if j == c else 0.0
        if not finite:  # NaN or infinity (a degenerate camera): the face is not drawn
            continue
        m = 3
        for p in range(5):
            if m < 3:
                break
            # is any corner outside this plane?
            anyout = False
            for c in range(m):
                if _plane_dist(p, pv[c, 0], pv[c, 1], pv[c, 2], pv[c, 3], G) < 0.0:
                    anyout = True
                    break
            if not anyout:
                continue
            q = 0
            for c in range(m):
                a = (c + m - 1) % m  # previous corner
                da = _plane_dist(p, pv[a, 0], pv[a, 1], pv[a, 2], pv[a, 3], G)
                dc = _plane_dist(p, pv[c, 0], pv[c, 1], pv[c, 2], pv[c, 3], G)
                if (da >= 0.0) != (dc >= 0.0):
                    # intersect from the inside corner, so that the two faces sharing
                    # this edge compute the very same point
                    if da >= 0.0:
                        s, o, t = a, c, da / (da - dc)
                    else:
                        s, o, t = c, a, dc / (dc - da)
                    for j in range(7):
                        qv[q, j] = pv[s, j] + t * (pv[o, j] - pv[s, j])
                    q += 1
                if dc >= 0.0:
                    for j in range(7):
                        qv[q, j] = pv[c, j]
                    q += 1
            m = q
            pv, qv = qv, pv
        mat = fmat[f]
        kind = mkind[mat]
        off = moffset[mat]
        # project the polygon's corners
        for c in range(m):
            iw = 1.0 / pv[c, 3]
            qv[c, 0] = snap((pv[c, 0] * iw + 1.0) * hw)
            qv[c, 1] = snap((1.0 - pv[c, 1] * iw) * hh)
            qv[c, 2] = pv[c, 2] * iw
            qv[c, 3] = iw
        for c in range(1, m - 1):
            r = first + n
            X0, Y0 = np.int64(qv[0, 0]), np.int64(qv[0, 1])
            X1, Y1 = np.int64(qv[c, 0]), np.int64(qv[c, 1])
            X2, Y2 = np.int64(qv[c + 1, 0]), np.int64(qv[c + 1, 1])
            back = _is_back(X0, Y0, X1, Y1, X2, Y2)
            fl = _emit(r, X0, Y0, qv[0, 2], qv[0, 3], X1, Y1, qv[c, 2], qv[c, 3],
                       X2, Y2, qv[c + 1, 2], qv[c + 1, 3], height, S, cull_back, off, kind,
                       _mixed(kind, f, pv, 0, faces, nrm, vcol, vcolb, fcol, back),
                       _mixed(kind, f, pv, c, faces, nrm, vcol, vcolb, fcol, back),
                       _mixed(kind, f, pv, c + 1, faces, nrm, vcol, vcolb, fcol, back),
                       tX, tY, tzp, trow, tpl)
            if fl == SKIP:
                continue
            tflag[r] = fl
            tmat[r] = mat
            tsrc[r] = f
            if mextra[mat, 1] > 0 and kind == PLANE_COLOR:
                ext = vextb if back else vext
                _mixed_extra(f, pv, 0, faces, ext, e0)
                _mixed_extra(f, pv, c, faces, ext, e1)
                _mixed_extra(f, pv, c + 1, faces, ext, e2)
                _extra_planes(r, mextra[mat, 0], mextra[mat, 1], X0, Y0, X1, Y1, X2, Y2,
                              qv[0, 3], qv[c, 3], qv[c + 1, 3], e0, e1, e2, tpl)
            if mextra[mat, 2] != 0:
                ua, va = _mixed_uv(f, pv, 0, faces, uvs)
                ub, vb = _mixed_uv(f, pv, c, faces, uvs)
                uc, vc = _mixed_uv(f, pv, c + 1, faces, uvs)
                _uv_planes(r, X0, Y0, X1, Y1, X2, Y2, qv[0, 3], qv[c, 3], qv[c + 1, 3],
                           ua, va, ub, vb, uc, vc, tpl)
            if trow[r, 0] <= trow[r, 1]:
                for s in range(trow[r, 0] // S, trow[r, 1] // S + 1):
                    counts[last, s] += 1
            n += 1
    return n


@njit(**_OPTS)
def bin_offsets(counts, starts, offsets):
    """starts[s]: where strip s's list begins in the bins; offsets[c, s]: where chunk c's
    triangles of strip s go. Returns the total."""
    total = 0
    for s in range(counts.shape[1]):
        starts[s] = total
        for c in range(counts.shape[0]):
            offsets[c, s] = total
            total += counts[c, s]
    starts[counts.shape[1]] = total
    return total


@njit(**_TASK_OPTS)
def fill_bins(tflag, trow, nface, ntri, S, offsets, bins, counter, t):
    """Each kept raster triangle into the bins of its strips, in drawing order; a chunk
    of setup_faces (and the clipped pieces, the last) a task, taken from `counter`
    as setup_faces takes them (tasks.run_on_threads)."""
    nchunks = offsets.shape[0] - 1
    mine = np.empty(offsets.shape[1], np.int64)
    while True:
        c = fetch_add(counter)
        if c > nchunks:
            break
        if c < nchunks:
            r0 = nface * c // nchunks
            r1 = nface * (c + 1) // nchunks
        else:
            r0 = nface
            r1 = ntri
        for s in range(offsets.shape[1]):  # (this chunk's row, kept here: setup_faces)
            mine[s] = offsets[c, s]
        for r in range(np.uint64(r0), np.uint64(r1)):  # unsigned: no wraparound tests
            fl = tflag[r]
            if (fl == FRONT or fl == BACK) and trow[r, 0] <= trow[r, 1]:
                for s in range(trow[r, 0] // S, trow[r, 1] // S + 1):
                    bins[np.uint64(mine[s])] = r
                    mine[s] += 1
        for s in range(offsets.shape[1]):
            offsets[c, s] = mine[s]



@njit(inline="always")
def _edges(X0, Y0, X1, Y1, X2, Y2, back):
    """Integer edge functions of a triangle, as E_i(px, py) = A_i px + B_i py + K_i
    at the center of pixel (px, py), >= 0 exactly on covered pixels (top-left rule).

    Edge i is the one opposite corner i; B_i is per row.
    """
    a0 = Y2 - Y1
    b0 = X1 - X2
    a1 = Y0 - Y2
    b1 = X2 - X0
    a2 = Y1 - Y0
    b2 = X0 - X1
    c0 = -(a0 * X1 + b0 * Y1)
    c1 = -(a1 * X2 + b1 * Y2)
    c2 = -(a2 * X0 + b2 * Y0)
    if back:
        a0, b0, c0 = -a0, -b0, -c0
        a1, b1, c1 = -a1, -b1, -c1
        a2, b2, c2 = -a2, -b2, -c2
    # (a, b) points into the triangle: a left edge has a > 0, a top edge a == 0, b > 0.
    # Pixel centers on any other edge are left to the neighbour (strict inequality).
    k0 = a0 * HALF + b0 * HALF + c0 - (0 if (a0 > 0 or (a0 == 0 and b0 > 0)) else 1)
    k1 = a1 * HALF + b1 * HALF + c1 - (0 if (a1 > 0 or (a1 == 0 and b1 > 0)) else 1)
    k2 = a2 * HALF + b2 * HALF + c2 - (0 if (a2 > 0 or (a2 == 0 and b2 > 0)) else 1)
    return (a0 * SUBPIXEL, b0 * SUBPIXEL, k0, a1 * SUBPIXEL, b1 * SUBPIXEL, k1,
            a2 * SUBPIXEL, b2 * SUBPIXEL, k2)


@njit(inline="always")
def _bound(A, K, lo, hi):
    """Narrow [lo, hi] to the px with A px + K >= 0."""
    if A > 0:
        m = -(K // A)
        if m > lo:
            lo = m
    elif A < 0:
        m = K // (-A)
        if m < hi:
            hi = m
    elif K < 0:
        hi = lo - 1
    return lo, hi


@njit(inline="always")
def _span(py, e, lo, hi):
    """The covered pixels [lo, hi] of row py (empty when lo > hi)."""
    lo, hi = _bound(e[0], e[1] * py + e[2], lo, hi)
    lo, hi = _bound(e[3], e[4] * py + e[5], lo, hi)
    lo, hi = _bound(e[6], e[7] * py + e[8], lo, hi)
    return lo, hi


@njit(inline="always")
def _bound_fast(A, invA, K, lo, hi):
    """_bound, with the division done in floating point and then made exact: the
    integer test A px + K >= 0 decides each end."""
    if A > 0:
        # the first px with A px + K >= 0: ceil(-K / A)
        mf = -float(K) * invA
        if mf > hi + 1.0:
            return lo, lo - 1
        if mf > lo - 1.0:
            m = np.int64(np.ceil(mf))
            while A * m + K < 0:
                m += 1
            while A * (m - 1) + K >= 0:
                m -= 1
            if m > lo:
                lo = m
    elif A < 0:
        # the last px with A px + K >= 0: floor(K / -A)
        mf = -float(K) * invA
        if mf < lo - 1.0:
            return lo, lo - 1
        if mf < hi + 1.0:
            m = np.int64(np.floor(mf))
            while A * m + K < 0:
                m -= 1
            while A * (m + 1) + K >= 0:
                m += 1
            if m < hi:
                hi = m
    elif K < 0:
        hi = lo - 1
    return lo, hi


SMALL = 8  # widest bounding box, in pixel columns, drawn by testing every pixel of it


@njit(inline="always")
def _scan_row(e, py, c0, c1):
    """The covered pixels [lo, hi] of row py of a narrow triangle: every column c0..c1
    tested by the three edge functions, stepped by whole pixels (no division, no branch
    but the loop's)."""
    a0, a1, a2 = e[0], e[3], e[6]
    w0 = e[1] * py + e[2] + a0 * c0
    w1 = e[4] * py + e[5] + a1 * c0
    w2 = e[7] * py + e[8] + a2 * c0
    lo = c1 + 1
    hi = c0 - 1
    for px in range(c0, c1 + 1):
        inside = (w0 | w1 | w2) >= 0
        lo = min(lo, px) if inside else lo
        hi = px if inside else hi
        w0 += a0
        w1 += a1
        w2 += a2
    return lo, hi


@njit(inline="always")
def _solve_row(e, i0, i1, i2, py, c0, c1):
    """The covered pixels [lo, hi] of row py of a wider triangle, solved from the edge
    functions (_bound_fast; i0..i2 their reciprocal slopes)."""
    lo, hi = _bound_fast(e[0], i0, e[1] * py + e[2], c0, c1)
    lo, hi = _bound_fast(e[3], i1, e[4] * py + e[5], lo, hi)
    return _bound_fast(e[6], i2, e[7] * py + e[8], lo, hi)


@callee(**_OPTS)
def raster_strip(k0, k1, bins, tmat, mcode, mplanes, tX, tY, tflag, tzp, trow, tpl, ys0,
                 ys1, width, depth, ids, mc, att, ext, mextra):
    """Draw the rows in [ys0, ys1) of raster triangles bins[k0:k1] into the strip's
    depth, ids and mc (the code a triangle shows: mcode of its material row, -1 for the
    background; row 0 is screen row ys0) and, for the materials with mplanes set, the
    float32 values of their first three planes into att: the normal planes of phong and
    blinn-phong (what the lighting reads), color / w of gouraud (shading.shade_row
    divides by 1 / w, from the depth; it reads the colors of flat triangles back from
    tpl), and the extra planes of mextra (att[3 + a]). Widens each row's written
    extent ext[row] = (first, last column).

    One loop over the triangles, every array access inline in it: helpers that take
    arrays would reference-count them at each call. Unsigned indices, no row views:
    no wraparound test per pixel.

    A kernel of its own (strips.draw_strips calls it once a strip, on borrowed arrays:
    nothing counted), not inlined: numba's inliner copied and typed its code, and its
    helpers', inside the strip pass's compile, which took 10.2 s with it apart against
    13.0 s inlined (benchmarks/compile.py, ANIMATOR_PREWARM=0; raster_strip's own
    compile 2.5 s), the same frame times (benchmarks/ab.py)."""
    for k in range(k0, k1):
        r = np.uint64(bins[k])
        m = np.uint64(tmat[r])
        code = mcode[m]
        planes = mplanes[m]
        xfirst = mextra[m, 0]
        xcount = mextra[m, 1] if planes else 0
        X0, X1, X2 = np.int64(tX[r, 0]), np.int64(tX[r, 1]), np.int64(tX[r, 2])
        Y0, Y1, Y2 = np.int64(tY[r, 0]), np.int64(tY[r, 1]), np.int64(tY[r, 2])
        y0 = max(trow[r, 0], ys0)
        y1 = min(trow[r, 1], ys1 - 1)
        # the columns whose pixel centers lie within the triangle's horizontal extent
        c0 = max(-((HALF - min(X0, min(X1, X2))) // SUBPIXEL), 0)
        c1 = min((max(X0, max(X1, X2)) - HALF) // SUBPIXEL, width - 1)
        if c0 > c1 or y0 > y1:
            continue
        e = _edges(X0, Y0, X1, Y1, X2, Y2, tflag[r] == BACK)
        zc, dzx, dzy = tzp[r, 0], tzp[r, 1], tzp[r, 2]
        small = c1 - c0 < SMALL
        i0 = i1 = i2 = 0.0
        if not small:  # (most of a dense mesh's triangles are small: no divisions)
            i0 = 1.0 / float(e[0]) if e[0] != 0 else 0.0
            i1 = 1.0 / float(e[3]) if e[3] != 0 else 0.0
            i2 = 1.0 / float(e[6]) if e[6] != 0 else 0.0
        for py in range(y0, y1 + 1):
            if small:
                lo, hi = _scan_row(e, py, c0, c1)
            else:
                lo, hi = _solve_row(e, i0, i1, i2, py, c0, c1)
            if lo > hi:
                continue
            zrow = zc + dzy * py
            v = np.uint64(py - ys0)
            q0 = q1 = q2 = a0 = a1 = a2 = 0.0
            if planes:
                fy = float(py)
                q0 = tpl[r, 0] + tpl[r, 2] * fy
                q1 = tpl[r, 3] + tpl[r, 5] * fy
                q2 = tpl[r, 6] + tpl[r, 8] * fy
                a0, a1, a2 = tpl[r, 1], tpl[r, 4], tpl[r, 7]
            if xcount == 0:
                for px in range(lo, hi + 1):
                    u = np.uint64(px)
                    z = zrow + dzx * px
                    if z < depth[v, u]:
                        depth[v, u] = z
                        ids[v, u] = r
                        mc[v, u] = code
                        if planes:
                            att[0, v, u] = np.float32(q0 + a0 * px)
                            att[1, v, u] = np.float32(q1 + a1 * px)
                            att[2, v, u] = np.float32(q2 + a2 * px)
            else:
                for px in range(lo, hi + 1):
                    u = np.uint64(px)
                    z = zrow + dzx * px
                    if z < depth[v, u]:
                        depth[v, u] = z
                        ids[v, u] = r
                        mc[v, u] = code
                        att[0, v, u] = np.float32(q0 + a0 * px)
                        att[1, v, u] = np.float32(q1 + a1 * px)
                        att[2, v, u] = np.float32(q2 + a2 * px)
                        for k in range(xcount):
                            col = NPLANE + 3 * (xfirst + k)
                            att[3 + xfirst + k, v, u] = np.float32(
                                tpl[r, col] + tpl[r, col + 2] * float(py)
                                + tpl[r, col + 1] * px)
            if lo < ext[v, 0]:
                ext[v, 0] = lo
            if hi > ext[v, 1]:
                ext[v, 1] = hi


TILE_SHIFT = 3  # depth maps keep, per tile of 8 x 8 texels, who drew in it
TILE_EMPTY, TILE_MIXED = -1, -2


@njit(inline="always")
def _depth_window(W, e, c0, y0, y1, zc, dzx, dzy, m, depth, owner):
    """depth_strip's rows y0..y1 of a triangle of edge functions e, tested at the W
    columns from c0 (W a constant of its call: the loop is of fixed length); the tiles
    where it came nearest (up to three: W is at most two tiles) noted in owner."""
    a0, a1, a2 = e[0], e[3], e[6]
    split = ((c0 >> TILE_SHIFT) + 1) << TILE_SHIFT
    split2 = split + (1 << TILE_SHIFT)
    for py in range(y0, y1 + 1):
        w0 = e[1] * py + e[2] + a0 * c0
        w1 = e[4] * py + e[5] + a1 * c0
        w2 = e[7] * py + e[8] + a2 * c0
        zrow = zc + dzy * py
        v = np.uint64(py)
        n0 = False
        n1 = False
        n2 = False
        for i in range(W):
            px = c0 + i
            u = np.uint64(px)
            z = np.float32(zrow + dzx * np.float64(np.int32(px)))
            d = depth[v, u]
            win = (((w0 + a0 * i) | (w1 + a1 * i) | (w2 + a2 * i)) >= 0) & (z < d)
            depth[v, u] = z if win else d
            n0 |= win & (px < split)
            if W > 1 << TILE_SHIFT:  # (W is a constant: decided when compiled)
                n1 |= win & (px >= split) & (px < split2)
                n2 |= win & (px >= split2)
            else:
                n1 |= win & (px >= split)
        ty = np.uint64(py >> TILE_SHIFT)
        t = np.uint64(c0 >> TILE_SHIFT)
        if n0:
            was = owner[ty, t]
            owner[ty, t] = m if was == TILE_EMPTY or was == m else TILE_MIXED
        if n1:
            was = owner[ty, t + np.uint64(1)]
            owner[ty, t + np.uint64(1)] = m if was == TILE_EMPTY or was == m else TILE_MIXED
        if n2:
            was = owner[ty, t + np.uint64(2)]
            owner[ty, t + np.uint64(2)] = m if was == TILE_EMPTY or was == m else TILE_MIXED


@njit(**_OPTS)
def depth_strip(k0, k1, bins, tX, tY, tflag, tzp, trow, tmat, ys0, ys1, width, depth, owner,
                nearer, nearer8):
    """Draw the rows in [ys0, ys1) of raster triangles bins[k0:k1] into `depth` (the
    whole map: row py is depth[py]), keeping the nearest (smallest) float32 depth:
    raster_strip's coverage and depth planes, and nothing else. owner[ty, tx], per
    tile of 2^TILE_SHIFT texels a side: TILE_EMPTY while nothing drew in it, then the
    material row (tmat) of the one object that did, TILE_MIXED once two did; a triangle
    counts in a tile where it came nearest at a texel of it at least, so an object hidden
    from the light by one drawn before it (shadows.py draws the casters nearest
    first) leaves the tiles to that one. nearer: a scratch row of bytes (a whole
    number of tiles wide), nearer8 the same memory as one uint64 a tile.

    A kernel of its own, called once a strip by shadows.draw_depth, as raster_strip is
    by the strip pass: inlined under draw_depth's parallel loop it made that kernel's
    first compile the longest of a shadowed frame."""
    for k in range(k0, k1):
        r = np.uint64(bins[k])
        m = tmat[r]
        X0, X1, X2 = np.int64(tX[r, 0]), np.int64(tX[r, 1]), np.int64(tX[r, 2])
        Y0, Y1, Y2 = np.int64(tY[r, 0]), np.int64(tY[r, 1]), np.int64(tY[r, 2])
        y0 = max(trow[r, 0], ys0)
        y1 = min(trow[r, 1], ys1 - 1)
        c0 = max(-((HALF - min(X0, min(X1, X2))) // SUBPIXEL), 0)
        c1 = min((max(X0, max(X1, X2)) - HALF) // SUBPIXEL, width - 1)
        if c0 > c1 or y0 > y1:
            continue
        e = _edges(X0, Y0, X1, Y1, X2, Y2, tflag[r] == BACK)
        zc, dzx, dzy = tzp[r, 0], tzp[r, 1], tzp[r, 2]
        small = c1 - c0 < SMALL
        i0 = i1 = i2 = 0.0
        if not small:  # (most of a dense mesh's triangles are small: no divisions)
            i0 = 1.0 / float(e[0]) if e[0] != 0 else 0.0
            i1 = 1.0 / float(e[3]) if e[3] != 0 else 0.0
            i2 = 1.0 / float(e[6]) if e[6] != 0 else 0.0
        if small and c0 + SMALL <= width:
            # a narrow triangle: each row's SMALL columns from c0 in one loop of fixed
            # length, each tested by the edge functions and the depth (no loop whose
            # length varies from row to row, whose ends the processor mispredicts)
            _depth_window(SMALL, e, c0, y0, y1, zc, dzx, dzy, m, depth, owner)
            continue
        if c1 - c0 < 2 * SMALL and y1 - y0 >= 4 and c0 + 2 * SMALL <= width:
            # one of middle width (a shadow map's triangles a few texels across): the
            # same, 2 SMALL columns (one vector register of 16 float32 depths); from 5
            # rows on (a sliver's few rows are solved for less than 16 tests each)
            _depth_window(2 * SMALL, e, c0, y0, y1, zc, dzx, dzy, m, depth, owner)
            continue
        for py in range(y0, y1 + 1):
            if small:
                lo, hi = _scan_row(e, py, c0, c1)
            else:
                lo, hi = _solve_row(e, i0, i1, i2, py, c0, c1)
            if lo > hi:
                continue
            zrow = zc + dzy * py
            v = np.uint64(py)
            t0 = lo >> TILE_SHIFT
            t1 = hi >> TILE_SHIFT
            if hi - lo < (1 << TILE_SHIFT):
                # a short span (a tile's width at most: two tiles at most) in a plain
                # loop, noting whether it came nearest in its first and last tile
                split = (t0 + 1) << TILE_SHIFT
                n0 = False
                n1 = False
                for px in range(lo, hi + 1):
                    u = np.uint64(px)
                    z = np.float32(zrow + dzx * np.float64(np.int32(px)))
                    d = depth[v, u]
                    if z < d:
                        depth[v, u] = z
                        if px < split:
                            n0 = True
                        else:
                            n1 = True
                ty = np.uint64(py >> TILE_SHIFT)
                if n0:
                    t = np.uint64(t0)
                    was = owner[ty, t]
                    owner[ty, t] = m if was == TILE_EMPTY or was == m else TILE_MIXED
                if n1:
                    t = np.uint64(t1)
                    was = owner[ty, t]
                    owner[ty, t] = m if was == TILE_EMPTY or was == m else TILE_MIXED
                continue
            # the span in one loop that vectorises (px through int32: int64 -> double
            # does not), noting in `nearer` (a byte per texel, 0 around the span up to
            # its tiles' edges) where it came nearest
            for px in range(t0 << TILE_SHIFT, lo):
                nearer[np.uint64(px)] = 0
            for px in range(hi + 1, (t1 + 1) << TILE_SHIFT):
                nearer[np.uint64(px)] = 0
            for px in range(np.int32(lo), np.int32(hi) + np.int32(1)):
                u = np.uint64(px)
                z = np.float32(zrow + dzx * np.float64(px))
                d = depth[v, u]
                nearer[u] = z < d
                depth[v, u] = min(d, z)
            ty = np.uint64(py >> TILE_SHIFT)
            for tx in range(t0, t1 + 1):
                t = np.uint64(tx)
                if nearer8[t] != 0:
                    was = owner[ty, t]
                    owner[ty, t] = m if was == TILE_EMPTY or was == m else TILE_MIXED


@njit(**_OPTS)
def coverage_count(X, Y, width, height, cull_back):
    """Debug: how many triangles cover each pixel, by the very rules `rasterize` uses.

    X, Y: (T, 3) int64 fixed-point screen coordinates (see `snap`). Returns (H, W) int32.
    """
    count = np.zeros((height, width), np.int32)
    for r in range(X.shape[0]):
        X0, X1, X2 = X[r, 0], X[r, 1], X[r, 2]
        Y0, Y1, Y2 = Y[r, 0], Y[r, 1], Y[r, 2]
        area = (Y2 - Y1) * (X0 - X1) - (X2 - X1) * (Y0 - Y1)
        if area == 0 or (area < 0 and cull_back):
            continue
        e = _edges(X0, Y0, X1, Y1, X2, Y2, area < 0)
        ylo, yhi = _row_range(Y0, Y1, Y2, height)
        for py in range(ylo, yhi + 1):
            lo, hi = _span(py, e, 0, width - 1)
            for px in range(lo, hi + 1):
                count[py, px] += 1
    return count


def snap_screen(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, 3, 2) float screen coordinates (pixels) -> fixed-point X, Y (T, 3) int64."""
    pts = np.floor(np.asarray(points, dtype=np.float64) * SUBPIXEL + 0.5).astype(np.int64)
    return np.ascontiguousarray(pts[..., 0]), np.ascontiguousarray(pts[..., 1])
