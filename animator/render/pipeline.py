"""FrameState -> world-space and clip-space arrays for the kernels.

A Python loop over objects (never over triangles) fills one set of arrays for the whole
frame: positions, unit normals and clip coordinates of every vertex; faces (indices
into them, winding flipped for mirrored objects), each with its object's row in the
material table; the edges of wireframe and hidden-line objects, each with its row in
the line color table and a flag that says whether to draw it (a wireframe under
`cull: back` draws only the edges of its faces that face the eye). Buffers are reused
from frame to frame (Workspace).
"""
from __future__ import annotations

import math
import threading
import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numba import njit, prange

from animator.render.camera import Eye, eye_for
from animator.render.raster import guard_band, project_vertex
from animator.render.shading import (
    BLINN_PHONG, HIDDEN_LINE, L_TYPE, LIGHT_CODES, LIGHT_COLUMNS, LIGHT_WIDTH, M_COLOR, M_MODE,
    M_TEXTURE, MATERIAL_COLUMNS, MATERIAL_WIDTH, MAX_EXPONENT, POINT, SHADING_CODES, SPOT,
    WIREFRAME, face_cross,
)

if TYPE_CHECKING:
    from animator.scene.state import FrameState, ObjectState

_OPTS = dict(cache=True, error_model="numpy")


