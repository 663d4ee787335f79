"""The fused per-strip pass: raster, lines, shading and encoding, one strip at a time.

The screen (supersampled) is cut into strips of raster.strip_rows(aa) rows, each a task
taken by whichever thread is free (tasks.run_on_threads, tasks.fetch_add) and drawn
into that thread's buffers, so threads never share a pixel and the buffers stay in the
thread's cache: draw the strip's raster triangles
(raster.raster_strip) then its line segments (lines.line_strip) in drawing order, shade
the visible pixels (shading.shade_row, called by address: row_shader.py), average
each antialias block and encode it
into the output rows (shading.encode_row); then clear what was drawn. With `export`,
the strip's depth and ids are also copied to full-frame arrays (render_buffers).

In linear mode (frame.draw's `linear`) the rows are not encoded: each output row's
linear values are written to (or added to) a float64 frame instead (linear_row), and
encode_frame later encodes such a frame, or the mean of several, with the same
per-value encoders (shading._level, shading._dithered) and dither pattern. Motion blur
(animator.blur) sums its sub-frames so.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from animator.render.borrowed import borrow, keep
from animator.render.callee import callee
from animator.render.lines import line_strip
from animator.render.raster import raster_strip
from animator.render.shading import (_columns, _dithered, _level, encode_row,
                                     encode_row_alpha)
from animator.render.tasks import fetch_add

_OPTS = dict(cache=True, error_model="numpy")


@callee(**_OPTS)
def linear_row(lin, add, oy, xlo, xhi, src, scale, cov, bgl):
    """lin[oy] = (add: +=) the linear values the encoders would take for output row oy:
    src * scale inside xlo..xhi, bgl (the background) outside. With 4 channels (a
    transparent frame, background black) the colors are premultiplied by alpha, src *
    scale, and channel 3 is the alpha, cov * scale (covered samples / antialias^2); 0
    outside. (The branch on `add` is the same for the whole row: it is hoisted.)"""
    o = lin[oy]
    width = o.shape[0]
    a, b = _columns(xlo, xhi, width)
    if o.shape[1] == 4:
        for x in range(width):
            inside = x >= a and x < b
            for c in range(3):
                v = src[c, x] * scale if inside else 0.0
                o[x, c] = o[x, c] + v if add else v
            v = cov[x] * scale if inside else 0.0
            o[x, 3] = o[x, 3] + v if add else v
        return
    b0, b1, b2 = bgl[0], bgl[1], bgl[2]
    for x in range(a):
        o[x, 0] = o[x, 0] + b0 if add else b0
        o[x, 1] = o[x, 1] + b1 if add else b1
        o[x, 2] = o[x, 2] + b2 if add else b2
    for x in range(b, width):
        o[x, 0] = o[x, 0] + b0 if add else b0
        o[x, 1] = o[x, 1] + b1 if add else b1
        o[x, 2] = o[x, 2] + b2 if add else b2
    for x in range(a, b):
        r = src[0, x] * scale
        g = src[1, x] * scale
        bl = src[2, x] * scale
        o[x, 0] = o[x, 0] + r if add else r
        o[x, 1] = o[x, 1] + g if add else g
        o[x, 2] = o[x, 2] + bl if add else bl


@njit(parallel=True, **_OPTS)
def encode_frame(lin, count, srgb, printer, lut, thresholds, dither, etab, dpat, out):
    """out = the 8-bit frame of lin / count (lin: a linear_row frame, or the sum of
    count of them), encoded as draw_strips encodes its rows: opaque, each value by
    shading._level (or _dithered with dpat[y % P, x % P], P = dpat's size, a power of
    two, when dither); with 4 channels, the straight color (premultiplied sum / alpha
    sum, 0 where no alpha) and the alpha round(255 alpha), as encode_row_alpha. Then
    `printer` inverts the levels. count 1 gives draw_strips' own bytes."""
    h = lin.shape[0]
    mask = dpat.shape[0] - 1
    # dividing by a power of two is multiplying by its inverse, exactly (and faster)
    whole = np.int64(count)
    exact = whole >= 1 and whole == count and (whole & (whole - 1)) == 0
    for y in prange(h):
        if lin.shape[2] == 4:
            _encode_alpha_row(out[y], lin[y], count, srgb, printer, lut, thresholds, dither,
                              etab, dpat[y & mask], mask)
        else:
            _encode_opaque_row(out[y], lin[y], count, exact, srgb, printer, lut, thresholds,
                               dither, etab, dpat[y & mask], mask)


