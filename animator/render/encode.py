"""From linear intensities to 8-bit values: encoding, tone, and what antialias averages.

`encoding: linear` writes round(255 I); `srgb` applies the exact piecewise sRGB transfer
curve (IEC 61966-2-1) first. `tone: printer` inverts the final 8-bit value. With
antialias N the shading pass averages the N x N linear values of each output pixel and
encodes the mean once (shading.py). Rounding is half up: floor(255 v + 0.5).
"""
from __future__ import annotations

import numpy as np
from numba import njit

LUT_SIZE = 4096  # cells of the sRGB table over [0, 1]


def srgb_encode(linear):
    """The sRGB transfer function (linear light -> encoded), on floats or arrays."""
    x = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def srgb_decode(encoded):
    """The inverse of `srgb_encode`."""
    y = np.clip(np.asarray(encoded, dtype=np.float64), 0.0, 1.0)
    return np.where(y <= 0.04045, y / 12.92, np.power((y + 0.055) / 1.055, 2.4))


def to_8bit(linear, encoding: str = "srgb", tone: str = "radiometric") -> np.ndarray:
    """Reference (numpy) version of what the renderer writes for linear intensities."""
    x = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    if encoding == "srgb":
        x = srgb_encode(x)
    v = np.floor(255.0 * x + 0.5).astype(np.int64)
    if tone == "printer":
        v = 255 - v
    return v.astype(np.uint8)


def _tables() -> tuple[np.ndarray, np.ndarray]:
    """The level at each grid point i / LUT_SIZE, and where each level k + 1 begins:
    where 255 srgb(I) + 0.5 reaches k + 1 (+inf after the last)."""
    thresholds = np.append(srgb_decode((np.arange(255) + 0.5) / 255.0), np.inf)
    grid = np.arange(LUT_SIZE + 1) / LUT_SIZE
    lut = np.searchsorted(thresholds, grid, side="right").astype(np.int64)
    # the grid is fine enough that a cell holds at most one threshold: one comparison
    # finishes the lookup (the narrowest step, on the linear toe, is 1 / (255 * 12.92))
    assert (np.diff(lut) <= 1).all() and np.diff(thresholds[:-1]).min() > 1.0 / LUT_SIZE
    return lut, np.ascontiguousarray(thresholds)


SRGB_LUT, SRGB_THRESHOLDS = _tables()
# per cell of the grid, the threshold encode() compares with (thresholds[lut[cell]]):
# indexed by the cell too, so the two loads of a lookup do not wait on each other
SRGB_CELL_THRESHOLD = np.ascontiguousarray(SRGB_THRESHOLDS[SRGB_LUT])
SRGB_CELL_LEVEL = np.ascontiguousarray(SRGB_LUT.astype(np.int32))


@njit(inline="always")
def encode(v, srgb, lut, thresholds):
    """One linear value -> its 8-bit level (before tone). NaN gives 0."""
    if not v > 0.0:
        return 0
    if v >= 1.0:
        return 255
    if srgb:
        q = lut[np.int64(v * LUT_SIZE)]
        return q + np.int64(v >= thresholds[q])
    return np.int64(v * 255.0 + 0.5)


def _encoded_levels() -> np.ndarray:
    """255 srgb(i / LUT_SIZE) for i = 0 .. LUT_SIZE: the encoded level as a float, which
    dithering adds its offset to before rounding (interpolated linearly between the
    points: within 0.005 of a level everywhere)."""
    return np.ascontiguousarray(255.0 * srgb_encode(np.arange(LUT_SIZE + 1) / LUT_SIZE))


ENCODED_LEVELS = _encoded_levels()


def _bayer(n: int) -> np.ndarray:
    """The n x n ordered-dither (Bayer) index matrix, n a power of 2: 0 .. n^2 - 1."""
    m = np.zeros((1, 1), np.int64)
    while m.shape[0] < n:
        m = np.block([[4 * m, 4 * m + 2], [4 * m + 3, 4 * m + 1]])
    return m


#: render.dither's fixed pattern: the 8 x 8 Bayer matrix as offsets of a level,
#: (b + 1/2) / 64 - 1/2: 64 values evenly spread over (-1/2, 1/2), mean 0, at most
#: 63/128 from 0; pixel (x, y) of every frame takes DITHER[y % 8, x % 8].
DITHER = np.ascontiguousarray((_bayer(8) + 0.5) / 64.0 - 0.5)
