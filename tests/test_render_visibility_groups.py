"""visibility._lit_groups, the shadow lookup's first pass: a group of points is marked
lit (2) exactly when the filter boxes of all its points lie in tiles that nobody or
the points' own object drew in, as the point-by-point lookup finds them; a group
marked in shadow (3) changes no point's visibility."""
from __future__ import annotations

import numpy as np
import pytest

from animator.render import visibility as V
from animator.render.raster import TILE_EMPTY, TILE_MIXED, TILE_SHIFT


# texels whose tiles' farthest texel is +inf (as an empty tile's): no group is in
# shadow at once, so _lit_groups marks only the lit ones
_NO_DEPTHS = (np.full(1 << 16, np.inf, np.float32), 0, 1.0, 0.0, 1e-3, 1e-3)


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
        kw = d17 * (1.0 / np.maximum(-Z, d16))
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
    V._lit_groups(n, px, py, pz, out, owners, me, ortho, size, 0, rad, *m, *_NO_DEPTHS)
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
    V._lit_groups(n, px, py, pz, out, owners, 7, True, size, 0, 1.0, *m, *_NO_DEPTHS)
    assert (out == 0.0).all()  # the top right tile is another's: point by point
    owners[nt - 1] = TILE_EMPTY
    V._lit_groups(n, px, py, pz, out, owners, 7, True, size, 0, 1.0, *m, *_NO_DEPTHS)
    assert (out == 2.0).all()


def _cube_table(size: int, near: float):
    """The map table of a point light's cube at the origin (shadows.light_maps' six
    maps, laid out as shadows._prepare does), the eye at the origin too."""
    from animator.render import shadows
    from animator.render.visibility import MAP_WIDTH, MP_OFFSET, MP_ORTHO, MP_PROJ, MP_SIZE, \
        MP_TILES, MP_VIEW

    t = 1.0 / (1.0 - shadows._padding(size, 1.0))
    maps = [shadows.perspective_map(np.zeros(3), fwd, up, t, near, size)
            for fwd, up in shadows.CUBE]
    table = np.zeros((6, MAP_WIDTH))
    tiles = (size >> TILE_SHIFT) ** 2
    for i, m in enumerate(maps):
        table[i, MP_OFFSET], table[i, MP_SIZE], table[i, MP_TILES] = 0, size, i * tiles
        table[i, MP_ORTHO] = 0.0
        table[i, MP_VIEW:MP_VIEW + 12] = m.view[:3].reshape(-1)
        table[i, MP_PROJ:MP_PROJ + 8] = m.params
    return table, tiles


