"""Textures outside the renderer: every primitive's UVs as the contract states them, the
render mesh's split along UV seams, the mip pyramid, texture files and their errors,
`material.texture` in the loader, the timeline and the frame state."""
from __future__ import annotations

import os
import textwrap

import numpy as np
import pytest
from PIL import Image

import animator
from animator.errors import StoryboardError
from animator.scene.mesh import build_render_mesh
from animator.scene.texture import Texture, build_texture, mip_levels, next_level
from animator.storyboard import load
from animator.storyboard.loader import loads
from animator.storyboard.meshes import PRIMITIVES, primitive

from builders import Yaml, small_board


def write_png(path, pixels) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.asarray(pixels, np.uint8)).save(path)


def quadrants() -> np.ndarray:
    """A 2 x 2 image: top-left red, top-right green, bottom-left blue, bottom-right
    white (row 0 is the top)."""
    return np.array([[[255, 0, 0], [0, 255, 0]], [[0, 0, 255], [255, 255, 255]]], np.uint8)


def texel(uv, image: np.ndarray) -> tuple:
    """The texel of `image` at UV (OpenGL's: (0, 0) the bottom-left), nearest."""
    h, w = image.shape[:2]
    u, v = uv
    col = min(int(np.floor(u * w)), w - 1)
    row = min(int(np.floor((1 - v) * h)), h - 1)
    return tuple(int(c) for c in image[row, col])


RED, GREEN, BLUE, WHITE = (255, 0, 0), (0, 255, 0), (0, 0, 255), (255, 255, 255)


def corner_uvs_at(mesh, point, normal=None):
    """The UVs of the face corners at `point` (of faces whose normal is `normal`)."""
    corners = mesh.vertices[mesh.faces]
    found = np.linalg.norm(corners - np.asarray(point), axis=2) < 1e-9
    if normal is not None:
        tri = corners
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        found &= (n @ np.asarray(normal, float) > 0.999)[:, None]
    return mesh.corner_uvs[found]


def inward(uvs, amount=1e-3):
    """UVs pulled slightly toward the square's center (to pick a corner texel)."""
    return [0.5 + (np.asarray(uv) - 0.5) * (1 - amount) for uv in uvs]


# ---------------------------------------------------------------- primitives

def test_the_plane_is_upright_seen_from_above_with_minus_z_up():
    mesh = primitive("plane", size=(4.0, 2.0))
    image = quadrants()
    # seen from above, -Z up: the far left corner (-x, -z) is the image's top left
    for point, color in (((-2, 0, -1), RED), ((2, 0, -1), GREEN), ((-2, 0, 1), BLUE),
                         ((2, 0, 1), WHITE)):
        uvs = inward(corner_uvs_at(mesh, point))
        assert uvs and all(texel(uv, image) == color for uv in uvs), point
    # u = x / size_x + 1/2, v = 1/2 - z / size_z exactly
    corners = mesh.vertices[mesh.faces]
    assert np.allclose(mesh.corner_uvs[..., 0], corners[..., 0] / 4 + 0.5)
    assert np.allclose(mesh.corner_uvs[..., 1], 0.5 - corners[..., 2] / 2)


# (outward normal, the corner seen at the image's top-left, top-right, bottom-left),
# upright seen from outside with +Y up; top with -Z up, bottom with +Z up
BOX_FACES = {
    "+z": ((0, 0, 1), (-1, 1, 1), (1, 1, 1), (-1, -1, 1)),
    "-z": ((0, 0, -1), (1, 1, -1), (-1, 1, -1), (1, -1, -1)),
    "+x": ((1, 0, 0), (1, 1, 1), (1, 1, -1), (1, -1, 1)),
    "-x": ((-1, 0, 0), (-1, 1, -1), (-1, 1, 1), (-1, -1, -1)),
    "+y": ((0, 1, 0), (-1, 1, -1), (1, 1, -1), (-1, 1, 1)),
    "-y": ((0, -1, 0), (-1, -1, 1), (1, -1, 1), (-1, -1, -1)),
}


