"""The renderer against mathematics: FrameStates built here (with tests/builders.py),
values computed here."""
from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from animator.render import render, render_buffers
from animator.render.camera import perspective_matrix, view_matrix
from animator.render.encode import srgb_encode
from animator.render.pipeline import light_table, material_table
from animator.render.raster import coverage_count, snap_screen
from animator.scene.state import ObjectState
from builders import camera, directional, frame, material, obj, point_light

# ---------------------------------------------------------------- helpers


def feature_edges(mesh):
    """Edges between faces that are not coplanar, and boundary edges: no diagonals."""
    sharp = mesh.face_adjacency_edges[mesh.face_adjacency_angles > 1e-6]
    boundary = mesh.edges_sorted[trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)]
    return np.vstack([np.sort(sharp, axis=1), boundary.reshape(-1, 2)])


def quad(x0, x1, y0, y1, z=0.0):
    """A rectangle in the plane z, facing +Z (counter-clockwise seen from +Z)."""
    v = [[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]]
    return trimesh.Trimesh(vertices=v, faces=[[0, 1, 2], [0, 2, 3]], process=False)


def translate(x=0.0, y=0.0, z=0.0, scale=1.0):
    m = np.eye(4)
    m[:3, :3] *= scale
    m[:3, 3] = (x, y, z)
    return m


def pixel_rays(width, height, fov):
    """Unit-less view-space ray directions (d_z = -1) through every pixel center."""
    t = math.tan(math.radians(fov) / 2)
    xs = ((np.arange(width) + 0.5) / width * 2 - 1) * t * width / height
    ys = (1 - (np.arange(height) + 0.5) / height * 2) * t
    dx, dy = np.meshgrid(xs, ys)
    return dx, dy


def project(cam, width, height, points):
    """World points -> pixel coordinates (x right, y down), perspective camera."""
    vp = perspective_matrix(cam.fov, width / height, cam.near, cam.far) @ view_matrix(
        cam.position, cam.target, cam.up)
    p = np.c_[np.asarray(points, float), np.ones(len(points))] @ vp.T
    ndc = p[:, :3] / p[:, 3:]
    return np.c_[(ndc[:, 0] + 1) * width / 2, (1 - ndc[:, 1]) * height / 2]


def formula(P, N, eye, mat, lights, ambient, blinn=False):
    """The lighting formula of the storyboard, written out once more (numpy)."""
    N = N / np.linalg.norm(N)
    V = eye - P
    V = V / np.linalg.norm(V)
    dsum = np.zeros(3)
    ssum = np.zeros(3)
    for li in lights:
        if li.type == "directional":
            L, k = li.direction / np.linalg.norm(li.direction), li.intensity
        else:
            L = P - li.position
            d = np.linalg.norm(L)
            L, k = L / d, li.intensity / (1 + (d / li.range) ** 2)
        diff = max(0.0, -N @ L)
        if blinn:
            H = (V - L) / np.linalg.norm(V - L)
            spec = max(0.0, N @ H) ** mat.shininess if diff > 0 else 0.0
        else:
            R = L - 2 * (N @ L) * N
            spec = max(0.0, R @ V) ** mat.shininess if diff > 0 else 0.0
        dsum += k * li.color * diff
        ssum += k * li.color * spec
    i = mat.color * mat.diffuse * (ambient + (1 - ambient) * dsum) + mat.specular * ssum
    return np.clip(i, 0, 1)


def level(i):
    return np.floor(255 * np.asarray(i) + 0.5).astype(int)


def line_pixels(img, bg=(0, 0, 0)):
    return np.any(img != np.array(bg, np.uint8), axis=2)


# ---------------------------------------------------------------- output and conventions


def test_image_shape_dtype_and_contiguity():
    img = render(frame([obj(quad(-1, 1, -1, 1), material())], size=(37, 23)))
    assert img.shape == (23, 37, 3) and img.dtype == np.uint8 and img.flags["C_CONTIGUOUS"]


def test_empty_frame_is_background_through_the_encoding():
    bg = np.array([0.5, 0.2, 0.0031308 / 2])
    lin = render(frame([], background=bg))
    assert (lin == level(bg)).all()
    srgb = render(frame([], background=bg, encoding="srgb"))
    y = np.where(bg <= 0.0031308, 12.92 * bg, 1.055 * bg ** (1 / 2.4) - 0.055)
    assert (srgb == level(y)).all()
    assert (srgb[0, 0] == [188, 124, 5]).all()


@pytest.mark.parametrize("rho", [0.2, 0.5, 0.8, 1.0])
@pytest.mark.parametrize("theta", [0, 30, 45, 60, 75, 90, 120])
def test_lecture_gray_levels(rho, theta):
    """round(255 rho (0.25 + 0.75 max(0, cos theta))) for a flat face lit at theta."""
    th = math.radians(theta)
    light = directional((math.sin(th), 0.0, -math.cos(th)))  # -N.L = cos(theta)
    f = frame([obj(quad(-3, 3, -3, 3), material("flat", diffuse=rho))], lights=[light])
    img = render(f)
    expect = round(255 * rho * (0.25 + 0.75 * max(0.0, math.cos(th))))
    center = img[24, 32]
    assert np.all(np.abs(center.astype(int) - expect) <= 1), (center, expect)
    assert (img == img[24, 32]).all()  # the face fills the frame, evenly


