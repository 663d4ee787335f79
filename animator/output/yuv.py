"""RGB frames -> Y'CbCr 4:2:0 planes (BT.709, TV range): what the H.264 and VP9 encoders take.

Converting here, in a parallel kernel, instead of in ffmpeg's scaler (one thread)
halves the bytes sent down the pipe and takes the conversion off the encoder's
critical path: on the 2-core machine the encoder then keeps up with the renderer.

The arithmetic is the BT.709 matrix in float32, rounded to the nearest code value
(within half a level of exact, as ffmpeg's own conversion is within one):
  Y' = 16 + 219 (Kr R' + Kg G' + Kb B'),  Cb = 128 + 224 (B' - Y) / (2 (1 - Kb)),
  Cr = 128 + 224 (R' - Y) / (2 (1 - Kr)),  Kr = 0.2126, Kb = 0.0722, R', G', B' in [0, 1].
Chroma is taken from the mean R'G'B' of each 2 x 2 block of pixels (sited at the
block's centre); at an odd width or height the last block is the pixels there are,
and the chroma planes are rounded up, as ffmpeg's yuv420p lays them out.
"""
from __future__ import annotations

import threading

import numpy as np
from numba import njit, prange, types

KR, KB = 0.2126, 0.0722
KG = 1.0 - KR - KB


def plane_sizes(width: int, height: int) -> tuple[int, int, int]:
    """(luma bytes, chroma width, chroma height) of a yuv420p frame."""
    return width * height, (width + 1) // 2, (height + 1) // 2


def frame_bytes(width: int, height: int) -> int:
    """Bytes of one yuv420p frame: the Y' plane, then Cb, then Cr."""
    n, cw, ch = plane_sizes(width, height)
    return n + 2 * cw * ch


@njit(cache=True, error_model="numpy", inline="always")
def _luma(r, g, b, kr, kg, kb):
    """Y' of one pixel (8-bit R', G', B') in fixed point, 16 fraction bits: within
    1/2 + 3/65536 of a level of the exact value."""
    return np.uint8((r * kr + g * kg + b * kb + np.int32(16 * 65536 + 32768)) >> 16)


@njit(cache=True, error_model="numpy", inline="always")
def _chroma(r, g, b, n, out, at_u, at_v):
    """Cb, Cr of the mean of n pixels whose R', G', B' sum to r, g, b."""
    inv = np.float32(1.0) / n
    r *= inv
    g *= inv
    b *= inv
    luma = np.float32(KR) * r + np.float32(KG) * g + np.float32(KB) * b
    out[at_u] = np.uint8(np.float32(128.5) + np.float32(224.0 / 255.0 / (2.0 * (1.0 - KB)))
                         * (b - luma))
    out[at_v] = np.uint8(np.float32(128.5) + np.float32(224.0 / 255.0 / (2.0 * (1.0 - KR)))
                         * (r - luma))


@njit(inline="always")
def _rgb(flat, at):
    return np.int32(flat[at]), np.int32(flat[at + np.uint64(1)]), np.int32(flat[at + np.uint64(2)])


