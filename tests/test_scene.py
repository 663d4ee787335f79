"""Scene features through a storyboard: morph targets blended by keyed weights, meshes
from every file format, wireframes culled on the topology mesh. Each test writes a
small storyboard (and its mesh files) into tmp_path, loads it with `loads`, and
measures the rendered frame against geometry worked out here."""
from __future__ import annotations

import dataclasses
import math
import textwrap

import numpy as np
import pytest
import trimesh

import animator
from animator.errors import StoryboardError
from animator.render import render, render_buffers
from animator.render.camera import orthographic_matrix
from animator.render.pipeline import face_edges_of
from animator.storyboard.loader import loads

# An orthographic camera 5 units up +Z, view height 4 on a 64 x 64 frame: 16 pixels per
# unit, the origin at the corner between pixels (31, 31) and (32, 32).
ORTHO = """
output: {size: [64, 64]}
render: {encoding: linear, ambient: 0.25}
camera: {position: [0, 0, 5], projection: orthographic, height: 4}
lights:
  sun: {type: directional, direction: [0, 0, -1]}
"""
PX = 16


def board(folder, text: str, name: str = "x.yaml"):
    """Load storyboard `text` with mesh files looked up in `folder`."""
    return loads(textwrap.dedent(text).lstrip("\n"), str(folder / name), folder)


def obj_text(vertices, faces) -> str:
    lines = [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in vertices]
    lines += ["f " + " ".join(str(i + 1) for i in f) for f in faces]
    return "\n".join(lines) + "\n"


def rect(x0, x1, y0, y1, size=64):
    """The pixels whose centers lie in world [x0, x1] x [y0, y1] (never on an edge here)."""
    c = np.arange(size) + 0.5
    wx = (c - size / 2) / PX
    wy = (size / 2 - c) / PX
    return (((wy >= y0) & (wy <= y1))[:, None]) & (((wx >= x0) & (wx <= x1))[None, :])


UNIT_BOX = trimesh.creation.box()  # [-0.5, 0.5]^3, 8 vertices, wound outward


# ---------------------------------------------------------------- morph targets


def _morph_text(extra_morph: str = "") -> str:
    return ORTHO + f"""
materials:
  clay: {{color: white, diffuse: 0.8, specular: 0, shading: phong}}
objects:
  block:
    mesh: {{file: box.obj}}
    material: clay
    morphs:
      wide: {{file: wide.obj}}
      wedge: {{file: wedge.obj}}{extra_morph}
keyframes:
  - at: 1s
    block: {{morph: {{wide: 1, wedge: 0}}}}
  - at: 2s
    block: {{morph: {{wide: 0, wedge: 1}}}}
"""


def _morph_board(tmp_path, extra_morph: str = ""):
    v = np.asarray(UNIT_BOX.vertices)
    (tmp_path / "box.obj").write_text(obj_text(v, UNIT_BOX.faces))
    (tmp_path / "wide.obj").write_text(obj_text(v * [2, 1, 1], UNIT_BOX.faces))
    wedge = v.copy()
    wedge[(v[:, 1] > 0) & (v[:, 2] > 0), 2] -= 0.5  # the top front edge leans back
    (tmp_path / "wedge.obj").write_text(obj_text(wedge, UNIT_BOX.faces))
    return board(tmp_path, _morph_text(extra_morph))


def test_morph_weight_widens_the_silhouette(tmp_path):
    # the target doubles the box's width: at weight w its projected width is (1 + w)
    # units, 16 (1 + w) pixels, and its height stays one unit
    tl = animator.timeline(_morph_board(tmp_path))
    for t, w in ((0, 0.0), (0.25, 0.25), (0.5, 0.5), (0.75, 0.75), (1, 1.0)):
        assert tl.value("block.morph.wide", t) == pytest.approx(w)
        b = render_buffers(tl.at(t))
        half = 0.5 * (1 + w)
        assert ((b.ids >= 0) == rect(-half, half, -0.5, 0.5)).all(), t
        widths = (b.ids >= 0).sum(axis=1)
        assert widths.max() == round(PX * (1 + w))


