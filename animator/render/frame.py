"""One frame, stage by stage: a Python function per stage, a numba kernel (or two) inside.

No Python loop here runs over triangles or pixels; the loop over objects calls the
per-object Gouraud vertex-color kernel. Flat face colors are lit once the faces are
culled (shading.flat_planes); everything per pixel happens in strips.draw_strips.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numba
import numpy as np

from animator import properties
from animator.render import (lines, prewarm, raster, row_shader, sampling, shading, shadows,
                             tasks)
from animator.render.encode import DITHER, ENCODED_LEVELS, SRGB_CELL_LEVEL, SRGB_CELL_THRESHOLD
from animator.render.pipeline import PARALLEL_MIN, Geometry, Workspace, gather
from animator.render.strips import draw_strips

if TYPE_CHECKING:
    from animator.scene.state import FrameState

# shading mode -> the kind of screen planes its raster triangles carry
_PLANE_KIND = {
    shading.FLAT: raster.PLANE_CONST, shading.GOURAUD: raster.PLANE_COLOR,
    shading.PHONG: raster.PLANE_NORMAL, shading.BLINN_PHONG: raster.PLANE_NORMAL,
    shading.HIDDEN_LINE: raster.PLANE_NONE, shading.WIREFRAME: raster.PLANE_NONE,
}
ITEMS_PER_TASK = 4096  # vertices or edges per task of a parallel loop
FACE_TASKS_PER_THREAD = 4  # setup and binning: face chunks per thread
# Below this many faces (set-up, binning), raster triangles (flat colors) or edges
# (lines), a frame sets up on one thread: the set-up, binning and flat color kernels
# run on one thread or as tasks on all (tasks.run_on_threads; one kernel either way);
# the lines have a serial twin (lines.project_lines_serial: a parallel loop costs the
# first run 0.5-2 s more to compile, which a frame this small never wins back). A
# small frame's serial set-up takes some 0.05 ms, and at 5,120 faces the serial set-up
# made a 640x480 sphere frame 3.6 % slower, so the line is below that.
SERIAL_BELOW = 4096


@dataclass
class Triangles:
    """Raster triangles: the faces (rows < nface), then the clipped pieces."""

    tflag: np.ndarray  # (R,) int8 raster.SKIP / FRONT / BACK / NEEDS_CLIP
    tX: np.ndarray  # (R, 3) int32 fixed-point screen x
    tY: np.ndarray  # (R, 3) int32 fixed-point screen y
    tzp: np.ndarray  # (R, 3) float64 depth plane: z_ndc at pixel (0, 0), d/dx, d/dy
    trow: np.ndarray  # (R, 2) int64 first and last row
    tpl: np.ndarray  # (R, 12) float64 shading planes (raster.py)
    tmat: np.ndarray  # (R,) int32 material row
    tsrc: np.ndarray  # (R,) int32 source face
    nface: int
    ntri: int
    starts: np.ndarray  # (strips + 1,) int64: strip s's triangles are bins[starts[s]:starts[s+1]]
    bins: np.ndarray  # raster triangle ids
    mkind: np.ndarray  # (M,) int64 raster.PLANE_* of each material row


@dataclass
class Drawn:
    image: np.ndarray
    depth: np.ndarray  # (sh, sw) when exported, else a placeholder
    ids: np.ndarray
    geo: Geometry
    tri: Triangles


def draw(state: FrameState, ws: Workspace, export: bool = False, upto: int = 3,
         times: dict | None = None, linear: np.ndarray | None = None,
         add: bool = False) -> Drawn:
    """Render `state` with the buffers of `ws`; `export`: keep full depth and ids.

    `linear`, an (H, W, 3 or 4) float64 array: the frame's linear values are written to
    it (`add`: added to it) instead of being encoded (strips.linear_row; the image is
    then scratch, not the picture); strips.encode_frame encodes them.

    For benchmarks: `upto` stops the strip pass early (1: raster and lines only,
    2: and shading, 3: and encoding: the picture), and `times`, a dict, gets the seconds
    of the stages before it (gather, shadows: the shadow maps, colors, setup, lines) and
    of the strip pass.
    """
    clock = time.perf_counter if times is not None else None
    t0 = clock() if clock else 0.0
    width, height = int(state.size[0]), int(state.size[1])
    if width < 1 or height < 1:
        raise ValueError(f"frame size must be positive, not {state.size}")
    for key, value, allowed in (("cull", state.cull, properties.CULLS),
                                ("encoding", state.encoding, properties.ENCODINGS),
                                ("tone", state.tone, properties.TONES),
                                ("projection", state.camera.projection,
                                 properties.PROJECTIONS)):
        if value not in allowed:
            raise ValueError(f"{key} must be one of {', '.join(allowed)}, not {value!r}")
    aa = min(max(int(state.antialias), 1), 4)
    sw, sh = width * aa, height * aa
    cull_back = state.cull != "none"
    nthreads = numba.get_num_threads()
    S = raster.strip_rows(aa)
    # the first run: the strip pass compiled in a helper process meanwhile (prewarm.py)
    prewarm.start(state, export, linear, add)
    # Every parallel loop is scheduled dynamically: its iterations (vertices, edges:
    # ITEMS_PER_TASK of them) go to whichever thread is free, so a thread the system
    # preempts (for the video encoder, say) holds up one task, not a half of the frame
    # fixed in advance; the colors, the set-up and the strips are tasks taken so too
    # (tasks.run_on_threads).
    with numba.parallel_chunksize(ITEMS_PER_TASK):
        geo = gather(state, sw, sh, aa, ws)
    t1 = clock() if clock else 0.0
    # the shadow maps (none, and no work, without a light with shadows)
    stables = shadows.prepare(state, geo, ws)
    mextra, nextra = _extras(geo, stables)
    t1s = clock() if clock else 0.0
    vcol, vcolb, fcol, vext, vextb = _precomputed_colors(state, geo, cull_back, ws, stables,
                                                         mextra, nextra, nthreads)
    t2 = clock() if clock else 0.0
    tri = _triangles(geo, sw, sh, S, cull_back, vcol, vcolb, fcol, nthreads, ws,
                     float(state.ambient), stables, mextra, nextra, vext, vextb)
    if stables[2].shape[0]:  # each triangle's face normal, for the shadow lookups
        tnrm = ws.get("tnrm", (max(tri.ntri, 1), 3), np.float32)
        with numba.parallel_chunksize(ITEMS_PER_TASK):
            shading.face_normals(tri.ntri, tri.tflag, tri.tmat, tri.tsrc, geo.faces, geo.pos,
                                 geo.eye.back, geo.mats, tnrm)
        stables = stables[:4] + (tnrm,) + stables[5:]
    t3 = clock() if clock else 0.0
    with numba.parallel_chunksize(ITEMS_PER_TASK):
        lstarts, lbins, seg = _lines(geo, sw, sh, aa, S, tri.starts.shape[0] - 1, ws)
    t4 = clock() if clock else 0.0

    if export:
        depth = np.empty((sh, sw), np.float64)
        ids = np.empty((sh, sw), np.int32)
    else:
        depth = ws.get("depth_none", (1, 1), np.float64)
        ids = ws.get("ids_none", (1, 1), np.int32)
    transparent = bool(state.transparent)
    shape = (height, width, 4 if transparent else 3)
    if linear is None:
        image = np.empty(shape, np.uint8)
        lin, lmode = ws.get("lin_none", (1, 1, shape[2]), np.float64), 0
    else:
        if (linear.shape != shape or linear.dtype != np.float64
                or not linear.flags.c_contiguous):
            raise ValueError(f"linear frame must be a C-contiguous {shape} float64 array, "
                             f"not {linear.shape} {linear.dtype}")
        image = ws.get("image_none", shape, np.uint8)  # its shape only: not written
        lin, lmode = linear, 2 if add else 1
    # (transparent: the background is black, so the sum of a pixel's samples is the
    # sum over the covered ones)
    background = (np.zeros(3) if transparent
                  else np.asarray(state.background, dtype=np.float64))
    linecol = geo.linecol if len(geo.linecol) else np.zeros((1, 3))
    pad = sw + raster.PAD
    pool = _pool()
    # every thread draws strips, each taking the next one free (tasks.py)
    rest = (
            aa, S, tri.starts, tri.bins, tri.tX, tri.tY, tri.tflag, tri.tzp, tri.trow,
            tri.tpl, tri.tmat, tri.tsrc, *_raster_codes(geo, tri), mextra, lstarts, lbins, seg,
            geo.ecol, geo.faces,
            geo.pos, background, linecol, geo.mats,
            *_view(state, geo, sw, sh), geo.lights, *stables, *_textures(geo, ws),
            # None: no shadow maps / no textures / no point or spot light this frame,
            # and their code is not compiled for it (shading.shade_row's switches)
            True if stables[2].shape[0] else None, True if geo.textures else None,
            True if geo.has_point else None,  # point or spot lights (shading._light_sums)
            _flat_or_gouraud(state, geo),  # flat or gouraud runs (shading.shade_row)
            # and which row writer is compiled in (strips.draw_strips): the encoder of
            # opaque or of transparent frames, or the linear rows
            True if not transparent and not lmode else None,
            True if transparent and not lmode else None, True if lmode else None,
            True if geo.edges.shape[0] else None,  # lines drawn (strips.draw_strips)
            state.encoding == "srgb", state.tone == "printer", SRGB_CELL_LEVEL, SRGB_CELL_THRESHOLD,
            bool(state.dither), ENCODED_LEVELS, DITHER, lin, lmode,
            ws.get("zbuf", (pool, S, pad), np.float64),
            ws.get("ibuf", (pool, S, pad), np.int32),
            ws.get("cbuf", (pool, S, pad), np.int32),
            ws.get("abuf", (pool, 3 + nextra, S, pad), np.float32),
            ws.get("ebuf", (pool, S, 2), np.int64),
            ws.get("rowbuf", (pool, 3, sw), np.float64),
            ws.get("acc", (pool, 4, width), np.float64),
            _scratch(ws),
            image, export, depth, ids, upto, tasks.new_counter())
    # the row shader: a function value, compiled apart from the strip pass (row_shader.py)
    args = (row_shader.for_args(rest), *rest)
    prewarm.wait(args)  # the first run: the strip pass compiled by the helper (prewarm.py)
    tasks.run_on_threads(draw_strips, args, nthreads)
    if times is not None:
        t5 = clock()
        for key, dt in (("gather", t1 - t0), ("shadows", t1s - t1), ("colors", t2 - t1s),
                        ("setup", t3 - t2), ("lines", t4 - t3), ("strips", t5 - t4)):
            times[key] = times.get(key, 0.0) + dt
    return Drawn(image=image, depth=depth, ids=ids, geo=geo, tri=tri)


def _textures(geo: Geometry, ws: Workspace):
    """The frame's textures packed for the kernels (sampling.pack_textures), kept from
    the last frame while they are the same Texture objects (they are immutable)."""
    if not geo.textures:
        return sampling.no_textures()
    memo = ws.texture_memo
    if len(memo.get("textures", ())) != len(geo.textures) or not all(
            a is b for a, b in zip(memo["textures"], geo.textures)):
        memo["textures"] = list(geo.textures)
        memo["packed"] = sampling.pack_textures(geo.textures)
    return memo["packed"]


def _flat_or_gouraud(state: FrameState, geo: Geometry) -> bool | None:
    """True where the row shader must shade flat or gouraud runs: this frame has such a
    material, or another frame of its storyboard may (FrameState.shadings; not known:
    it may), so that the strip pass is compiled once for the storyboard; else None."""
    here = bool(((geo.mmode == shading.FLAT) | (geo.mmode == shading.GOURAUD)).any())
    later = state.shadings is None or not {"flat", "gouraud"}.isdisjoint(state.shadings)
    return True if here or later else None


def _raster_codes(geo: Geometry, tri: Triangles):
    """Per material row, what its triangles show in the visibility buffer (the row
    itself; -1, the background, for hidden-line faces) and whether the rasterizer writes
    the values of their planes per pixel (the normals of phong and blinn-phong, the
    color / w of gouraud)."""
    mcode = np.where(geo.mmode == shading.HIDDEN_LINE, -1, np.arange(len(geo.mmode)))
    planes = (tri.mkind == raster.PLANE_NORMAL) | (tri.mkind == raster.PLANE_COLOR)
    return mcode.astype(np.int32), planes.astype(np.int8)


def _scratch(ws: Workspace) -> np.ndarray:
    """The lighting scratch rows, one set for every thread of numba's pool."""
    return ws.get("fs", (_pool(), shading.NSCRATCH, shading.CHUNK), np.float32)


