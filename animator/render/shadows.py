"""Shadow maps: before a frame, the shadow casters drawn into a depth map from each light
with `shadows`, by this renderer's own rasterizer (raster.py's setup, clipping,
binning and coverage; a depth-only strip pass).

Per light (a *shadow slot* of the frame, visibility.py's tables):
- directional: one orthographic map looking along the light, fitted every frame: its
  square covers, as the light sees them, the casters' bounds intersected with what the
  camera can see of the receivers (the union of the receivers' bounding boxes clipped
  to the view frustum), and its depth range runs from the nearest caster to the
  farthest of that. A large floor outside the view does not take texels from the
  shadows in it. The square is padded by the filter's radius and two texels,
  its side rounded up to a step of 2^(1/8) and its corner snapped to whole texels, so a
  shadow does not crawl as the camera and the objects move;
- spot: one perspective map along its axis, covering the outer cone and the filter's
  margin beyond it (a cone wider than SPOT_SINGLE_MAX degrees uses a cube, as a point
  light does);
- point: a cube of six perspective maps (+X, -X, +Y, -Y, +Z, -Z), each map_size / 2
  texels a side, each a little wider than 90 degrees so the filter never leaves its
  face (no seams).

The casters are the objects with cast_shadows that are lit (flat, gouraud, phong,
blinn-phong: wireframe and hidden-line objects neither cast nor receive); both sides
of their faces are drawn, into the maps whose view volumes they reach (_in_view). A
light without casters, or whose map would cover no receiver, or whose casters can
shadow no receiver (_can_shadow, _shadowable), gets no slot (its light is never
shadowed that frame); a frame without a light with shadows does none of this work.

The depth bias (visibility.py): a receiver-plane bias (each filter texel is compared
with the receiver's own face's plane at its center: no acne on flat surfaces, however
steep) and a slope-scaled margin of BIAS_TEXELS + BIAS_SLOPE (softness + 1) tan theta
texels, tan theta at most TAN_MAX. Chosen on the storyboards in storyboards/ (and the
tests' grazing planes): the plane takes away what a slope-scaled bias alone would
need (about (softness + 1/2) sqrt 2 tan theta texels, several texels on a floor lit
at a slant), so the margin left is small: half a texel for rounding, and a quarter
texel per texel of filter radius per unit of slope for the curvature between a
faceted sphere's neighbouring faces. Any more pushes the shadow off the contact point
of a ball on the floor (a ball of radius r leaks light within about sqrt(2 r bias) of
its contact point); none shows no acne on the storyboards either, but leaves no room
for rounding at grazing angles.
"""
from __future__ import annotations

import math
import weakref
from typing import TYPE_CHECKING

import numba
import numpy as np
from numba import njit, prange

from animator.render import raster, tasks
from animator.render.pipeline import Geometry, Workspace
from animator.render.shading import (
    BLINN_PHONG, DIRECTIONAL, FLAT, GOURAUD, L_SHADOW, L_TYPE, M_RECEIVE, PHONG,
)
from animator.render.visibility import (
    MAP_WIDTH, MP_OFFSET, MP_ORTHO, MP_PROJ, MP_SIZE, MP_TILES, MP_VIEW, SL_DIR, SL_DIRECTIONAL,
    SL_LIGHT, SL_MAP, SL_MAPS, SL_POS, SLOT_WIDTH, empty_tables,
)

if TYPE_CHECKING:
    from animator.scene.state import FrameState

_OPTS = dict(cache=True, error_model="numpy")