@pytest.mark.parametrize("face", BOX_FACES)
def test_each_box_face_shows_the_whole_image_upright_from_outside(face):
    size = np.array([2.0, 4.0, 6.0])
    mesh = primitive("box", size=tuple(size))
    normal, top_left, top_right, bottom_left = BOX_FACES[face]
    image = quadrants()
    for corner, color in ((top_left, RED), (top_right, GREEN), (bottom_left, BLUE)):
        uvs = inward(corner_uvs_at(mesh, np.array(corner) * size / 2, normal))
        assert uvs and all(texel(uv, image) == color for uv in uvs), (face, corner)


def test_spheres_go_from_minus_z_through_plus_x_and_up_from_the_south_pole():
    for mesh in (primitive("uv_sphere"), primitive("icosphere")):
        corners = mesh.vertices[mesh.faces]
        uv = mesh.corner_uvs
        on = lambda p: np.linalg.norm(corners - np.array(p, float), axis=2) < 1e-9
        # +X on the equator is a quarter turn from -Z
        assert np.allclose(uv[on((1, 0, 0))], [0.25, 0.5])
        assert np.allclose(uv[on((0, 0, 1))], [0.5, 0.5])
        assert np.allclose(uv[on((-1, 0, 0))], [0.75, 0.5])
        assert np.allclose(uv[on((0, 1, 0))][:, 1], 1.0)  # north pole
        assert np.allclose(uv[on((0, -1, 0))][:, 1], 0.0)  # south pole
        # -Z is the seam: 0 on one side, 1 on the other
        assert set(np.round(uv[on((0, 0, -1))][:, 0], 9)) == {0.0, 1.0}
        # v is the latitude from the south pole, u the longitude, everywhere
        lat = np.degrees(np.arcsin(np.clip(corners[..., 1], -1, 1)))
        assert np.allclose(uv[..., 1], (lat + 90) / 180, atol=1e-9)
        off_axis = np.hypot(corners[..., 0], corners[..., 2]) > 1e-6
        lon = np.arctan2(corners[..., 0], -corners[..., 2]) / (2 * np.pi)
        apart = np.mod(uv[..., 0] - lon + 0.5, 1.0) - 0.5  # around the circle
        assert np.allclose(apart[off_axis], 0, atol=1e-9)


def test_capsule_v_runs_along_the_meridian():
    mesh = primitive("capsule", radius=0.5, height=2.0)
    corners = mesh.vertices[mesh.faces]
    uv = mesh.corner_uvs
    length = np.pi * 0.5 + 1.0  # two quarter circles of radius 0.5 and the 1-long side
    for point, v in (((0, -1, 0), 0.0), ((0, 1, 0), 1.0),
                     ((0.5, -0.5, 0), (np.pi / 4) / length),
                     ((0.5, 0.5, 0), (np.pi / 4 + 1) / length)):
        at = np.linalg.norm(corners - np.array(point, float), axis=2) < 1e-9
        assert at.any() and np.allclose(uv[at][:, 1], v), point
    assert np.allclose(uv[np.linalg.norm(corners - [0.5, 0.5, 0], axis=2) < 1e-9][:, 0], 0.25)


@pytest.mark.parametrize("name", ["cylinder", "cone"])
def test_cylinder_and_cone_sides_wrap_around_and_caps_are_planar(name):
    mesh = primitive(name, radius=0.5, height=2.0)
    corners = mesh.vertices[mesh.faces]
    uv = mesh.corner_uvs
    n = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    side = np.abs(n[:, 1]) < 0.999
    assert np.allclose(uv[side][..., 1], corners[side][..., 1] / 2 + 0.5)
    at_x = side[:, None] & (np.linalg.norm(corners - [0.5, -1, 0], axis=2) < 1e-9)
    assert np.allclose(uv[at_x][:, 0], 0.25)
    bottom = n[:, 1] < -0.999
    # the bottom seen from below with +Z up: +X is to the right, +Z up in the image
    assert np.allclose(uv[bottom][..., 0], corners[bottom][..., 0] + 0.5)
    assert np.allclose(uv[bottom][..., 1], corners[bottom][..., 2] + 0.5)
    top = n[:, 1] > 0.999
    if name == "cylinder":
        assert np.allclose(uv[top][..., 0], corners[top][..., 0] + 0.5)
        assert np.allclose(uv[top][..., 1], 0.5 - corners[top][..., 2])
    else:
        assert not top.any()


