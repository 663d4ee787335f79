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
#: Cb and Cr code values per unit of 8-bit B' - Y', R' - Y' (float32, as the kernel computes)
_CU = np.float32(224.0 / 255.0 / (2.0 * (1.0 - KB)))
_CV = np.float32(224.0 / 255.0 / (2.0 * (1.0 - KR)))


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
def _cbcr(r, g, b, n):
    """(Cb, Cr) of the mean of n pixels whose R', G', B' sum to r, g, b."""
    inv = np.float32(1.0) / n
    r *= inv
    g *= inv
    b *= inv
    luma = np.float32(KR) * r + np.float32(KG) * g + np.float32(KB) * b
    return (np.uint8(np.float32(128.5) + _CU * (b - luma)),
            np.uint8(np.float32(128.5) + _CV * (r - luma)))


@njit(inline="always")
def _luma_row(flat, at, to, w, kr, kg, kb, out):
    """Y' of the w pixels of the row whose R'G'B' triples start at flat[at], into out
    from `to` on: a loop of plain loads and integer arithmetic that LLVM vectorises."""
    for x in range(np.uint64(w)):
        q = at + np.uint64(3) * x
        out[to + x] = _luma(np.int32(flat[q]), np.int32(flat[q + np.uint64(1)]),
                            np.int32(flat[q + np.uint64(2)]), kr, kg, kb)


@njit(parallel=True, cache=True, error_model="numpy")
def _convert(flat, h, w, out):
    """flat: the frame's bytes, rows of R'G'B' triples. Per pair of rows, a loop over
    each row for Y' and one over the pair's 2 x 2 blocks for chroma: each a straight
    run of loads and arithmetic that LLVM vectorises (one loop reading each block once
    for its four Y' and its chroma, with four scattered stores, did not vectorise and
    took three times as long: 1.36 against 0.45 ms a 1280 x 720 frame on one thread,
    1.15-1.24 against 0.36-0.40 ms on two).
    Unsigned flat indices: no wraparound tests."""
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
        _luma_row(flat, p0, np.uint64(r0 * w), w, kr, kg, kb, out)
        if r1 != r0:
            _luma_row(flat, p1, np.uint64(r1 * w), w, kr, kg, kb, out)
        uo = np.uint64(u0 + j * cw)
        vo = np.uint64(v0 + j * cw)
        for i in range(np.uint64(w // 2)):
            a = p0 + np.uint64(6) * i
            c = p1 + np.uint64(6) * i
            # a row paired with itself counts twice: the mean is its own. The loads and
            # stores are here, not in a helper called per block (an array handed to a
            # helper, even an inlined one, costs reference-count calls at each call:
            # _luma_row is called once a row; _cbcr takes numbers only), and their
            # offsets are literals in the loop (a name bound outside the prange reaches
            # the loop as an argument, its value unknown to LLVM): either stops the
            # vectoriser
            cb, cr = _cbcr(
                np.float32(np.int32(flat[a]) + np.int32(flat[a + np.uint64(3)])
                           + np.int32(flat[c]) + np.int32(flat[c + np.uint64(3)])),
                np.float32(np.int32(flat[a + np.uint64(1)]) + np.int32(flat[a + np.uint64(4)])
                           + np.int32(flat[c + np.uint64(1)]) + np.int32(flat[c + np.uint64(4)])),
                np.float32(np.int32(flat[a + np.uint64(2)]) + np.int32(flat[a + np.uint64(5)])
                           + np.int32(flat[c + np.uint64(2)]) + np.int32(flat[c + np.uint64(5)])),
                np.float32(4.0))
            out[uo + i] = cb
            out[vo + i] = cr
        if w % 2:  # the last column of an odd width
            a = p0 + np.uint64(3 * (w - 1))
            c = p1 + np.uint64(3 * (w - 1))
            cb, cr = _cbcr(np.float32(np.int32(flat[a]) + np.int32(flat[c])),
                           np.float32(np.int32(flat[a + np.uint64(1)]) + np.int32(flat[c + np.uint64(1)])),
                           np.float32(np.int32(flat[a + np.uint64(2)]) + np.int32(flat[c + np.uint64(2)])),
                           np.float32(2.0))
            out[uo + np.uint64(cw - 1)] = cb
            out[vo + np.uint64(cw - 1)] = cr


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
