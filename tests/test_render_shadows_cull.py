"""The shadow pass's culling of closed casters (shadows._closed_orientation, _cull_rows),
its drawing order (_nearest_first), the views and boxes its maps are fitted with, and
what it works out (and does not) for a deformed, morphed object."""
import dataclasses

import numpy as np
import pytest
import trimesh

from animator.render import shadows


def test_a_closed_mesh_is_told_by_its_winding():
    ball = trimesh.creation.icosphere(subdivisions=1)
    v, f = np.asarray(ball.vertices), np.asarray(ball.faces, np.int64)
    assert shadows._closed_orientation(v, f) == 1
    assert shadows._closed_orientation(v, f[:, ::-1].copy()) == -1


def test_open_or_inconsistent_meshes_keep_both_sides():
    ball = trimesh.creation.icosphere(subdivisions=1)
    v, f = np.asarray(ball.vertices), np.asarray(ball.faces, np.int64)
    assert shadows._closed_orientation(v, f[1:]) == 0  # a hole
    flipped = f.copy()
    flipped[0] = flipped[0, ::-1]
    assert shadows._closed_orientation(v, flipped) == 0  # one face wound the other way
    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    assert shadows._closed_orientation(quad, np.array([[0, 1, 2], [0, 2, 3]])) == 0
    # a seam: the same corner as two vertices, so the edges along it do not pair up
    seam = np.vstack([v, v[:1]])
    g = f.copy()
    first = int(np.flatnonzero((g == 0).any(axis=1))[0])  # one face around vertex 0
    g[first][g[first] == 0] = len(v)
    assert shadows._closed_orientation(seam, g) == 0


def test_no_culling_for_a_light_inside_a_casters_box():
    m = shadows.perspective_map((0.0, 0.0, 0.0), (0.0, 0.0, -1.0), None, 1.0, 0.01, 64)
    boxes = np.array([[[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]],   # around the light
                      [[-1.0, -1.0, -5.0], [1.0, 1.0, -3.0]]])  # before it
    mcull = shadows._cull_rows(m, 3, np.array([1, -1]), [0, 2], boxes)
    assert mcull.tolist() == [0, 0, -1]


def test_casters_are_drawn_by_their_far_end():
    # a spot above a grid of balls before a wide backdrop: the backdrop's center is
    # nearer the light than a corner ball's, its far end is not
    m = shadows.perspective_map((2.0, 3.0, 9.0), (-2.0, -3.0, -10.2), None, 0.7, 1.0, 256)
    boxes = np.array([[[-7.0, -7.0, -1.2], [7.0, 7.0, -1.2]],
                      [[-4.9, -4.9, -0.4], [-4.1, -4.1, 0.4]]])
    assert shadows._nearest_first(m, boxes).tolist() == [1, 0]


@pytest.mark.parametrize("forward, up", [
    ((0.3, -1.0, 0.2), None), ((0.0, -5.0, 0.0), None), ((0.0, 2.0, 0.0), None),
    ((1e-5, 3e-6, -2e-5), None), ((1.0, 0.0, 0.0), (1.0, 0.0, 0.0)), ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
])
def test_a_maps_view_basis_is_orthonormal_right_handed_and_looks_along_forward(forward, up):
    rot = shadows._basis(np.array(forward), None if up is None else np.array(up))
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rot) == pytest.approx(1.0)
    f = np.array(forward) / np.linalg.norm(forward)
    np.testing.assert_allclose(rot[2], -f, atol=1e-12)  # the view looks down -Z
    if up is not None and np.linalg.norm(np.cross(f, up)) > 1e-6:
        assert rot[1] @ np.array(up) > 0.0  # the hint's side is up


def test_box_corners_are_every_combination_of_the_ends():
    boxes = np.array([[[0.0, 1.0, 2.0], [10.0, 11.0, 12.0]], [[-1.0, -2.0, -3.0], [1.0, 2.0, 3.0]]])
    c = shadows._corners(boxes).reshape(8, 2, 3)
    for i in range(8):
        for b in range(2):
            want = [boxes[b, (i >> k) & 1, k] for k in range(3)]
            assert c[i, b].tolist() == want


def _state(v, f, deformed):
    """An ObjectState of mesh (v, f) for the shadow pass's per-mesh questions."""
    from builders import material, obj
    o = obj(trimesh.Trimesh(v, f, process=False), material("phong"))
    return dataclasses.replace(o, deformed=deformed)


