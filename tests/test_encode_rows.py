"""The strip pass's row encoders (shading.encode_row, opaque, dithered or not, and
encode_row_alpha) give, pixel by pixel, the levels of the per-value encoders
(shading._level, _dithered) they are passes of, and copy the background outside the
row's drawn columns."""
from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from animator.render import shading
from animator.render.encode import (DITHER, ENCODED_LEVELS, LUT_SIZE, SRGB_CELL_LEVEL,
                                    SRGB_CELL_THRESHOLD)

W = 1031  # odd: not a whole number of dither pattern repeats


@njit
def _levels_one_by_one(src, scale, srgb, printer, dither, oy, xlo, xhi, bg):
    """The row as the per-value encoders make it: background levels outside xlo..xhi."""
    out = np.empty((W, 3), np.uint8)
    for x in range(W):
        d = DITHER[oy % 8, x % 8]
        for c in range(3):
            v = src[c, x] * scale if xlo <= x <= xhi else bg[c]
            if dither:
                q = shading._dithered(v, d, srgb, ENCODED_LEVELS)
            else:
                q = shading._level(v, srgb, SRGB_CELL_LEVEL, SRGB_CELL_THRESHOLD)
            out[x, c] = (255 - q) if printer else q
    return out


def _row(seed: int, dtype=np.float64) -> np.ndarray:
    """Linear values over and beyond [0, 1]: random, the sRGB table's cell edges and
    thresholds, and NaN, infinities, 0 and 1; float64 as the strip pass's rows are
    (the shaded row and the antialias sums), or float32."""
    rng = np.random.default_rng(seed)
    values = np.concatenate([
        rng.uniform(-0.1, 1.1, 3 * W - 60),  # many: a level off by rounding shows
        SRGB_CELL_THRESHOLD[rng.integers(0, LUT_SIZE, 20)],
        rng.integers(0, LUT_SIZE, 20) / LUT_SIZE,
        [np.nan, np.inf, -np.inf, 0.0, 1.0, np.nextafter(1.0, 0.0)] + [0.5] * 14])
    return rng.permutation(values).astype(dtype).reshape(3, W)


@pytest.mark.parametrize("dither", [False, True])
@pytest.mark.parametrize("srgb", [True, False])
@pytest.mark.parametrize("printer", [False, True])
@pytest.mark.parametrize("scale", [1.0, 0.25])
@pytest.mark.parametrize("xlo, xhi", [(0, W - 1), (13, 700), (40, 40), (50, 49),
                                      (900, W + 40)])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_row_encoders_give_the_per_value_levels(dither, srgb, printer, scale, xlo, xhi, dtype):
    bg = np.array([0.2, 0.5, 0.9])
    # the background rows and pattern rows as strips.draw_strips makes them: one
    # background row and no pattern columns where the frame is not dithered
    bgrows = np.stack([_levels_one_by_one(_row(0), scale, srgb, printer, dither, r, W, -1,
                                          bg).reshape(-1) for r in range(8 if dither else 1)])
    drows = np.ascontiguousarray(np.tile(DITHER, (1, (W + 7) // 8))[:, :W if dither else 0])
    scratch = (np.full((3, W), 7, np.uint8), np.full(W, -5, np.int32), np.full(W, np.nan))
    for oy in range(1, 9):  # every row of the dither pattern
        src = _row(oy + xlo + 7 * xhi, dtype)
        want = _levels_one_by_one(src, scale, srgb, printer, dither, oy, xlo, xhi, bg)
        out = np.zeros((10, W, 3), np.uint8)
        shading.encode_row(out, oy, xlo, xhi, src, scale, srgb, printer, SRGB_CELL_LEVEL,
                           SRGB_CELL_THRESHOLD, bgrows, dither, ENCODED_LEVELS, drows,
                           *scratch)
        np.testing.assert_array_equal(out[oy], want)
        assert not out[oy - 1].any() and not out[oy + 1].any()  # no other row written


@njit
def _alpha_one_by_one(src, scale, cov, srgb, printer, dither, oy, xlo, xhi, bg):
    """A transparent row as the per-value encoders make it: inside xlo..xhi the mean of
    the covered samples (src / cov) and alpha round(255 cov scale), outside the
    background with alpha 0."""
    out = np.empty((W, 4), np.uint8)
    for x in range(W):
        inside = xlo <= x <= xhi
        d = DITHER[oy % 8, x % 8]
        c = cov[x] if inside else 0.0
        inv = 1.0 / c if c > 0.0 else 0.0
        for ch in range(3):
            v = src[ch, x] * inv if inside else bg[ch]
            if dither:
                q = shading._dithered(v, d, srgb, ENCODED_LEVELS)
            else:
                q = shading._level(v, srgb, SRGB_CELL_LEVEL, SRGB_CELL_THRESHOLD)
            out[x, ch] = (255 - q) if printer else q
        out[x, 3] = np.int32(c * scale * 255.0 + 0.5)
    return out


@pytest.mark.parametrize("dither", [False, True])
@pytest.mark.parametrize("srgb", [True, False])
@pytest.mark.parametrize("printer", [False, True])
@pytest.mark.parametrize("scale", [1.0, 0.25])
@pytest.mark.parametrize("xlo, xhi", [(0, W - 1), (13, 700), (50, 49), (900, W + 40)])
def test_the_transparent_row_encoder_gives_the_per_value_levels(dither, srgb, printer, scale,
                                                                xlo, xhi):
    bg = np.zeros(3)  # a transparent frame's (frame.draw)
    rng = np.random.default_rng(xlo + xhi)
    bgrows = np.stack([_alpha_one_by_one(_row(0), scale, np.zeros(W), srgb, printer, dither,
                                         r, W, -1, bg).reshape(-1)
                       for r in range(8 if dither else 1)])
    # as strips.draw_strips makes it: no columns where the frame is not dithered
    drows = np.ascontiguousarray(np.tile(DITHER, (1, (W + 7) // 8))[:, :W if dither else 0])
    scratch = (np.full((4, W), 7, np.uint8), np.full(W, -5, np.int32), np.full(W, np.nan),
               np.full(W, np.nan))
    for oy in range(1, 9):
        # sums of samples: covered counts 0 .. 1 / scale, the colors' sums up to that
        cov = rng.integers(0, int(round(1 / scale)) + 1, W).astype(np.float64)
        src = _row(oy + xlo) * np.maximum(cov, 1.0)
        want = _alpha_one_by_one(src, scale, cov, srgb, printer, dither, oy, xlo, xhi, bg)
        out = np.zeros((10, W, 4), np.uint8)
        shading.encode_row_alpha(out, oy, xlo, xhi, src, scale, cov, srgb, printer,
                                 SRGB_CELL_LEVEL, SRGB_CELL_THRESHOLD, bgrows, dither,
                                 ENCODED_LEVELS, drows, *scratch)
        np.testing.assert_array_equal(out[oy], want)
        assert not out[oy - 1].any() and not out[oy + 1].any()