def _pool() -> int:
    """Threads in numba's pool: per-thread buffers come one set for each (a strip goes
    to whichever thread is free: its number in tasks.run_on_threads picks the set)."""
    return numba.config.NUMBA_NUM_THREADS


def _view(state: FrameState, geo: Geometry, sw: int, sh: int):
    """What the deferred pass needs of the eye: the pixel rays (world direction from
    the eye through pixel (px, py)'s center: D0 + px Dx + py Dy), the map from
    (px, py, z_ndc) back to world space (homogeneous: U0 + px Ux + py Uy + z Uz),
    whether there are point lights, and the eye's position."""
    eye = geo.eye
    inv = np.linalg.inv(eye.view_proj)
    # NDC of pixel centers: x = (px + 0.5) 2 / sw - 1, y = 1 - (py + 0.5) 2 / sh
    unproj = np.empty((4, 4))
    unproj[0] = inv[:, 0] * (1.0 / sw - 1.0) + inv[:, 1] * (1.0 - 1.0 / sh) + inv[:, 3]
    unproj[1] = inv[:, 0] * (2.0 / sw)
    unproj[2] = inv[:, 1] * (-2.0 / sh)
    unproj[3] = inv[:, 2]
    dray = np.zeros((3, 3))
    if not eye.orthographic:
        def near_point(px, py):
            h = unproj[0] + px * unproj[1] + py * unproj[2] - unproj[3]
            return h[:3] / h[3]
        p00 = near_point(0.0, 0.0)
        dray[0] = p00 - eye.position
        dray[1] = near_point(1.0, 0.0) - p00
        dray[2] = near_point(0.0, 1.0) - p00
    return (bool(eye.orthographic), eye.back, np.ascontiguousarray(dray), unproj,
            float(state.ambient), geo.has_point, eye.position)