def test_a_deformed_object_is_a_caster_that_may_shadow_itself(monkeypatch):
    # its vertices are new every frame its morph weights move: no convex hull, no plane
    # fitted (each would be paid every frame), whatever its shape
    def refused(*_):
        raise AssertionError("worked out for a deformed object")

    monkeypatch.setattr(shadows, "_convex_or_flat", refused)
    monkeypatch.setattr(shadows, "_flat_plane", refused)
    ball = trimesh.creation.icosphere(subdivisions=2)
    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    for v, f in ((ball.vertices, ball.faces), (quad, np.array([[0, 1, 2], [0, 2, 3]]))):
        o = _state(np.array(v, float), np.asarray(f), deformed=True)
        assert shadows._self_safe(o) is False
        assert shadows._world_plane(o) is None


def test_a_deformed_objects_closed_side_is_its_volumes_sign_every_frame():
    # closed and consistently wound: from its faces, once; which side faces out: from
    # the frame's vertices (a morph may turn the surface inside out)
    ball = trimesh.creation.icosphere(subdivisions=2)
    f = np.asarray(ball.faces, np.int32)
    v = np.array(ball.vertices, float)
    assert shadows._closed_side(_state(v, f, deformed=True)) == 1
    assert shadows._closed_side(_state(v * [1.0, 1.0, -1.0], f, deformed=True)) == -1
    assert shadows._closed_side(_state(v, f, deformed=False)) == 1
    assert shadows._closed_side(_state(v, f[1:].copy(), deformed=True)) == 0  # a hole


def test_a_deformed_objects_closedness_is_worked_out_once_per_face_array(monkeypatch):
    # every frame brings new vertices but the same faces: the edge pairing once, then
    # kept while that face array lives (a new vertex count, or new faces: again)
    calls = []
    real = shadows._closed_topology
    monkeypatch.setattr(shadows, "_closed_topology",
                        lambda f, n: calls.append(n) or real(f, n))
    ball = trimesh.creation.icosphere(subdivisions=2)
    o = _state(np.array(ball.vertices, float), np.asarray(ball.faces), deformed=True)
    for k in range(4):
        frame = dataclasses.replace(o, vertices=o.vertices * (1.0 + 0.1 * k))
        assert shadows._closed_side(frame) == 1
    assert len(calls) == 1
    assert shadows._closed_side(dataclasses.replace(o, faces=o.faces.copy())) == 1
    assert len(calls) == 2


# ---------------------------------------------------------------- what a map's pass skips

def _floor_and_ball(light, at=(0.0, 0.9, 0.0), map_size=256, before=(), after=(),
                    shading="phong"):
    """A 6 x 6 floor (a caster that can shadow nothing above it) and a ball at `at`
    under `light` (and the lights `before` and `after` it), seen from above."""
    from builders import camera, frame, material, obj

    t = np.linspace(-3.0, 3.0, 5)
    x, z = np.meshgrid(t, t, indexing="ij")
    v = np.column_stack([x.ravel(), np.zeros(x.size), z.ravel()])
    f = [[i * 5 + j, i * 5 + j + 1, (i + 1) * 5 + j + 1] for i in range(4) for j in range(4)]
    f += [[i * 5 + j, (i + 1) * 5 + j + 1, (i + 1) * 5 + j] for i in range(4) for j in range(4)]
    world = np.eye(4)
    world[:3, 3] = at
    floor = obj(trimesh.Trimesh(v, np.array(f), process=False), material(shading),
                name="floor")
    ball = obj(trimesh.creation.icosphere(3, 0.5), material(shading, (0.9, 0.4, 0.3)),
               world=world, name="ball")
    return frame([floor, ball], size=(96, 72), lights=[*before, light, *after],
                 cam=camera(position=(0.0, 4.5, 5.0), target=(0.0, 0.0, -0.3)),
                 shadow_map_size=map_size, shadow_softness=1.0)


def _maps(monkeypatch):
    """Calls frame.draw in this test's frames record: each frame's shadow texels and
    tile owners, copied (shadows.prepare's tables)."""
    seen = []
    real = shadows.prepare

    def prepare(*args):
        tables = real(*args)
        seen.append((tables[1].copy(), tables[5].copy()))
        return tables

    monkeypatch.setattr(shadows, "prepare", prepare)
    return seen