def test_torus_v_goes_around_the_tube_from_the_outer_equator_over_the_top():
    mesh = primitive("torus", major_radius=1.0, minor_radius=0.25)
    corners = mesh.vertices[mesh.faces]
    uv = mesh.corner_uvs
    for point, expected in (((0, 0.25, -1), (0.0, 0.25)), ((1.0, 0.25, 0), (0.25, 0.25)),
                            ((0.75, 0, 0), (0.25, 0.5)), ((0, -0.25, 1), (0.5, 0.75))):
        at = np.linalg.norm(corners - np.array(point, float), axis=2) < 1e-9
        assert at.any() and np.allclose(np.mod(uv[at], 1.0), expected), point


@pytest.mark.parametrize("name", list(PRIMITIVES))
def test_no_face_spans_a_seam(name):
    """Faces around a seam (a sphere's, a cylinder's side, a torus) jump less than half
    the image; faces that show the whole image (a box's, a plane's, a cap's) stay in it."""
    params = {"icosphere": {"subdivisions": 2}}.get(name, {})
    mesh = primitive(name, **params)
    uv = mesh.corner_uvs
    assert uv.shape == (len(mesh.faces), 3, 2) and np.isfinite(uv).all()
    corners = mesh.vertices[mesh.faces]
    n = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    flat = np.abs(n[:, 1]) > 0.999 * np.linalg.norm(n, axis=1)
    around = ~flat if name not in ("box", "plane") else np.zeros(len(uv), bool)
    # the coordinates that wrap: u around the axis (v too round a torus's tube); the
    # sides of a cylinder or cone span their whole height in v, as they should
    wrapping = [0, 1] if name in ("torus", "uv_sphere", "icosphere", "capsule") else [0]
    if around.any():
        faces = uv[around][..., wrapping]
        jump = np.abs(faces[:, :, None, :] - faces[:, None, :, :]).max()
        assert jump < 0.5, f"{name}: a face spans {jump:.3f} of the image"
        assert uv[around].min() >= -1e-9 and uv[around].max() < 1.5
    if (~around).any():
        assert uv[~around].min() >= -1e-9 and uv[~around].max() <= 1 + 1e-9


def test_seams_split_render_vertices_but_not_the_light():
    mesh = primitive("uv_sphere")
    plain = build_render_mesh(mesh.vertices, mesh.faces, 30.0)
    split = build_render_mesh(mesh.vertices, mesh.faces, 30.0, mesh.corner_uvs)
    assert split.vertex_count > plain.vertex_count  # the seam's vertices come twice
    # every render vertex has one UV: its corners agree
    assert np.array_equal(split.uvs[split.corner_vertex], mesh.corner_uvs.reshape(-1, 2))
    # and the normals of the two copies of a seam vertex are the same (one fan)
    normals = split.normals(mesh.vertices)
    plain_normals = plain.normals(mesh.vertices)
    assert np.array_equal(normals[split.faces], plain_normals[plain.faces])
    assert np.array_equal(split.positions(mesh.vertices)[split.faces],
                          plain.positions(mesh.vertices)[plain.faces])


def test_a_box_keeps_its_24_render_vertices_and_smooth_true_still_splits_uvs():
    mesh = primitive("box")
    assert build_render_mesh(mesh.vertices, mesh.faces, 30.0, mesh.corner_uvs).vertex_count == 24
    smooth = build_render_mesh(mesh.vertices, mesh.faces, 180.0, mesh.corner_uvs)
    assert smooth.vertex_count > 8  # the light is smooth, the image still per face
    assert len(set(smooth.render_to_fan.tolist())) == 8


# ---------------------------------------------------------------- the mip pyramid