@pytest.mark.parametrize("seed", range(4))
def test_a_cube_groups_points_on_one_face_and_tests_them_on_its_map(seed):
    rng = np.random.default_rng(seed)
    size, rad, me = 64, 1.0, 5
    table, tiles = _cube_table(size, 0.05)
    owners = rng.choice(np.array([TILE_EMPTY, me, 2], np.int32), 6 * tiles,
                        p=[0.7, 0.25, 0.05])
    n = 16 * 12 + seed
    # points in runs around the light, some runs across two faces
    p = np.concatenate([c + np.cumsum(rng.normal(0.0, 0.01, (16, 3)), axis=0)
                        for c in rng.normal(0.0, 1.0, (n // 16 + 1, 3))])[:n]
    px, py, pz = (np.ascontiguousarray(p[:, i], dtype=np.float32) for i in range(3))
    out = np.full(n, 5.0, np.float32)
    V._lit_cube_groups(n, px, py, pz, out, owners, me, table, 0, 0.0, 0.0, 0.0, rad,
                       _NO_DEPTHS[0])
    want = np.zeros(n, np.float32)
    faces = np.array([V._cube_face(float(a), float(b), float(c)) for a, b, c in
                      zip(px, py, pz)])
    for g0 in range(0, n, V.GROUP):
        g = slice(g0, min(g0 + V.GROUP, n))
        if len(set(faces[g])) != 1:
            continue
        f = faces[g0]
        m = tuple(table[f, 3:19])
        mine = _expected(len(faces[g]), px[g], py[g], pz[g],
                         owners[f * tiles:(f + 1) * tiles], me, False, size, rad, m)
        want[g] = mine
    np.testing.assert_array_equal(out, want)
    assert (want == 2.0).any() and (want == 0.0).any()


def _frame_tables(kind: str, softness: float, map_size: int):
    """A ball over a floor under a light of `kind` with shadows (test_render_shadows'
    scene), rendered: its shadow tables, its eye, its floor's material row, and the
    floor's points (relative to the eye) where the pixels' rays meet it."""
    from animator.render import render, shadows
    from test_render_shadows import CAM, LIGHTS, SIZE, floor_points, scene

    got = {}
    prepare = shadows.prepare

    def spy(state, geo, ws):
        got["sh"] = prepare(state, geo, ws)
        got["eye"] = np.asarray(geo.eye.position, np.float64)
        return got["sh"]

    shadows.prepare = spy
    try:
        render(scene(LIGHTS[kind](shadows=True), softness=softness, map_size=map_size))
    finally:
        shadows.prepare = prepare
    p = floor_points(CAM, SIZE).reshape(-1, 3)
    p = p[np.isfinite(p).all(axis=1)] - got["eye"]
    _frame_tables.eye = got["eye"]
    return got["sh"], p.astype(np.float32)


def _blind(table, sdata):
    """The texels with every tile's farthest texel (after each map's texels) +inf."""
    blind = sdata.copy()
    for row in table:  # (a cube's six maps)
        size, offset = int(row[V.MP_SIZE]), int(row[V.MP_OFFSET])
        tiles = ((size + (1 << TILE_SHIFT) - 1) >> TILE_SHIFT) ** 2
        far = blind[offset + size * size:offset + size * size + tiles]
        assert far.size == tiles
        far[:] = np.inf
    assert not np.array_equal(blind, sdata)  # (some tiles were drawn in)
    return blind


def _lookup(sh, texels, p, normal, dif, me):
    """visibility_rows over the points p in chunks of 256 (the last one shorter)."""
    n = p.shape[0]
    px, py, pz = (np.ascontiguousarray(p[:, i]) for i in range(3))
    tables = (sh[0], texels, *sh[2:])
    out = np.zeros(n, np.float32)
    for k0 in range(0, n, 256):
        V.visibility_rows(min(256, n - k0), px[k0:], py[k0:], pz[k0:],
                          *(a[k0:] for a in normal), dif[k0:], dif[k0:], out[k0:], 0,
                          tables, False, me)
    return out


def _marks(kind, sh, p, me):
    """The first pass's marks of the points p (2 lit, 3 in shadow, 0 neither)."""
    table, sdata, slots = sh[0], sh[1], sh[2]
    n = p.shape[0]
    px, py, pz = (np.ascontiguousarray(p[:, i]) for i in range(3))
    marks = np.zeros(n, np.float32)
    size, offset = int(table[0, V.MP_SIZE]), int(table[0, V.MP_OFFSET])
    for k0 in range(0, n, 256):
        m = min(256, n - k0)
        if kind == "point":
            V._lit_cube_groups(m, px[k0:], py[k0:], pz[k0:], marks[k0:], sh[5], me, table,
                               0, *slots[0, V.SL_POS:V.SL_POS + 3], sh[3], sdata)
        else:
            V._lit_groups(m, px[k0:], py[k0:], pz[k0:], marks[k0:], sh[5], me,
                          table[0, V.MP_ORTHO] != 0.0, size, int(table[0, V.MP_TILES]),
                          sh[3], *table[0, 3:19], sdata, offset + size * size,
                          *table[0, 19:23])
    return marks


@pytest.mark.parametrize("map_size", [256, 2048])
@pytest.mark.parametrize("softness", [0.0, 1.0, 2.5])
@pytest.mark.parametrize("kind", ["directional", "spot", "point"])
def test_groups_in_shadow_at_once_change_no_points_visibility(kind, softness, map_size):
    """The floor's visibility under a ball's shadow, point by point, against the same
    lookup with every tile's farthest texel set to +inf (nothing is found in shadow
    without the filter, neither a group nor a point): the same values to the bit, with
    every fifth point's face turned away from the light (lit) and every seventh out of
    its reach (not looked up), in chunks whose last group is short. Taken as the
    ball's points (whose tiles are then their own: lit at once, never in shadow at
    once) the same. With a map of about half a texel a pixel and a small filter, the
    shadow's middle is taken a group at once (a denser map puts a group's boxes over
    more tiles than the test takes, and a tile the ball does not cover whole has an
    empty texel, whose depth is +inf)."""
    sh, p = _frame_tables(kind, softness, map_size)
    p = p[:p.shape[0] // 256 * 256 - 37]  # (a last chunk of 219 points)
    n = p.shape[0]
    up = np.ones(n, np.float32)
    up[::5] = -1.0  # facing away from the light
    normal = [np.zeros(n, np.float32), up, np.zeros(n, np.float32)]
    dif = np.ones(n, np.float32)
    dif[3::7] = 0.0  # out of its reach
    blind = _blind(sh[0], sh[1])
    for me in (-3, 1):  # as the floor's points (-3: asks nothing), as the ball's (row 1)
        out = _lookup(sh, sh[1], p, normal, dif, me)
        want = _lookup(sh, blind, p, normal, dif, me)
        np.testing.assert_array_equal(out.view(np.uint32), want.view(np.uint32))
        assert (out[::5] == 1.0).all() and (out[3::7] == 1.0).all()
        marks = _marks(kind, sh, p, me)
        dark = marks == 3.0
        if me == 1:
            assert not dark.any()  # (its tiles are its own)
            continue
        assert 0.003 < (out == 0.0).mean() < 0.5  # the shadow is there
        assert (out[dark & (up > 0) & (dif > 0)] == 0.0).all()
        if map_size == 256 and softness <= 1.0:  # (a shadow some 35 pixels across)
            assert dark.sum() >= 4 * V.GROUP


@pytest.mark.parametrize("softness", [0.0, 1.0])
@pytest.mark.parametrize("kind", ["directional", "spot", "point"])
def test_groups_on_a_caster_that_may_shadow_itself_keep_every_points_visibility(kind,
                                                                                softness):
    """Points on the ball itself, taken as an object that may shadow itself (me -3: no
    tile is its own), in rows over its surface with its own normals: their groups'
    tiles hold the ball's texels, some a little nearer the light than the points and
    some a little farther, where a bound too bold would find a lit point in shadow.
    The visibility is the same to the bit as without the tiles' farthest texels."""
    from test_render_shadows import CENTER, RADIUS

    sh, _ = _frame_tables(kind, softness, 2048)  # (the ball some 30 tiles across)
    eye = _frame_tables.eye
    lat, lon = np.meshgrid(np.linspace(-1.5, 1.5, 60), np.linspace(-3.1, 3.1, 300),
                           indexing="ij")
    d = np.stack([np.cos(lat) * np.cos(lon), np.sin(lat), np.cos(lat) * np.sin(lon)], -1)
    d = d.reshape(-1, 3)
    p = (CENTER + (RADIUS * 0.999) * d - eye).astype(np.float32)
    normal = [np.ascontiguousarray(d[:, i], dtype=np.float32) for i in range(3)]
    dif = np.ones(p.shape[0], np.float32)
    out = _lookup(sh, sh[1], p, normal, dif, -3)
    want = _lookup(sh, _blind(sh[0], sh[1]), p, normal, dif, -3)
    np.testing.assert_array_equal(out.view(np.uint32), want.view(np.uint32))
    # groups on the side turned from the light are found in shadow at once (and lit
    # point by point: they face away), groups on the lit side are not
    marks = _marks(kind, sh, p, -3)
    assert 0.1 < (marks == 3.0).mean() < 0.9


def test_a_group_over_one_of_its_own_tiles_is_not_found_in_shadow_at_once():
    """A group of points whose boxes lie in four tiles, every texel of them nearer the
    light than the points: in shadow at once (3) while another object drew in all four;
    not (0: point by point) once one of them is the points' own object's alone, where
    the point-by-point lookup finds a point lit at once; lit at once (2) when all four
    are its own."""
    size, me, nt = 256, 7, 256 >> TILE_SHIFT
    n = V.GROUP
    px = np.linspace(-1.0, -0.99, n).astype(np.float32)  # u = (X + 2) 64: 64 .. 64.6
    py = np.zeros(n, np.float32)  # v = (2 - Y) 64 = 128
    pz = np.full(n, -3.0, np.float32)  # depth 1 (-Z) + 0 = 3
    m = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -2.0, 64.0, 2.0, 64.0)
    far = np.zeros(nt * nt, np.float32)  # every tile's farthest texel at depth 0: nearer
    depths = (far, 0, 1.0, 0.0, 1e-3, 1e-3)
    under = [15 * nt + 7, 15 * nt + 8, 16 * nt + 7, 16 * nt + 8]  # tiles (ty, tx)

    def marks(owners):
        out = np.full(n, 5.0, np.float32)
        V._lit_groups(n, px, py, pz, out, owners, me, True, size, 0, 1.0, *m, *depths)
        return set(out.tolist())

    owners = np.full(nt * nt, 3, np.int32)  # another object's, everywhere
    assert marks(owners) == {3.0}
    owners[under[0]] = me
    assert marks(owners) == {0.0}
    owners[under] = me
    assert marks(owners) == {2.0}
    far[:] = np.inf  # (a tile with an empty texel: never in shadow at once)
    owners[:] = 3
    assert marks(owners) == {0.0}


def _face(lx, ly, lz):
    """The cube face a direction looks into, written out: its largest coordinate in
    magnitude (a tie to X, then to Y), +X 0, -X 1, +Y 2, -Y 3, +Z 4, -Z 5."""
    ax, ay, az = abs(lx), abs(ly), abs(lz)
    if ax >= ay and ax >= az:
        return 0 if lx > 0 else 1
    if ay >= az:
        return 2 if ly > 0 else 3
    return 4 if lz > 0 else 5


def test_a_groups_face_count_is_the_cube_faces_each_point_looks_into():
    # _cube_face (selects, for loops that vectorise) and _off_face's count against the
    # choice written out, ties between coordinates, zeros and signs included: small
    # whole numbers
    rng = np.random.default_rng(5)
    for _ in range(400):
        m = int(rng.integers(1, V.GROUP + 1))
        p = rng.integers(-2, 3, (3, m)).astype(np.float32)
        light = rng.integers(-1, 2, 3).astype(np.float64)
        d = p.astype(np.float64) - light[:, None]
        faces = [_face(*d[:, k]) for k in range(m)]
        assert [V._cube_face(*d[:, k]) for k in range(m)] == faces
        for face in range(6):
            got = V._off_face(p[0], p[1], p[2], 0, m, light[0], light[1], light[2], face)
            assert got == sum(f != face for f in faces)
