"""visibility._lit_groups, the shadow lookup's first pass: a group of points is marked
lit (2) exactly when the filter boxes of all its points lie in tiles that nobody or
the points' own object drew in, as the point-by-point lookup finds them."""
from __future__ import annotations

import numpy as np
import pytest

from animator.render import visibility as V
from animator.render.raster import TILE_EMPTY, TILE_MIXED, TILE_SHIFT


def _expected(n, px, py, pz, owners, me, ortho, size, rad, m):
    """The groups' marks by the point-by-point formulas, in float64 numpy."""
    w = np.array(m[:12]).reshape(3, 4)
    q = np.stack([px, py, pz, np.ones(n, np.float32)]).astype(np.float64)
    X, Y, Z = w @ q
    d15, d16, d17, d18 = m[12:]
    if ortho:
        u, v, seen = (X - d15) * d16, (d17 - Y) * d18, np.ones(n, bool)
    else:
        seen = -Z > d16
        kw = d17 / np.maximum(-Z, d16)
        u, v = (X * kw + 1.0) * 0.5 * size, (1.0 - Y * kw) * 0.5 * size
    nt = (size + (1 << TILE_SHIFT) - 1) >> TILE_SHIFT
    tiles = owners.reshape(nt, nt)
    out = np.zeros(n, np.float32)
    for g0 in range(0, n, V.GROUP):
        g = slice(g0, min(g0 + V.GROUP, n))
        if not seen[g].all():
            continue
        t = [min(max(int(np.floor(x)) >> TILE_SHIFT, 0), nt - 1) for x in (
            u[g].min() - rad, u[g].max() + rad, v[g].min() - rad, v[g].max() + rad)]
        if (t[1] - t[0] + 1) * (t[3] - t[2] + 1) > 16:
            continue
        who = tiles[t[2]:t[3] + 1, t[0]:t[1] + 1]
        if ((who == TILE_EMPTY) | (who == me)).all():
            out[g] = 2.0
    return out


@pytest.mark.parametrize("ortho", [True, False])
def test_a_group_is_lit_at_once_exactly_where_every_box_lies_in_free_tiles(ortho):
    kinds = set()
    for seed in range(12):
        kinds |= _check(ortho, seed)
    assert kinds == {0.0, 2.0}  # both kinds of group occur


def _check(ortho: bool, seed: int) -> set[float]:
    rng = np.random.default_rng(seed)
    size, rad, me = 256, [0.0, 1.0, 2.5][seed % 3], 7
    nt = size >> TILE_SHIFT
    # tiles: most free (empty or the points' own object), some another's or mixed
    owners = rng.choice(np.array([TILE_EMPTY, me, 3, TILE_MIXED], np.int32), nt * nt,
                        p=[0.6, 0.3, 0.05, 0.05])
    n = 16 * 9 + seed  # a last group shorter than the others, but for seed 0
    # points along a row of pixels: close together, a few jumping elsewhere
    base = rng.uniform(-1.0, 1.0, 3) + np.array([0.0, 0.0, -3.0])
    p = base + np.cumsum(rng.normal(0.0, 0.004, (n, 3)), axis=0)
    jump = rng.random(n) < 0.05
    p[jump] += rng.normal(0.0, 0.5, (jump.sum(), 3))
    px, py, pz = (np.ascontiguousarray(p[:, i], dtype=np.float32) for i in range(3))
    if ortho:  # u = (X + 2) * 64, v = (2 - Y) * 64
        m = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -2.0, 64.0, 2.0, 64.0)
    else:  # a light at the origin looking down -Z, tan of half its field of view 1
        m = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0,
             2.9 if seed % 2 else 0.1, 1.0, 2.0 / size)
    out = np.full(n, 5.0, np.float32)
    V._lit_groups(n, px, py, pz, out, owners, me, ortho, size, 0, rad, *m)
    want = _expected(n, px, py, pz, owners, me, ortho, size, rad, m)
    np.testing.assert_array_equal(out, want, err_msg=f"seed {seed}")
    return set(want.tolist())


def test_points_far_outside_the_map_are_clamped_to_its_edge_tiles():
    """A point a billion texels and more off the map (or beyond int64's range) finds
    the map's edge tiles, as a point just off it does."""
    size, nt = 64, 64 >> TILE_SHIFT
    owners = np.full(nt * nt, TILE_EMPTY, np.int32)
    owners[nt - 1] = 3  # the top row's last tile, another object's
    n = 16
    px = np.full(n, 1e30, np.float32)  # far to the right
    py = np.zeros(n, np.float32)
    pz = np.full(n, -1.0, np.float32)
    m = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 1.0)
    out = np.zeros(n, np.float32)
    V._lit_groups(n, px, py, pz, out, owners, 7, True, size, 0, 1.0, *m)
    assert (out == 0.0).all()  # the top right tile is another's: point by point
    owners[nt - 1] = TILE_EMPTY
    V._lit_groups(n, px, py, pz, out, owners, 7, True, size, 0, 1.0, *m)
    assert (out == 2.0).all()