@njit(parallel=True, cache=True, error_model="numpy")
def _convert(flat, h, w, out):
    """flat: the frame's bytes, rows of R'G'B' triples. Each 2 x 2 block of pixels is
    read once, for its four Y' and its chroma (reading the rows once for Y' and again
    for chroma took twice as long). Unsigned flat indices: no wraparound tests."""
    cw, ch = (w + 1) // 2, (h + 1) // 2
    u0 = w * h
    v0 = u0 + cw * ch
    # Y' code values per unit of 8-bit R', G', B'
    kr = np.int32(round(65536 * 219.0 / 255.0 * KR))
    kg = np.int32(round(65536 * 219.0 / 255.0 * KG))
    kb = np.int32(round(65536 * 219.0 / 255.0 * KB))
    for j in prange(ch):
        r0 = 2 * j
        r1 = min(r0 + 1, h - 1)  # the last row of an odd height pairs with itself
        p0 = np.uint64(3 * r0 * w)
        p1 = np.uint64(3 * r1 * w)
        y0 = np.uint64(r0 * w)
        y1 = np.uint64(r1 * w)
        uo = np.uint64(u0 + j * cw)
        vo = np.uint64(v0 + j * cw)
        for i in range(np.uint64(w // 2)):
            q = np.uint64(6) * i
            x = np.uint64(2) * i
            # the block's top left, top right, bottom left and bottom right pixels
            ra, ga, ba = _rgb(flat, p0 + q)
            rb, gb, bb = _rgb(flat, p0 + q + np.uint64(3))
            rc, gc, bc = _rgb(flat, p1 + q)
            rd, gd, bd = _rgb(flat, p1 + q + np.uint64(3))
            out[y0 + x] = _luma(ra, ga, ba, kr, kg, kb)
            out[y0 + x + np.uint64(1)] = _luma(rb, gb, bb, kr, kg, kb)
            out[y1 + x] = _luma(rc, gc, bc, kr, kg, kb)
            out[y1 + x + np.uint64(1)] = _luma(rd, gd, bd, kr, kg, kb)
            # a row paired with itself counts twice: the mean is its own
            _chroma(np.float32(ra + rb + rc + rd), np.float32(ga + gb + gc + gd),
                    np.float32(ba + bb + bc + bd), np.float32(4.0), out, uo + i, vo + i)
        if w % 2:  # the last column of an odd width
            x = np.uint64(w - 1)
            ra, ga, ba = _rgb(flat, p0 + np.uint64(3) * x)
            rc, gc, bc = _rgb(flat, p1 + np.uint64(3) * x)
            out[y0 + x] = _luma(ra, ga, ba, kr, kg, kb)
            out[y1 + x] = _luma(rc, gc, bc, kr, kg, kb)
            _chroma(np.float32(ra + rc), np.float32(ga + gc), np.float32(ba + bc),
                    np.float32(2.0), out, uo + np.uint64(cw - 1), vo + np.uint64(cw - 1))


#: _convert's one signature, as to_yuv420 calls it: the frame's bytes, h, w, the planes
_SIGNATURE = (types.Array(types.uint8, 1, "C"), types.int64, types.int64,
              types.Array(types.uint8, 1, "C"))
_prepare_lock = threading.Lock()
_preparing = False


def prepare() -> None:
    """Compile the conversion kernel (or load it from the kernel cache) on a thread of
    its own, once a process. The video writers call it as they open, before the first
    frame is drawn: on the first run after installing it then compiles before the
    renderer's own kernels (numba compiles one kernel at a time), instead of after the
    first frame, when the frames queue behind it. Where the renderer's helper process
    is the longer half of the first run (render/prewarm.py: the lecture storyboard),
    that takes the conversion's 3 s off the first `animator render`; elsewhere it
    moves them before the first frame. Not a daemon thread: a process that ends
    meanwhile (an early error) waits for the compile rather than stop it inside LLVM.
    Where it fails, the first frame compiles it as before."""
    global _preparing
    if not hasattr(_convert, "compile"):  # NUMBA_DISABLE_JIT: a plain function
        return
    with _prepare_lock:
        if _preparing or _convert.signatures:
            return
        _preparing = True
    threading.Thread(target=_compile, name="yuv-compile").start()


def _compile() -> None:
    try:
        _convert.compile(_SIGNATURE)
    except Exception:  # noqa: BLE001 - the first frame compiles it, and says why
        pass


def to_yuv420(frame: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """An (h, w, 3) uint8 R'G'B' frame as one flat uint8 yuv420p frame (into `out`)."""
    h, w = frame.shape[0], frame.shape[1]
    size = frame_bytes(w, h)
    if out is None or out.shape != (size,):
        out = np.empty(size, np.uint8)
    if not frame.flags.c_contiguous:
        frame = np.ascontiguousarray(frame)
    _convert(frame.reshape(-1), h, w, out)
    return out