def test_a_morphed_object_is_marked_deformed_while_its_weights_are_not_zero(tmp_path):
    # the shadow pass works out nothing per vertex array for a deformed object (its
    # vertices new every frame the weights move); at weight 0 the object keeps its own
    # unmorphed vertex array, the same in every frame state
    tl = animator.timeline(_morph_board(tmp_path))
    rest = tl.at(0).objects[0]
    assert not rest.deformed
    assert tl.at(0).objects[0].vertices is rest.vertices
    for t in (0.25, 1, 1.5):
        block = tl.at(t).objects[0]
        assert block.deformed, t
        assert block.vertices is not rest.vertices


def test_morph_moves_the_normals_too(tmp_path):
    # the wedge target tilts the front face back: Phong lights it with the blended
    # face's own normal (0, s, 1) / |.|, s = 0.5 w, as the formula says
    tl = animator.timeline(_morph_board(tmp_path))
    for t, w in ((1, 0.0), (1.5, 0.5), (2, 1.0)):
        img = render(tl.at(t))
        n = np.array([0.0, 0.5 * w, 1.0])
        n /= np.linalg.norm(n)
        expect = 0.8 * (0.25 + 0.75 * n[2])  # the light travels along -Z
        assert abs(int(img[36, 32, 0]) - round(255 * expect)) <= 1, (t, img[36, 32], expect)


def test_morph_target_with_another_vertex_count_is_refused(tmp_path):
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    extra = "\n      bad: {file: tri.obj}"
    lines = _morph_text(extra).lstrip("\n").splitlines()
    line = next(i for i, text in enumerate(lines) if "bad:" in text) + 1
    col = lines[line - 1].index("tri.obj") + 1
    with pytest.raises(StoryboardError) as info:
        _morph_board(tmp_path, extra)
    err = info.value
    assert err.location is not None and err.location.file.endswith("x.yaml")
    assert (err.location.line, err.location.col) == (line, col)  # the file name of `bad`
    assert str(err).startswith(f"{tmp_path / 'x.yaml'}:{line}:{col}: ")
    assert err.message == ("morph 'bad' of object 'block' has 3 vertices but the object's "
                           "mesh has 8; a morph target needs the same vertices in the same "
                           "order")


def test_morph_target_with_its_vertices_in_another_order_warns(tmp_path):
    v = np.asarray(UNIT_BOX.vertices)
    order = np.roll(np.arange(8), 3)
    inverse = np.argsort(order)
    (tmp_path / "box.obj").write_text(obj_text(v, UNIT_BOX.faces))
    (tmp_path / "shuffled.obj").write_text(obj_text(v[order], inverse[UNIT_BOX.faces]))
    with pytest.warns(UserWarning, match="in another order"):
        board(tmp_path, ORTHO + """
objects:
  block:
    mesh: {file: box.obj}
    morphs: {mixed: {file: shuffled.obj}}
""")


# ---------------------------------------------------------------- mesh files


def _cube_file(folder, kind: str) -> str:
    """A unit cube with a corner at the origin, [0, 1]^3, written as a `kind` file."""
    cube = UNIT_BOX.copy()
    cube.apply_translation([0.5, 0.5, 0.5])
    v, f = np.asarray(cube.vertices), np.asarray(cube.faces)
    name = f"cube.{kind}"
    if kind == "obj":
        (folder / name).write_text(obj_text(v, f))
    elif kind == "off":
        lines = ["OFF", f"{len(v)} {len(f)} 0"]
        lines += [" ".join(repr(float(c)) for c in p) for p in v]
        lines += ["3 " + " ".join(str(i) for i in t) for t in f]
        (folder / name).write_text("\n".join(lines) + "\n")
    else:  # binary STL, PLY, GLB through trimesh's exporters
        (folder / name).write_bytes(cube.export(file_type=kind))
    return name