def test_mip_levels_are_box_filters_of_the_level_above():
    rng = np.random.default_rng(3)
    texels = rng.random((16, 8, 3)).astype(np.float32)
    levels = mip_levels(texels)
    assert [lvl.shape[:2] for lvl in levels] == [(16, 8), (8, 4), (4, 2), (2, 1), (1, 1)]
    for above, below in zip(levels, levels[1:]):
        h, w = above.shape[:2]
        if h % 2 == 0 and w % 2 == 0:
            expect = above.astype(np.float64).reshape(h // 2, 2, w // 2, 2, 3).mean(axis=(1, 3))
        else:  # a side of 1 stays 1
            expect = above.astype(np.float64).reshape(h // 2, 2, 1, 1, 3).mean(axis=(1, 3))
        assert np.allclose(below, expect, atol=1e-7)
        assert below.dtype == np.float32 and below.flags.c_contiguous
        assert not below.flags.writeable
    assert np.allclose(levels[-1][0, 0], texels.astype(np.float64).mean(axis=(0, 1)), atol=1e-6)


def test_odd_sizes_are_resampled_by_area_and_keep_the_mean():
    rng = np.random.default_rng(5)
    texels = rng.random((7, 5, 3))
    level = next_level(texels)
    assert level.shape == (3, 2, 3)
    assert np.allclose(level.mean(axis=(0, 1)), texels.mean(axis=(0, 1)))
    # one row of 3 -> 1: each texel counts a third
    row = np.arange(3.0).reshape(1, 3, 1)
    assert np.allclose(next_level(row), [[[1.0]]])
    # a row of 5 -> 2: the first new texel covers 2.5 old ones
    row = np.array([1.0, 2.0, 3.0, 4.0, 5.0]).reshape(1, 5, 1)
    assert np.allclose(next_level(row).reshape(-1), [(1 + 2 + 0.5 * 3) / 2.5,
                                                      (0.5 * 3 + 4 + 5) / 2.5])
    assert [lvl.shape[:2] for lvl in mip_levels(np.zeros((7, 5, 3)))] == \
        [(7, 5), (3, 2), (1, 1)]


def test_texels_are_linearised_once_under_srgb():
    pixels = np.array([[[0, 128, 255]]], np.uint8)
    srgb = build_texture(pixels, "srgb")
    linear = build_texture(pixels, "linear")
    assert np.allclose(srgb.levels[0][0, 0], [0.0, 0.21586050, 1.0], atol=1e-6)
    assert np.allclose(linear.levels[0][0, 0], [0.0, 128 / 255, 1.0], atol=1e-7)
    assert srgb.size == (1, 1) and srgb.filter == "trilinear" and srgb.wrap == "repeat"
    with pytest.raises(ValueError, match="filter"):
        build_texture(pixels, "srgb", filter="cubic")


# ---------------------------------------------------------------- material.texture

def textured_board(texture: str, **more) -> str:
    return small_board(materials={"tiles": {"color": "white", "texture": Yaml(texture)}},
                       objects={"ball": {"mesh": "plane", "material": "tiles"}}, **more)


@pytest.fixture
def folder(tmp_path):
    write_png(tmp_path / "textures" / "checker.png", quadrants())
    return tmp_path


def board_at(folder, text: str, name: str = "t.yaml"):
    path = folder / name
    path.write_text(text)
    return path


def test_a_texture_reaches_the_frame_state(folder):
    sb = load(board_at(folder, textured_board(
        "{file: textures/checker.png, repeat: [4, 2], offset: [0.5, 0], filter: nearest, "
        "wrap: mirror}")))
    spec = sb.materials["tiles"].texture
    assert spec.image.size == (2, 2) and spec.repeat == (4.0, 2.0)
    assert spec.filter == "nearest" and spec.wrap == "mirror"
    state = animator.timeline(sb).at(0)
    obj = state.objects[0]
    material = obj.material
    assert isinstance(material.texture, Texture)
    assert material.texture.filter == "nearest" and material.texture.wrap == "mirror"
    assert np.array_equal(material.texture_repeat, [4.0, 2.0])
    assert np.array_equal(material.texture_offset, [0.5, 0.0])
    # the top-left texel is red, linearised
    assert np.allclose(material.texture.levels[0][0, 0], [1, 0, 0])
    assert obj.uvs.shape == (len(obj.vertices), 2) and obj.uvs.dtype == np.float64


def test_a_bare_file_gets_the_defaults(folder):
    sb = load(board_at(folder, textured_board("textures/checker.png")))
    material = animator.timeline(sb).at(0).objects[0].material
    assert material.texture.filter == "trilinear" and material.texture.wrap == "repeat"
    assert np.array_equal(material.texture_repeat, [1, 1])
    assert np.array_equal(material.texture_offset, [0, 0])


def test_an_untextured_material_has_none(folder):
    state = animator.timeline(loads(small_board(), "t.yaml")).at(0)
    assert state.objects[0].material.texture is None
    assert np.array_equal(state.objects[0].material.texture_repeat, [1, 1])
    assert state.objects[0].uvs is not None  # an icosphere has UVs all the same


def test_texture_offset_and_repeat_are_keyed_both_ways(folder):
    text = textured_board("{file: textures/checker.png, repeat: 2}", keyframes=[
        {"at": "0s"},
        {"at": "1s", "tiles": {"texture": {"offset": [1, 0], "ease": "in-quad"}}},
    ])
    sb = load(board_at(folder, text))
    tl = animator.timeline(sb)
    assert tl.value("tiles.texture.offset", 0.5).tolist() == [0.25, 0.0]  # in-quad: 1/4
    assert tl.value("tiles.texture.repeat", 0.5).tolist() == [2.0, 2.0]
    dotted = textured_board("textures/checker.png", keyframes=[
        {"at": "0s"}, {"at": "1s", "tiles": {"texture.repeat": [3, 1]}}])
    tl = animator.timeline(load(board_at(folder, dotted, "d.yaml")))
    assert np.allclose(tl.at(0.5).objects[0].material.texture_repeat, [2.0, 1.0])


def test_texture_tracks_take_options(folder):
    text = small_board(
        materials={"tiles": {"texture": "textures/checker.png",
                             "tracks": {"texture.offset": {"loop": "cycle"}}}},
        objects={"ball": {"mesh": "plane", "material": "tiles"}},
        keyframes=[{"at": "0s"}, {"at": "1s", "tiles": {"texture": {"offset": [1, 0]}}}],
        output={"duration": "2s"})
    tl = animator.timeline(load(board_at(folder, text)))
    assert np.allclose(tl.value("tiles.texture.offset", 1.5), [0.5, 0])


def test_a_mesh_files_texture_is_used_when_the_material_names_none(folder):
    (folder / "m").mkdir()
    (folder / "m" / "quad.obj").write_text(
        "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
        "usemtl skin\nf 1/1 2/2 3/3\n")
    (folder / "m" / "quad.mtl").write_text("newmtl skin\nmap_Kd skin.png\n")
    write_png(folder / "m" / "skin.png", quadrants()[::-1])
    text = small_board(objects={
        "ball": None, "a": {"mesh": {"file": "m/quad.obj"}},
        "b": {"mesh": {"file": "m/quad.obj"},
              "material": {"texture": "textures/checker.png"}},
        "c": {"mesh": "box"}}, keyframes=None)
    state = animator.timeline(load(board_at(folder, text))).at(0)
    a, b, c = state.objects
    assert a.material.texture is not None and a.material.texture.source == "m/skin.png"
    assert b.material.texture.source == "textures/checker.png"
    assert c.material.texture is None


# ---------------------------------------------------------------- bad textures

def texture_error(folder, texture: str, *fragments: str, line: int = 5):
    with pytest.raises(StoryboardError) as info:
        load(board_at(folder, textured_board(texture)))
    err = info.value
    assert err.location is not None and err.location.line == line, str(err)
    for fragment in fragments:
        assert fragment in str(err), f"{fragment!r} not in {err}"
    return err


def test_a_missing_texture_names_its_line_and_suggests(folder):
    texture_error(folder, "textures/checkr.png", "does not exist",
                  "did you mean 'checker.png'?")


def test_a_texture_that_is_not_png_or_jpeg(folder):
    (folder / "textures" / "fake.png").write_bytes(b"GIF89a....")
    texture_error(folder, "textures/fake.png", "a GIF", "must be PNG or JPEG")
    (folder / "textures" / "notes.jpg").write_text("hello")
    texture_error(folder, "textures/notes.jpg", "must be PNG or JPEG")


def test_a_truncated_png_is_an_error_not_a_traceback(folder):
    data = (folder / "textures" / "checker.png").read_bytes()
    (folder / "textures" / "cut.png").write_bytes(data[: len(data) // 2])
    texture_error(folder, "textures/cut.png", "could not be read as PNG")


def test_a_png_cut_after_its_header_is_named_without_pillows_internals(folder):
    data = (folder / "textures" / "checker.png").read_bytes()
    (folder / "textures" / "cut.png").write_bytes(data[:40])
    err = texture_error(folder, "textures/cut.png")
    # Pillow's "cannot identify image file <_io.BytesIO object at 0x7f...>" before
    assert err.message == ("texture 'textures/cut.png' could not be read as PNG: it is "
                           "truncated or damaged past its first bytes")


@pytest.mark.parametrize("pillow_limit", [10, 5])  # 16 texels: its warning, its error
def test_pillows_decompression_bomb_limit_does_not_decide(folder, monkeypatch, recwarn,
                                                          pillow_limit):
    from animator.storyboard import textures

    write_png(folder / "textures" / "four.png", np.zeros((4, 4, 3)))
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", pillow_limit)
    sb = load(board_at(folder, textured_board("textures/four.png")))
    assert sb.materials["tiles"].texture.image.size == (4, 4)
    assert not recwarn.list, [str(w.message) for w in recwarn.list]
    assert Image.MAX_IMAGE_PIXELS == pillow_limit  # put back after
    monkeypatch.setattr(textures, "MAX_TEXELS", 10)
    err = texture_error(folder, "textures/four.png")
    assert err.message == ("texture 'textures/four.png' is 4x4; at most 10 texels "
                           "(16384x16384) are allowed")
    monkeypatch.setattr(textures, "MAX_TEXELS", 5)  # past twice ours: Pillow refuses
    err = texture_error(folder, "textures/four.png")
    assert err.message == ("texture 'textures/four.png' is over 10 texels; at most 5 "
                           "texels (16384x16384) are allowed")
    assert not recwarn.list, [str(w.message) for w in recwarn.list]


def test_a_texture_outside_the_folder(folder, tmp_path_factory):
    outside = tmp_path_factory.mktemp("outside") / "x.png"
    write_png(outside, quadrants())
    texture_error(folder, "../" + outside.parent.name + "/x.png", "outside the storyboard's folder")
    texture_error(folder, str(outside), "must be a relative path")
    (folder / "textures" / "link.png").symlink_to(outside)
    texture_error(folder, "textures/link.png", "outside the storyboard's folder")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_is_refused_without_blocking(folder):
    os.mkfifo(folder / "textures" / "pipe.png")
    texture_error(folder, "textures/pipe.png", "not a regular file")


def test_texture_keys_are_checked(folder):
    texture_error(folder, "{file: textures/checker.png, filter: cubic}",
                  "'nearest', 'bilinear' or 'trilinear'")
    texture_error(folder, "{file: textures/checker.png, wrap: clmap}", "did you mean 'clamp'?")
    texture_error(folder, "{fille: textures/checker.png}", "did you mean 'file'?")
    texture_error(folder, "{repeat: 2}", "needs a file")
    texture_error(folder, "{file: textures/checker.png, repeat: [1, 2, 3]}", "[u, v]")
    texture_error(folder, "[1, 2]", "texture must be")


def test_keying_a_textures_file_is_an_error(folder):
    text = textured_board("textures/checker.png", keyframes=[
        {"at": "0s"}, {"at": "1s", "tiles": {"texture": {"file": "textures/other.png"}}}])
    with pytest.raises(StoryboardError, match="texture file cannot be keyed") as info:
        load(board_at(folder, text))
    assert info.value.location.line == 11
    text = textured_board("textures/checker.png", keyframes=[
        {"at": "0s"}, {"at": "1s", "tiles": {"texture": {"ofset": [1, 0]}}}])
    with pytest.raises(StoryboardError, match="did you mean 'offset'"):
        load(board_at(folder, text))
    text = small_board(materials={"tiles": {"texture": "textures/checker.png",
                                            "tracks": {"texture": {"curve": "smooth"}}}},
                       objects={"ball": {"mesh": "plane", "material": "tiles"}})
    with pytest.raises(StoryboardError, match="texture.offset and texture.repeat can"):
        load(board_at(folder, text))


def test_an_error_in_an_mtl_texture_names_both_lines(folder):
    (folder / "m").mkdir()
    (folder / "m" / "quad.obj").write_text(
        "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nf 1/1 2/1 3/1\n")
    (folder / "m" / "quad.mtl").write_text("# a material\nnewmtl skin\nmap_Kd -s 1 1 1 gone.png\n")
    text = textwrap.dedent("""\
        objects:
          thing:
            mesh: {file: m/quad.obj}
        """)
    with pytest.raises(StoryboardError) as info:
        load(board_at(folder, text))
    err = info.value
    assert err.location.line == 3
    assert "'quad.mtl' line 3" in str(err) and "texture 'gone.png' does not exist" in str(err)