def _lights():
    from builders import directional, point_light, spot_light

    return {"directional": directional((0.4, -1.0, 0.3), shadows=True),
            "spot": spot_light((0.6, 3.0, 0.4), (-0.2, -1.0, -0.1), inner=20, outer=50,
                               shadows=True),
            "point": point_light((0.7, 2.4, 0.5), shadows=True)}


def test_a_cube_face_that_sees_no_caster_is_drawn_empty_and_the_maps_are_the_same(monkeypatch):
    # a point light over the ball: the faces that look up and away see neither the
    # ball nor the floor (which shadows nothing: not drawn at all). They get no faces to
    # set up, and every map holds what it held when every caster was set up for it
    from animator.render.frame import draw
    from animator.render.pipeline import Workspace

    state = _floor_and_ball(_lights()["point"])
    faces_per_map = []
    real = shadows.draw_map
    monkeypatch.setattr(shadows, "draw_map",
                        lambda m, geo, faces, *a: (faces_per_map.append(len(faces)),
                                                   real(m, geo, faces, *a))[1])
    seen = _maps(monkeypatch)
    image = draw(state, Workspace()).image.copy()
    ball_faces = 20 * 4 ** 3
    assert len(faces_per_map) == 6 and faces_per_map.count(0) >= 2
    assert set(faces_per_map) <= {0, ball_faces}
    monkeypatch.setattr(shadows, "_in_view", lambda m, boxes: np.ones(len(boxes), bool))
    faces_per_map.clear()
    again = draw(state, Workspace()).image
    assert faces_per_map == [ball_faces] * 6
    np.testing.assert_array_equal(seen[-1][0].view(np.uint32), seen[-2][0].view(np.uint32))
    np.testing.assert_array_equal(seen[-1][1], seen[-2][1])
    np.testing.assert_array_equal(again, image)


@pytest.mark.parametrize("kind", ["directional", "spot", "point"])
def test_maps_drawn_frame_after_frame_hold_what_maps_drawn_afresh_hold(kind, monkeypatch):
    # the ball moves across the floor, out of the lights' reach and back, in one
    # workspace: the strips it leaves are cleared (a strip known empty is skipped only
    # while nothing is drawn in it), its new strips drawn; each frame's texels and tile
    # owners are those a fresh workspace draws
    from animator.render.frame import draw
    from animator.render.pipeline import Workspace

    lights = _lights()
    light = lights[kind]
    seen = _maps(monkeypatch)
    ws = Workspace()
    path = [(0.0, 0.9, 0.0), (0.8, 0.9, 0.3), (-1.5, 0.9, -1.0), (0.0, 0.9, 0.0),
            (2.0, 0.6, 2.0), (0.0, 0.9, 0.0), (0.0, 0.9, 0.0), (-0.4, 1.5, 0.2)]
    # another shadowed light ahead of it in the fourth and fifth frames (its maps take
    # the buffers' first texels, this light's move behind them), after it in the sixth
    # (as many maps in the same buffers, laid out anew: a point light's six of half the
    # size); then larger maps for a frame, and the first size again
    other = lights["directional" if kind == "point" else "point"]
    for k, at in enumerate(path):
        state = _floor_and_ball(light, at, map_size=512 if k == 6 else 256,
                                before=(other,) if k in (3, 4) else (),
                                after=(other,) if k == 5 else ())
        got = draw(state, ws).image.copy()
        kept = seen[-1]
        want = draw(state, Workspace()).image
        fresh = seen[-1]
        assert kept[0].shape == fresh[0].shape
        np.testing.assert_array_equal(kept[0].view(np.uint32), fresh[0].view(np.uint32))
        np.testing.assert_array_equal(kept[1], fresh[1])
        np.testing.assert_array_equal(got, want)
    assert np.isfinite(seen[-1][0]).any()  # (the ball is in the maps)