@pytest.mark.parametrize("kind", ["obj", "stl", "ply", "off", "glb"])
def test_unit_cube_from_a_mesh_file_renders_its_footprint(tmp_path, kind):
    # seen down -Z through the orthographic camera the cube [0, 1]^3 covers exactly
    # the pixels of [0, 1]^2 (columns 32..47, rows 16..31); the face drawn is the near
    # one (z = 1: the file's winding kept outward, culling right) and lit head-on
    name = _cube_file(tmp_path, kind)
    sb = board(tmp_path, ORTHO + f"""
materials:
  clay: {{color: white, diffuse: 0.8, specular: 0, shading: flat}}
objects:
  cube: {{mesh: {{file: {name}}}, material: clay}}
""")
    assert len(sb.objects["cube"].mesh.vertices) == 8 and len(sb.objects["cube"].mesh.faces) == 12
    b = render_buffers(animator.timeline(sb).at(0))
    assert ((b.ids >= 0) == rect(0, 1, 0, 1)).all()
    proj = orthographic_matrix(4.0, 1.0, 0.1, 100.0)
    p = proj @ [0, 0, 1.0 - 5.0, 1]
    assert b.depth[24, 40] == pytest.approx(p[2] / p[3], abs=1e-9)
    assert (b.image[b.ids >= 0] == round(255 * 0.8)).all()
    # turned to show three faces, the footprint is the regular hexagon of a cube's
    # shadow along its diagonal: every pixel center inside it covered, none outside
    diagonal = ORTHO.replace("position: [0, 0, 5],",
                             "position: [5.5, 5.5, 5.5], look_at: [0.5, 0.5, 0.5],")
    sb = board(tmp_path, diagonal + f"""
objects:
  cube: {{mesh: {{file: {name}}}}}
""")
    b = render_buffers(animator.timeline(sb).at(0))
    c = np.arange(64) + 0.5
    cx, cy = np.meshgrid((c - 32) / PX, (32 - c) / PX)
    # circumradius sqrt(2/3), a corner straight up (where the view's up, +Y, points);
    # the edges' midpoints lie at 30 + 60 k degrees from it
    r = math.sqrt(2 / 3)
    from_up = np.arctan2(cy, cx) - math.pi / 2
    off_midpoint = np.mod(from_up, math.pi / 3) - math.pi / 6
    boundary = r * math.cos(math.pi / 6) / np.cos(off_midpoint)
    dist = np.hypot(cx, cy)
    drawn = b.ids >= 0
    assert drawn[dist < boundary - 0.02].all() and not drawn[dist > boundary + 0.02].any()
    assert abs(drawn.sum() - 1.5 * math.sqrt(3) * r * r * PX * PX) < 0.03 * drawn.sum()


# ---------------------------------------------------------------- wireframes and cull


@pytest.mark.parametrize("mesh, smooth", [("box", "30"), ("icosphere: {subdivisions: 2}", "false"),
                                          ("{uv_sphere: {segments: 12, rings: 6}}", "true")])
def test_wireframe_culls_on_the_topology_mesh(tmp_path, mesh, smooth):
    # the render mesh is split along creases, but each face's edges are named on the
    # topology mesh, once each: the same rows the renderer would work out from positions
    text = f"""
output: {{size: [96, 72]}}
render: {{cull: back}}
camera: {{position: [2.2, 1.6, 3.0]}}
objects:
  thing:
    mesh: {mesh}
    smooth: {smooth}
    material: {{shading: wireframe}}
"""
    if mesh.startswith("icosphere"):
        text = text.replace("mesh: icosphere", "mesh:\n      icosphere")
    state = animator.timeline(board(tmp_path, text)).at(0)
    thing = state.objects[0]
    assert thing.face_edges is not None and thing.face_edges.shape == thing.faces.shape
    derived = face_edges_of(dataclasses.replace(thing, face_edges=None))
    assert (derived == thing.face_edges).all()
    culled = render(state)
    every = render(dataclasses.replace(state, cull="none"))
    lit, all_lit = culled.any(axis=2), every.any(axis=2)
    assert (lit <= all_lit).all() and all_lit.sum() > 1.2 * lit.sum() > 0