SPOT_SINGLE_MAX = 60.0  # degrees: a spot's outer angle up to which one map covers it
MAP_STRIP = 16  # rows of a map per task of the depth pass
FACE_TASKS_PER_THREAD = 4
# the cube's faces: the way each looks, and its up
CUBE = ((( 1.0, 0.0, 0.0), (0.0, 1.0, 0.0)), ((-1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
        (( 0.0, 1.0, 0.0), (0.0, 0.0, -1.0)), ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
        (( 0.0, 0.0, 1.0), (0.0, 1.0, 0.0)), ((0.0, 0.0, -1.0), (0.0, 1.0, 0.0)))
_LIT = (FLAT, GOURAUD, PHONG, BLINN_PHONG)
_IS_LIT = np.isin(np.arange(max(_LIT) + 8), _LIT)  # by shading code (np.isin is slow)


# ---------------------------------------------------------------- kernels

@njit(parallel=True, **_OPTS)
def span_bounds(pos, spans, out):
    """out[k] = (min, max) corner of the world positions pos[spans[k, 0]:spans[k, 1]]
    (+inf, -inf for an empty span). Kept in locals over the span: stored at each
    vertex, the sums could not leave memory."""
    for k in prange(spans.shape[0]):
        x0 = y0 = z0 = np.inf
        x1 = y1 = z1 = -np.inf
        for i in range(spans[k, 0], spans[k, 1]):
            x, y, z = pos[i, 0], pos[i, 1], pos[i, 2]
            x0, x1 = min(x0, x), max(x1, x)
            y0, y1 = min(y0, y), max(y1, y)
            z0, z1 = min(z0, z), max(z1, z)
        out[k, 0, 0], out[k, 0, 1], out[k, 0, 2] = x0, y0, z0
        out[k, 1, 0], out[k, 1, 1], out[k, 1, 2] = x1, y1, z1


@njit(parallel=True, **_OPTS)
def project_to_map(pos, rows, vp, G, hw, hh, clip, vx, vy, vz, viw, vcode):
    """World positions pos[rows] -> the map's clip coordinates and
    raster.project_vertex (the other rows are left as they are)."""
    for j in prange(rows.shape[0]):
        i = rows[j]
        x, y, z = pos[i, 0], pos[i, 1], pos[i, 2]
        for k in range(4):
            clip[i, k] = vp[k, 0] * x + vp[k, 1] * y + vp[k, 2] * z + vp[k, 3]
        raster.project_vertex(i, clip, G, hw, hh, vx, vy, vz, viw, vcode)


@njit(parallel=True, **_OPTS)
def draw_depth(starts, bins, tX, tY, tflag, tzp, trow, tmat, S, depth, owner, far, clean):
    """The depth pass: each strip of S rows (a whole number of tiles) cleared to +inf
    (empty) and its tiles to TILE_EMPTY, then its raster triangles drawn depth-only
    (raster.depth_strip), then each of its tiles' farthest texel into far (+inf for an
    empty tile: visibility.py takes a point behind all of it as in shadow without the
    filter); a strip per task, the strip still in cache for the last step.

    clean[s]: 1 where strip s is known to be empty (its texels +inf, its tiles empty,
    their far values +inf): with no triangle binned to it, it is left as it is (most of
    a map fitted to a floor that casts no shadow, where a ball took a few tiles: clearing
    a 2048^2 map and reading it back costs 0.6 ms on two threads). Set here for the next
    frame: 1 where no triangle was binned, else 0."""
    size = depth.shape[0]
    side = 1 << raster.TILE_SHIFT
    for s in prange(starts.shape[0] - 1):
        if starts[s] == starts[s + 1]:
            if clean[s]:
                continue
            clean[s] = 1
        else:
            clean[s] = 0
        ys0 = s * S
        ys1 = min(ys0 + S, size)
        nearer = np.zeros(owner.shape[1] * side, np.uint8)
        nearer8 = nearer.view(np.uint64)
        for py in range(ys0, ys1):
            v = np.uint64(py)
            for x in range(depth.shape[1]):
                depth[v, np.uint64(x)] = np.inf
        for ty in range(ys0 >> raster.TILE_SHIFT, min((ys1 + (1 << raster.TILE_SHIFT) - 1)
                                                     >> raster.TILE_SHIFT, owner.shape[0])):
            for tx in range(owner.shape[1]):
                owner[np.uint64(ty), np.uint64(tx)] = raster.TILE_EMPTY
        raster.depth_strip(starts[s], starts[s + 1], bins, tX, tY, tflag, tzp, trow, tmat,
                           ys0, ys1, depth.shape[1], depth, owner, nearer, nearer8)
        _tile_far(ys0, ys1, depth, owner, far)


@njit(**_OPTS)
def _tile_far(ys0, ys1, depth, owner, far):
    """The farthest texel of each tile in rows ys0..ys1 (whole tiles), +inf where the
    tile is empty. Per row of tiles, the texels' maximum down each column first (a
    loop over the row LLVM vectorises), then across each tile's columns: a maximum
    taken texel by texel is one chain of dependent compares, 3.4 times as long (2048^2
    texels: 1.0 against 3.45 ms on one thread, the same values). A kernel of its own
    (one call a strip), not inlined into draw_depth's parallel loop: there the arrays'
    uses would each take a reference-count call, and the loops would not vectorise."""
    size = depth.shape[0]
    width = depth.shape[1]
    column = np.empty(width, np.float32)
    for ty in range(ys0 >> raster.TILE_SHIFT, min((ys1 + (1 << raster.TILE_SHIFT) - 1)
                                                 >> raster.TILE_SHIFT, owner.shape[0])):
        j0 = ty << raster.TILE_SHIFT
        j1 = min(j0 + (1 << raster.TILE_SHIFT), size)
        for x in range(width):
            column[np.uint64(x)] = depth[np.uint64(j0), np.uint64(x)]
        for j in range(j0 + 1, j1):
            v = np.uint64(j)
            for x in range(width):
                u = np.uint64(x)
                d = depth[v, u]
                m = column[u]
                column[u] = d if d > m else m
        for tx in range(owner.shape[1]):
            t = (np.uint64(ty), np.uint64(tx))
            if owner[t] == raster.TILE_EMPTY:
                far[t] = np.inf
                continue
            m = np.float32(-np.inf)
            for i in range(tx << raster.TILE_SHIFT,
                           min((tx + 1) << raster.TILE_SHIFT, width)):
                d = column[np.uint64(i)]
                m = d if d > m else m
            far[t] = m


@njit(**_OPTS)
def region_points(lo, hi, vp, out):
    """The corners of the box [lo, hi] clipped to the view frustum of `vp` (world ->
    clip): its faces clipped to the six planes of the frustum, and the frustum's
    corners inside the box. Writes them to out (at most 6 * 12 + 8 rows); returns the
    count."""
    # the frustum's planes a . (x, y, z, 1) >= 0, in world coordinates
    planes = np.empty((6, 4))
    for k in range(4):
        planes[0, k] = vp[3, k] + vp[0, k]
        planes[1, k] = vp[3, k] - vp[0, k]
        planes[2, k] = vp[3, k] + vp[1, k]
        planes[3, k] = vp[3, k] - vp[1, k]
        planes[4, k] = vp[3, k] + vp[2, k]
        planes[5, k] = vp[3, k] - vp[2, k]
    corner = np.empty((8, 3))
    for i in range(8):
        corner[i, 0] = hi[0] if i & 1 else lo[0]
        corner[i, 1] = hi[1] if i & 2 else lo[1]
        corner[i, 2] = hi[2] if i & 4 else lo[2]
    quads = np.array([[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6],
                      [0, 2, 6, 4], [1, 5, 7, 3]])
    poly = np.empty((16, 3))
    nxt = np.empty((16, 3))
    n_out = 0
    for q in range(6):
        m = 4
        for c in range(4):
            for k in range(3):
                poly[c, k] = corner[quads[q, c], k]
        for p in range(6):
            if m == 0:
                break
            mm = 0
            for c in range(m):
                a = (c + m - 1) % m
                da = (planes[p, 0] * poly[a, 0] + planes[p, 1] * poly[a, 1]
                      + planes[p, 2] * poly[a, 2] + planes[p, 3])
                dc = (planes[p, 0] * poly[c, 0] + planes[p, 1] * poly[c, 1]
                      + planes[p, 2] * poly[c, 2] + planes[p, 3])
                if (da >= 0.0) != (dc >= 0.0):
                    t = da / (da - dc)
                    for k in range(3):
                        nxt[mm, k] = poly[a, k] + t * (poly[c, k] - poly[a, k])
                    mm += 1
                if dc >= 0.0:
                    for k in range(3):
                        nxt[mm, k] = poly[c, k]
                    mm += 1
            m = mm
            poly, nxt = nxt, poly
        for c in range(m):
            for k in range(3):
                out[n_out, k] = poly[c, k]
            n_out += 1
    # the frustum's corners inside the box
    inv = np.linalg.inv(vp)
    for i in range(8):
        h = np.empty(4)
        ndc = (1.0 if i & 1 else -1.0, 1.0 if i & 2 else -1.0, 1.0 if i & 4 else -1.0, 1.0)
        for r in range(4):
            h[r] = inv[r, 0] * ndc[0] + inv[r, 1] * ndc[1] + inv[r, 2] * ndc[2] + inv[r, 3]
        if h[3] == 0.0:
            continue
        x, y, z = h[0] / h[3], h[1] / h[3], h[2] / h[3]
        tol = 1e-9 * (1.0 + abs(x) + abs(y) + abs(z))
        if (lo[0] - tol <= x <= hi[0] + tol and lo[1] - tol <= y <= hi[1] + tol
                and lo[2] - tol <= z <= hi[2] + tol):
            out[n_out, 0] = x
            out[n_out, 1] = y
            out[n_out, 2] = z
            n_out += 1
    return n_out



# ---------------------------------------------------------------- the maps of a frame

class _Map:
    """One depth map: world -> clip for the raster, and its row of the map table."""

    def __init__(self, view: np.ndarray, proj: np.ndarray, size: int, ortho: bool,
                 params: tuple[float, ...]):
        self.view = view  # (4, 4) world -> the light's view
        self.vp = np.ascontiguousarray(proj @ view)
        self.size = size
        self.ortho = ortho
        self.params = params


def _basis(forward: np.ndarray, up_hint: np.ndarray | None = None) -> np.ndarray:
    """Rows right, up, -forward: world -> a view looking down -Z along `forward`. (In
    plain floats: a frame fits a map or six for each shadowed light, and numpy's cross
    and norm of 3-vectors cost tens of microseconds each.)"""
    fx, fy, fz = (float(c) for c in forward)
    n = math.sqrt(fx * fx + fy * fy + fz * fz)
    fx, fy, fz = fx / n, fy / n, fz / n
    ups = ([tuple(float(c) for c in up_hint)] if up_hint is not None else []) + [
        (0.0, 1.0, 0.0), (0.0, 0.0, -1.0)]
    for ux, uy, uz in ups:
        rx, ry, rz = fy * uz - fz * uy, fz * ux - fx * uz, fx * uy - fy * ux
        n = math.sqrt(rx * rx + ry * ry + rz * rz)
        if n > 1e-6:
            break
    rx, ry, rz = rx / n, ry / n, rz / n
    return np.array([[rx, ry, rz],
                     [ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx],
                     [-fx, -fy, -fz]])


def _view(rot: np.ndarray, origin: np.ndarray) -> np.ndarray:
    view = np.eye(4)
    view[:3, :3] = rot
    view[:3, 3] = -rot @ origin
    return view


# which end of a box each of its 8 corners takes along x, y and z (corner i: bit k of i)
_CORNER_ENDS = np.array([[(i >> k) & 1 for k in range(3)] for i in range(8)])


def _box_corners(boxes: np.ndarray) -> np.ndarray:
    """The 8 corners of each (2, 3) box, (n, 8, 3) (bit k of corner i: the high end
    along axis k)."""
    return np.asarray(boxes)[:, _CORNER_ENDS, np.arange(3)]


def _corners(boxes: np.ndarray) -> np.ndarray:
    """The 8 corners of each (2, 3) box, (8 n, 3): corner i of every box, then corner
    i + 1 (_box_corners)."""
    return _box_corners(boxes).transpose(1, 0, 2).reshape(-1, 3)


def _padding(size: int, soft: float) -> float:
    """The share of a map's side kept around what it must cover: the filter's radius and
    two texels on each side."""
    return 2.0 * (soft + 2.0) / size


def directional_map(direction, casters: np.ndarray, region: np.ndarray, size: int,
                    soft: float) -> _Map | None:
    """The fitted orthographic map of a directional light travelling along `direction`
    (casters: their bounding boxes' corners; region: what the camera sees of the
    receivers), or None when no caster can shadow a receiver in view."""
    rot = _basis(np.asarray(direction, dtype=np.float64))
    c = casters @ rot.T
    r = region @ rot.T
    x0, x1 = max(c[:, 0].min(), r[:, 0].min()), min(c[:, 0].max(), r[:, 0].max())
    y0, y1 = max(c[:, 1].min(), r[:, 1].min()), min(c[:, 1].max(), r[:, 1].max())
    near, far = -c[:, 2].max(), -r[:, 2].min()  # depths along the light
    if x1 < x0 or y1 < y0 or not far > near:
        return None
    scale = max(x1 - x0, y1 - y0, far - near, 1e-9)
    # the square's side: padded, at least a millionth of the scene, in steps of 2^(1/8)
    side = max(x1 - x0, y1 - y0, 1e-6 * scale) / (1.0 - _padding(size, soft))
    side = 2.0 ** (math.ceil(8.0 * math.log2(side)) / 8.0)
    texel = side / size
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    x0 = math.floor((cx - 0.5 * side) / texel) * texel
    y0 = math.floor((cy - 0.5 * side) / texel) * texel
    x1, y1 = x0 + side, y0 + side
    pad = 1e-3 * (far - near) + 1e-9 * scale
    near, far = near - pad, far + pad
    proj = np.eye(4)
    proj[0, 0], proj[0, 3] = 2.0 / side, -(x1 + x0) / side
    proj[1, 1], proj[1, 3] = 2.0 / side, -(y1 + y0) / side
    proj[2, 2], proj[2, 3] = -2.0 / (far - near), -(far + near) / (far - near)
    ku = size / side
    a = 2.0 / (far - near)
    params = (x0, ku, y1, ku, a, -(far + near) / (far - near), a / ku, a / ku)
    return _Map(_view(rot, np.zeros(3)), proj, size, True, params)


def perspective_map(position, forward, up, tan_half: float, near: float, size: int) -> _Map:
    """A perspective map at `position` looking along `forward`, tan_half the tangent of
    half its field of view; it holds -near / w (visibility.py)."""
    rot = _basis(np.asarray(forward, dtype=np.float64),
                 None if up is None else np.asarray(up, dtype=np.float64))
    proj = np.zeros((4, 4))
    proj[0, 0] = proj[1, 1] = 1.0 / tan_half
    proj[2, 3] = -near
    proj[3, 2] = -1.0
    return _Map(_view(rot, np.asarray(position, dtype=np.float64)), proj, size, False,
                (tan_half, near, 1.0 / tan_half, 2.0 * tan_half / size, 0.0, 0.0, 0.0, 0.0))


def _near(position: np.ndarray, boxes: np.ndarray) -> float:
    """A near plane for a perspective map at `position`: half the distance to the
    nearest caster's box, or (inside one) a ten-thousandth of the farthest corner. (The
    maps hold -near / w: the near plane only decides what is too close to cast.)"""
    outside = np.maximum(np.maximum(boxes[:, 0] - position, position - boxes[:, 1]), 0.0)
    nearest = float(np.sqrt((outside ** 2).sum(axis=1)).min())
    far = float(np.abs(_corners(boxes) - position).max())
    return 0.5 * nearest if nearest > 1e-6 * far else 1e-4 * max(far, 1e-9)


def light_maps(light, casters_boxes: np.ndarray, region: np.ndarray | None, size: int,
               soft: float) -> list[_Map]:
    """The maps of one light with shadows ([] when it needs none this frame)."""
    if light.type == "directional":
        if region is None:
            return []
        m = directional_map(light.direction, _corners(casters_boxes), region, size, soft)
        return [m] if m is not None else []
    position = np.asarray(light.position, dtype=np.float64)
    near = _near(position, casters_boxes)
    if light.type == "spot" and float(light.outer_angle) <= SPOT_SINGLE_MAX:
        t = math.tan(math.radians(float(light.outer_angle))) / (1.0 - _padding(size, soft))
        return [perspective_map(position, light.direction, None, t, near, size)]
    face = max(size // 2, 16)
    t = 1.0 / (1.0 - _padding(face, soft))
    return [perspective_map(position, fwd, up, t, near, face) for fwd, up in CUBE]


def prepare(state: FrameState, geo: Geometry, ws: Workspace):
    """Draw the frame's shadow maps; mark the shadowed lights (their L_SHADOW: a slot)
    and the receiving material rows (M_RECEIVE) in geo's tables. Returns the shadow
    tables (visibility.py): map table, texels, slot table, softness, and a place for
    the raster triangles' face normals (frame.py fills it in).

    A frame whose lights, objects (the very vertex and face arrays, their world
    matrices, who casts and receives, their shading) and camera are the last frame's
    gets the last frame's tables again, its maps still in the workspace: a scene
    standing still under a shadowed light pays for the comparison alone, not for
    fitting its maps and laying out their tables again (most of a kept frame's shadow
    pass)."""
    shadowed = [j for j, light in enumerate(state.lights) if light.shadows]
    if not shadowed:
        return empty_tables()
    memo = ws.shadow_memo
    key = _frame_key(state, geo)
    last = memo.pop("frame", None)  # (dropped while the maps are worked on)
    if last is not None and _same_frame(last[0], key):
        _, marks, receivers, tables = memo["frame"] = last
        for j, slot in marks:
            geo.lights[j, L_SHADOW] = slot
        geo.mats[receivers, M_RECEIVE] = 1.0
        return tables
    tables = _prepare(state, geo, ws, shadowed)
    memo["frame"] = (key, [(j, geo.lights[j, L_SHADOW]) for j in shadowed],
                     np.flatnonzero(geo.mats[:, M_RECEIVE] != 0.0), tables)
    return tables


def _frame_key(state: FrameState, geo: Geometry) -> tuple:
    """What a frame's shadow tables and maps are made of (prepare)."""
    def values(a) -> bytes:
        return np.asarray(a, dtype=np.float64).tobytes()

    lights = tuple((light.type, bool(light.shadows), values(light.position),
                    values(light.direction), float(light.range), float(light.inner_angle),
                    float(light.outer_angle)) for light in state.lights)
    objs = tuple((o.vertices, o.faces, values(o.world), bool(o.cast_shadows),
                  bool(o.receive_shadows), bool(o.deformed)) for o in state.objects)
    return (lights, objs, geo.mmode.tobytes(), values(geo.eye.view_proj),
            values(geo.eye.position), tuple(state.size), int(state.shadow_map_size),
            float(state.shadow_softness))


def _same_frame(a: tuple, b: tuple) -> bool:
    """Whether two _frame_keys are alike: equal values, the very same mesh arrays."""
    return (a[0] == b[0] and a[2:] == b[2:] and len(a[1]) == len(b[1]) and all(
        x[0] is y[0] and x[1] is y[1] and x[2:] == y[2:] for x, y in zip(a[1], b[1])))


def _prepare(state: FrameState, geo: Geometry, ws: Workspace, shadowed: list[int]):
    """prepare's work for a frame unlike the last one."""
    lit = _IS_LIT[geo.mmode]
    objs = state.objects
    casters = [k for k, o in enumerate(objs) if o.cast_shadows and lit[k]
               and geo.spans[k][4] > geo.spans[k][3]]
    receivers = [k for k, o in enumerate(objs) if o.receive_shadows and lit[k]]
    if not casters or not receivers:
        return empty_tables()
    spans = np.array([(s[1], s[2]) for s in geo.spans], dtype=np.int64).reshape(-1, 2)
    bounds = ws.get("sh_bounds", (len(spans), 2, 3), np.float64)
    span_bounds(geo.pos, spans, bounds)
    cboxes = bounds[casters]
    rboxes = bounds[receivers]
    rboxes = rboxes[np.isfinite(rboxes).all(axis=(1, 2))]
    region = None
    if len(rboxes) and any(state.lights[j].type == "directional" for j in shadowed):
        pts = ws.get("sh_region", (6 * 16 + 8, 3), np.float64)
        n = region_points(rboxes[:, 0].min(axis=0), rboxes[:, 1].max(axis=0),
                          geo.eye.view_proj, pts)
        region = pts[:n].copy() if n else None
    size = int(state.shadow_map_size)
    soft = float(state.shadow_softness)
    maps: list[_Map] = []
    slots = []
    eye = geo.eye.position
    planes = [_world_plane(objs[k]) for k in casters]
    drawing: list[np.ndarray] = []  # per map: which casters (rows of cboxes) it draws
    safe = [_self_safe(o) for o in objs]
    shadowable: set[int] = set()  # the receivers some light's drawn casters may shadow
    for j in shadowed:
        light = state.lights[j]
        can = _can_shadow(light, planes, casters, receivers, bounds)
        if not can.any():
            continue
        reach = _shadowable(receivers, [casters[c] for c in np.flatnonzero(can)], safe)
        if not reach:
            continue
        found = light_maps(light, cboxes, region, size, soft)
        if not found:
            continue
        drawing.extend([can] * len(found))
        row = np.zeros(SLOT_WIDTH)
        row[SL_LIGHT], row[SL_MAP], row[SL_MAPS] = j, len(maps), len(found)
        row[SL_DIRECTIONAL] = 1.0 if geo.lights[j, L_TYPE] == DIRECTIONAL else 0.0
        row[SL_POS:SL_POS + 3] = np.asarray(light.position, dtype=np.float64) - eye
        d = np.asarray(light.direction, dtype=np.float64)
        row[SL_DIR:SL_DIR + 3] = d / np.linalg.norm(d) if np.linalg.norm(d) > 0 else d
        geo.lights[j, L_SHADOW] = len(slots)
        slots.append(row)
        maps.extend(found)
        shadowable.update(reach)
    if not slots:
        return empty_tables()
    geo.mats[sorted(shadowable), M_RECEIVE] = 1.0
    table = np.zeros((len(maps), MAP_WIDTH))
    offset = tiles = 0
    for i, m in enumerate(maps):
        table[i, MP_OFFSET], table[i, MP_SIZE], table[i, MP_TILES] = offset, m.size, tiles
        table[i, MP_ORTHO] = 1.0 if m.ortho else 0.0
        # the view on points relative to the eye: X = R (P + eye) + t
        view = m.view[:3].copy()
        view[:, 3] += m.view[:3, :3] @ eye
        table[i, MP_VIEW:MP_VIEW + 12] = view.reshape(-1)
        table[i, MP_PROJ:MP_PROJ + 8] = m.params
        offset += m.size * m.size + _tiles(m.size) ** 2  # its texels, its tiles' farthest
        tiles += _tiles(m.size) ** 2
    sdata = ws.get("sh_texels", (offset,), np.float32)
    owners = ws.get("sh_owners", (tiles,), np.int32)
    # a map whose view, size and place are the last frame's, over the same casters in
    # the same places, is still in the buffers: it is not drawn again
    memo = ws.shadow_memo
    geometry = _caster_signature(objs, casters)
    same = (memo.get("texels") == (sdata.ctypes.data, owners.ctypes.data)
            and _same_signature(memo.get("geometry"), geometry))
    drawn = memo.get("maps", {}) if same else {}
    clean = _clean_strips(memo, sdata, owners, table, maps)
    order = None
    sides = np.array([_closed_side(objs[k]) for k in casters], np.int64)
    for i, m in enumerate(maps):
        draw = drawing[i] & _in_view(m, cboxes)
        key = (m.vp.tobytes(), m.size, int(table[i, MP_OFFSET]), int(table[i, MP_TILES]),
               draw.tobytes())
        if drawn.get(i) == key or (not draw.any() and clean[i].all()):
            # (kept; or, with no caster in its view, already empty: every strip clean)
            drawn[i] = key
            continue
        nearest = _nearest_first(m, cboxes)
        nearest = nearest[draw[nearest]]
        if order is None or not np.array_equal(order, nearest):
            order = nearest
            faces, fmat = _caster_faces(geo, [casters[c] for c in order], objs, memo)
            rows = _caster_vertices(geo, [casters[c] for c in order], memo)
        o, t, n = int(table[i, MP_OFFSET]), int(table[i, MP_TILES]), _tiles(m.size)
        mcull = _cull_rows(m, geo.mats.shape[0], sides, casters, cboxes)
        e = o + m.size * m.size
        draw_map(m, geo, faces, fmat, rows, sdata[o:e].reshape(m.size, m.size),
                 owners[t:t + n * n].reshape(n, n), ws, mcull, sdata[e:e + n * n].reshape(n, n),
                 clean[i])
        drawn[i] = key
    memo.update(texels=(sdata.ctypes.data, owners.ctypes.data), geometry=geometry,
                maps={i: k for i, k in drawn.items() if i < len(maps)})
    mself = np.array(safe or [0], dtype=np.int8)
    return (table, sdata, np.array(slots), soft, np.zeros((0, 3), np.float32), owners,
            mself)


def _clean_strips(memo: dict, sdata: np.ndarray, owners: np.ndarray, table: np.ndarray,
                  maps: list[_Map]) -> list[np.ndarray]:
    """Per map, which of its strips of MAP_STRIP rows are known to be empty (draw_depth's
    `clean`): what the last frame's depth passes left, where the maps lie where they
    lay in the same buffers (kept alive in the memo, so that no other buffer can come to
    the same address); else none is known (all 0)."""
    layout = tuple((int(table[i, MP_OFFSET]), int(table[i, MP_TILES]), m.size)
                   for i, m in enumerate(maps))
    kept = memo.get("clean")
    if kept is not None and kept[0] is sdata.base and kept[1] is owners.base \
            and kept[2] == layout:
        return kept[3]
    flags = [np.zeros(-(-m.size // MAP_STRIP), np.uint8) for m in maps]
    memo["clean"] = (sdata.base, owners.base, layout, flags)
    return flags


def _tiles(size: int) -> int:
    """Tiles along a side of a map of `size` texels (raster.depth_strip's owners)."""
    return (size + (1 << raster.TILE_SHIFT) - 1) >> raster.TILE_SHIFT


def _caster_signature(objs, casters: list[int]) -> list:
    """What decides the casters' faces in world space: each one's place in the frame,
    its vertex and face arrays (the very arrays: FrameState's are not written to),
    its world matrix."""
    return [(k, objs[k].vertices, objs[k].faces, np.asarray(objs[k].world).tobytes())
            for k in casters]


def _same_signature(a, b) -> bool:
    return a is not None and len(a) == len(b) and all(
        x[0] == y[0] and x[1] is y[1] and x[2] is y[2] and x[3] == y[3] for x, y in zip(a, b))


# id(array) -> (a weak reference to it, its tag, the answer), one table per question:
# by vertex array (its faces the tag), and for deformed objects by face array (its
# vertex count the tag); an entry goes when its array does (numpy arrays cannot be
# keys of a WeakKeyDictionary)
_self_safe_memo: dict[int, tuple] = {}
_closed_memo: dict[int, tuple] = {}
_plane_memo: dict[int, tuple] = {}
_topology_memo: dict[int, tuple] = {}


def _kept(memo: dict[int, tuple], array, tag, make):
    """make(), worked out once while `array` lives and comes with the same `tag` (the
    very object, or an equal whole number), and kept in `memo` meanwhile."""
    known = memo.get(id(array))
    if known is not None and known[0]() is array and (
            known[1] is tag or (isinstance(tag, int) and known[1] == tag)):
        return known[2]
    result = make()
    try:
        memo[id(array)] = (weakref.ref(array), tag, result)
        weakref.finalize(array, memo.pop, id(array), None)
    except TypeError:  # not weakly referable: worked out again next time
        pass
    return result


def _per_vertex_array(memo: dict[int, tuple], obj, answer):
    """answer(vertices, faces) for obj's mesh (float64 (V, 3), int64 (F, 3)), worked out
    once per vertex array and kept in `memo` while that array and its faces live."""
    return _kept(memo, obj.vertices, obj.faces, lambda: answer(
        np.asarray(obj.vertices, dtype=np.float64),
        np.asarray(obj.faces, dtype=np.int64).reshape(-1, 3)))


def _self_safe(obj) -> bool:
    """Whether an object cannot shadow itself, whatever its transform: a flat mesh (all
    its faces in one plane), or a closed convex one (its volume that of its convex
    hull). Worked out once per vertex array. A deformed object (ObjectState.deformed:
    its vertices a morph blend, a new array every frame its weights move) is taken as
    one that may, whatever its shape: the hull of a dense mesh takes tens of
    milliseconds (50 ms for a ball of 10,242 vertices), which it would pay every frame.
    (The answer depends on the frame alone, as a chunked render needs: not on which
    frames were drawn before it.)"""
    if obj.deformed:
        return False
    return _per_vertex_array(_self_safe_memo, obj, _convex_or_flat)


def _with_area(v: np.ndarray, f: np.ndarray):
    """The corners a, b, c of each face, its normal's direction (b - a) x (c - a), which
    faces have an area, and the mesh's scale; None for a mesh of no face of any area."""
    if len(f) == 0 or len(v) < 3:
        return None
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    cross = np.cross(b - a, c - a)
    scale = float(np.abs(v).max()) or 1.0
    big = np.linalg.norm(cross, axis=1) > 1e-12 * scale * scale
    return (a, b, c, cross, big, scale) if big.any() else None


def _flat_plane(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """(unit normal, a point) of the one plane every vertex of a mesh lies in, its faces
    all facing one way along the normal; None when there is no such plane (or no face of
    any area)."""
    faces = _with_area(v, f)
    return None if faces is None else _plane_of(v, faces)


def _plane_of(v: np.ndarray, faces) -> tuple[np.ndarray, np.ndarray] | None:
    a, _, _, cross, big, scale = faces
    n = cross[big] / np.linalg.norm(cross[big], axis=1, keepdims=True)
    p = a[big][0]
    if (n @ n[0] > 1.0 - 1e-9).all() and (np.abs((v - p) @ n[0]) < 1e-9 * scale).all():
        return n[0], p
    return None


def _convex_or_flat(v: np.ndarray, f: np.ndarray) -> bool:
    faces = _with_area(v, f)
    if faces is None or _plane_of(v, faces) is not None:
        return True  # no area, or flat
    a, b, c = faces[:3]
    if len(v) > 200_000:
        return False
    volume = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0
    if not volume > 0.0:
        return False
    try:
        from scipy.spatial import ConvexHull

        hull = ConvexHull(v).volume
    except Exception:  # flat in some direction, or too few points: not a closed solid
        return False
    return abs(hull - volume) <= 1e-6 * hull


def _world_plane(obj) -> tuple[np.ndarray, float] | None:
    """The plane a flat object lies in, in world space: (unit normal n, c) with n . x = c
    on it; None for an object that is not flat (_flat_plane, once per vertex array) or
    is deformed (as in _self_safe: not worked out every frame; it is then drawn into
    the maps as any caster)."""
    if obj.deformed:
        return None
    local = _per_vertex_array(_plane_memo, obj, _flat_plane)
    if local is None:
        return None
    m = np.asarray(obj.world, dtype=np.float64)
    try:
        n = np.linalg.solve(m[:3, :3].T, local[0])  # normals go by the inverse transpose
    except np.linalg.LinAlgError:
        return None
    norm = float(np.linalg.norm(n))
    if not norm > 0.0 or not np.isfinite(norm):
        return None
    n = n / norm
    return n, float(n @ (m[:3, :3] @ local[1] + m[:3, 3]))


def _can_shadow(light, planes: list, casters: list[int], receivers: list[int],
                bounds: np.ndarray) -> np.ndarray:
    """Per caster, whether it can shadow any receiver under this light. A flat caster
    (planes[c]: its world plane, else None) casts only into the half-space beyond its
    plane from the light; when every other receiver's bounding box lies on the light's
    side of the plane (or on it), as the objects over a floor or before a backdrop do,
    it shadows nothing (and itself neither: it is flat) and is not drawn into the
    light's maps: fewer texels to draw, and the lookups find the tiles it covered empty.
    The maps keep the place and size all casters give them, so the shadows keep their
    sharpness (what changes: where a filter box reached over such a caster's texels at a
    concave edge, as at the foot of a box on the floor, it no longer darkens)."""
    can = np.ones(len(casters), dtype=bool)
    boxes = bounds[receivers]
    finite = np.isfinite(boxes).all(axis=(1, 2))
    corners = _corners(boxes[finite]).reshape(8, -1, 3) if finite.any() else None
    others = np.asarray(receivers, dtype=np.int64)[finite]
    for c, plane in enumerate(planes):
        if plane is None:
            continue
        n, d = plane
        if corners is None:  # no receiver with a box: nothing to shadow
            can[c] = False
            continue
        if light.type == "directional":
            side = float(n @ np.asarray(light.direction, dtype=np.float64))
        else:
            side = d - float(n @ np.asarray(light.position, dtype=np.float64))
        height = (corners @ n - d) * math.copysign(1.0, side)  # > 0: beyond the plane
        height = height.max(axis=0)[others != casters[c]]
        scale = float(np.abs(corners).max()) + abs(d)
        if abs(side) > 1e-9 and not (height > 1e-9 * scale).any():
            can[c] = False
    return can


def _shadowable(receivers: list[int], drawn: list[int], safe: list[bool]) -> list[int]:
    """The receivers that the casters `drawn` into a light's maps may shadow: all but
    one that is the only caster drawn and cannot shadow itself (safe: _self_safe), as a
    ball over a floor that shadows nothing (_can_shadow) is. Such a receiver is lit
    wherever the light reaches it: every tile of the maps is empty or its own, where
    visibility.py finds it lit without a texel read. Left unmarked (M_RECEIVE), its
    pixels are shaded as under a light without shadows, the same values with no lookup
    (and a light none of whose receivers can be shadowed gets no maps at all)."""
    alone = drawn[0] if len(drawn) == 1 else None
    return [r for r in receivers if r != alone or not safe[r]]


def _closed_side(obj) -> int:
    """Which side of a closed mesh faces out: 1 its front faces' (counter-clockwise
    seen from outside), -1 its back faces', 0 when it is not a closed, consistently
    wound surface (every directed edge once, and its reverse once). Worked out once per
    vertex array; for a deformed object (ObjectState.deformed: new vertices every
    frame, see _self_safe), whether it is closed once per face array and its volume's
    sign every frame (a morph may turn it inside out).
    (gather already turns the faces of a mirrored object around.)"""
    if obj.deformed:
        f = np.asarray(obj.faces, dtype=np.int64).reshape(-1, 3)
        n = len(obj.vertices)
        if not _kept(_topology_memo, obj.faces, n, lambda: _closed_topology(f, n)):
            return 0
        return _volume_sign(np.asarray(obj.vertices, dtype=np.float64), f)
    return _per_vertex_array(_closed_memo, obj, _closed_orientation)


def _closed_orientation(v: np.ndarray, f: np.ndarray) -> int:
    if not _closed_topology(f, len(v)):
        return 0
    return _volume_sign(v, f)


def _closed_topology(f: np.ndarray, vertices: int) -> bool:
    """Whether faces f (over `vertices` vertices) form a closed, consistently wound
    surface: every directed edge once, and its reverse once."""
    if len(f) < 4 or vertices < 4 or len(f) > 4_000_000:
        return False
    if f.min() < 0 or f.max() >= vertices:
        return False
    n = np.int64(vertices)
    a = np.concatenate([f[:, 0], f[:, 1], f[:, 2]])
    b = np.concatenate([f[:, 1], f[:, 2], f[:, 0]])
    if (a == b).any():
        return False
    fwd = np.sort(a * n + b)
    if (fwd[1:] == fwd[:-1]).any():  # a directed edge twice: not consistently wound
        return False
    # an edge without its reverse: open
    return bool(np.array_equal(fwd, np.sort(b * n + a)))


def _volume_sign(v: np.ndarray, f: np.ndarray) -> int:
    """1 where the closed surface f encloses a positive volume (its front faces seen from
    outside), -1 a negative one, 0 none to speak of."""
    p, q, r = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    volume = float(np.einsum("ij,ij->i", p, np.cross(q, r)).sum())
    scale = float(np.abs(v).max()) or 1.0
    if not abs(volume) > 1e-9 * scale ** 3:
        return 0
    return 1 if volume > 0.0 else -1


def _cull_rows(m: _Map, nmat: int, sides: np.ndarray, casters: list[int],
               boxes: np.ndarray) -> np.ndarray:
    """raster.setup_depth's mcull for map m (sides: _closed_side of each caster): for a
    closed caster the side of its faces that looks away from the light goes (the
    light's rays meet a closed surface first where it faces them, so that side never
    is the nearest; half the triangles), unless the light (a perspective map's) is
    inside its bounding box."""
    mcull = np.zeros(nmat, np.int64)
    keep = sides.copy()
    if not m.ortho:
        light = -m.view[:3, :3].T @ m.view[:3, 3]
        inside = ((boxes[:, 0] <= light) & (light <= boxes[:, 1])).all(axis=1)
        keep[inside] = 0
    mcull[np.asarray(casters, dtype=np.int64)] = keep
    return mcull


def _nearest_first(m: _Map, boxes: np.ndarray) -> np.ndarray:
    """The casters (rows of boxes) in the order to draw them into map m: by how far
    from the light their bounding boxes reach (the far end: a box's corner farthest
    along the light, or from it), nearest first, so a ball over a large floor or before
    a large backdrop comes first; the depth pass then leaves each tile to the object
    nearest in it (raster.depth_strip), and the lookups find most tiles to one object
    alone (visibility.py). (By the boxes' centers, a backdrop larger than the distance
    to the balls before it would come first, and every ball's tiles would be mixed.)
    The order decides only how fast the lookups are: the depths are the nearest
    whatever the order."""
    corners = _box_corners(boxes)
    if m.ortho:
        depth = -(corners @ m.view[2, :3])  # along the light
    else:
        light = -m.view[:3, :3].T @ m.view[:3, 3]
        depth = np.linalg.norm(corners - light, axis=2)
    return np.argsort(depth.max(axis=1), kind="stable")


def _in_view(m: _Map, boxes: np.ndarray) -> np.ndarray:
    """Per caster (rows of boxes), whether map m may see any of it: not when all eight
    corners of its bounding box lie beyond one and the same plane of the map's view
    volume, as most of a point light's casters do for most of its cube's six faces.
    Each of its triangles' corners would then lie beyond that plane too, and the
    raster's set-up would drop them all (raster._outcode): left out before, the map
    is the same and its vertices are not projected nor its faces set up. (Beyond by a
    margin of a millionth, so that a rounding in the vertices' own projection cannot
    make a difference.)"""
    corners = _box_corners(boxes)
    clip = corners @ m.vp[:, :3].T + m.vp[:, 3]  # (n, 8, 4)
    x, y, z, w = clip[..., 0], clip[..., 1], clip[..., 2], clip[..., 3]
    room = 1e-6 * (np.abs(clip).max(axis=2))
    out = np.zeros(len(boxes), dtype=bool)
    for beyond in (x - w, -w - x, y - w, -w - y, z - w, -w - z):
        out |= (beyond > room).all(axis=1)
    return ~out


def _caster_vertices(geo: Geometry, casters: list[int], memo=None) -> np.ndarray:
    """The rows of geo's vertex arrays that belong to `casters` (int64, ascending per
    caster): the vertices a map's depth pass projects. Kept in `memo` (the shadow memo)
    for the same casters in the same places."""
    key = tuple((geo.spans[k][1], geo.spans[k][2]) for k in casters)
    kept = memo.setdefault("vertices", {}) if memo is not None else {}
    rows = kept.get(key)
    if rows is None:
        rows = (np.concatenate([np.arange(a, b, dtype=np.int64) for a, b in key])
                if key else np.zeros(0, np.int64))
        if len(kept) >= 8:
            kept.clear()
        kept[key] = rows
    return rows


def _caster_faces(geo: Geometry, casters: list[int], objs=None, memo=None):
    """The faces to draw into a map, object by object in the order given (and their
    material rows). Kept in `memo` (the shadow memo; up to 8 sets of casters, a copy of
    their faces each: a point light's cube faces may each see others) while the casters, their order,
    their places in the frame's arrays, their face arrays and which are mirrored are the
    last frame's: then geo's faces of them are too (turning objects keep their faces)."""
    drawn = [k for k, s in enumerate(geo.spans) if s[4] > s[3]]
    if drawn == casters:
        return geo.faces, geo.fmat
    if not casters:  # (a map that sees none of them: drawn empty)
        return np.zeros((0, 3), geo.faces.dtype), np.zeros(0, geo.fmat.dtype)
    key = None
    if memo is not None and objs is not None:
        worlds = np.array([np.asarray(objs[k].world, dtype=np.float64)[:3, :3]
                           for k in casters])
        key = (tuple(casters), tuple(geo.spans),
               tuple((np.linalg.det(worlds) < 0.0).tolist()))
        kept = memo.setdefault("faces", {}).get(key)
        if kept is not None and all(a is objs[k].faces for a, k in zip(kept[0], casters)):
            return kept[1], kept[2]
    ranges = [np.arange(geo.spans[k][3], geo.spans[k][4]) for k in casters]
    pick = np.concatenate(ranges) if ranges else np.zeros(0, np.int64)
    faces = np.ascontiguousarray(geo.faces[pick])
    fmat = np.ascontiguousarray(geo.fmat[pick])
    if key is not None:
        kept = memo["faces"]
        if len(kept) >= 8:  # (a cube's faces see different casters: one set each)
            kept.clear()
        kept[key] = ([objs[k].faces for k in casters], faces, fmat)
    return faces, fmat


def draw_map(m: _Map, geo: Geometry, faces, fmat, rows, depth: np.ndarray, owner: np.ndarray,
             ws: Workspace, mcull: np.ndarray, far: np.ndarray, clean: np.ndarray) -> None:
    """One map's depth pass: project the casters' vertices (rows of geo's vertex
    arrays: _caster_vertices), set up, clip and bin the casters'
    faces (raster.py: setup_depth, no shading planes; mcull: per material row, the side
    of its faces left out, _cull_rows), draw them depth-only, and each tile's farthest
    texel into far (draw_depth; clean: its strips known empty, _clean_strips)."""
    nv = geo.pos.shape[0]
    size = m.size
    G = raster.guard_band(size, size)
    clip = ws.get("sh_clip", (nv, 4), np.float64)
    vx = ws.get("sh_vx", (nv,), np.int32)
    vy = ws.get("sh_vy", (nv,), np.int32)
    vz = ws.get("sh_vz", (nv,), np.float64)
    viw = ws.get("sh_viw", (nv,), np.float64)
    vcode = ws.get("sh_vcode", (nv,), np.uint8)
    nthreads = numba.get_num_threads()
    nface = faces.shape[0]
    S = MAP_STRIP
    nstrips = -(-size // S)
    if nface == 0:  # nothing to draw: the map cleared (a parallel call costs 0.1 ms)
        starts = np.zeros(nstrips + 1, np.int64)
        none = np.zeros(1, np.int32)
        with numba.parallel_chunksize(1):
            draw_depth(starts, none, np.zeros((1, 3), np.int32), np.zeros((1, 3), np.int32),
                       np.zeros(1, np.int8), np.zeros((1, 3)), np.zeros((1, 2), np.int64),
                       none, S, depth, owner, far, clean)
        return
    with numba.parallel_chunksize(4096):
        project_to_map(geo.pos, rows, m.vp, G, 0.5 * size, 0.5 * size, clip, vx, vy, vz, viw,
                       vcode)
    nmat = geo.mats.shape[0]
    mkind = np.full(nmat, raster.PLANE_NONE, np.int64)
    moffset = np.zeros(nmat)
    mextra = np.zeros((nmat, 3), np.int64)
    dummy = np.zeros((1, 3))
    tpl = np.zeros((1, raster.NPLANE))

    def buffers(cap, keep=0):
        return (ws.get("sh_tflag", (cap,), np.int8, keep),
                ws.get("sh_tX", (cap, 3), np.int32, keep),
                ws.get("sh_tY", (cap, 3), np.int32, keep),
                ws.get("sh_tzp", (cap, 3), np.float64, keep),
                ws.get("sh_trow", (cap, 2), np.int64, keep), tpl,
                ws.get("sh_tmat", (cap,), np.int32, keep),
                ws.get("sh_tsrc", (cap,), np.int32, keep))

    counts = ws.get("sh_counts", (FACE_TASKS_PER_THREAD * nthreads + 1, nstrips), np.int64)
    bufs = buffers(nface)
    tasks.run_on_threads(raster.setup_depth, (faces, fmat, mcull, vx, vy, vz, vcode, size, S,
                                              *bufs[:5], bufs[6], counts, tasks.new_counter()),
                         nthreads)
    todo = np.flatnonzero(bufs[0] == raster.NEEDS_CLIP)
    npieces = 0
    if todo.size:
        bufs = buffers(nface + raster.MAX_PIECES * todo.size, keep=nface)
        npieces = raster.clip_faces(todo, faces, fmat, mkind, moffset, clip, G, size, size, S,
                                    False, geo.nrm, dummy, dummy, dummy, nface, *bufs, counts,
                                    mextra, dummy, dummy, dummy)
    else:
        counts[-1] = 0
    ntri = nface + npieces
    starts = ws.get("sh_starts", (nstrips + 1,), np.int64)
    offsets = ws.get("sh_offsets", counts.shape, np.int64)
    total = raster.bin_offsets(counts, starts, offsets)
    bins = ws.get("sh_bins", (max(total, 1),), np.int32)
    tflag, tX, tY, tzp, trow = bufs[:5]
    tasks.run_on_threads(raster.fill_bins, (tflag, trow, nface, ntri, S, offsets, bins,
                                            tasks.new_counter()), nthreads)
    with numba.parallel_chunksize(1):
        draw_depth(starts, bins, tX, tY, tflag, tzp, trow, bufs[6], S, depth, owner, far,
                   clean)