@callee(**_OPTS)
def _encode_opaque_row(o, src, count, exact, srgb, printer, lut, thresholds, dither, etab,
                       drow, mask):
    """One opaque row of encode_frame (its branches are the same for the whole row:
    `exact`, count a power of two, multiplies by 1 / count, the same value as the
    division and cheaper)."""
    flip = 255 if printer else 0
    inv = 1.0 / count
    for x in range(o.shape[0]):
        d = drow[x & mask]
        for c in range(3):
            v = src[x, c] * inv if exact else src[x, c] / count
            if dither:
                q = _dithered(v, d, srgb, etab)
            else:
                q = _level(v, srgb, lut, thresholds)
            o[x, c] = q ^ flip


@callee(**_OPTS)
def _encode_alpha_row(o, src, count, srgb, printer, lut, thresholds, dither, etab, drow,
                      mask):
    """One transparent row of encode_frame (4 channels, the colors premultiplied)."""
    flip = 255 if printer else 0
    for x in range(o.shape[0]):
        d = drow[x & mask]
        a = src[x, 3]
        scale = 1.0 / a if a > 0.0 else 0.0
        o[x, 3] = np.int32((a / count) * 255.0 + 0.5)
        for c in range(3):
            v = src[x, c] * scale
            if dither:
                q = _dithered(v, d, srgb, etab)
            else:
                q = _level(v, srgb, lut, thresholds)
            o[x, c] = q ^ flip


@callee(**_OPTS)
def _clear(width, depth, ids, mc, ext):
    for ly in range(depth.shape[0]):
        for x in range(width):
            u = np.uint64(x)
            depth[ly, u] = 1.0
            ids[ly, u] = -1
            mc[ly, u] = -1
        ext[ly, 0] = width
        ext[ly, 1] = -1


