"""The lighting formula and the deferred pass that shades the visible pixels.

For a surface point P with unit normal N, V the unit vector toward the eye, and each
light j with color C_j (intensity folded in) and unit travel direction L_j:

    diffuse_j  = max(0, -N.L_j)
    specular_j = max(0, R_j.V)^n,  R_j = L_j - 2 (N.L_j) N      (where diffuse_j > 0)
                 max(0, N.H_j)^n,  H_j = normalize(V - L_j)     (blinn-phong)
    I = color * kd * (ambient + (1 - ambient) sum_j k_j C_j diffuse_j)
        + ks * sum_j k_j C_j specular_j,     clamped to [0, 1] per channel

k_j = 1 for a directional light, 1 / (1 + (d / range)^2) for a point light at distance
d. `flat` evaluates it once per face (face normal, V from the centroid), `gouraud` at
the vertices, `phong` / `blinn-phong` per pixel. Orthographic views use one V.
(Flat: `flat_planes`, for the raster triangles kept after culling; Gouraud:
`vertex_colors`; per pixel: the deferred pass below.)
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from animator.render.output import LUT_SIZE
from animator.render.raster import BACK, FRONT

# shading codes (MaterialState.shading)
FLAT, GOURAUD, PHONG, BLINN_PHONG, HIDDEN_LINE, WIREFRAME = 0, 1, 2, 3, 4, 5
SHADING_CODES = {
    "flat": FLAT, "gouraud": GOURAUD, "phong": PHONG, "blinn-phong": BLINN_PHONG,
    "hidden-line": HIDDEN_LINE, "wireframe": WIREFRAME,
}
# light types
DIRECTIONAL, POINT = 0, 1

_OPTS = dict(cache=True, error_model="numpy")


@njit(inline="always")
def _power(x, e):
    """x ** e for x in [0, 1]; by repeated squaring when e is a small whole number."""
    n = np.int64(e)
    if n == e and 0 <= n <= 256:
        r = 1.0
        while n:
            if n & 1:
                r *= x
            x *= x
            n >>= 1
        return r
    return x ** e


@njit(inline="always")
def lighting(px, py, pz, nx, ny, nz, vx, vy, vz, cr, cg, cb, kd, ks, shininess, blinn,
             ambient, lights):
    """The formula above at one point; N and V unit. Returns clamped (r, g, b).

    lights = (type, travel direction, position, color * intensity, range) arrays.
    """
    ltype, ldir, lpos, lcol, lrange = lights
    dr = 0.0
    dg = 0.0
    db = 0.0
    sr = 0.0
    sg = 0.0
    sb = 0.0
    for j in range(ltype.shape[0]):
        if ltype[j] == DIRECTIONAL:
            lx, ly, lz = ldir[j, 0], ldir[j, 1], ldir[j, 2]
            k = 1.0
        else:
            lx = px - lpos[j, 0]
            ly = py - lpos[j, 1]
            lz = pz - lpos[j, 2]
            d = np.sqrt(lx * lx + ly * ly + lz * lz)
            if not (d > 0.0 and lrange[j] > 0.0):
                continue
            inv = 1.0 / d
            lx *= inv
            ly *= inv
            lz *= inv
            q = d / lrange[j]
            k = 1.0 / (1.0 + q * q)
        ndl = nx * lx + ny * ly + nz * lz
        diff = -ndl
        if not diff > 0.0:
            continue
        if blinn:
            hx = vx - lx
            hy = vy - ly
            hz = vz - lz
            hn = np.sqrt(hx * hx + hy * hy + hz * hz)
            c = (nx * hx + ny * hy + nz * hz) / hn if hn > 0.0 else 0.0
        else:
            c = (lx - 2.0 * ndl * nx) * vx + (ly - 2.0 * ndl * ny) * vy + (lz - 2.0 * ndl * nz) * vz
        spec = _power(c, shininess) if c > 0.0 else (1.0 if shininess == 0.0 else 0.0)
        kr = k * lcol[j, 0]
        kg = k * lcol[j, 1]
        kb = k * lcol[j, 2]
        dr += kr * diff
        dg += kg * diff
        db += kb * diff
        sr += kr * spec
        sg += kg * spec
        sb += kb * spec
    ia = 1.0 - ambient
    r = cr * kd * (ambient + ia * dr) + ks * sr
    g = cg * kd * (ambient + ia * dg) + ks * sg
    b = cb * kd * (ambient + ia * db) + ks * sb
    return min(max(r, 0.0), 1.0), min(max(g, 0.0), 1.0), min(max(b, 0.0), 1.0)


@njit(inline="always")
def _to_eye(px, py, pz, eye, back, ortho):
    """V: the unit vector from P toward the eye (the reverse view direction if ortho)."""
    if ortho:
        return back[0], back[1], back[2]
    vx = eye[0] - px
    vy = eye[1] - py
    vz = eye[2] - pz
    n = np.sqrt(vx * vx + vy * vy + vz * vz)
    if n > 0.0:
        inv = 1.0 / n
        return vx * inv, vy * inv, vz * inv
    return back[0], back[1], back[2]


@njit(inline="always")
def _vertex_color(i, pos, nrm, color, kd, ks, shininess, ambient, eye, back, ortho,
                  lights, out_front, out_back, both):
    px, py, pz = pos[i, 0], pos[i, 1], pos[i, 2]
    vx, vy, vz = _to_eye(px, py, pz, eye, back, ortho)
    nx, ny, nz = nrm[i, 0], nrm[i, 1], nrm[i, 2]
    r, g, b = lighting(px, py, pz, nx, ny, nz, vx, vy, vz, color[0], color[1], color[2],
                       kd, ks, shininess, False, ambient, lights)
    out_front[i, 0] = r
    out_front[i, 1] = g
    out_front[i, 2] = b
    if both:
        r, g, b = lighting(px, py, pz, -nx, -ny, -nz, vx, vy, vz, color[0], color[1],
                           color[2], kd, ks, shininess, False, ambient,
                           lights)
        out_back[i, 0] = r
        out_back[i, 1] = g
        out_back[i, 2] = b


@njit(parallel=True, **_OPTS)
def vertex_colors(pos, nrm, color, kd, ks, shininess, ambient, eye, back, ortho,
                  lights, out_front, out_back, both):
    """Gouraud: I at each vertex, with its normal (and, if `both`, the flipped one)."""
    for i in prange(pos.shape[0]):
        _vertex_color(i, pos, nrm, color, kd, ks, shininess, ambient, eye, back, ortho,
                      lights, out_front, out_back, both)


@njit(**_OPTS)
def vertex_colors_serial(pos, nrm, color, kd, ks, shininess, ambient, eye, back, ortho,
                         lights, out_front, out_back, both):
    for i in range(pos.shape[0]):
        _vertex_color(i, pos, nrm, color, kd, ks, shininess, ambient, eye, back, ortho,
                      lights, out_front, out_back, both)


@njit(inline="always")
def face_cross(f, faces, pos):
    """(P1 - P0) x (P2 - P0) of face f: its outward normal (counter-clockwise winding)
    times twice its area, unnormalised."""
    i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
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


@njit(inline="always")
def _face_rgb(f, faces, pos, color, kd, ks, shininess, blinn, ambient, eye, back, ortho,
              lights):
    nx, ny, nz = face_cross(f, faces, pos)
    n = np.sqrt(nx * nx + ny * ny + nz * nz)
    r = g = b = 0.0
    if n > 0.0:
        inv = 1.0 / n
        nx *= inv
        ny *= inv
        nz *= inv
        i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
        cx = (pos[i0, 0] + pos[i1, 0] + pos[i2, 0]) / 3.0
        cy = (pos[i0, 1] + pos[i1, 1] + pos[i2, 1]) / 3.0
        cz = (pos[i0, 2] + pos[i1, 2] + pos[i2, 2]) / 3.0
        vx, vy, vz = _to_eye(cx, cy, cz, eye, back, ortho)
        if nx * vx + ny * vy + nz * vz < 0.0:
            nx, ny, nz = -nx, -ny, -nz
        r, g, b = lighting(cx, cy, cz, nx, ny, nz, vx, vy, vz, color[0], color[1], color[2],
                           kd, ks, shininess, blinn, ambient, lights)
    return r, g, b


@njit(parallel=True, **_OPTS)
def flat_planes(ntri, tflag, tmat, tsrc, mflat, faces, pos, mcolor, mkd, mks, mshin,
                ambient, eye, back, ortho, lights, tpl):
    """Flat: the lit color of each kept raster triangle's source face (its constant
    plane, raster.py), once per triangle drawn: the face normal turned toward the eye,
    V from the centroid; a face seen from behind (cull: none) is lit as seen."""
    for r in prange(ntri):
        fl = tflag[r]
        if fl == FRONT or fl == BACK:
            m = tmat[r]
            if mflat[m]:
                cr, cg, cb = _face_rgb(tsrc[r], faces, pos, mcolor[m], mkd[m], mks[m],
                                       mshin[m], False, ambient, eye, back, ortho, lights)
                tpl[r, 0] = cr
                tpl[r, 3] = cg
                tpl[r, 6] = cb


# ---------------------------------------------------------------- the deferred pass
#
# The rasterizer leaves, per pixel of a strip, the raster triangle (ids) and what it shows
# (mc: its material row, -1 for the background), and for phong / blinn-phong triangles
# the float32 values of their normal planes (att: q0 / w, q1 / w, q2 / w). A row is
# shaded run by run, a run being pixels side by side that show the same thing: a phong /
# blinn-phong run is lit in chunks of CHUNK pixels, light by light, each step a plain
# loop over contiguous arrays (they vectorise: unsigned indices or from 0, no calls;
# one function, shade_row, for the whole row, see there); a flat /
# gouraud run is q / (1 / w), its planes read back from tpl[ids] (raster.py); a
# background or line run is one color. Lighting runs in float32 (8 lanes a vector): its
# rounding is some 1e-7 of a value, far below the 1 / 255 of an output level. Rows come
# out as linear colors in rowbuf (3, width), planar, float64.

CHUNK = 256
# rows of the per-thread float32 scratch (CHUNK wide)
_NX, _NY, _NZ, _VX, _VY, _VZ, _PX, _PY, _PZ = 0, 1, 2, 3, 4, 5, 6, 7, 8
_DR, _DG, _DB, _SR, _SG, _SB = 9, 10, 11, 12, 13, 14
_DIF, _BASE, _RES, _K = 15, 16, 17, 18
NSCRATCH = 19

_F0 = np.float32(0.0)
_F1 = np.float32(1.0)
_F2 = np.float32(2.0)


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


@njit(inline="always")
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


@njit(inline="always")
def _blinn_base(nx, ny, nz, vx, vy, vz, lx, ly, lz):
    """Blinn's specular base N.H, H the unit half vector of V and -L (0 if they
    cancel)."""
    hx = vx - lx
    hy = vy - ly
    hz = vz - lz
    hn = np.sqrt(hx * hx + hy * hy + hz * hz)
    c = (nx * hx + ny * hy + nz * hz) / hn
    return c if hn > _F0 else _F0


@njit(inline="always")
def _phong_base(nx, ny, nz, vx, vy, vz, lx, ly, lz, ndl):
    """Phong's specular base R.V, R the light's travel direction L mirrored in N."""
    return (lx - _F2 * ndl * nx) * vx + (ly - _F2 * ndl * ny) * vy + (lz - _F2 * ndl * nz) * vz


@njit(inline="always")
def _plane_at(tpl, r, slot, fy, px):
    """Shading plane `slot` of raster triangle r at pixel (px, fy), as the rasterizer
    would have computed it: (C + B py) + A px."""
    return (tpl[r, slot] + tpl[r, slot + 2] * fy) + tpl[r, slot + 1] * px


@njit(**_OPTS)
def shade_row(py, ly, xlo, xhi, ids, mc, att, tpl, depth, rowbuf, fs, bg, linecol, tflag,
              tsrc, faces, pos, mats, view, lights):
    """Linear colors of pixels xlo..xhi of supersampled row py (strip row ly) into
    rowbuf[:, xlo:xhi + 1]. mc: per pixel, the material row shown, -1 the background,
    <= -2 a line color (-2 - k).

    One function for the whole row, its views of the buffers made once: a view made
    per run or per chunk (or a call taking arrays) costs two atomic reference-count
    updates for each array. Pixel indices are unsigned (no wraparound test: the loops
    vectorise)."""
    mcolor, mkd, mks, mshin, mmode, mexp, mblinn = mats
    ortho, back, dray, unproj, ambient, has_point = view
    ltype, ldir, lpos, lcol, lrange = lights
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
    fdif, fbase, fres, fk = fs[_DIF], fs[_BASE], fs[_RES], fs[_K]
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
        elif mmode[code] == PHONG or mmode[code] == BLINN_PHONG:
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
                    for k in range(n):
                        r = idrow[o + np.uint64(k)]
                        nx = _plane_at(tpl, r, 0, fy, x0 + k)
                        ny = _plane_at(tpl, r, 3, fy, x0 + k)
                        nz = _plane_at(tpl, r, 6, fy, x0 + k)
                        if not nx * nx + ny * ny + nz * nz > 0.0:
                            qx, qy, qz = _fallback_normal(r, tflag, tsrc, faces, pos, back)
                            fnx[k] = np.float32(qx)
                            fny[k] = np.float32(qy)
                            fnz[k] = np.float32(qz)
                # P, for point lights: the pixel center at its depth, back to world space (float64:
                # z_ndc is steep in the view depth)
                if has_point:
                    for k in range(n):
                        fx = float(x0 + k)
                        z = zs[o + np.uint64(k)]
                        hx = unproj[0, 0] + unproj[1, 0] * fx + unproj[2, 0] * fy + unproj[3, 0] * z
                        hy = unproj[0, 1] + unproj[1, 1] * fx + unproj[2, 1] * fy + unproj[3, 1] * z
                        hz = unproj[0, 2] + unproj[1, 2] * fx + unproj[2, 2] * fy + unproj[3, 2] * z
                        hw = unproj[0, 3] + unproj[1, 3] * fx + unproj[2, 3] * fy + unproj[3, 3] * z
                        iw = 1.0 / hw
                        fpx[k] = hx * iw
                        fpy[k] = hy * iw
                        fpz[k] = hz * iw
                blinn = mblinn[code] != 0
                e = mexp[code]
                shin = mshin[code]
                shin32 = np.float32(shin)
                for j in range(ltype.shape[0]):
                    # the diffuse factor -N.L and the specular base (R.V or N.H) of light j
                    if ltype[j] == DIRECTIONAL:
                        lx = np.float32(ldir[j, 0])
                        ly_ = np.float32(ldir[j, 1])
                        lz = np.float32(ldir[j, 2])
                        # (two loops, not a test in one: each vectorises)
                        if blinn:
                            for k in range(n):
                                nx, ny, nz = fnx[k], fny[k], fnz[k]
                                fdif[k] = -(nx * lx + ny * ly_ + nz * lz)
                                fbase[k] = _blinn_base(nx, ny, nz, fvx[k], fvy[k], fvz[k],
                                                       lx, ly_, lz)
                                fk[k] = _F1
                        else:
                            for k in range(n):
                                nx, ny, nz = fnx[k], fny[k], fnz[k]
                                ndl = nx * lx + ny * ly_ + nz * lz
                                fdif[k] = -ndl
                                fbase[k] = _phong_base(nx, ny, nz, fvx[k], fvy[k], fvz[k],
                                                       lx, ly_, lz, ndl)
                                fk[k] = _F1
                    else:
                        qx = np.float32(lpos[j, 0])
                        qy = np.float32(lpos[j, 1])
                        qz = np.float32(lpos[j, 2])
                        rng = np.float32(lrange[j])
                        # (two loops, as for directional lights: each vectorises)
                        if blinn:
                            for k in range(n):
                                nx, ny, nz = fnx[k], fny[k], fnz[k]
                                lx, ly_, lz, ndl, ok, att = _point_light(
                                    fpx[k], fpy[k], fpz[k], qx, qy, qz, rng, nx, ny, nz)
                                fdif[k] = -ndl if ok else _F0
                                fk[k] = att
                                fbase[k] = _blinn_base(nx, ny, nz, fvx[k], fvy[k], fvz[k],
                                                       lx, ly_, lz)
                        else:
                            for k in range(n):
                                nx, ny, nz = fnx[k], fny[k], fnz[k]
                                lx, ly_, lz, ndl, ok, att = _point_light(
                                    fpx[k], fpy[k], fpz[k], qx, qy, qz, rng, nx, ny, nz)
                                fdif[k] = -ndl if ok else _F0
                                fk[k] = att
                                fbase[k] = _phong_base(nx, ny, nz, fvx[k], fvy[k], fvz[k],
                                                       lx, ly_, lz, ndl)
                    # specular: c ** n (_power), 0 where c <= 0 (1 if n == 0); a whole n by
                    # repeated squaring, one pass over the chunk per bit
                    if e >= 0:
                        for k in range(n):
                            c = fbase[k]
                            fbase[k] = c if c > _F0 else _F0
                            fres[k] = _F1
                        b = e
                        while b:
                            if b & 1:
                                for k in range(n):
                                    fres[k] *= fbase[k]
                            b >>= 1
                            if b:
                                for k in range(n):
                                    fbase[k] *= fbase[k]
                    else:
                        for k in range(n):
                            c = fbase[k]
                            fres[k] = c ** shin32 if c > _F0 else (_F1 if shin == 0.0 else _F0)
                    cr = np.float32(lcol[j, 0])
                    cg = np.float32(lcol[j, 1])
                    cb = np.float32(lcol[j, 2])
                    if j == 0:  # (two loops, not a test in one: each vectorises)
                        for k in range(n):
                            dif = fdif[k]
                            lit = dif > _F0
                            kk = fk[k]
                            d = dif if lit else _F0
                            spec = fres[k] if lit else _F0
                            dr[k] = kk * cr * d
                            dg[k] = kk * cg * d
                            db[k] = kk * cb * d
                            sr[k] = kk * cr * spec
                            sg[k] = kk * cg * spec
                            sb[k] = kk * cb * spec
                    else:
                        for k in range(n):
                            dif = fdif[k]
                            lit = dif > _F0
                            kk = fk[k]
                            d = dif if lit else _F0
                            spec = fres[k] if lit else _F0
                            dr[k] += kk * cr * d
                            dg[k] += kk * cg * d
                            db[k] += kk * cb * d
                            sr[k] += kk * cr * spec
                            sg[k] += kk * cg * spec
                            sb[k] += kk * cb * spec
                if ltype.shape[0] == 0:
                    for k in range(n):
                        dr[k] = _F0
                        dg[k] = _F0
                        db[k] = _F0
                        sr[k] = _F0
                        sg[k] = _F0
                        sb[k] = _F0
                amb = np.float32(ambient)
                ia = np.float32(1.0 - ambient)
                kd = mkd[code]
                ks = np.float32(mks[code])
                cr = np.float32(mcolor[code, 0] * kd)
                cg = np.float32(mcolor[code, 1] * kd)
                cb = np.float32(mcolor[code, 2] * kd)
                for k in range(n):
                    r = cr * (amb + ia * dr[k]) + ks * sr[k]
                    g = cg * (amb + ia * dg[k]) + ks * sg[k]
                    b = cb * (amb + ia * db[k]) + ks * sb[k]
                    u = o + np.uint64(k)
                    outr[u] = min(max(r, _F0), _F1)
                    outg[u] = min(max(g, _F0), _F1)
                    outb[u] = min(max(b, _F0), _F1)
        else:
            # flat and gouraud: (color / w) / (1 / w)
            for k in range(n):
                u = o + np.uint64(k)
                r = idrow[u]
                fx = float(x + k)
                inv = 1.0 / ((tpl[r, 9] + tpl[r, 11] * fy) + tpl[r, 10] * fx)
                outr[u] = ((tpl[r, 0] + tpl[r, 2] * fy) + tpl[r, 1] * fx) * inv
                outg[u] = ((tpl[r, 3] + tpl[r, 5] * fy) + tpl[r, 4] * fx) * inv
                outb[u] = ((tpl[r, 6] + tpl[r, 8] * fy) + tpl[r, 7] * fx) * inv
        x = x1


@njit(inline="always")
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


@njit(**_OPTS)
def encode_row(out, oy, xlo, xhi, src, scale, srgb, printer, lut, thresholds, bgrow):
    """out[oy, xlo:xhi + 1] = the 8-bit encoding of the planar linear row src (times
    scale); the rest of the row is copied from bgrow, the background's row. (Loops over
    slices, indices from 0 so that they vectorise; not slice assignments: those check
    for overlap and cost more than the copy.)"""
    o = out[oy].reshape(-1)
    a = 3 * max(min(xlo, out.shape[1]), 0)
    b = 3 * max(min(xhi + 1, out.shape[1]), 0)
    if b < a:
        b = a
    for i in range(a):
        o[i] = bgrow[i]
    tail = o[b:]
    bgtail = bgrow[b:]
    for i in range(tail.shape[0]):
        tail[i] = bgtail[i]
    x0 = a // 3
    n = b // 3 - x0
    dst = o[a:b]
    r = src[0, x0:x0 + n]
    g = src[1, x0:x0 + n]
    bl = src[2, x0:x0 + n]
    flip = 255 if printer else 0
    for k in range(n):
        dst[3 * k] = _level(r[k] * scale, srgb, lut, thresholds) ^ flip
        dst[3 * k + 1] = _level(g[k] * scale, srgb, lut, thresholds) ^ flip
        dst[3 * k + 2] = _level(bl[k] * scale, srgb, lut, thresholds) ^ flip