@pytest.mark.parametrize("shininess", [8.0, 7.5, 0.0])
def test_gouraud_vertex_colors_are_the_formula_at_each_vertex(shininess):
    """Lit in float32 chunks of shading.CHUNK vertices; the formula in float64 here."""
    import numba

    from animator.render import shading, tasks

    rng = np.random.default_rng(7)
    nv = 2 * shading.CHUNK + 37  # two whole chunks and a part
    nrm = rng.normal(size=(nv, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    pos = nrm * 1.3 + rng.normal(scale=0.1, size=(nv, 3))
    lights = [directional((1, -1, -1), color=(1.0, 0.9, 0.8)),
              point_light((0.5, 2.0, 1.5), range_=2.5, color=(0.3, 0.6, 1.0), intensity=1.5)]
    mat = material("gouraud", color=(1.0, 0.5, 0.25), diffuse=0.8, specular=0.6,
                   shininess=shininess)
    eye = np.array([0.3, 0.2, 4.0])
    front, back = np.zeros((nv, 3)), np.zeros((nv, 3))
    fs = np.zeros((numba.config.NUMBA_NUM_THREADS, shading.NSCRATCH, shading.CHUNK),
                  np.float32)
    tasks.run_on_threads(shading.vertex_colors, (
        pos, nrm, material_table([mat], 1)[0], 0.25, eye, np.array([0.0, 0.0, 1.0]), False,
        light_table(lights), front, back, True, fs, tasks.new_counter()), 2)
    for i in range(nv):
        assert front[i] == pytest.approx(formula(pos[i], nrm[i], eye, mat, lights, 0.25),
                                         abs=2e-6)
        assert back[i] == pytest.approx(formula(pos[i], -nrm[i], eye, mat, lights, 0.25),
                                        abs=2e-6)
    lit = front.max(axis=1) > 0.3
    assert lit.sum() > nv // 4  # not a test of black against black


def test_a_point_light_of_no_range_on_a_vertex_lights_nothing():
    """d = 0 and range = 0 at once: the light is skipped, not a NaN in the sums."""
    import numba

    from animator.render import shading, tasks

    pos = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    nrm = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    lights = [point_light((0.0, 0.0, 0.0), range_=0.0), directional((0.0, 0.0, -1.0))]
    out = np.zeros((2, 3))
    fs = np.zeros((numba.config.NUMBA_NUM_THREADS, shading.NSCRATCH, shading.CHUNK),
                  np.float32)
    mat = material("gouraud", color=(1.0, 1.0, 1.0), diffuse=0.8, specular=0.0, shininess=8.0)
    tasks.run_on_threads(shading.vertex_colors, (
        pos, nrm, material_table([mat], 1)[0], 0.25, np.array([0.0, 0.0, 3.0]),
        np.array([0.0, 0.0, 1.0]), False, light_table(lights), out, out, False, fs,
        tasks.new_counter()), 1)
    assert out == pytest.approx(np.full((2, 3), 0.8))  # the directional light alone


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong", "blinn-phong"])
def test_a_scene_far_from_the_origin_looks_the_same(shading):
    """Objects, camera and lights moved together a million units: the same picture
    (float32 lighting works on positions relative to the eye)."""
    sph = trimesh.creation.icosphere(subdivisions=3)
    mat = material(shading, color=(1.0, 0.6, 0.3), specular=0.6, shininess=30.0)

    def picture(offset):
        o = np.asarray(offset, float)
        lights = [directional((1, -1, -1)),
                  point_light(o + (1.0, 1.5, 1.5), range_=4.0, color=(0.4, 0.7, 1.0))]
        world = np.eye(4)
        world[:3, 3] = o
        return render(frame([obj(sph, mat, world=world)], size=(96, 72), lights=lights,
                            cam=camera(tuple(o + (0.3, 0.2, 3.0)), target=tuple(o))))

    near, far = picture((0.0, 0.0, 0.0)), picture((1e6, -3e5, 2e5))
    assert near.any(axis=2).sum() > 1000
    assert np.abs(near.astype(int) - far.astype(int)).max() <= 1


@pytest.mark.parametrize("shininess", [8.0, 7.5])
@pytest.mark.parametrize("side", [1.0, -1.0])
def test_flat_face_is_the_formula_at_its_centroid(shininess, side):
    """Face normal turned toward the eye, V and point lights from the centroid; seen
    from behind (cull: none) it is lit as seen."""
    v = np.array([[-1.5, -1.2, 0.1], [1.4, -0.9, -0.2], [0.1, 1.3, 0.3]])
    tri = trimesh.Trimesh(vertices=v if side > 0 else v[[0, 2, 1]], faces=[[0, 1, 2]],
                          process=False)
    lights = [directional((0.4, -0.3, -1.0), color=(1.0, 0.9, 0.8)),
              point_light((0.6, 0.5, 1.2), range_=1.5, color=(0.3, 0.6, 1.0))]
    mat = material("flat", color=(1.0, 0.5, 0.25), diffuse=0.7, specular=0.6,
                   shininess=shininess)
    eye = np.array([0.0, 0.0, 3.0])
    img = render(frame([obj(tri, mat)], size=(96, 72), lights=lights, cull="none",
                       cam=camera(tuple(eye))))
    c = v.mean(axis=0)
    n = np.cross(v[1] - v[0], v[2] - v[0])  # toward +Z: toward the eye
    expect = level(formula(c, n, eye, mat, lights, 0.25))
    inside = img.any(axis=2)
    assert inside.sum() > 500
    assert (np.abs(img[inside].astype(int) - expect) <= 1).all(), (np.unique(
        img[inside], axis=0), expect)
    assert expect.min() > 40 and len(set(expect)) == 3  # lit, specular and colored


def test_srgb_encoding_of_a_lit_face():
    f = frame([obj(quad(-3, 3, -3, 3), material("flat", color=(1, 0.5, 0.25), diffuse=0.9))],
              lights=[directional((0, 0, -1))], encoding="srgb")
    i = np.array([1, 0.5, 0.25]) * 0.9
    assert (render(f)[24, 32] == level(srgb_encode(i))).all()


def test_printer_tone_inverts_everything():
    objs = [obj(trimesh.creation.icosphere(subdivisions=2), material("phong", specular=0.5))]
    bg = np.array([0.1, 0.2, 0.3])
    a = render(frame(objs, background=bg, encoding="srgb"))
    b = render(frame(objs, background=bg, encoding="srgb", tone="printer"))
    assert (b.astype(int) == 255 - a.astype(int)).all()


# ---------------------------------------------------------------- camera


def test_bad_cameras_are_refused():
    q = [obj(quad(-1, 1, -1, 1), material())]
    for cam in (camera(near=0.0), camera(near=5.0, far=1.0), camera(fov=180.0),
                camera(projection="orthographic", height=0.0)):
        with pytest.raises(ValueError):
            render(frame(q, cam=cam))


def test_same_picture_on_one_thread():
    import numba

    objs = [obj(trimesh.creation.icosphere(subdivisions=3), material("phong", specular=0.5)),
            obj(grid(6, 3.0, -1.0), material("gouraud"))]
    f = frame(objs, size=(96, 72), cam=camera((0.5, 0.3, 2.5)))
    two = render(f)
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        one = render(f)
    finally:
        numba.set_num_threads(before)
    assert (one == two).all()


@pytest.mark.parametrize("at", ["0.5", "2.25"])
def test_serial_kernels_of_a_small_frame_draw_what_the_parallel_ones_do(monkeypatch, at):
    """Below frame.SERIAL_BELOW faces, triangles or edges a frame sets up, bins, lights
    its flat faces and projects its lines with the serial kernels: the lecture (every
    shading model, wireframe and hidden-line edges) comes out the same to the byte
    either way, at two times."""
    from fractions import Fraction
    from pathlib import Path

    import animator
    from animator.render import frame as frame_module

    board = animator.load(Path(__file__).resolve().parents[1] / "storyboards" / "lecture.yaml")
    state = animator.timeline(board).at(Fraction(at))
    images = {}
    for name, below in (("serial", 10 ** 9), ("parallel", 0)):
        monkeypatch.setattr(frame_module, "SERIAL_BELOW", below)
        images[name] = render(state)
    assert (images["serial"] == images["parallel"]).all()
    assert len(np.unique(images["serial"].reshape(-1, 3), axis=0)) > 20  # a real picture


def test_view_and_projection_matrices():
    v = view_matrix([1, 2, 3], [1, 2, -7], [0, 1, 0])
    assert np.allclose(v @ [1, 2, 3, 1], [0, 0, 0, 1])
    assert np.allclose(v @ [1, 2, -7, 1], [0, 0, -10, 1])
    p = perspective_matrix(60, 4 / 3, 0.5, 50)
    near = p @ [0, 0, -0.5, 1]
    far = p @ [0, 0, -50, 1]
    assert near[2] / near[3] == pytest.approx(-1) and far[2] / far[3] == pytest.approx(1)
    top = p @ [0, math.tan(math.radians(30)) * 2, -2, 1]
    assert top[1] / top[3] == pytest.approx(1)


def test_up_parallel_to_view_uses_minus_z():
    sph = trimesh.creation.icosphere(subdivisions=2)
    # a sphere and a marker square off its side, seen from straight above
    marker = trimesh.creation.box(bounds=[[0.5, 0.0, -1.5], [1.5, 0.2, -0.5]])
    objs = [obj(sph, material("phong", specular=0.5)), obj(marker, material(), split=True)]
    a = render_buffers(frame(objs, cam=camera((0, 5, 0), up=(0, 1, 0))))
    b = render_buffers(frame(objs, cam=camera((0, 5, 0), up=(0, 0, -1))))
    assert (a.image == b.image).all()
    assert np.isfinite(a.depth).all() and (a.ids >= 0).any()


def test_orthographic_unit_quad_covers_its_pixel_rectangle():
    # height 2 over 48 rows: 24 pixels per unit; the unit quad spans columns 20..43, rows 12..35
    cam = camera(projection="orthographic", height=2.0)
    b = render_buffers(frame([obj(quad(-0.5, 0.5, -0.5, 0.5), material())], cam=cam))
    expect = np.zeros((48, 64), bool)
    expect[12:36, 20:44] = True
    assert ((b.ids >= 0) == expect).all()


def test_orthographic_ignores_distance():
    q = obj(quad(-0.5, 0.5, -0.5, 0.5), material("phong", specular=0.5))
    near_ = render(frame([q], cam=camera((0, 0, 2), projection="orthographic")))
    far_ = render(frame([q], cam=camera((0, 0, 20), projection="orthographic")))
    assert (near_ == far_).all()


# ---------------------------------------------------------------- rasterization


def _triangulations(poly):
    """Two different triangulations of a convex polygon, as (T, 3, 2) arrays."""
    n = len(poly)
    fan0 = np.array([[poly[0], poly[i], poly[i + 1]] for i in range(1, n - 1)])
    c = poly.mean(axis=0)
    fanc = np.array([[c, poly[i], poly[(i + 1) % n]] for i in range(n)])
    return fan0, fanc


@pytest.mark.parametrize("offset", [0.0, 0.5, 1 / 256, 0.25, 0.37, 127 / 256, 0.75])
def test_top_left_rule_split_quad_covers_each_pixel_once(offset):
    o = offset
    corners = np.array([[3, 2], [20, 2], [20, 15], [3, 15]], float) + o
    tris = np.array([[corners[0], corners[2], corners[1]], [corners[0], corners[3], corners[2]]])
    X, Y = snap_screen(tris)
    count = coverage_count(X, Y, 32, 24, True)
    # counter-clockwise on screen (y down) is a front face here: both are drawn
    assert count.max() == 1
    # pixel centers with x0 <= c < x1 and y0 <= c < y1 (left and top edges belong)
    cx = np.arange(32) + 0.5
    cy = np.arange(24) + 0.5
    inx = (cx >= corners[0, 0]) & (cx < corners[1, 0])
    iny = (cy >= corners[0, 1]) & (cy < corners[2, 1])
    assert (count == (iny[:, None] & inx[None, :])).all()
    # the other diagonal, and the reversed winding drawn as back faces, agree
    tris2 = np.array([[corners[0], corners[3], corners[1]], [corners[1], corners[3], corners[2]]])
    X2, Y2 = snap_screen(tris2)
    assert (coverage_count(X2, Y2, 32, 24, True) == count).all()
    X3, Y3 = snap_screen(tris[:, ::-1])
    assert (coverage_count(X3, Y3, 32, 24, False) == count).all()
    assert coverage_count(X3, Y3, 32, 24, True).max() == 0


def test_top_left_rule_random_convex_polygons():
    rng = np.random.default_rng(7)
    for k in range(40):
        n = rng.integers(3, 9)
        ang = np.sort(rng.uniform(0, 2 * np.pi, n))
        # screen y points down: decreasing angle is counter-clockwise as seen
        poly = np.c_[20 + 14 * np.cos(-ang), 15 + 11 * np.sin(-ang)]
        if k % 2:
            poly = np.round(poly * 2) / 2  # vertices and edges through pixel centers
        fan0, fanc = _triangulations(poly)
        c0 = coverage_count(*snap_screen(fan0), 40, 30, True)
        c1 = coverage_count(*snap_screen(fanc), 40, 30, True)
        assert c0.max() <= 1 and c1.max() <= 1
        assert (c0 == c1).all()


def test_shared_vertex_at_a_pixel_center_is_drawn_once():
    # a fan of 12 triangles around (10.5, 10.5), a pixel center
    ang = np.linspace(0, 2 * np.pi, 13)[:-1]
    ring = np.c_[10.5 + 6 * np.cos(-ang), 10.5 + 6 * np.sin(-ang)]
    tris = np.array([[[10.5, 10.5], ring[i], ring[(i + 1) % 12]] for i in range(12)])
    count = coverage_count(*snap_screen(tris), 21, 21, True)
    assert count[10, 10] == 1 and count.max() == 1


def test_sphere_covers_its_projected_disc():
    d, r, fov, W, H = 4.0, 1.0, 45.0, 160, 120
    sph = trimesh.creation.icosphere(subdivisions=4, radius=r)
    b = render_buffers(frame([obj(sph, material("phong"))], size=(W, H),
                             cam=camera((0, 0, d), fov=fov)))
    f = (H / 2) / math.tan(math.radians(fov) / 2)
    radius = f * math.tan(math.asin(r / d))
    area = (b.ids >= 0).sum()
    assert abs(area - math.pi * radius**2) <= 0.01 * math.pi * radius**2
    ys, xs = np.nonzero(b.ids >= 0)
    assert abs(xs.mean() + 0.5 - W / 2) < 0.5 and abs(ys.mean() + 0.5 - H / 2) < 0.5


def test_z_buffer_near_hides_far_in_either_order():
    red = obj(quad(-0.5, 0.5, -0.5, 0.5, z=0.0), material(color=(1, 0, 0), diffuse=1.0))
    blue = obj(quad(-1.5, 1.5, -1.5, 1.5, z=-1.0), material(color=(0, 0, 1), diffuse=1.0))
    f = dict(lights=[directional((0, 0, -1))])
    a = render(frame([red, blue], **f))
    b = render(frame([blue, red], **f))
    assert (a == b).all()
    assert a[24, 32, 0] == 255 and a[24, 32, 2] == 0  # the near red quad in the middle
    assert a[24, 16, 2] == 255 and a[24, 16, 0] == 0  # the far blue one around it


def test_z_buffer_tie_keeps_the_first_drawn():
    # nearest wins, strictly less: of two coincident faces the earlier one stays
    red = obj(quad(-1, 1, -1, 1), material(color=(1, 0, 0), diffuse=1.0))
    blue = obj(quad(-1, 1, -1, 1), material(color=(0, 0, 1), diffuse=1.0))
    f = dict(lights=[directional((0, 0, -1))])
    assert tuple(render(frame([red, blue], **f))[24, 32]) == (255, 0, 0)
    assert tuple(render(frame([blue, red], **f))[24, 32]) == (0, 0, 255)


def _visible_wall(width, height, fov, near, x_wall, depth_max, y_half, eps):
    """Pixels whose ray from the eye (at the origin, looking down -Z) meets the wall
    x = x_wall with view depth in [near, depth_max] and |y| <= y_half; eps > 0 shrinks
    the wall, eps < 0 grows it."""
    dx, dy = pixel_rays(width, height, fov)
    with np.errstate(divide="ignore"):
        t = np.where(dx > 0, x_wall / dx, -1.0)
    return ((t >= near * (1 + eps)) & (t <= depth_max * (1 - eps))
            & (np.abs(t * dy) <= y_half * (1 - eps)))


@pytest.mark.parametrize("z_end", [1.0, -0.2])
def test_near_plane_clipping_box_reaching_behind_the_eye(z_end):
    # a box to the right of the eye, from 3 units ahead to z_end (behind the eye, or
    # between the eye and the near plane); only its inner wall x = 0.2 faces the eye,
    # and the near plane (0.5) cuts it on screen
    W, H, fov, near = 64, 48, 45.0, 0.5
    box = trimesh.creation.box(bounds=[[0.2, -0.5, -3.0], [1.2, 0.5, z_end]])
    light = directional((1, 0, -0.2))
    f = frame([obj(box, material("flat", diffuse=1.0), split=True)], size=(W, H),
              cam=camera((0, 0, 0), (0, 0, -1), near=near), lights=[light])
    b = render_buffers(f)
    assert np.isfinite(b.depth).all() and (b.depth >= -1).all() and (b.depth <= 1).all()
    drawn = b.ids >= 0
    sure_in = _visible_wall(W, H, fov, near, 0.2, 3.0, 0.5, 1e-3)
    maybe_in = _visible_wall(W, H, fov, near, 0.2, 3.0, 0.5, -1e-3)
    assert sure_in.sum() > 200
    assert (drawn >= sure_in).all() and (drawn <= maybe_in).all()
    # and what shows is that wall, lit by the formula
    L = light.direction
    expect = level(np.clip(1.0 * (0.25 + 0.75 * max(0.0, -np.array([-1, 0, 0]) @ L)), 0, 1))
    assert (b.image[drawn] == expect).all()


def grid(n, size, y):
    """An n x n grid of quads in the plane y, facing +Y, spanning [-size, size]^2."""
    u = np.linspace(-size, size, n + 1)
    xx, zz = np.meshgrid(u, u)
    v = np.c_[xx.ravel(), np.full(xx.size, y), zz.ravel()]
    i = np.arange(n * (n + 1)).reshape(n, n + 1)[:, :n].ravel()
    faces = np.r_[np.c_[i, i + n + 1, i + 1], np.c_[i + 1, i + n + 1, i + n + 2]]
    return trimesh.Trimesh(vertices=v, faces=faces, process=False)


@pytest.mark.parametrize("cells, y, near", [(1, -1.0, 0.1), (12, -1.0, 0.1),
                                             (1, -0.15, 0.5), (12, -0.15, 0.5)])
def test_near_plane_clipping_ground_reaching_behind_the_eye(cells, y, near):
    # a ground from 10 units ahead to 10 behind the eye: exactly the pixels whose ray
    # meets it (beyond the near plane) are drawn, once (no crack where clipped faces
    # meet), shaded by the formula at the point the ray meets
    W, H, fov = 64, 48, 45.0
    ground = grid(cells, 10.0, y)
    mat = material("phong", diffuse=0.9, specular=0.5, shininess=4)
    light = directional((1, -1, -1))
    cam = camera((0, 0, 0), (0, 0, -1), near=near)
    b = render_buffers(frame([obj(ground, mat)], size=(W, H), cam=cam, lights=[light]))
    assert np.isfinite(b.depth).all()
    if cells == 1 or y > -1:
        assert len(b.face_of) > len(ground.faces)  # clipped pieces were drawn
    dx, dy = pixel_rays(W, H, fov)
    with np.errstate(divide="ignore"):
        t = np.where(dy < 0, y / dy, np.inf)  # view depth where the ray meets the ground
    expect = (t <= 10) & (np.abs(t * dx) <= 10) & (t >= near)
    assert ((b.ids >= 0) == expect).all()
    if y > -1:
        assert not expect[-1].any()  # the near plane cuts the ground on screen
    ys, xs = np.nonzero(expect)
    for k in np.linspace(0, len(xs) - 1, 7).astype(int):
        py, px = ys[k], xs[k]
        d = np.array([dx[py, px], dy[py, px], -1.0])
        want = level(formula(t[py, px] * d, np.array([0, 1.0, 0]), cam.position, mat, [light],
                             0.25))
        assert np.abs(b.image[py, px].astype(int) - want).max() <= 1, (px, py)


def test_everything_behind_the_eye_draws_nothing():
    sph = trimesh.creation.icosphere(subdivisions=2)
    b = render_buffers(frame([obj(sph, material("phong"), world=translate(0, 0, 6))]))
    assert (b.ids == -1).all() and (b.image == 0).all()


def test_inside_a_box_with_cull_none_sees_walls_everywhere():
    box = trimesh.creation.box(extents=(4, 4, 4))
    b = render_buffers(frame([obj(box, material("phong"), split=True)], cull="none",
                             cam=camera((0.3, 0.2, 0.1), (1, 0.5, -3))))
    assert (b.ids >= 0).all() and np.isfinite(b.depth).all()


# ---------------------------------------------------------------- shading


@pytest.mark.parametrize("shading", ["phong", "blinn-phong"])
def test_phong_sphere_center_pixel_equals_the_formula(shading):
    sph = trimesh.creation.icosphere(subdivisions=3)
    # turn a vertex toward the eye, so the center ray meets the sphere there exactly
    world = trimesh.geometry.align_vectors(sph.vertices[0], [0, 0, 1])
    mat = material(shading, color=(1.0, 0.6, 0.3), diffuse=0.8, specular=0.5, shininess=8)
    lights = [directional((-0.3, -0.5, -1), color=(1.0, 0.9, 0.8), intensity=0.6),
              directional((0.6, 0.1, -0.4), intensity=0.3)]
    W, H = 81, 61  # odd: the center pixel's center is on the axis
    img = render(frame([obj(sph, mat, world=world)], size=(W, H), lights=lights))
    expect = level(formula(np.array([0, 0, 1.0]), np.array([0, 0, 1.0]), np.array([0, 0, 3.0]),
                           mat, lights, 0.25, blinn=shading == "blinn-phong"))
    assert np.abs(img[30, 40].astype(int) - expect).max() <= 1, (img[30, 40], expect)
    assert 60 < expect.min() and expect.max() < 255  # nothing clamped
    spec_free = level(formula(np.array([0, 0, 1.0]), np.array([0, 0, 1.0]), np.array([0, 0, 3.0]),
                              material(shading, (1.0, 0.6, 0.3), 0.8, 0.0), lights, 0.25))
    assert (expect - spec_free).min() > 10  # and a specular term is in there


def test_phong_point_light_on_a_tilted_plane_is_perspective_correct():
    # the plane through the origin tilted 60 degrees about X; a point light near it.
    # Per pixel, the shaded point must be where the pixel's ray meets the plane.
    rot = trimesh.transformations.rotation_matrix(math.radians(-60), [1, 0, 0])
    plane = quad(-2, 2, -2, 2)
    mat = material("phong", diffuse=0.9, specular=0.6, shininess=12)
    light = point_light((0.3, 0.6, 0.8), range_=1.5)
    W, H = 80, 60
    cam = camera((0, 0, 3))
    img = render(frame([obj(plane, mat, world=rot)], size=(W, H), cam=cam, lights=[light]))
    n = rot[:3, :3] @ [0, 0, 1]
    dx, dy = pixel_rays(W, H, cam.fov)
    checked = 0
    for py, px in [(5, 40), (15, 20), (20, 60), (30, 40), (40, 10), (45, 70), (55, 40), (50, 25)]:
        d = np.array([dx[py, px], dy[py, px], -1.0])
        t = -(n @ cam.position) / (n @ d)
        P = cam.position + t * d
        q = np.linalg.inv(rot)[:3, :3] @ P
        if max(abs(q[0]), abs(q[1])) > 1.95:
            continue
        expect = level(formula(P, n, cam.position, mat, [light], 0.25))
        assert np.abs(img[py, px].astype(int) - expect).max() <= 1, (px, py, img[py, px], expect)
        checked += 1
    assert checked >= 6


def test_gouraud_box_has_uniform_faces():
    box = trimesh.creation.box()
    cam = camera((1.5, 1.2, 2.5))
    mat_g = material("gouraud", diffuse=0.9)
    light = [directional((-0.3, -1, -0.6))]
    g = render_buffers(frame([obj(box, mat_g, split=True)], cam=cam, size=(96, 72), lights=light))
    f = render(frame([obj(box, material("flat", diffuse=0.9), split=True)], cam=cam,
                     size=(96, 72), lights=light))
    assert np.abs(g.image.astype(int) - f.astype(int)).max() <= 1
    drawn = g.ids >= 0
    normal = np.round(box.face_normals[g.face_of[np.maximum(g.ids, 0)]]).astype(int)
    side = np.where(drawn, normal @ [1, 3, 9], 99)
    sides = np.unique(side[drawn])
    assert len(sides) == 3  # +X, +Y, +Z in view
    for k in sides:
        pix = g.image[side == k]
        assert (pix == pix[0]).all()
    assert len({tuple(g.image[side == k][0]) for k in sides}) == 3


def test_gouraud_interpolates_vertex_colors():
    sph = trimesh.creation.icosphere(subdivisions=1)
    g = render(frame([obj(sph, material("gouraud"))], size=(96, 72)))
    f = render(frame([obj(sph, material("flat"))], size=(96, 72)))
    # not faceted like flat: many more distinct levels over the same faces
    assert len(np.unique(g[..., 0])) > 2 * len(np.unique(f[..., 0]))


def test_mixed_shadings_in_one_frame():
    sph = trimesh.creation.icosphere(subdivisions=1)
    shades = ["wireframe", "hidden-line", "flat", "gouraud", "phong", "blinn-phong"]
    objs = [obj(sph, material(s, color=(1, 0.5, 0.3), specular=0.5),
                world=translate(-2.75 + 1.1 * i, 0, 0, 0.5)) for i, s in enumerate(shades)]
    W, H = 360, 96
    img = render(frame(objs, size=(W, H), cam=camera((0, 0, 7), fov=30),
                       background=np.full(3, 0.1)))
    centers = project(camera((0, 0, 7), fov=30), W, H, [[-2.75 + 1.1 * i, 0, 0] for i in range(6)])
    bgv = level(0.1)
    for i, s in enumerate(shades):
        x, y = centers[i].astype(int)
        patch = img[y - 1:y + 2, x - 1:x + 2].reshape(-1, 3)
        if s in ("wireframe", "hidden-line"):
            assert (patch == bgv).all(axis=1).any()  # see-through between its lines
        else:
            assert not (patch == bgv).all(axis=1).any()


def test_cull_none_lights_a_back_face_as_seen():
    plane = obj(quad(-3, 3, -3, 3), material("flat", diffuse=0.6))
    behind = camera((0, 0, -3))
    toward = directional((0, 0, 1))  # travels from the eye's side onto the back face
    away = directional((0, 0, -1))  # lights the front face, the one not seen
    for shading in ("flat", "gouraud", "phong"):
        p = obj(quad(-3, 3, -3, 3), material(shading, diffuse=0.6))
        lit = render(frame([p], cam=behind, cull="none", lights=[toward]))
        assert abs(int(lit[24, 32, 0]) - round(255 * 0.6)) <= 1, shading
        dark = render(frame([p], cam=behind, cull="none", lights=[away]))
        assert abs(int(dark[24, 32, 0]) - round(255 * 0.6 * 0.25)) <= 1, shading
    culled = render(frame([plane], cam=behind, lights=[toward]))
    assert (culled == 0).all()


def test_mirrored_scale_still_culls_right():
    sph = trimesh.creation.icosphere(subdivisions=2)
    mat = material("phong", specular=0.5)
    light = [directional((0.4, -1, -1))]  # not symmetric: normals must mirror right
    mirror = np.diag([-1.0, 1.0, 1.0, 1.0])  # maps the icosphere onto itself
    a = render_buffers(frame([obj(sph, mat)], lights=light))
    b = render_buffers(frame([obj(sph, mat, world=mirror)], lights=light))
    assert ((a.ids >= 0) == (b.ids >= 0)).all()
    assert np.abs(a.image.astype(int) - b.image.astype(int)).max() <= 1
    # the flat face normals too (from the transformed triangles' winding)
    box = trimesh.creation.box()
    fa = render(frame([obj(box, material("flat"), split=True, world=translate(0.2, 0, 0))],
                      lights=light, cam=camera((1.5, 1, 2))))
    mb = np.diag([-1.0, 1.0, 1.0, 1.0]) @ translate(-0.2, 0, 0)
    fb = render(frame([obj(box, material("flat"), split=True, world=mb)],
                      lights=light, cam=camera((1.5, 1, 2))))
    assert (fa == fb).all()


def test_normals_go_to_world_by_the_inverse_transpose():
    # a tilted quad, squashed unevenly: the vertex normals (phong) must agree with the
    # transformed triangles' own normal (flat)
    rot = trimesh.transformations.rotation_matrix(math.radians(50), [1, 0.3, 0])
    q = quad(-1, 1, -1, 1)
    q.vertices = trimesh.transform_points(q.vertices, rot)
    n = np.tile(rot[:3, :3] @ [0, 0, 1], (4, 1))
    world = np.diag([1.5, 0.4, 1.0, 1.0])
    light = [directional((0.3, -0.5, -1))]
    objs = {s: ObjectState(name="q", world=world, vertices=np.asarray(q.vertices),
                           faces=q.faces.astype(np.int32), vertex_normals=n,
                           edges=np.zeros((0, 2), np.int32), material=material(s, diffuse=1.0))
            for s in ("flat", "phong")}
    flat = render(frame([objs["flat"]], lights=light, cull="none"))
    phong = render(frame([objs["phong"]], lights=light, cull="none"))
    assert (flat > 0).any()
    assert np.abs(flat.astype(int) - phong.astype(int)).max() <= 1


# ---------------------------------------------------------------- antialias


def test_antialias_gives_intermediate_values_along_an_edge():
    tri = trimesh.Trimesh(vertices=[[-1, -1, 0], [1.3, -0.6, 0], [-0.2, 1.1, 0]],
                          faces=[[0, 1, 2]], process=False)
    o = obj(tri, material("flat", diffuse=1.0))
    one = render(frame([o], ambient=1.0))
    assert set(np.unique(one)) == {0, 255}
    two = render(frame([o], ambient=1.0, antialias=2))
    values = set(np.unique(two))
    assert values <= {0, 64, 128, 191, 255} and len(values - {0, 255}) >= 2
    # the same coverage on average
    assert abs(two.astype(float).mean() - one.astype(float).mean()) < 0.02 * 255


# ---------------------------------------------------------------- lines


def _cube_frames(shading, cam, **kw):
    box = trimesh.creation.box()
    o = obj(box, material(shading, color=(0.2, 0.9, 0.4)), split=True, edges=feature_edges(box))
    return box, frame([o], cam=cam, size=(96, 72), **kw)


def _segment_distance(p, a, b):
    ab = b - a
    s = np.clip((p - a) @ ab / (ab @ ab), 0, 1)
    return np.linalg.norm(p - (a + s * ab))


def _has_line_near(mask, xy):
    x, y = int(math.floor(xy[0])), int(math.floor(xy[1]))
    return mask[max(y - 1, 0):y + 2, max(x - 1, 0):x + 2].any()


def test_wireframe_draws_edges_in_the_line_color_and_nothing_else():
    cam = camera((2.2, 1.6, 3.0))
    box, f = _cube_frames("wireframe", cam, cull="none", line_color=np.array([1.0, 0.0, 0.0]))
    img = render(f)
    is_line = (img == [255, 0, 0]).all(axis=2)
    assert (is_line | (img == 0).all(axis=2)).all()
    edges = feature_edges(box)
    assert len(edges) == 12
    for a, b in edges:
        for s in np.linspace(0.05, 0.95, 10):
            p = project(cam, 96, 72, [box.vertices[a] * (1 - s) + box.vertices[b] * s])[0]
            assert _has_line_near(is_line, p)
    # without a line color: the material's own color, unlit
    _, f2 = _cube_frames("wireframe", cam, cull="none")
    img2 = render(f2)
    colors = {tuple(c) for c in img2.reshape(-1, 3)}
    assert colors == {(0, 0, 0), tuple(level([0.2, 0.9, 0.4]))}


@pytest.mark.parametrize("aa", [1, 2])
def test_hidden_line_hides_the_back_edges_of_a_cube(aa):
    cam = camera((2.2, 1.6, 3.0))
    box, fw = _cube_frames("wireframe", cam, cull="none", antialias=aa)
    _, fh = _cube_frames("hidden-line", cam, antialias=aa)
    wire, hidden = line_pixels(render(fw)), line_pixels(render(fh))
    assert hidden.sum() < 0.85 * wire.sum()
    assert (hidden <= wire | np.roll(wire, 1, 0) | np.roll(wire, -1, 0)).all() or aa > 1
    far = np.argmin(box.vertices @ (cam.position / np.linalg.norm(cam.position)))
    edges = feature_edges(box)
    screen = project(cam, 96, 72, box.vertices)
    front = [(screen[a], screen[b]) for a, b in edges if far not in (a, b)]
    assert len(front) == 9
    checked = 0
    for a, b in edges:
        back = far in (a, b)
        for s in np.linspace(0.05, 0.95, 10):
            p = screen[a] * (1 - s) + screen[b] * s  # straight lines stay straight
            if back and min(_segment_distance(p, u, v) for u, v in front) < 2.5:
                continue  # a visible edge passes right there
            assert _has_line_near(hidden, p) != back, (a, b, s, back)
            checked += back
    assert checked >= 10


@pytest.mark.parametrize("z", [0.0, 0.3, -5.0])
def test_hidden_line_edges_of_a_face_on_quad_all_show(z):
    # the quad's own face lies at the very depth of its edges: they must still win
    q = quad(-0.8, 0.7, -0.6, 0.9)
    world = translate(0, 0, z)
    hidden = frame([obj(q, material("hidden-line"), world=world, edges=feature_edges(q))],
                   size=(96, 72))
    wire = frame([obj(q, material("wireframe"), world=world, edges=feature_edges(q))],
                 size=(96, 72))
    assert (render(hidden) == render(wire)).all()


def test_lines_are_clipped_at_the_near_plane():
    # an edge from behind the eye to far ahead: only its visible part is drawn
    W, H = 64, 48
    seg = trimesh.Trimesh(vertices=[[0.3, -0.2, 5.0], [0.3, -0.2, -20.0], [0.3, -0.2, -20.0]],
                          faces=[[0, 1, 2]], process=False)
    o = obj(seg, material("wireframe"), edges=np.array([[0, 1]]))
    img = render(frame([o], size=(W, H), cam=camera((0, 0, 0), (0, 0, -1), near=0.5)))
    ys, xs = np.nonzero(line_pixels(img))
    assert len(xs) > 10
    # the visible part runs from depth 0.5 (off screen) to 20, toward the vanishing point
    tanh = math.tan(math.radians(22.5))
    end = np.array([(0.3 / (20 * tanh * W / H) + 1) * W / 2, (1 + 0.2 / (20 * tanh)) * H / 2])
    direction = np.array([0.3 / (W / H) * W / 2, 0.2 * H / 2])
    direction /= np.linalg.norm(direction)
    rel = np.c_[xs + 0.5, ys + 0.5] - end
    dist = np.abs(rel[:, 0] * direction[1] - rel[:, 1] * direction[0])
    assert dist.max() <= 1.0
    assert (rel @ direction >= -1.0).all()  # nothing beyond the far end


# ---------------------------------------------------------------- wireframe and cull


def _front_edge_subset(mesh, world, eye):
    """The rows of mesh.edges_unique that have at least one face facing the eye."""
    tris = trimesh.transform_points(mesh.vertices, world)[mesh.faces]
    normals = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    if np.linalg.det(world[:3, :3]) < 0:
        normals = -normals
    front = np.einsum("ij,ij->i", normals, eye - tris[:, 0]) > 0
    keep = np.zeros(len(mesh.edges_unique), bool)
    keep[mesh.faces_unique_edges[front].ravel()] = True
    return keep


@pytest.mark.parametrize("mirror", [False, True])
def test_wireframe_under_cull_back_draws_the_edges_of_front_faces(mirror):
    # an icosphere turned off its symmetry, seen from an angle: under cull: back the
    # picture is the see-through wireframe of exactly the edges with a front face
    sph = trimesh.creation.icosphere(subdivisions=2)
    world = trimesh.transformations.rotation_matrix(0.7, [0.3, 1, 0.2]) @ translate(0.1, -0.05, 0)
    if mirror:  # a negative determinant: the winding flips, the culling must not
        world = np.diag([-1.0, 1.0, 1.0, 1.0]) @ world
    cam = camera((0.8, 0.6, 2.9))
    mat = material("wireframe", color=(1, 1, 1))
    culled = render(frame([obj(sph, mat, world=world)], size=(128, 96), cam=cam))
    keep = _front_edge_subset(sph, world, cam.position)
    assert 0.3 * len(keep) < keep.sum() < 0.75 * len(keep)
    subset = obj(sph, mat, world=world, edges=sph.edges_unique[keep])
    expect = render(frame([subset], size=(128, 96), cam=cam, cull="none"))
    assert (culled == expect).all()
    # cull: none draws every edge, and that is more
    every = render(frame([obj(sph, mat, world=world)], size=(128, 96), cam=cam, cull="none"))
    assert (line_pixels(culled) <= line_pixels(every)).all()
    assert line_pixels(every).sum() > 1.3 * line_pixels(culled).sum()


def test_wireframe_under_cull_back_leaves_out_a_cubes_back_edges():
    cam = camera((2.2, 1.6, 3.0))
    box, fb = _cube_frames("wireframe", cam, cull="back")
    _, fn = _cube_frames("wireframe", cam, cull="none")
    culled, every = line_pixels(render(fb)), line_pixels(render(fn))
    far = np.argmin(box.vertices @ (cam.position / np.linalg.norm(cam.position)))
    edges = feature_edges(box)
    screen = project(cam, 96, 72, box.vertices)
    front = [(screen[a], screen[b]) for a, b in edges if far not in (a, b)]
    assert len(front) == 9  # the edges of the three faces toward the eye
    hidden_checked = 0
    for a, b in edges:
        back = far in (a, b)
        for s in np.linspace(0.05, 0.95, 10):
            p = screen[a] * (1 - s) + screen[b] * s
            assert _has_line_near(every, p)  # cull: none draws all twelve
            if back and min(_segment_distance(p, u, v) for u, v in front) < 2.5:
                continue
            assert _has_line_near(culled, p) != back, (a, b, s)
            hidden_checked += back
    assert hidden_checked >= 10
    # lines are still not depth-tested against the object's own faces: a culled
    # wireframe shows all of each front edge, the same pixels as the see-through one
    assert (culled <= every).all()


def test_wireframe_loose_edges_are_never_culled():
    # an edge of no face (and of a face of no area) has no face to face away
    seg = trimesh.Trimesh(vertices=[[-0.5, 0.0, 0.0], [0.5, 0.1, 0.0], [0.5, 0.1, 0.0]],
                          faces=[[0, 1, 2]], process=False)
    o = obj(seg, material("wireframe"), edges=np.array([[0, 1]]))
    drawn = render(frame([o]))
    assert line_pixels(drawn).sum() > 15
    assert (drawn == render(frame([o], cull="none"))).all()


# ---------------------------------------------------------------- coverage, against geometry


def _screen_points(cam, width, height, points):
    """World points -> pixel coordinates, any projection (as the renderer's matrices)."""
    from animator.render.camera import projection_matrix

    vp = projection_matrix(cam, width / height) @ view_matrix(cam.position, cam.target, cam.up)
    p = np.c_[np.asarray(points, float), np.ones(len(points))] @ vp.T
    ndc = p[:, :3] / p[:, 3:]
    return np.c_[(ndc[:, 0] + 1) * width / 2, (1 - ndc[:, 1]) * height / 2]


def _inside_convex_hull(points, width, height):
    """Signed distance in pixels of each pixel center to the boundary of the points'
    convex hull: positive inside."""
    from scipy.spatial import ConvexHull

    eq = ConvexHull(points).equations  # a x + b y + c <= 0 inside, (a, b) unit
    cx, cy = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    return -(eq[:, 0, None, None] * cx + eq[:, 1, None, None] * cy + eq[:, 2, None, None]).max(0)


_HALF_PX = 0.5 / 24  # half a pixel at 24 pixels per unit (orthographic height 2, 48 rows)


@pytest.mark.parametrize("shape, pose, projection", [
    ("icosphere", (0.0, [0, 1, 0], (0, 0, 0)), "perspective"),
    ("icosphere", (0.9, [1, 2, 0.5], (0.31, -0.17, 0)), "perspective"),
    ("icosphere", (2.1, [0.2, 0.1, 1], (1.6, 0.4, 0)), "perspective"),  # across the edge
    ("icosphere", (0.4, [1, 0, 1], (0.0, 0.0, 0)), "orthographic"),
    ("box", (0.0, [0, 1, 0], (_HALF_PX, -_HALF_PX, 0)), "orthographic"),  # on pixel centers
    ("box", (0.6, [1, 1, 0], (0.0, 0.0, 0)), "perspective"),
    ("box", (2.3, [0.3, 1, 0.7], (-0.2, 0.25, 0.5)), "perspective"),
    ("box", (1.1, [1, 0.2, 0.4], (0.1, 0.05, 0)), "orthographic"),
])
def test_closed_mesh_silhouette_is_covered_exactly_once_by_front_faces(shape, pose, projection):
    # every pixel center inside the silhouette (the convex hull of the projected
    # vertices, these meshes being convex) is written by exactly one front-facing
    # triangle, none outside: counted over the very triangles the renderer rasterized
    from animator.render.raster import BACK, FRONT

    mesh = (trimesh.creation.icosphere(subdivisions=3, radius=0.9) if shape == "icosphere"
            else trimesh.creation.box(extents=(1.0, 1.0, 1.0)))
    angle, axis, at = pose
    world = translate(*at) @ trimesh.transformations.rotation_matrix(angle, axis)
    W, H = 64, 48
    cam = camera((0, 0, 3), projection=projection, height=2.0)
    b = render_buffers(frame([obj(mesh, material("flat"), world=world)], size=(W, H), cam=cam))
    drawn = (b.raster_flag == FRONT) | (b.raster_flag == BACK)
    assert (b.raster_flag[drawn] == FRONT).all()  # cull: back leaves no back face
    count = coverage_count(b.raster_x[drawn], b.raster_y[drawn], W, H, False)
    # and those triangles are the faces that face the eye, by the geometry
    tris = trimesh.transform_points(mesh.vertices, world)[mesh.faces]
    normal = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    toward = (np.tile(cam.position - cam.target, (len(tris), 1)) if projection == "orthographic"
              else cam.position - tris[:, 0])
    facing = np.einsum("ij,ij->i", normal, toward) / (
        np.linalg.norm(normal, axis=1) * np.linalg.norm(toward, axis=1))
    src = b.face_of[drawn]
    assert (facing[src] > -1e-9).all()
    corners = _screen_points(cam, W, H, tris.reshape(-1, 3))
    on_screen = ((corners >= 0) & (corners <= [W, H])).all(axis=1).reshape(-1, 3).all(axis=1)
    assert set(np.flatnonzero((facing > 1e-6) & on_screen)) <= set(src)  # none was lost
    inside = _inside_convex_hull(corners, W, H)
    sure_in, sure_out = inside > 0.01, inside < -0.01
    assert sure_in.sum() > 300 and (~sure_in & ~sure_out).sum() < 100
    assert (count[sure_in] == 1).all(), np.argwhere(sure_in & (count != 1))[:5]
    assert (count[sure_out] == 0).all()
    assert count.max() <= 1
    # the visibility buffer shows exactly what was covered
    assert ((b.ids >= 0) == (count == 1)).all()


# ---------------------------------------------------------------- highlights, against geometry


def _unit(v):
    return np.asarray(v, float) / np.linalg.norm(v)


def _sphere_point(a):
    return np.array([math.cos(a[1]) * math.sin(a[0]), math.sin(a[1]),
                     math.cos(a[1]) * math.cos(a[0])])


def _mirror_point(eye, L, r):
    """The point of the sphere (center 0, radius r) whose reflected light ray
    R = L - 2 (N.L) N points straight at the eye (found by minimizing 1 - R.V)."""
    from scipy.optimize import minimize

    def miss(a):
        N = _sphere_point(a)
        return 1.0 - (L - 2 * (N @ L) * N) @ _unit(eye - r * N)

    best = minimize(miss, [0.0, 0.0], method="Nelder-Mead",
                    options=dict(xatol=1e-12, fatol=1e-15))
    assert best.fun < 1e-12
    return r * _sphere_point(best.x)


def _half_vector_point(eye, L, r):
    """The point of the sphere where N lies along H = normalize(V - L) (fixed point)."""
    N = np.array([0.0, 0.0, 1.0])
    for _ in range(200):
        N = _unit(_unit(eye - r * N) - L)
    assert np.allclose(N, _unit(_unit(eye - r * N) - L), atol=1e-12)
    return r * N


@pytest.mark.parametrize("shading, shininess", [("phong", 60), ("blinn-phong", 240)])
@pytest.mark.parametrize("travel", [(-0.4, -0.5, -1), (0.7, -0.2, -1), (-0.3, 0.6, -0.8)])
def test_specular_peak_sits_where_the_reflection_puts_it(shading, shininess, travel):
    # only the specular term (no diffuse, no ambient), a sharp exponent; the brightest
    # pixel lies where the geometry says: Phong's where R points at the eye, Blinn's
    # where N is along H (on a sphere they are the same point, found two ways here)
    eye = np.array([0.0, 0.0, 3.0])
    L = _unit(travel)
    peak = (_mirror_point(eye, L, 1.0) if shading == "phong"
            else _half_vector_point(eye, L, 1.0))
    W = H = 201
    cam = camera(tuple(eye))
    mat = material(shading, diffuse=0.0, specular=1.0, shininess=shininess)
    img = render(frame([obj(trimesh.creation.icosphere(subdivisions=5), mat)], size=(W, H),
                       cam=cam, lights=[directional(travel, intensity=0.9)]))
    red = img[..., 0].astype(int)
    assert abs(red.max() - level(0.9)) <= 1  # the peak itself: (R.V)^n = 1
    want = project(cam, W, H, [peak])[0]
    assert np.linalg.norm(want - [W / 2, H / 2]) > 20  # well off the center
    for y, x in np.argwhere(red == red.max()):
        assert np.hypot(x + 0.5 - want[0], y + 0.5 - want[1]) <= 1.5, ((x, y), want)


# ---------------------------------------------------------------- antialias, against geometry


def _square_coverage(px, py, a, b, c):
    """Exact area of the pixel [px, px + 1] x [py, py + 1] where a x + b y + c >= 0."""
    poly = [(px, py), (px + 1, py), (px + 1, py + 1), (px, py + 1)]
    out = []
    for k in range(4):
        p, q = poly[k - 1], poly[k]
        dp, dq = a * p[0] + b * p[1] + c, a * q[0] + b * q[1] + c
        if (dp >= 0) != (dq >= 0):
            t = dp / (dp - dq)
            out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
        if dq >= 0:
            out.append(q)
    if len(out) < 3:
        return 0.0
    xs, ys = np.array(out).T
    return 0.5 * abs(xs @ np.roll(ys, -1) - ys @ np.roll(xs, -1))


@pytest.mark.parametrize("theta", [7, 23, 52, 113, 150])
def test_antialias_2_halves_the_edge_error_against_exact_coverage(theta):
    # a half-plane (a large quad) with one slanted edge across an orthographic view,
    # lit to exactly 1 (ambient 1, linear): each pixel's value should be the area it
    # covers. The mean error at antialias 2 is at most about half that at 1.
    W = H = 64
    o = np.array([32.3, 30.1])  # a point of the edge, in pixels
    d = np.array([math.cos(math.radians(theta)), math.sin(math.radians(theta))])
    n = np.array([-d[1], d[0]])  # toward the covered side
    corners = [o - 200 * d, o + 200 * d, o + 200 * d + 200 * n, o - 200 * d + 200 * n]
    to_world = [[c[0] / (H / 2) - W / H, 1 - c[1] / (H / 2), 0.0] for c in corners]
    faces = [[0, 1, 2], [0, 2, 3]]
    if np.cross(np.subtract(to_world[1], to_world[0]), np.subtract(to_world[2], to_world[0]))[2] < 0:
        faces = [[0, 2, 1], [0, 3, 2]]  # counter-clockwise seen from +Z
    plane = obj(trimesh.Trimesh(vertices=to_world, faces=faces, process=False),
                material("flat", diffuse=1.0))
    cam = camera(projection="orthographic", height=2.0)
    exact = np.array([[_square_coverage(x, y, n[0], n[1], -(n @ o)) for x in range(W)]
                      for y in range(H)])
    assert 0.3 < exact.mean() < 0.7 and ((exact > 0) & (exact < 1)).sum() > 50
    err = {}
    for aa in (1, 2):
        img = render(frame([plane], size=(W, H), cam=cam, ambient=1.0, antialias=aa))
        err[aa] = np.abs(img[..., 0] / 255.0 - exact).mean()
    assert err[2] <= 0.55 * err[1], err


# ---------------------------------------------------------------- lights, against the formula


@pytest.mark.parametrize("offset", [(0.0, 0.0), (0.8, -0.5)])
def test_point_light_falloff(offset):
    # a point light at several distances from the point the center pixel sees (the
    # origin, normal +Z): I = kd * (-N.L) / (1 + (d / range)^2), ambient 0
    W, H = 81, 61
    plane = obj(quad(-3, 3, -3, 3), material("phong", diffuse=0.9))
    seen = []
    for height in (0.25, 0.5, 1.0, 2.0, 3.5, 6.0):
        at = np.array([offset[0], offset[1], height])
        d = np.linalg.norm(at)
        light = point_light(at, range_=2.0)
        img = render(frame([plane], size=(W, H), lights=[light], ambient=0.0))
        expect = 0.9 * (height / d) / (1 + (d / 2.0) ** 2)
        assert abs(int(img[30, 40, 0]) - level(expect)) <= 1, (height, img[30, 40], expect)
        seen.append(int(img[30, 40, 0]))
    assert len(set(seen)) == len(seen)  # distinct values: the falloff is really measured
    # range scales distance; intensity scales the light
    img = render(frame([plane], size=(W, H), ambient=0.0,
                       lights=[point_light((0, 0, 3.0), range_=6.0, intensity=0.5)]))
    assert abs(int(img[30, 40, 0]) - level(0.9 * 0.5 / (1 + 0.25))) <= 1


def test_two_colored_lights_add_per_channel():
    # a red light and a blue one from different directions onto a colored Phong plane:
    # each channel is the formula's sum, and the lights' contributions simply add
    W, H = 81, 61
    mat = material("phong", color=(0.9, 0.8, 0.7), diffuse=0.8, specular=0.4, shininess=6)
    plane = obj(quad(-3, 3, -3, 3), mat)
    red = directional((0.5, 0.2, -1), color=(1, 0, 0), intensity=0.7)
    blue = directional((-0.4, -0.3, -1), color=(0, 0, 1), intensity=0.6)
    P, N, eye = np.zeros(3), np.array([0, 0, 1.0]), np.array([0, 0, 3.0])
    got = {}
    for name, lights in (("none", []), ("red", [red]), ("blue", [blue]), ("both", [red, blue])):
        img = render(frame([plane], size=(W, H), lights=lights))
        got[name] = img[30, 40].astype(int)
        expect = level(formula(P, N, eye, mat, lights, 0.25))
        assert np.abs(got[name] - expect).max() <= 1, (name, got[name], expect)
    ambient = level(np.array(mat.color) * 0.8 * 0.25)
    assert (np.abs(got["none"] - ambient) <= 1).all()
    # red lights only the red channel, blue only the blue; green keeps the ambient
    assert got["red"][0] > got["none"][0] + 40 and abs(got["red"][2] - got["none"][2]) <= 1
    assert got["blue"][2] > got["none"][2] + 40 and abs(got["blue"][0] - got["none"][0]) <= 1
    assert abs(got["both"][1] - got["none"][1]) <= 1
    added = got["red"] + got["blue"] - got["none"]
    assert np.abs(got["both"] - added).max() <= 2
    # nothing clamped, so the sum is the formula's and not a saturation
    assert got["both"].max() < 250


def test_wireframe_refuses_face_edges_that_do_not_fit():
    import dataclasses

    sph = trimesh.creation.icosphere(subdivisions=1)
    good = obj(sph, material("wireframe"))
    for bad in (np.zeros((3, 3), np.int32), np.full((len(sph.faces), 3), len(sph.edges_unique))):
        with pytest.raises(ValueError, match="face_edges"):
            render(frame([dataclasses.replace(good, face_edges=bad)]))
    fine = dataclasses.replace(good, face_edges=sph.faces_unique_edges.astype(np.int32))
    assert (render(frame([fine])) == render(frame([good]))).all()


# ---------------------------------------------------------------- what a fuzz campaign found (issue 19)

def test_a_camera_whose_projection_overflows_is_a_clean_error():
    q = [obj(quad(-1, 1, -1, 1), material("wireframe"))]
    for cam in (camera(fov=1e-320), camera(projection="orthographic", height=1e-320)):
        with pytest.raises(ValueError, match="projection is not finite"):
            render(frame(q, cam=cam))


def _bad(value: float) -> ObjectState:
    """A quad, one corner of it at `value` (NaN or an infinity)."""
    mesh = quad(-1, 1, -1, 1)
    thing = obj(mesh, material("wireframe"))
    vertices = np.array(thing.vertices)
    vertices[2, :2] = value
    return ObjectState(name="bad", world=np.eye(4), vertices=vertices, faces=thing.faces,
                       vertex_normals=thing.vertex_normals, edges=thing.edges,
                       material=thing.material)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_the_line_kernels_never_index_with_coordinates_that_are_not_finite(value):
    from animator.render import lines

    # straight to the kernels: edge 0 has a NaN / infinite end, edge 1 is fine
    clip = np.array([[0.0, 0.0, 0.0, 1.0], [value, 0.5, 0.0, 1.0], [0.5, 0.5, 0.0, 1.0]])
    edges = np.array([[0, 1], [0, 2]], np.int32)
    seg = np.zeros((2, 6))
    valid = np.zeros(2, np.int8)
    lines.project_lines(edges, np.ones(2, np.int8), clip, 100.0, 64, 48, 0.0, 0.0, seg, valid)
    assert valid.tolist() == [0, 1]
    rows = np.zeros((2, 2), np.int64)
    lines.line_rows(seg, valid, 1, 48, rows)
    assert rows[0, 0] > rows[0, 1]  # no rows for the edge not drawn
    assert 0 <= rows[1, 0] <= rows[1, 1] <= 47


def test_a_frame_with_vertices_that_are_not_finite_draws_what_is_finite():
    # In a process of its own: a crash (the kernels indexing with NaN) is a failed test,
    # not a dead test run. Every shading, NaN and both infinities.
    import subprocess
    import sys
    from pathlib import Path

    here = Path(__file__).resolve().parent
    script = f"""
import sys
sys.path[:0] = [{str(here)!r}, {str(here.parent)!r}]
from dataclasses import replace
import test_render as t
from animator.render import render
from builders import frame, material, obj

for shading in ("wireframe", "hidden-line", "flat", "gouraud", "phong"):
    good = obj(t.quad(-0.5, 0.5, -0.5, 0.5, z=-1.0), material(shading))
    alone = render(frame([good]))
    for value in ("nan", "inf", "-inf"):
        bad = replace(t._bad(float(value)), material=material(shading))
        both = render(frame([bad, good]))
        nothing = render(frame([bad]))
        print(shading, value, int(alone.sum() > 0), int(nothing.sum() <= both.sum()))
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    rows = [line.split() for line in done.stdout.splitlines()]
    assert len(rows) == 15 and all(row[2:] == ["1", "1"] for row in rows), done.stdout


def test_frames_drawn_in_turn_in_one_workspace_equal_each_drawn_afresh():
    """gather keeps what the last frame left (transforms of unmoved objects, the small
    meshes stacked for its one transform call): a sequence in which some objects move,
    one leaves, a wireframe turns (its back edges from the transformed positions) and a
    mesh big enough for the parallel transform stays, drawn in one workspace, gives
    the pictures each frame gives drawn on its own."""
    import dataclasses

    from animator.render.frame import draw
    from animator.render.pipeline import PARALLEL_MIN, Workspace

    big = trimesh.creation.icosphere(subdivisions=6, radius=0.5)
    assert len(big.vertices) >= PARALLEL_MIN

    def at(x, y):
        w = np.eye(4)
        w[:3, 3] = (x, y, 0.0)
        return w

    # each ball its own arrays (meshes of their own), as distinct objects bring
    small = [obj(trimesh.creation.icosphere(subdivisions=1 + k % 2, radius=0.2 + 0.03 * k),
                 material("phong", color=(0.2 * k, 0.5, 0.9)), world=at(-1.2 + 0.6 * k, 0.6),
                 name=f"b{k}") for k in range(5)]
    wire = obj(trimesh.creation.box(extents=(0.5, 0.5, 0.5)), material("wireframe"),
               world=at(0.9, -0.6), name="wire")
    large = obj(big, material("gouraud"), world=at(-0.6, -0.6), name="big")
    frames = []
    for step in range(4):
        moved = [dataclasses.replace(o, world=at(-1.2 + 0.6 * k, 0.6 + 0.1 * step * (k % 2)))
                 for k, o in enumerate(small)]
        turn = trimesh.transformations.rotation_matrix(0.4 * step, (0.3, 1.0, 0.2))
        spun = dataclasses.replace(wire, world=at(0.9, -0.6) @ turn)
        objects = moved[:4] + ([moved[4]] if step != 2 else []) + [spun, large]
        frames.append(frame(objects, size=(96, 64), cam=camera(position=(0, 0, 4))))
    ws = Workspace()
    in_turn = [draw(f, ws).image.copy() for f in frames + frames[:1]]
    afresh = [draw(f, Workspace()).image for f in frames + frames[:1]]
    for k, (a, b) in enumerate(zip(in_turn, afresh)):
        assert np.array_equal(a, b), k
    assert len(np.unique(in_turn[0].reshape(-1, 3), axis=0)) > 20  # a picture, not a blank