class Workspace:
    """Named scratch arrays that keep their memory between frames (one per thread)."""

    def __init__(self) -> None:
        self._bufs: dict[str, np.ndarray] = {}
        self._views: dict[str, np.ndarray] = {}  # the last view handed out, by name
        self.generation = 0  # bumped whenever a buffer is replaced
        self.memo: dict = {}  # what gather() may reuse from the last frame
        self.shadow_memo: dict = {}  # the shadow maps left by the last frame (shadows.py)
        self.texture_memo: dict = {}  # the textures packed for the last frame (frame.py)
        # what gather keeps whatever the camera does: the small meshes stacked for its one
        # transform call, the material table (_stacked, _material_rows)
        self.gather_memo: dict = {}

    def get(self, name: str, shape: tuple[int, ...], dtype, keep: int = 0) -> np.ndarray:
        """A C-contiguous array of `shape`; `keep` leading rows survive a regrowth."""
        view = self._views.get(name)
        if view is not None and view.shape == shape and view.dtype == dtype:
            return view
        n = math.prod(shape)
        buf = self._bufs.get(name)
        if buf is None or buf.size < n or buf.dtype != np.dtype(dtype):
            new = np.empty(max(n + n // 4, 16), dtype)
            if buf is not None and keep and buf.dtype == new.dtype:
                row = n // shape[0] if shape[0] else 0
                new[: keep * row] = buf[: keep * row]
            self._bufs[name] = buf = new
            self.generation += 1
        view = self._views[name] = buf[:n].reshape(shape)
        return view


_local = threading.local()


def workspace() -> Workspace:
    ws = getattr(_local, "ws", None)
    if ws is None:
        ws = _local.ws = Workspace()
    return ws


# Per-object kernels run on one thread below this many items: a parallel launch costs
# more than it saves on a small mesh (and a scene may hold a hundred of them).
PARALLEL_MIN = 16384


@njit(inline="always")
def _transform_one(j, i, verts, normals, m, nm, q, G, hw, hh, pos, nrm, clip, vx, vy, vz,
                   viw, vcode):
    """Vertex j of verts and normals, transformed, into row i of the frame's arrays."""
    x, y, z = verts[j, 0], verts[j, 1], verts[j, 2]
    wx = m[0, 0] * x + m[0, 1] * y + m[0, 2] * z + m[0, 3]
    wy = m[1, 0] * x + m[1, 1] * y + m[1, 2] * z + m[1, 3]
    wz = m[2, 0] * x + m[2, 1] * y + m[2, 2] * z + m[2, 3]
    pos[i, 0] = wx
    pos[i, 1] = wy
    pos[i, 2] = wz
    for k in range(4):
        clip[i, k] = q[k, 0] * wx + q[k, 1] * wy + q[k, 2] * wz + q[k, 3]
    a, b, c = normals[j, 0], normals[j, 1], normals[j, 2]
    nx = nm[0, 0] * a + nm[0, 1] * b + nm[0, 2] * c
    ny = nm[1, 0] * a + nm[1, 1] * b + nm[1, 2] * c
    nz = nm[2, 0] * a + nm[2, 1] * b + nm[2, 2] * c
    n = np.sqrt(nx * nx + ny * ny + nz * nz)
    inv = 1.0 / n if n > 0.0 else 0.0
    nrm[i, 0] = nx * inv
    nrm[i, 1] = ny * inv
    nrm[i, 2] = nz * inv
    project_vertex(i, clip, G, hw, hh, vx, vy, vz, viw, vcode)


@njit(parallel=True, **_OPTS)
def transform_vertices(verts, normals, world, normal_m, view_proj, G, hw, hh, pos, nrm, clip,
                       vx, vy, vz, viw, vcode):
    """Object -> world positions and unit normals, world -> clip coordinates, and the
    screen projection (raster.project_vertex)."""
    for i in prange(verts.shape[0]):
        _transform_one(i, i, verts, normals, world, normal_m, view_proj, G, hw, hh, pos, nrm,
                       clip, vx, vy, vz, viw, vcode)


@njit(**_OPTS)
def transform_stacked(verts, normals, src, dst, count, worlds, normal_ms, view_proj, G, hw,
                      hh, pos, nrm, clip, vx, vy, vz, viw, vcode):
    """transform_vertices for several meshes in one call, on one thread: mesh j is
    count[j] rows of the stacked verts and normals from src[j], moved by worlds[j]
    (normals by normal_ms[j]) into the frame's rows from dst[j]. A hundred small
    objects make one call, not a hundred (each paying some microseconds to pass its
    arrays in)."""
    for j in range(count.shape[0]):
        m = worlds[j]
        nm = normal_ms[j]
        s0 = src[j]
        d0 = dst[j]
        for k in range(count[j]):
            _transform_one(s0 + k, d0 + k, verts, normals, m, nm, view_proj, G, hw, hh, pos,
                           nrm, clip, vx, vy, vz, viw, vcode)


def offset_indices(src: np.ndarray, offset: int, flip: bool, out: np.ndarray) -> None:
    """out = src + offset (int32), swapping columns 1 and 2 when flip (reversed winding).
    numpy, not a kernel: gather copies a face or edge list only when it moved (its
    memo), and a kernel here cost the first run a compile of its own (and a parallel
    twin for large meshes another)."""
    if flip and src.shape[1] > 2:
        src = src[:, [0, 2, 1]]
    np.add(src, np.int32(offset), out=out, casting="unsafe")


@njit(**_OPTS)
def front_face_edges(faces, face_edges, pos, eye, back, ortho, flip, out):
    """out[e] = 0 for the edges whose faces all face away from the eye, 1 for the rest:
    an edge of a front face, or of no face at all (a loose edge).

    faces index `pos` (world positions); a face is front when its outward normal
    (P1 - P0) x (P2 - P0), reversed if `flip` (a mirrored object), points toward the
    eye: at the eye from P0, or along `back` when orthographic. A face of no area
    counts for none of its edges. Serial: a few operations per face, and no two faces
    race for the edge they share.
    """
    for e in range(out.shape[0]):
        out[e] = 2  # no face seen yet
    for f in range(faces.shape[0]):
        nx, ny, nz = face_cross(f, faces, pos)
        if nx == 0.0 and ny == 0.0 and nz == 0.0:
            continue
        if ortho:
            vx, vy, vz = back[0], back[1], back[2]
        else:
            i0 = faces[f, 0]
            vx = eye[0] - pos[i0, 0]
            vy = eye[1] - pos[i0, 1]
            vz = eye[2] - pos[i0, 2]
        d = nx * vx + ny * vy + nz * vz
        front = d < 0.0 if flip else d > 0.0
        for c in range(3):
            k = face_edges[f, c]
            if k >= 0:
                if front:
                    out[k] = 1
                elif out[k] == 2:
                    out[k] = 0
    for e in range(out.shape[0]):
        if out[e] == 2:
            out[e] = 1


_derived_face_edges: "weakref.WeakKeyDictionary[ObjectState, np.ndarray]" = \
    weakref.WeakKeyDictionary()


def face_edges_of(obj: ObjectState) -> np.ndarray:
    """obj.face_edges, or (once per object) worked out from positions: each face's
    three edges as rows of obj.edges, -1 where the face's edge is not among them."""
    if obj.face_edges is not None:
        fe = np.ascontiguousarray(obj.face_edges, dtype=np.int32)
        if fe.shape != (len(obj.faces), 3) or (fe.size and not (
                fe.min() >= -1 and fe.max() < len(obj.edges))):
            raise ValueError(f"object {obj.name!r}: face_edges must be ({len(obj.faces)}, 3) "
                             f"rows of its {len(obj.edges)} edges or -1, not shape "
                             f"{fe.shape} with values {fe.min() if fe.size else None}.."
                             f"{fe.max() if fe.size else None}")
        return fe
    known = _derived_face_edges.get(obj)
    if known is not None:
        return known
    faces = np.asarray(obj.faces, dtype=np.int64).reshape(-1, 3)
    edges = np.asarray(obj.edges, dtype=np.int64).reshape(-1, 2)
    out = np.full(faces.shape, -1, np.int32)
    if len(faces) and len(edges):
        _, topo = np.unique(np.asarray(obj.vertices, dtype=np.float64), axis=0,
                            return_inverse=True)
        topo = topo.reshape(-1).astype(np.int64)
        n = np.int64(len(topo) + 1)
        e = np.sort(topo[edges], axis=1)
        ecode = e[:, 0] * n + e[:, 1]
        corners = topo[faces]
        fe = np.sort(np.stack([corners, np.roll(corners, -1, axis=1)], axis=2), axis=2)
        fcode = fe[..., 0] * n + fe[..., 1]
        order = np.argsort(ecode, kind="stable")
        at = np.minimum(np.searchsorted(ecode[order], fcode), len(order) - 1)
        out = np.where(ecode[order][at] == fcode, order[at], -1).astype(np.int32)
    out = np.ascontiguousarray(out)
    _derived_face_edges[obj] = out
    return out


@dataclass
class Geometry:
    """The frame's arrays, world space unless said otherwise."""

    eye: Eye
    pos: np.ndarray  # (Nv, 3) float64
    nrm: np.ndarray  # (Nv, 3) float64, unit
    clip: np.ndarray  # (Nv, 4) float64
    vx: np.ndarray  # (Nv,) int32 fixed-point screen x (raster.project_vertex)
    vy: np.ndarray  # (Nv,) int32 fixed-point screen y
    vz: np.ndarray  # (Nv,) float64 z_ndc
    viw: np.ndarray  # (Nv,) float64 1 / w
    vcode: np.ndarray  # (Nv,) uint8 outcode, raster.OUT_GUARD: needs clipping
    faces: np.ndarray  # (F, 3) int32, global vertex indices, faces drawn into depth
    fmat: np.ndarray  # (F,) int32, material row per face
    edges: np.ndarray  # (E, 2) int32, global vertex indices, lines to draw
    ecol: np.ndarray  # (E,) int32, line color row per edge
    edraw: np.ndarray  # (E,) int8, 1: draw the edge, 0: culled (its faces all face away)
    linecol: np.ndarray  # (K, 3) float64
    mats: np.ndarray  # (M, K) the material table, one row per object (material_table)
    mmode: np.ndarray  # (M,) int64 its shading codes
    # per object: (material row, vertex start, vertex end, face start, face end)
    spans: list[tuple[int, int, int, int, int]]
    lights: np.ndarray  # (L, K) the light table (light_table)
    has_point: bool  # a point or spot light among them (the shading needs P)
    uvs: np.ndarray  # (Nv, 2) float64 texture coordinates (set for textured objects only)
    textures: list  # the frame's textures (scene.texture.Texture), by mats' texture index


def _normal_matrices(m3: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse-transposes of a stack of 3x3 matrices (pseudo-inverse where singular),
    and their determinants."""
    det = np.linalg.det(m3)
    ok = np.abs(det) > 1e-300
    inv = np.empty_like(m3)
    if ok.all():
        inv[:] = np.linalg.inv(m3)
    else:
        for k in range(len(m3)):  # a loop over objects
            inv[k] = np.linalg.inv(m3[k]) if ok[k] else np.linalg.pinv(m3[k])
    return np.ascontiguousarray(inv.transpose(0, 2, 1)), det


def _fill(table: np.ndarray, columns: tuple[tuple[str, int], ...], states,
          derived: dict) -> None:
    """The rows of a renderer table, one per state: a column named in `derived` is what
    its function gives, `derived[name](states, table, first)` (whole columns, after the
    others are filled; `first`: name -> first column); every other column holds the
    states' field of its name. Column by column, one array assignment each: a scene may
    hold a hundred objects."""
    n = len(states)
    first, at = {}, 0
    for name, width in columns:
        first[name] = at
        if name not in derived and n:
            column = [getattr(st, name) for st in states]
            table[:n, at:at + width] = np.asarray(column, dtype=np.float64).reshape(n, width)
        at += width
    if n:
        for name, width in columns:
            if name in derived:
                at = first[name]
                table[:n, at:at + width] = np.asarray(
                    derived[name](states, table[:n], first), dtype=np.float64).reshape(n, width)


def _light_direction(lights, table, first) -> np.ndarray:
    """The unit travel directions (0 where a direction has no length)."""
    d = np.array([light.direction for light in lights], dtype=np.float64).reshape(-1, 3)
    norm = np.linalg.norm(d, axis=1, keepdims=True)
    return np.divide(d, norm, out=np.zeros_like(d), where=norm > 0)


def _cone(light) -> tuple[float, float]:
    """A spot's cos outer_angle and 1 / (cos inner_angle - cos outer_angle) (an outer
    angle not above the inner one, which only a tween between keys can reach, gives
    a hard edge at the outer angle)."""
    outer = math.radians(min(max(float(light.outer_angle), 0.0), 90.0))
    inner = math.radians(min(max(float(light.inner_angle), 0.0), 90.0))
    span = math.cos(inner) - math.cos(outer)
    return math.cos(outer), 1.0 / span if span > 1e-9 else 1e9


#: The light table's worked-out columns (the rest are LightState's fields as they are).
LIGHT_VALUES = {
    "type": lambda lights, table, first: [LIGHT_CODES[light.type] for light in lights],
    "direction": _light_direction,
    "color": lambda lights, table, first: (
        np.array([light.color for light in lights], dtype=np.float64).reshape(-1, 3)
        * np.array([float(light.intensity) for light in lights])[:, None]),
    "cone_cos": lambda lights, table, first: [_cone(light)[0] for light in lights],
    "cone_scale": lambda lights, table, first: [_cone(light)[1] for light in lights],
    # the shadow pass sets the lights it draws maps for
    "shadow": lambda lights, table, first: np.full(len(lights), -1.0),
}


def light_table(lights) -> np.ndarray:
    """A frame's lights (LightStates) as one float64 row each (shading.LIGHT_COLUMNS)."""
    table = np.zeros((len(lights), LIGHT_WIDTH))
    _fill(table, LIGHT_COLUMNS, lights, LIGHT_VALUES)
    return table


def material_table(materials, aa: int) -> np.ndarray:
    """The material table, a row per object (one row of zeros if there is none):
    shading.MATERIAL_COLUMNS, from each object's MaterialState (`materials`, in the
    objects' order; aa: the antialias factor); the shininess kept >= 0, its whole
    exponent (raised by repeated squaring: a whole shininess up to MAX_EXPONENT; else -1,
    raised by `**`), the shading code, the polygon offset factor (hidden-line faces are
    pushed back by their depth slope, times the farthest a line pixel's center lies
    from its edge: half the line width, and a margin), 1 for blinn-phong."""
    def shininess(mats, table, first):
        return np.maximum([float(m.shininess) for m in mats], 0.0)

    def exponent(mats, table, first):
        shin = table[:, first["shininess"]]
        return np.where((shin == np.floor(shin)) & (shin <= MAX_EXPONENT), shin, -1.0)

    def mode(mats, table, first):
        return [SHADING_CODES[m.shading] for m in mats]

    def offset(mats, table, first):
        return np.where(table[:, first["mode"]] == HIDDEN_LINE, 0.5 * aa + 1.0, 0.0)

    def blinn(mats, table, first):
        return table[:, first["mode"]] == BLINN_PHONG

    # (in the columns' order: exponent, offset and blinn read shininess and mode)
    def emission(mats, table, first):
        return (np.array([m.emission for m in mats], dtype=np.float64).reshape(-1, 3)
                * np.array([float(m.emission_strength) for m in mats])[:, None])

    def receive(mats, table, first):  # the shadow pass sets the rows that receive
        return np.zeros(len(mats))

    def texture(mats, table, first):  # gather sets the rows that sample a texture
        return np.full(len(mats), -1.0)

    table = np.zeros((max(len(materials), 1), MATERIAL_WIDTH))
    _fill(table, MATERIAL_COLUMNS, materials, {
        "shininess": shininess, "exponent": exponent, "mode": mode, "offset": offset,
        "blinn": blinn, "emission": emission, "receive": receive, "texture": texture})
    return table


def _same(a, b) -> bool:
    return a is b or (a is not None and b is not None and a.shape == b.shape
                      and bool((a == b).all()))


def _mesh_arrays(obj) -> tuple[np.ndarray, np.ndarray]:
    """An object's vertices and vertex normals as C-contiguous float64 (normals of the
    wrong shape: zeros)."""
    verts = np.ascontiguousarray(obj.vertices, dtype=np.float64)
    normals = np.ascontiguousarray(obj.vertex_normals, dtype=np.float64)
    if normals.shape != verts.shape:
        normals = np.zeros_like(verts)
    return verts, normals


def _material_rows(memo: dict, materials: list, aa: int) -> np.ndarray:
    """material_table(materials, aa), a copy of the last frame's while the objects bring
    the very same MaterialStates (a timeline keeps a material that is not keyed from
    frame to frame): a hundred objects' table costs a few hundred microseconds to fill.
    A copy, because gather and the shadow pass write their columns into it."""
    last = memo.get("materials")
    if not (last is not None and memo.get("aa") == aa and len(last) == len(materials)
            and all(a is b for a, b in zip(materials, last))):
        memo.update(materials=materials, aa=aa, table=material_table(materials, aa))
    return memo["table"].copy()


def _stacked(memo: dict, objs: list) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The vertices and normals of `objs` stacked (for transform_stacked), with each
    one's first row and row count; kept in `memo` while the objects bring the same
    arrays (a FrameState's arrays are not written to: a timeline's frames share their
    meshes), so a hundred small meshes are copied once, not every frame."""
    arrays = [(o.vertices, o.vertex_normals) for o in objs]
    last = memo.get("arrays")
    if last is not None and len(last) == len(arrays) and all(
            a is b and c is d for (a, c), (b, d) in zip(arrays, last)):
        return memo["stack"]
    parts = [_mesh_arrays(o) for o in objs]
    count = np.array([len(v) for v, _ in parts], np.int64)
    src = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64)
    if len(parts) == 1:
        verts, normals = parts[0]
    else:
        verts = np.concatenate([v for v, _ in parts])
        normals = np.concatenate([nm for _, nm in parts])
    memo.update(arrays=arrays, stack=(verts, normals, src, count))
    return memo["stack"]


def gather(state: FrameState, width: int, height: int, aa: int, ws: Workspace) -> Geometry:
    """Transform every object of the frame; `width` x `height` is the raster's size.

    What the last frame of the same workspace left in its buffers is kept where it
    still holds: an object whose vertex arrays (the very same arrays: FrameState's
    are not written to), world matrix, camera and raster size are unchanged is not
    transformed again, and face and edge lists that sit where they sat are not copied.
    """
    eye = eye_for(state.camera, width, height)
    objs = state.objects
    nobj = len(objs)
    for o in objs:
        if o.material.shading not in SHADING_CODES:
            raise ValueError(f"object {o.name!r}: unknown shading {o.material.shading!r}")
    for light in state.lights:
        if light.type not in LIGHT_CODES:
            raise ValueError(f"unknown light type {light.type!r}")
    modes = [SHADING_CODES[o.material.shading] for o in objs]
    nv = sum(len(o.vertices) for o in objs)
    nf = sum(len(o.faces) for o, md in zip(objs, modes) if md != WIREFRAME)
    ne = sum(len(o.edges) for o, md in zip(objs, modes) if md in (WIREFRAME, HIDDEN_LINE))

    pos = ws.get("pos", (nv, 3), np.float64)
    nrm = ws.get("nrm", (nv, 3), np.float64)
    clip = ws.get("clip", (nv, 4), np.float64)
    vx = ws.get("vx", (nv,), np.int32)
    vy = ws.get("vy", (nv,), np.int32)
    vz = ws.get("vz", (nv,), np.float64)
    viw = ws.get("viw", (nv,), np.float64)
    vcode = ws.get("vcode", (nv,), np.uint8)
    faces = ws.get("faces", (nf, 3), np.int32)
    fmat = ws.get("fmat", (nf,), np.int32)
    edges = ws.get("edges", (ne, 2), np.int32)
    ecol = ws.get("ecol", (ne,), np.int32)
    edraw = ws.get("edraw", (ne,), np.int8)
    # texture coordinates, for the objects that sample a texture (uvs and a face mode)
    textured = [o.material.texture is not None and o.uvs is not None and md not in (
        WIREFRAME, HIDDEN_LINE) and len(o.uvs) == len(o.vertices) for o, md in zip(objs, modes)]
    uvs = ws.get("uvs", (nv if any(textured) else 1, 2), np.float64)
    textures: list = []
    cull_back = state.cull != "none"

    mats = _material_rows(ws.gather_memo, [o.material for o in objs], aa)
    linecol = []
    spans = []
    line_color = None if state.line_color is None else np.asarray(state.line_color, np.float64)

    worlds = np.array([o.world for o in objs], dtype=np.float64).reshape(nobj, 4, 4)
    normal_ms, dets = _normal_matrices(worlds[:, :3, :3])
    G = guard_band(width, height)
    hw, hh = 0.5 * width, 0.5 * height
    view_proj = eye.view_proj
    # what the last frame left: per object slot, the arrays and matrices it used
    memo = ws.memo
    if memo.get("generation") != ws.generation or memo.get("size") != (width, height) \
            or not _same(memo.get("view_proj"), view_proj):
        memo.clear()
    old = memo.get("slots", {})
    slots = {}
    # per object, whether its world matrix is the last frame's (one comparison for all)
    last = memo.get("worlds")
    same_world = ((last == worlds).all(axis=(1, 2)).tolist()
                  if last is not None and last.shape == worlds.shape else [False] * nobj)

    vo = fo = eo = 0
    small = []  # (object, first row) of the small meshes to transform: in one call below
    culled = []  # the wireframes whose back faces' edges are left out: from their pos
    for k, (obj, mode) in enumerate(zip(objs, modes)):
        prev = old.get(k)
        n = len(obj.vertices)
        flip = bool(dets[k] < 0.0)
        slot = dict(prev) if prev is not None and prev["vo"] == vo else {"vo": vo}
        if not (slot.get("vertices") is obj.vertices
                and slot.get("normals") is obj.vertex_normals
                and same_world[k]):
            slot.update(vertices=obj.vertices, normals=obj.vertex_normals)
            if n >= PARALLEL_MIN:
                verts, normals = _mesh_arrays(obj)
                transform_vertices(verts, normals, worlds[k], normal_ms[k], view_proj, G, hw,
                                   hh, pos[vo:vo + n], nrm[vo:vo + n], clip[vo:vo + n],
                                   vx[vo:vo + n], vy[vo:vo + n], vz[vo:vo + n],
                                   viw[vo:vo + n], vcode[vo:vo + n])
            elif n:
                small.append((k, vo))
        f0 = fo
        if mode != WIREFRAME and len(obj.faces):
            nfo = len(obj.faces)
            if not (slot.get("faces") is obj.faces and slot.get("fo") == fo
                    and slot.get("flip") == flip and slot.get("fk") == k):
                fs = np.ascontiguousarray(obj.faces, dtype=np.int32)
                offset_indices(fs, vo, flip, faces[fo:fo + nfo])
                fmat[fo:fo + nfo] = k
                slot.update(faces=obj.faces, fo=fo, flip=flip, fk=k)
            fo += nfo
        else:
            slot.pop("faces", None)
        if mode in (WIREFRAME, HIDDEN_LINE) and len(obj.edges):
            es = np.ascontiguousarray(obj.edges, dtype=np.int32)
            offset_indices(es, vo, False, edges[eo:eo + len(es)])
            ecol[eo:eo + len(es)] = len(linecol)
            if mode == WIREFRAME and cull_back and len(obj.faces):
                culled.append((obj, vo, n, eo, len(es), flip))  # once pos is set, below
            else:
                edraw[eo:eo + len(es)] = 1
            eo += len(es)
            linecol.append(line_color if line_color is not None
                           else mats[k, M_COLOR:M_COLOR + 3].copy())
        if textured[k]:
            tex = obj.material.texture
            at = next((i for i, t in enumerate(textures) if t is tex), None)
            if at is None:
                at = len(textures)
                textures.append(tex)
            mats[k, M_TEXTURE] = at
            uvs[vo:vo + n] = obj.uvs
        slots[k] = slot
        spans.append((k, vo, vo + n, f0, fo))
        vo += n
    if small:
        verts, normals, src, count = _stacked(ws.gather_memo, [objs[k] for k, _ in small])
        ks = [k for k, _ in small]
        transform_stacked(verts, normals, src, np.array([d for _, d in small], np.int64), count,
                          np.ascontiguousarray(worlds[ks]), np.ascontiguousarray(normal_ms[ks]),
                          view_proj, G, hw, hh, pos, nrm, clip, vx, vy, vz, viw, vcode)
    for obj, v0, n, e0, ne_obj, flip in culled:
        front_face_edges(np.ascontiguousarray(obj.faces, dtype=np.int32), face_edges_of(obj),
                         pos[v0:v0 + n], eye.position, eye.back, bool(eye.orthographic), flip,
                         edraw[e0:e0 + ne_obj])
    memo.update(generation=ws.generation, size=(width, height), view_proj=view_proj.copy(),
                slots=slots, worlds=worlds)

    lights = light_table(state.lights)
    return Geometry(
        eye=eye, pos=pos, nrm=nrm, clip=clip, vx=vx, vy=vy, vz=vz, viw=viw, vcode=vcode,
        faces=faces, fmat=fmat, edges=edges,
        ecol=ecol, edraw=edraw, linecol=np.array(linecol, dtype=np.float64).reshape(-1, 3),
        mats=mats, mmode=mats[:, M_MODE].astype(np.int64), spans=spans, lights=lights,
        has_point=bool(((lights[:, L_TYPE] == POINT) | (lights[:, L_TYPE] == SPOT)).any()),
        uvs=uvs, textures=textures,
    )