def test_a_receiver_only_itself_can_shadow_is_not_one():
    # receivers 0 (the floor) and 1 (the ball); the ball the only caster drawn
    assert shadows._shadowable([0, 1], [1], [True, True]) == [0]
    assert shadows._shadowable([0, 1], [1], [True, False]) == [0, 1]  # it may shadow itself
    assert shadows._shadowable([0, 1], [0, 1], [True, True]) == [0, 1]
    assert shadows._shadowable([1], [1], [True, True]) == []


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
@pytest.mark.parametrize("kind", ["directional", "spot", "point"])
def test_a_ball_over_a_floor_that_shadows_nothing_is_lit_as_without_shadows(kind, shading,
                                                                             monkeypatch):
    # the floor cannot shadow the ball above it (not drawn into the maps), the ball
    # cannot shadow itself: the floor is a receiver and the ball not (its material
    # row's M_RECEIVE), the ball's pixels are those of the light without shadows, the
    # floor's shadowed; and with the floor receiving none, no map is drawn at all
    from animator.render.frame import draw
    from animator.render.pipeline import Workspace
    from animator.render.shading import M_RECEIVE

    marks = []
    real_prepare = shadows.prepare

    def prepare(state, geo, ws):
        tables = real_prepare(state, geo, ws)
        marks.append(geo.mats[:, M_RECEIVE].tolist())
        return tables

    monkeypatch.setattr(shadows, "prepare", prepare)
    light = _lights()[kind]
    state = _floor_and_ball(light, shading=shading)
    plain = _floor_and_ball(dataclasses.replace(light, shadows=False), shading=shading)
    ball_only = dataclasses.replace(plain, objects=(plain.objects[1],))
    shadowed = draw(state, Workspace()).image.copy()
    assert marks[-1] == [1.0, 0.0]  # the floor receives, the ball does not
    lit = draw(plain, Workspace()).image.copy()
    alone = draw(ball_only, Workspace()).image
    ball = (alone != draw(dataclasses.replace(ball_only, objects=()), Workspace()).image).any(
        axis=2)
    assert ball.sum() > 100
    np.testing.assert_array_equal(shadowed[ball], lit[ball])
    assert (shadowed[~ball] < lit[~ball]).any()  # (the floor has the ball's shadow)
    drawn = []
    real = shadows.draw_map
    monkeypatch.setattr(shadows, "draw_map", lambda *a: (drawn.append(1), real(*a))[1])
    floor, sphere = state.objects
    none = dataclasses.replace(state, objects=(dataclasses.replace(floor, receive_shadows=False),
                                               sphere))
    unshadowed = dataclasses.replace(plain, objects=(
        dataclasses.replace(plain.objects[0], receive_shadows=False), plain.objects[1]))
    np.testing.assert_array_equal(draw(none, Workspace()).image,
                                  draw(unshadowed, Workspace()).image)
    assert drawn == []


@pytest.mark.parametrize("kind", ["directional", "spot", "point"])
def test_maps_kept_or_left_empty_while_the_ball_stands_hold_what_maps_drawn_afresh_hold(
        kind, monkeypatch):
    # the ball stands still while the light (or, for a directional light, whose map
    # follows the view, the camera) moves, then the ball moves: maps kept, maps left
    # empty because no caster is in their view, and maps drawn again all hold what a
    # fresh workspace draws
    from builders import camera
    from animator.render.frame import draw
    from animator.render.pipeline import Workspace

    light = _lights()[kind]
    seen = _maps(monkeypatch)
    ws = Workspace()
    frames = []
    base = _floor_and_ball(light)  # (the same mesh arrays in every frame)
    for k in range(5):
        state = base
        if kind == "directional":
            state = dataclasses.replace(state, camera=camera(
                position=(0.3 * k, 4.5, 5.0), target=(0.0, 0.0, -0.3)))
        else:
            moved = dataclasses.replace(
                light, position=np.asarray(light.position) + np.array([0.15 * k, 0.0, 0.0]))
            state = dataclasses.replace(state, lights=(moved,))
        frames.append(state)
    floor, ball = base.objects
    world = ball.world.copy()
    world[0, 3] += 0.6
    frames += [frames[-1], dataclasses.replace(frames[-1], objects=(
        floor, dataclasses.replace(ball, world=world)))]
    for state in frames:
        got = draw(state, ws).image.copy()
        kept = seen[-1]
        want = draw(state, Workspace()).image
        fresh = seen[-1]
        np.testing.assert_array_equal(kept[0].view(np.uint32), fresh[0].view(np.uint32))
        np.testing.assert_array_equal(kept[1], fresh[1])
        np.testing.assert_array_equal(got, want)
