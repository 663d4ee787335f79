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

import numpy as np
from numba import njit, prange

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
def _luma_row(rgb, row, out, base, w, a, b, c):
    # fixed point, 16 fraction bits: within 1/2 + 3/65536 of a level of the exact value
    for x in range(w):
        out[base + x] = np.uint8((np.int32(rgb[row, x, 0]) * a + np.int32(rgb[row, x, 1]) * b
                                  + np.int32(rgb[row, x, 2]) * c + np.int32(16 * 65536 + 32768))
                                 >> 16)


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


@njit(parallel=True, cache=True, error_model="numpy")
def _convert(rgb, out):
    h, w = rgb.shape[0], rgb.shape[1]
    cw, ch = (w + 1) // 2, (h + 1) // 2
    u0 = w * h
    v0 = u0 + cw * ch
    # Y' code values per unit of 8-bit R', G', B'
    a = np.int32(round(65536 * 219.0 / 255.0 * KR))
    b = np.int32(round(65536 * 219.0 / 255.0 * KG))
    c = np.int32(round(65536 * 219.0 / 255.0 * KB))
    for j in prange(ch):
        r0 = 2 * j
        r1 = min(r0 + 1, h - 1)
        _luma_row(rgb, r0, out, r0 * w, w, a, b, c)
        if r1 > r0:
            _luma_row(rgb, r1, out, r1 * w, w, a, b, c)
        for i in range(w // 2):
            x = 2 * i
            sr = np.float32(rgb[r0, x, 0]) + np.float32(rgb[r0, x + 1, 0]) \
                + np.float32(rgb[r1, x, 0]) + np.float32(rgb[r1, x + 1, 0])
            sg = np.float32(rgb[r0, x, 1]) + np.float32(rgb[r0, x + 1, 1]) \
                + np.float32(rgb[r1, x, 1]) + np.float32(rgb[r1, x + 1, 1])
            sb = np.float32(rgb[r0, x, 2]) + np.float32(rgb[r0, x + 1, 2]) \
                + np.float32(rgb[r1, x, 2]) + np.float32(rgb[r1, x + 1, 2])
            if r1 == r0:  # the last row of an odd height counted twice
                sr *= np.float32(0.5)
                sg *= np.float32(0.5)
                sb *= np.float32(0.5)
                _chroma(sr, sg, sb, np.float32(2.0), out, u0 + j * cw + i, v0 + j * cw + i)
            else:
                _chroma(sr, sg, sb, np.float32(4.0), out, u0 + j * cw + i, v0 + j * cw + i)
        if w % 2:  # the last column of an odd width
            x = w - 1
            sr = np.float32(rgb[r0, x, 0]) + np.float32(rgb[r1, x, 0])
            sg = np.float32(rgb[r0, x, 1]) + np.float32(rgb[r1, x, 1])
            sb = np.float32(rgb[r0, x, 2]) + np.float32(rgb[r1, x, 2])
            _chroma(sr, sg, sb, np.float32(2.0), out, u0 + j * cw + cw - 1,
                    v0 + j * cw + cw - 1)


def to_yuv420(frame: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """An (h, w, 3) uint8 R'G'B' frame as one flat uint8 yuv420p frame (into `out`)."""
    h, w = frame.shape[0], frame.shape[1]
    size = frame_bytes(w, h)
    if out is None or out.shape != (size,):
        out = np.empty(size, np.uint8)
    _convert(frame, out)
    return out