def _extras(geo: Geometry, stables) -> tuple[np.ndarray, int]:
    """The extra planes (raster.py) of each material row, and how many the frame has:
    on a flat or gouraud shadow receiver, each shadow slot's share of the color (three
    channels a slot); and whether the row is textured (its UV planes, column 2)."""
    mextra = np.zeros((geo.mats.shape[0], 3), np.int64)
    mextra[:, 2] = geo.mats[:, shading.M_TEXTURE] >= 0.0  # textured: the UV planes
    nslots = stables[2].shape[0]
    if not nslots:
        return mextra, 0
    split = (geo.mats[:, shading.M_RECEIVE] != 0.0) & (
        (geo.mmode == shading.FLAT) | (geo.mmode == shading.GOURAUD))
    mextra[split, 1] = 3 * nslots
    return mextra, (3 * nslots if split.any() else 0)


def _precomputed_colors(state: FrameState, geo: Geometry, cull_back: bool, ws: Workspace,
                        stables, mextra: np.ndarray, nextra: int, nthreads: int):
    """Gouraud vertex colors (front, and flipped for back faces when they are drawn), for
    the objects that use them; the rest of the rows stay unset; on a shadow receiver
    split into the unshadowed part and each shadowed light's share (the extra columns
    vext, vextb). (Flat face colors are lit after culling: shading.flat_planes.)"""
    eye = geo.eye
    ortho = bool(eye.orthographic)
    ambient = float(state.ambient)
    nv = geo.pos.shape[0]
    vcol = ws.get("vcol", (nv, 3), np.float64)
    vcolb = vcol if cull_back else ws.get("vcolb", (nv, 3), np.float64)
    fcol = ws.get("fcol", (1, 3), np.float64)  # unused: flat colors are lit after culling
    if nextra:
        vext = ws.get("vext", (nv, nextra), np.float64)
        vextb = vext if cull_back else ws.get("vextb", (nv, nextra), np.float64)
    else:
        vext = vextb = ws.get("vext_none", (1, 1), np.float64)
    if not (geo.mmode == shading.GOURAUD).any():
        return vcol, vcolb, fcol, vext, vextb
    fs = _scratch(ws)
    for k, v0, v1, f0, f1 in geo.spans:
        if geo.mmode[k] == shading.GOURAUD and v1 > v0:
            # chunks of vertices as tasks: on every thread for a large mesh
            threads = nthreads if v1 - v0 >= PARALLEL_MIN else 1
            if mextra[k, 1]:
                tasks.run_on_threads(shading.vertex_colors_split, (
                    geo.pos[v0:v1], geo.nrm[v0:v1], geo.mats[k], ambient, eye.position,
                    eye.back, ortho, geo.lights, vcol[v0:v1], vcolb[v0:v1], vext[v0:v1],
                    vextb[v0:v1], mextra[k, 0], not cull_back, fs, stables,
                    tasks.new_counter()), threads)
                continue
            tasks.run_on_threads(shading.vertex_colors, (
                geo.pos[v0:v1], geo.nrm[v0:v1], geo.mats[k], ambient, eye.position, eye.back,
                ortho, geo.lights, vcol[v0:v1], vcolb[v0:v1], not cull_back, fs,
                tasks.new_counter()), threads)
    return vcol, vcolb, fcol, vext, vextb


