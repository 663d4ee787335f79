"""Edges as 1-pixel lines (N pixels wide at antialias N), depth-tested, for wireframe and
hidden-line objects.

`project_lines` skips the edges flagged not to be drawn (a wireframe's back edges under
`cull: back`, see pipeline.front_face_edges) and those with a coordinate that is not
finite (no pixel index is ever computed from one), clips each edge in homogeneous clip space
(near plane and the guard band, Liang-Barsky), rejects what lies outside the view,
projects to float screen coordinates and pulls the depth a little toward the eye
(camera.LINE_DEPTH_PULL), so an edge wins against its own faces. `bin_lines` lists the
segments of each row strip of raster.py; `line_strip` (per strip, after its triangles)
steps along the major axis one pixel at a time, keeping the strip's rows. A line pixel
writes depth and the id -2 - k, k its row in the line color table.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from animator.render.raster import _outcode, _plane_dist
from animator.render.serial import serial_twin

_OPTS = dict(cache=True, error_model="numpy")


@njit(parallel=True, **_OPTS)
def project_lines(edges, edraw, clip, G, width, height, pull_w, pull_c, seg, valid):
    """seg[e] = (x0, y0, z0, x1, y1, z1) in screen pixels / z_ndc; valid[e] 0 or 1.
    (project_lines_serial: its serial twin, serial.py, for small frames.)"""
    for e in prange(edges.shape[0]):
        valid[e] = 0
        if edraw[e] == 0:
            continue
        a = edges[e, 0]
        b = edges[e, 1]
        ax, ay, az, aw = clip[a, 0], clip[a, 1], clip[a, 2], clip[a, 3]
        bx, by, bz, bw = clip[b, 0], clip[b, 1], clip[b, 2], clip[b, 3]
        if not (np.isfinite(ax) and np.isfinite(ay) and np.isfinite(az) and np.isfinite(aw)
                and np.isfinite(bx) and np.isfinite(by) and np.isfinite(bz)
                and np.isfinite(bw)):
            continue  # NaN or infinity (a degenerate camera): never indexed with
        if _outcode(ax, ay, az, aw) & _outcode(bx, by, bz, bw):
            continue
        t0 = 0.0
        t1 = 1.0
        for p in range(5):
            da = _plane_dist(p, ax, ay, az, aw, G)
            db = _plane_dist(p, bx, by, bz, bw, G)
            if da < 0.0 and db < 0.0:
                t1 = -1.0
                break
            if da < 0.0:
                t0 = max(t0, da / (da - db))
            elif db < 0.0:
                t1 = min(t1, da / (da - db))
        if not t0 <= t1:
            continue
        hw = 0.5 * width
        hh = 0.5 * height
        for side in range(2):
            t = t0 if side == 0 else t1
            x = ax + t * (bx - ax)
            y = ay + t * (by - ay)
            z = az + t * (bz - az)
            w = aw + t * (bw - aw)
            iw = 1.0 / w
            seg[e, 3 * side] = (x * iw + 1.0) * hw
            seg[e, 3 * side + 1] = (1.0 - y * iw) * hh
            seg[e, 3 * side + 2] = z * iw - pull_w * iw - pull_c
        ok = True
        for k in range(6):
            v = seg[e, k]
            if k % 3 == 2:
                ok = ok and np.isfinite(v)
            else:  # a pixel coordinate: within the guard band's 2^19 pixels (NaN is not)
                ok = ok and abs(v) < 1e12
        valid[e] = 1 if ok else 0


project_lines_serial = serial_twin(project_lines, "project_lines_serial")


@njit(**_OPTS)
def line_rows(seg, valid, lw, height, rows):
    """rows[e] = the screen rows segment e may touch (a little generous), lo > hi for
    none."""
    for e in range(seg.shape[0]):
        rows[e, 0] = 0
        rows[e, 1] = -1
        if valid[e] == 0:
            continue
        ylo = min(seg[e, 1], seg[e, 4])
        yhi = max(seg[e, 1], seg[e, 4])
        lo = np.floor(ylo - 0.5 * lw - 2.0)
        hi = np.ceil(yhi + 0.5 * lw + 2.0)
        rows[e, 0] = np.int64(max(lo, 0.0))
        rows[e, 1] = np.int64(min(hi, height - 1.0))


@njit(**_OPTS)
def bin_lines(rows, S, nstrips, starts, bins):
    """The segments of each strip, in order: bins[starts[s]:starts[s + 1]]."""
    for s in range(nstrips + 1):
        starts[s] = 0
    for e in range(rows.shape[0]):
        if rows[e, 0] <= rows[e, 1]:
            for s in range(rows[e, 0] // S, rows[e, 1] // S + 1):
                starts[s + 1] += 1
    for s in range(nstrips):
        starts[s + 1] += starts[s]
    fill = starts[:nstrips].copy()
    for e in range(rows.shape[0]):
        if rows[e, 0] <= rows[e, 1]:
            for s in range(rows[e, 0] // S, rows[e, 1] // S + 1):
                bins[fill[s]] = e
                fill[s] += 1
    return starts[nstrips]


@njit(inline="always")
def _plot(px, py, z, idv, depth, ids, mc, ext, ys0, ys1, width):
    if 0 <= px < width and ys0 <= py < ys1:
        ly = py - ys0
        if z < depth[ly, px]:
            depth[ly, px] = z
            ids[ly, px] = idv
            mc[ly, px] = idv
            if px < ext[ly, 0]:
                ext[ly, 0] = px
            if px > ext[ly, 1]:
                ext[ly, 1] = px


@njit(inline="always")
def line_strip(e, seg, ecol, lw, ys0, ys1, width, height, depth, ids, mc, ext):
    """Draw segment e, lw pixels wide, into the strip of rows [ys0, ys1) (depth, ids
    and mc hold its rows from ys0), id and code -2 - ecol[e]; widen the rows' extents."""
    x0, y0, z0 = seg[e, 0], seg[e, 1], seg[e, 2]
    x1, y1, z1 = seg[e, 3], seg[e, 4], seg[e, 5]
    idv = -2 - ecol[e]
    dx = x1 - x0
    dy = y1 - y0
    xmajor = abs(dx) >= abs(dy)
    # major axis u, minor v
    if xmajor:
        u0, u1, v0, du, dv = x0, x1, y0, dx, dy
        ulimit, vlimit = width, height
    else:
        u0, u1, v0, du, dv = y0, y1, x0, dy, dx
        ulimit, vlimit = height, width
    ulo = min(u0, u1)
    uhi = max(u0, u1)
    p0 = max(np.int64(np.floor(ulo)), 0)
    p1 = min(np.int64(np.floor(uhi)), ulimit - 1)
    if not xmajor:
        # the major axis runs along the rows: only the strip's
        p0 = max(p0, ys0)
        p1 = min(p1, ys1 - 1)
    elif dv != 0.0 and du != 0.0:
        # the columns whose minor coordinate can reach the strip's rows (generous)
        ua = u0 + (ys0 - lw - 2.0 - v0) * du / dv
        ub = u0 + (ys1 + lw + 2.0 - v0) * du / dv
        qa = np.floor(min(ua, ub)) - 2.0
        qb = np.ceil(max(ua, ub)) + 2.0
        if qa > p0:
            p0 = np.int64(min(qa, p1 + 1.0))
        if qb < p1:
            p1 = np.int64(max(qb, p0 - 1.0))
    for pu in range(p0, p1 + 1):
        uc = min(max(pu + 0.5, ulo), uhi)
        s = (uc - u0) / du if du != 0.0 else 0.0
        v = v0 + s * dv
        z = z0 + s * (z1 - z0)
        q0 = np.int64(np.ceil(v - 0.5 * lw - 0.5))
        for q in range(q0, q0 + lw):
            if q < 0 or q >= vlimit:
                continue
            if xmajor:
                _plot(pu, q, z, idv, depth, ids, mc, ext, ys0, ys1, width)
            else:
                _plot(q, pu, z, idv, depth, ids, mc, ext, ys0, ys1, width)
