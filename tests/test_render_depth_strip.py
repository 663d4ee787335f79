"""raster.depth_strip, the shadow maps' depth-only pass: the texels it covers are the
main rasterizer's (coverage_count: the same fill rule), each keeps the nearest depth,
and each tile's owner is the one object that came nearest in it (or TILE_MIXED), for
triangles of every width the pass has a path for: narrow (under SMALL columns), of
middle width (under 2 SMALL columns, a few rows and more), wide, and by the map's
right edge; and each tile's farthest texel (shadows._tile_far)."""
from __future__ import annotations

import numpy as np
import pytest

from animator.render import raster, shadows
from animator.render.raster import (
    BACK, FRONT, SMALL, TILE_EMPTY, TILE_MIXED, TILE_SHIFT, coverage_count, snap_screen,
)

W, H = 96, 64


def _triangles(rng, count):
    """Random triangles of every width class, some reaching the right edge."""
    tris = []
    for k in range(count):
        width = [3, SMALL + 3, 2 * SMALL - 1, 30][k % 4]
        height = rng.uniform(2.0, 20.0)
        x = rng.uniform(-2.0, W - width + 2.0) if k % 5 else W - rng.uniform(1.0, width)
        y = rng.uniform(-2.0, H - height + 2.0)
        p = np.array([[x, y], [x + width, y + rng.uniform(0, height)],
                      [x + rng.uniform(0, width), y + height]])
        tris.append(p if k % 3 else p[::-1])  # both windings
    return np.array(tris)


def _draw(X, Y, z, mat):
    """depth_strip over the whole map as one strip; constant depth z[t] per triangle."""
    n = len(X)
    area = (Y[:, 2] - Y[:, 1]) * (X[:, 0] - X[:, 1]) - (X[:, 2] - X[:, 1]) * (Y[:, 0] - Y[:, 1])
    keep = np.flatnonzero(area != 0)
    tflag = np.where(area > 0, FRONT, BACK).astype(np.int8)
    ymin, ymax = Y.min(axis=1), Y.max(axis=1)
    trow = np.stack([np.maximum(-((raster.HALF - ymin) // raster.SUBPIXEL), 0),
                     np.minimum((ymax - raster.HALF) // raster.SUBPIXEL, H - 1)], axis=1)
    tzp = np.zeros((n, 3))
    tzp[:, 0] = z
    depth = np.full((H, W), np.inf, np.float32)
    owner = np.full((H >> TILE_SHIFT, W >> TILE_SHIFT), TILE_EMPTY, np.int32)
    nearer = np.zeros(W, np.uint8)
    raster.depth_strip(0, len(keep), keep.astype(np.int32), X.astype(np.int32),
                       Y.astype(np.int32), tflag, tzp, trow.astype(np.int64),
                       mat.astype(np.int32), 0, H, W, depth, owner, nearer,
                       nearer.view(np.uint64))
    return depth, owner


@pytest.mark.parametrize("seed", range(4))
def test_the_depth_pass_covers_what_the_rasterizer_does_and_keeps_the_nearest(seed):
    rng = np.random.default_rng(seed)
    tris = _triangles(rng, 48)
    X, Y = snap_screen(tris)
    z = rng.permutation(len(tris)).astype(np.float64) + 0.5  # distinct depths
    mat = rng.integers(0, 4, len(tris))
    depth, owner = _draw(X, Y, z, mat)
    # the same, triangle by triangle, from the rasterizer's coverage
    want = np.full((H, W), np.inf, np.float32)
    want_owner = np.full(owner.shape, TILE_EMPTY, np.int32)
    for t in range(len(tris)):
        cov = coverage_count(X[t:t + 1], Y[t:t + 1], W, H, False) > 0
        win = cov & (np.float32(z[t]) < want)
        want[win] = np.float32(z[t])
        tiles = win.reshape(H >> TILE_SHIFT, 1 << TILE_SHIFT, W >> TILE_SHIFT,
                            1 << TILE_SHIFT).any(axis=(1, 3))
        was = want_owner[tiles]
        want_owner[tiles] = np.where((was == TILE_EMPTY) | (was == mat[t]), mat[t], TILE_MIXED)
    np.testing.assert_array_equal(depth, want)
    np.testing.assert_array_equal(owner, want_owner)
    assert np.isfinite(depth[:, -SMALL:]).any()  # the right edge was drawn up to


def test_every_width_class_is_drawn():
    """Each class of _triangles alone covers texels (the test above compares them all)."""
    rng = np.random.default_rng(11)
    tris = _triangles(rng, 8)
    X, Y = snap_screen(tris)
    for k in range(4):
        pick = [k, k + 4]
        depth, _ = _draw(X[pick], Y[pick], np.array([1.0, 2.0]), np.array([0, 0]))
        cov = coverage_count(X[pick], Y[pick], W, H, False) > 0
        assert cov.sum() > 0 and (np.isfinite(depth) == cov).all()


@pytest.mark.parametrize("size", [64, 45])
def test_each_tiles_farthest_texel(size):
    # shadows._tile_far against numpy: the largest depth of each tile, +inf where the
    # tile is empty; a map whose side is not a whole number of tiles keeps partial tiles
    rng = np.random.default_rng(size)
    depth = (rng.random((size, size)) * 4 - 1).astype(np.float32)
    depth[rng.random((size, size)) < 0.005] = np.inf  # texels nothing drew in
    side = 1 << raster.TILE_SHIFT
    tiles = -(-size // side)
    owner = rng.integers(0, 3, (tiles, tiles)).astype(np.int32)
    owner[rng.random((tiles, tiles)) < 0.25] = raster.TILE_EMPTY
    far = np.zeros((tiles, tiles), np.float32)
    shadows._tile_far(0, size, depth, owner, far)
    want = np.full((tiles, tiles), np.inf, np.float32)
    for ty in range(tiles):
        for tx in range(tiles):
            if owner[ty, tx] != raster.TILE_EMPTY:
                want[ty, tx] = depth[ty * side:(ty + 1) * side, tx * side:(tx + 1) * side].max()
    assert np.array_equal(far, want)
    # a strip of rows: only its rows of tiles are written
    part = np.full((tiles, tiles), -7.0, np.float32)
    shadows._tile_far(2 * side, 4 * side, depth, owner, part)
    assert np.array_equal(part[2:4], want[2:4])
    assert (part[:2] == -7.0).all() and (part[4:] == -7.0).all()
