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