# ---------------------------------------------------------------- the lecture's storyboard

LECTURE = __import__("pathlib").Path(__file__).resolve().parents[1] / "storyboards" / "lecture.yaml"


def _footprints(state, b):
    """Object name -> its pixels in the supersampled buffers (its faces, or for a
    wireframe its lines), and name -> its line pixels (each line object has its own
    row of line colors, in the order of the objects)."""
    masks, lines = {}, {}
    safe = np.maximum(b.ids, 0)
    for o, (f0, f1) in zip(state.objects, b.object_faces):
        if o.material.shading in ("wireframe", "hidden-line"):
            lines[o.name] = b.ids == -2 - len(lines)
        if o.material.shading == "wireframe":
            masks[o.name] = lines[o.name]
        else:
            src = b.face_of[safe]
            masks[o.name] = (b.ids >= 0) & (src >= f0) & (src < f1)
    return masks, lines


def test_lecture_spheres_are_round_apart_and_in_the_lecture_s_gray_levels():
    from animator.storyboard.loader import load

    sb = load(LECTURE)
    tl = animator.timeline(sb)
    assert sb.render.cull == "none" and sb.render.encoding == "linear"
    # the walk: one model per stage, stepping at its key; then n = 4 -> 12
    for t, shading in ((0, "wireframe"), (1.9, "wireframe"), (2, "hidden-line"),
                       (4, "flat"), (6, "gouraud"), (8, "phong"), (12, "phong")):
        assert tl.value("walk.shading", t) == shading, t
    assert tl.value("walk.specular", 7.9) == 0 and tl.value("walk.specular", 8) == 0.5
    assert [tl.value("walk.shininess", t) for t in (8, 10, 12)] == pytest.approx([4, 8, 12])
    assert all(k.label for k in sb.keyframes)
    for t in (0, 4):
        state = tl.at(t)
        b = render_buffers(state)
        masks, lines = _footprints(state, b)
        boxes = {}
        for name, mask in masks.items():
            ys, xs = np.nonzero(mask)
            boxes[name] = (xs.min(), xs.max() + 1, ys.min(), ys.max() + 1)
            w, h = xs.max() + 1 - xs.min(), ys.max() + 1 - ys.min()
            assert abs(w / h - 1) < 0.02, (t, name, w, h)  # round, not stretched
        row = sorted((boxes[n] for n in ("wireframe", "hidden_line", "flat", "gouraud", "phong")))
        for left, right in zip(row, row[1:]):
            assert right[0] - left[1] > 0.15 * (left[1] - left[0])  # clearly apart
        if t == 0:
            # the wireframe sees every edge through the sphere: far more lines than
            # hidden-line's (under cull: back the two would be the same picture)
            assert lines["wireframe"].sum() > 1.3 * lines["hidden_line"].sum() > 0
        # flat: each pixel whose samples all see one face is the lecture's level of that
        # face, round(255 * 0.8 * (0.25 + 0.75 max(0, cos theta)))
        name = "stage" if t == 4 else "flat"
        obj = next(o for o in state.objects if o.name == name)
        f0, f1 = b.object_faces[[o.name for o in state.objects].index(name)]
        tris = trimesh.transform_points(obj.vertices, obj.world)[obj.faces]
        n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        cos = np.clip(-(n @ state.lights[0].direction), 0, None)
        levels = np.floor(255 * 0.8 * (0.25 + 0.75 * cos) + 0.5).astype(int)
        aa = sb.render.antialias
        H, W = b.image.shape[:2]
        src = np.where(b.ids >= 0, b.face_of[np.maximum(b.ids, 0)], -1).reshape(H, aa, W, aa)
        one = (src == src[:, :1, :, :1]).all(axis=(1, 3))
        face = src[:, 0, :, 0]
        pure = one & (face >= f0) & (face < f1)
        assert pure.sum() > 1000
        assert (np.abs(b.image[pure][:, 0].astype(int) - levels[face[pure] - f0]) <= 1).all()
        assert len(np.unique(b.image[pure][:, 0])) >= 20  # facets, not a flat disc