def _triangles(geo: Geometry, sw: int, sh: int, S: int, cull_back: bool, vcol, vcolb, fcol,
               nthreads: int, ws: Workspace, ambient: float, stables, mextra: np.ndarray,
               nextra: int, vext, vextb) -> Triangles:
    """Reject, clip, project, cull and set up the frame's faces; bin them to strips."""
    G = raster.guard_band(sw, sh)
    nface = geo.faces.shape[0]
    nstrips = -(-sh // S)
    mkind = np.array([_PLANE_KIND[int(m)] for m in geo.mmode], np.int64)
    uvp = raster.UV_PLANES if mextra[:, 2].any() else 0  # the UV planes come last

    def buffers(cap, keep=0):
        return (ws.get("tflag", (cap,), np.int8, keep), ws.get("tX", (cap, 3), np.int32, keep),
                ws.get("tY", (cap, 3), np.int32, keep),
                ws.get("tzp", (cap, 3), np.float64, keep),
                ws.get("trow", (cap, 2), np.int64, keep),
                ws.get("tpl", (cap, raster.NPLANE + 3 * nextra + uvp), np.float64, keep),
                ws.get("tmat", (cap,), np.int32, keep), ws.get("tsrc", (cap,), np.int32, keep))

    # chunks of faces (the rows; the last row is for the clipped pieces) x strips
    counts = ws.get("counts", (FACE_TASKS_PER_THREAD * nthreads + 1, nstrips), np.int64)
    bufs = buffers(nface)
    moffset = np.ascontiguousarray(geo.mats[:, shading.M_OFFSET])
    threads = 1 if nface < SERIAL_BELOW else nthreads  # in one thread (SERIAL_BELOW)
    tasks.run_on_threads(raster.setup_faces, (
        geo.faces, geo.fmat, mkind, moffset, geo.vx, geo.vy, geo.vz, geo.viw, geo.vcode,
        geo.nrm, vcol, vcolb, fcol, sh, S, cull_back, *bufs, counts, mextra, vext, vextb,
        geo.uvs,
        # None where no row has extra planes / UV planes: compiled without them
        True if mextra[:, 1].any() else None, True if uvp else None,
        tasks.new_counter()), threads)
    todo = np.flatnonzero(bufs[0] == raster.NEEDS_CLIP)
    npieces = 0
    if todo.size:
        bufs = buffers(nface + raster.MAX_PIECES * todo.size, keep=nface)
        npieces = raster.clip_faces(todo, geo.faces, geo.fmat, mkind, moffset, geo.clip,
                                    G, sw, sh, S, cull_back, geo.nrm, vcol, vcolb, fcol,
                                    nface, *bufs, counts, mextra, vext, vextb, geo.uvs)
    else:
        counts[-1] = 0
    ntri = nface + npieces
    starts = ws.get("starts", (nstrips + 1,), np.int64)
    offsets = ws.get("offsets", counts.shape, np.int64)
    total = raster.bin_offsets(counts, starts, offsets)
    bins = ws.get("bins", (max(total, 1),), np.int32)
    tasks.run_on_threads(raster.fill_bins, (bufs[0], bufs[4], nface, ntri, S, offsets, bins,
                                            tasks.new_counter()), threads)
    tflag, tX, tY, tzp, trow, tpl, tmat, tsrc = bufs
    mflat = geo.mmode == shading.FLAT
    if mflat.any():
        eye = geo.eye
        # a task per chunk of shading.CHUNK triangles, on every thread for a large frame
        tasks.run_on_threads(shading.flat_planes, (
            ntri, tflag, tmat, tsrc, mflat, geo.mats, geo.faces, geo.pos, float(ambient),
            eye.position, eye.back, bool(eye.orthographic), geo.lights, tpl, _scratch(ws),
            ws.get("fsel", (_pool(), shading.CHUNK), np.int64), *stables, mextra,
            tasks.new_counter()), 1 if ntri < SERIAL_BELOW else nthreads)
    return Triangles(tflag=tflag, tX=tX, tY=tY, tzp=tzp, trow=trow, tpl=tpl, tmat=tmat,
                     tsrc=tsrc, nface=nface, ntri=ntri, starts=starts, bins=bins,
                     mkind=mkind)


def _lines(geo: Geometry, sw: int, sh: int, aa: int, S: int, nstrips: int, ws: Workspace):
    """Wireframe and hidden-line edges: projected, clipped, binned to strips."""
    ne = geo.edges.shape[0]
    seg = ws.get("seg", (max(ne, 1), 6), np.float64)
    starts = ws.get("lstarts", (nstrips + 1,), np.int64)
    if not ne:
        starts[:] = 0
        return starts, ws.get("lbins", (1,), np.int32), seg
    valid = ws.get("valid", (ne,), np.int8)
    rows = ws.get("lrows", (ne, 2), np.int64)
    project = lines.project_lines_serial if ne < SERIAL_BELOW else lines.project_lines
    project(geo.edges, geo.edraw, geo.clip, raster.guard_band(sw, sh), sw, sh,
            geo.eye.line_pull_w, geo.eye.line_pull_c, seg, valid)
    lines.line_rows(seg, valid, aa, sh, rows)
    span = np.maximum(rows[:, 1] // S - rows[:, 0] // S + 1, 0)
    bins = ws.get("lbins", (max(int(span[rows[:, 0] <= rows[:, 1]].sum()), 1),), np.int32)
    lines.bin_lines(rows, S, nstrips, starts, bins)
    return starts, bins, seg