@njit(nogil=True, **_OPTS)
def draw_strips(shade, aa, S, starts, bins, tX, tY, tflag, tzp, trow, tpl, tmat, tsrc,
                mcode, mplanes, mextra, lstarts, lbins, seg, ecol, faces, pos, bg, linecol,
                mats, ortho, back, dray, unproj, ambient, has_point, eye, lights, smaps, sdata,
                slots, soft, tnrm, owners, mself, tex, ttab, tlev, shon, txon, pton, fgon, opon, aon,
                lon, lnon,
                srgb, printer, lut, thresholds, dither, etab, dpat, lframe, lmode, zbuf, ibuf,
                cbuf, abuf, ebuf,
                rowbuf, acc, fs, out, export, depth_full, ids_full, upto, counter, t):
    """Draw, shade and encode the strips this thread takes: tasks.run_on_threads runs it
    on every thread at once, and each call takes the next strip from `counter`
    (tasks.fetch_add) until none is left, drawing into buffer set t of zbuf .. fs.
    out is (H, W, 3) uint8, the raster aa times, or (H, W, 4) for straight alpha from
    coverage (shading.encode_row_alpha; then bg is black).
    upto < 3 stops each strip early, for benchmarks (frame.draw). mats, lights: the
    material and light tables (shading.MATERIAL_COLUMNS, LIGHT_COLUMNS); smaps, sdata,
    slots, soft, tnrm, owners, mself: the shadow tables (visibility.py); mextra: the extra planes of
    each material row (raster.py); tex, ttab, tlev: the textures (sampling.py); shon, txon,
    pton, fgon: None where the frame has no shadow maps / no textures / no point or spot
    light / no flat or gouraud material in the frame or its storyboard, else True
    (their types pick what is compiled: shading.shade_row); opon, aon, lon: True for an
    opaque frame / a transparent one / linear rows (lmode > 0), None for the other two:
    the row writer compiled (encode_row, encode_row_alpha, linear_row) is the one whose
    switch is True (numba drops a branch `if SWITCH is not None` where it is None, and
    keeps one whose switch is a boolean: each writer has a switch of its own);
    lnon: None for a frame without line segments, whose pass leaves them out;
    dither,
    etab, dpat: add dpat's offsets before rounding (encode.DITHER, ENCODED_LEVELS);
    lmode 1 / 2: write / add the linear rows to lframe ((H, W, 3 or 4) float64, linear_row)
    instead of encoding them to out (whose shape still sets the frame's); lmode 0: out;
    acc: (threads, 4, W), the fourth row the covered samples (alpha). shade: the row
    shader, shading.shade_row as a function value (row_shader.for_args: compiled apart,
    for the types these arguments give it).

    A serial kernel, run on every thread at once (compiled nogil), not a parallel loop:
    numba compiles a parallel loop's body as a function of its own and optimises the
    whole tree of kernels under it once more, a fifth of the first run's compile
    (tasks.py)."""
    nstrips = starts.shape[0] - 1
    width = out.shape[1] * aa
    norm = 1.0 / (aa * aa)
    # the background's linear values, as the encoder of this frame takes them (averaged
    # as a block of aa x aa samples where it is neither dithered nor transparent)
    bgl = np.empty(3)
    for c in range(3):
        v = 0.0
        for i in range(aa * aa):
            v += bg[c]
        bgl[c] = bg[c] if dither or out.shape[2] == 4 else v * norm
    # and its 8-bit levels, as the encoders make them: one color, so P x P levels where
    # dithered (else one row), laid out as whole output rows (pattern row r: bgrows[r];
    # alpha 0) that the encoders copy outside the drawn columns
    period = dpat.shape[0]
    C = out.shape[2]
    bgrows = np.zeros((period if dither else 1, C * out.shape[1]), np.uint8)
    for r in range(bgrows.shape[0]):
        for k in range(period):
            for c in range(3):
                q = (_dithered(bgl[c], dpat[r, k], srgb, etab) if dither
                     else _level(bgl[c], srgb, lut, thresholds))
                q = 255 - q if printer else q
                for x in range(k, out.shape[1], period):
                    bgrows[r, C * x + c] = q
    # the dither pattern along whole rows, and the encoders' scratch rows: made once a
    # call, per thread
    drows = np.empty((period, out.shape[1] if dither else 0))
    for r in range(drows.shape[0]):
        for x in range(drows.shape[1]):
            drows[r, x] = dpat[r, x & (period - 1)]
    levels = np.empty((4, out.shape[1]), np.uint8)
    cell = np.empty(out.shape[1], np.int32)
    value = np.empty(out.shape[1])
    weight = np.empty(out.shape[1] if out.shape[2] == 4 else 0)
    # this thread's strip buffers start clean; after each strip only what it drew is
    # cleared
    _clear(width, zbuf[t], ibuf[t], cbuf[t], ebuf[t])
    # every argument array borrowed: the helpers called per chunk of pixels count no
    # references (borrowed.py). bgl, bgrows, drows and the scratch rows, made here, too:
    # the tuple `owned` holds them to the end of the call (keep), so their borrowed
    # copies stay valid; counted, they cost encode_row and its level runs two atomic
    # updates an array a call, several times a row (7 % of the sphere's frame on one
    # thread, perf)
    b = borrow
    owned = (bgl, bgrows, drows, levels, cell, value, weight)
    bgl, bgrows, drows, levels = b(bgl), b(bgrows), b(drows), b(levels)
    cell, value, weight = b(cell), b(value), b(weight)
    starts, bins, tX, tY, tflag = b(starts), b(bins), b(tX), b(tY), b(tflag)
    tzp, trow, tpl, tmat, tsrc = b(tzp), b(trow), b(tpl), b(tmat), b(tsrc)
    mcode, mplanes, mextra = b(mcode), b(mplanes), b(mextra)
    lstarts, lbins, seg, ecol = b(lstarts), b(lbins), b(seg), b(ecol)
    faces, pos, bg, linecol, mats, lights = b(faces), b(pos), b(bg), b(linecol), b(mats), \
        b(lights)
    # what the row shader takes as tuples
    view = (ortho, b(back), b(dray), b(unproj), ambient, has_point, b(eye))
    sh = (b(smaps), b(sdata), b(slots), b(soft), b(tnrm), b(owners), b(mself))
    tx = (b(tex), b(ttab), b(tlev))
    lut, thresholds, etab, dpat, lframe = b(lut), b(thresholds), b(etab), b(dpat), b(lframe)
    # this thread's buffers
    depth, ids, mc, att = b(zbuf[t]), b(ibuf[t]), b(cbuf[t]), b(abuf[t])
    ext, row, sums, scratch = b(ebuf[t]), b(rowbuf[t]), b(acc[t]), b(fs[t])
    out, depth_full, ids_full = b(out), b(depth_full), b(ids_full)
    alpha = out.shape[2] == 4
    # an opaque frame's rows: encode_row; a transparent one's: encode_row_alpha
    cov = sums[3]  # covered samples per output pixel (alpha)
    height = out.shape[0] * aa
    # strip by strip: raster, lines, shade (`shade`, the row shader), encode, clear
    while True:
        s = fetch_add(counter)
        if s >= nstrips:
            break
        ys0 = s * S
        ys1 = min(ys0 + S, height)
        raster_strip(starts[s], starts[s + 1], bins, tmat, mcode, mplanes, tX, tY, tflag, tzp,
                     trow, tpl, ys0, ys1, width, depth, ids, mc, att, ext, mextra)
        if lnon is not None:  # (a frame without lines: dropped, not compiled)
            for k in range(lstarts[s], lstarts[s + 1]):
                line_strip(lbins[k], seg, ecol, aa, ys0, ys1, width, height, depth, ids, mc,
                           ext)
        for oy in range(ys0 // aa, ys1 // aa if upto > 1 else ys0 // aa):
            # the output columns something was drawn in
            lo = width
            hi = -1
            for j in range(aa):
                ly = np.uint64(oy * aa + j - ys0)
                lo = min(lo, ext[ly, 0])
                hi = max(hi, ext[ly, 1])
            olo = lo // aa
            ohi = hi // aa if hi >= 0 else -1
            if aa == 1:
                if ohi >= olo:
                    shade(oy, oy - ys0, olo, ohi, ids, mc, att, tpl, depth, row, scratch, bg,
                          linecol, tflag, tsrc, faces, pos, mats, view, lights, sh, mextra, tx,
                          shon, txon, pton, fgon)
                    if alpha:
                        ly = np.uint64(oy - ys0)
                        for x in range(olo, ohi + 1):
                            cov[np.uint64(x)] = 1.0 if mc[ly, np.uint64(x)] != -1 else 0.0
            else:
                if ohi >= olo:
                    u0 = np.uint64(olo)
                    n = np.uint64(ohi - olo + 1)
                    for c in range(4 if alpha else 3):
                        for k in range(n):
                            sums[c, u0 + k] = 0.0
                    for j in range(aa):
                        py = oy * aa + j
                        shade(py, py - ys0, olo * aa, ohi * aa + aa - 1, ids, mc, att, tpl, depth,
                              row, scratch, bg, linecol, tflag, tsrc, faces, pos, mats, view,
                              lights, sh, mextra, tx, shon, txon, pton, fgon)
                        for c in range(3):
                            for k in range(n):
                                x = u0 + k
                                for i in range(aa):
                                    sums[c, x] += row[c, x * np.uint64(aa) + np.uint64(i)]
                        if alpha:
                            ly = np.uint64(py - ys0)
                            for k in range(n):
                                x = u0 + k
                                for i in range(aa):
                                    if mc[ly, x * np.uint64(aa) + np.uint64(i)] != -1:
                                        cov[x] += 1.0
            if upto > 2:
                # the row writer of this kind of frame (the others' branches are dropped:
                # their switches are None), from the shaded row itself (aa 1: norm is 1)
                # or the sums of its aa x aa samples
                src = row if aa == 1 else sums
                if lon is not None:
                    linear_row(lframe, lmode == 2, oy, olo, ohi, src, norm, cov, bgl)
                if aon is not None:
                    encode_row_alpha(out, oy, olo, ohi, src, norm, cov, srgb, printer, lut,
                                     thresholds, bgrows, dither, etab, drows, levels, cell,
                                     value, weight)
                if opon is not None:
                    encode_row(out, oy, olo, ohi, src, norm, srgb, printer, lut, thresholds,
                               bgrows, dither, etab, drows, levels, cell, value)
        # (unsigned indices here and above: no wraparound test, so the loops store and load
        # contiguously instead of scattering and gathering)
        if export:
            for ly in range(ys1 - ys0):
                for x in range(width):
                    u = np.uint64(x)
                    depth_full[ys0 + ly, u] = depth[ly, u]
                    ids_full[ys0 + ly, u] = ids[ly, u]
        for ly in range(ys1 - ys0):
            if ext[ly, 1] >= ext[ly, 0]:
                u0 = np.uint64(ext[ly, 0])
                for k in range(np.uint64(ext[ly, 1] - ext[ly, 0] + 1)):
                    u = u0 + k
                    depth[ly, u] = 1.0
                    ids[ly, u] = -1
                    mc[ly, u] = -1
            ext[ly, 0] = width
            ext[ly, 1] = -1
    keep(owned)
