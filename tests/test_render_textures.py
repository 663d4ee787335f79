"""The renderer's textures, alpha and dither, against the mathematics: the texel a ray
cast finds, mip-mapping's mean and falling variance, mesh files' textures where their
UVs put them, straight alpha equal to the antialias samples' coverage, and a dither
that breaks a slow gradient's bands without moving its mean."""
from __future__ import annotations

import dataclasses
import textwrap

import numpy as np
import pytest

import animator
from animator.render import render, render_buffers
from animator.render.encode import srgb_decode, srgb_encode
from animator.scene.state import ObjectState
from animator.scene.texture import build_texture
from animator.storyboard import load
from builders import camera, frame, material
from test_mesh_surfaces import PLY, QUAD_MTL, QUAD_OBJ, TRIANGLE, glb, png_bytes

# ---------------------------------------------------------------- helpers


def unlit(shading: str = "phong", texture=None, repeat=(1.0, 1.0), offset=(0.0, 0.0),
          color=(1.0, 1.0, 1.0)):
    """A material whose pixel is color x texel exactly (frame ambient 1, diffuse 1)."""
    return dataclasses.replace(material(shading, color=color, diffuse=1.0), texture=texture,
                               texture_repeat=np.array(repeat, float),
                               texture_offset=np.array(offset, float))


def plane(mat, size=(2.0, 2.0), y=0.0, name="floor") -> ObjectState:
    """A plane at height y facing +Y with the contract's UVs: u = x / size_x + 1/2,
    v = 1/2 - z / size_z."""
    sx, sz = size
    v = np.array([[-sx / 2, y, sz / 2], [sx / 2, y, sz / 2], [sx / 2, y, -sz / 2],
                  [-sx / 2, y, -sz / 2]], float)
    uv = np.column_stack([v[:, 0] / sx + 0.5, 0.5 - v[:, 2] / sz])
    return ObjectState(name=name, world=np.eye(4), vertices=v,
                       faces=np.array([[0, 1, 2], [0, 2, 3]], np.int32),
                       vertex_normals=np.tile([0.0, 1.0, 0.0], (4, 1)),
                       edges=np.array([[0, 1], [1, 2], [2, 3], [3, 0]], np.int32),
                       material=mat, uvs=uv)


def distinct_texels(n: int, seed: int = 3) -> np.ndarray:
    """An n x n image whose texels all differ (so a pixel names its texel)."""
    rng = np.random.default_rng(seed)
    codes = rng.permutation(n * n)
    return np.stack([codes % 16 * 16 + 8, codes // 16 % 16 * 16 + 8,
                     np.full(n * n, 200)], -1).reshape(n, n, 3).astype(np.uint8)


def pixel_rays(cam_pos, target, fov, size):
    """World directions of the rays through every pixel center (a perspective camera
    with +Y up): (H, W, 3)."""
    w, h = size
    f = np.asarray(target, float) - cam_pos
    f /= np.linalg.norm(f)
    r = np.cross(f, [0.0, 1.0, 0.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    t = np.tan(np.radians(fov) / 2)
    xs = ((np.arange(w) + 0.5) / w * 2 - 1) * t * w / h
    ys = (1 - (np.arange(h) + 0.5) / h * 2) * t
    return f + xs[None, :, None] * r + ys[:, None, None] * u


CAM = dict(position=(0.0, 0.9, 2.2), target=(0.0, 0.0, -0.4), fov=50.0)


def perspective_plane(filter_: str, n: int = 16, size=(160, 120)):
    """A textured floor in perspective (nearest), the texture's texels all distinct;
    returns (image, texels, the texel index a ray cast finds per pixel, plane mask)."""
    pix = distinct_texels(n)
    tex = build_texture(pix, "linear", filter_, "repeat")
    state = frame([plane(unlit(texture=tex))], size=size, ambient=1.0,
                  cam=camera(position=CAM["position"], target=CAM["target"], fov=CAM["fov"]))
    image = render(state)
    pos = np.array(CAM["position"])
    d = pixel_rays(pos, CAM["target"], CAM["fov"], size)
    t = -pos[1] / d[..., 1]
    hit = pos + t[..., None] * d
    u = hit[..., 0] / 2 + 0.5
    v = 0.5 - hit[..., 2] / 2
    on = (d[..., 1] < 0) & (u > 0) & (u < 1) & (v > 0) & (v < 1)
    col = np.clip(np.floor(u * n).astype(int), 0, n - 1)
    row = np.clip(np.floor((1 - v) * n).astype(int), 0, n - 1)
    return image, pix, (row, col), on, (u, v)


# ---------------------------------------------------------------- sampling


def test_nearest_in_perspective_shows_the_texel_a_ray_cast_finds():
    image, pix, (row, col), on, _ = perspective_plane("nearest")
    expected = pix[row, col]
    # texel boundaries: a ray within 1e-3 texel of one may go either way
    match = (image == expected).all(axis=2)
    assert on.sum() > 5000
    assert match[on].mean() >= 0.99
    assert (image[~on] == 0).all()  # the background is black


def test_affine_interpolation_would_fail_the_ray_cast():
    """Interpolating UV linearly in screen space (no 1 / w) picks another texel for a
    large share of the plane's pixels: the test above can tell the two apart."""
    image, pix, (row, col), on, (u, v) = perspective_plane("nearest")
    w, h = 160, 120
    pos = np.array(CAM["position"])
    corners = np.array([[-1, 0, 1], [1, 0, 1], [1, 0, -1], [-1, 0, -1]], float)
    uvs = np.column_stack([corners[:, 0] / 2 + 0.5, 0.5 - corners[:, 2] / 2])
    # the corners on screen, by the same camera as pixel_rays
    f = np.array(CAM["target"]) - pos
    f /= np.linalg.norm(f)
    r = np.cross(f, [0.0, 1.0, 0.0])
    r /= np.linalg.norm(r)
    up = np.cross(r, f)
    t = np.tan(np.radians(CAM["fov"]) / 2)
    rel = corners - pos
    z = rel @ f
    sx = ((rel @ r) / z / (t * w / h) + 1) / 2 * w
    sy = (1 - (rel @ up) / z / t) / 2 * h
    px, py = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    au = np.zeros((h, w))
    av = np.zeros((h, w))
    for tri in ([0, 1, 2], [0, 2, 3]):
        (x0, x1, x2), (y0, y1, y2) = sx[tri], sy[tri]
        area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        b1 = ((px - x0) * (y2 - y0) - (x2 - x0) * (py - y0)) / area
        b2 = ((x1 - x0) * (py - y0) - (px - x0) * (y1 - y0)) / area
        b0 = 1 - b1 - b2
        inside = (b0 >= 0) & (b1 >= 0) & (b2 >= 0)
        au = np.where(inside, b0 * uvs[tri[0], 0] + b1 * uvs[tri[1], 0] + b2 * uvs[tri[2], 0], au)
        av = np.where(inside, b0 * uvs[tri[0], 1] + b1 * uvs[tri[1], 1] + b2 * uvs[tri[2], 1], av)
    n = pix.shape[0]
    acol = np.clip(np.floor(au * n).astype(int), 0, n - 1)
    arow = np.clip(np.floor((1 - av) * n).astype(int), 0, n - 1)
    affine_match = (pix[arow, acol] == pix[row, col]).all(axis=2)
    assert affine_match[on].mean() < 0.8
    # and the renderer is not affine
    assert ((image == pix[arow, acol]).all(axis=2))[on].mean() < 0.8


def checker(n: int = 64, check: int = 8) -> np.ndarray:
    c = ((np.indices((n, n)) // check).sum(0) % 2 * 255).astype(np.uint8)
    return np.repeat(c[:, :, None], 3, axis=2)


def horizon(filter_: str, aa: int = 1):
    """A checkerboard floor 400 units square, 50 x 50 repeats, seen from just above it
    toward the horizon: the image and the floor's pixels sorted by distance."""
    tex = build_texture(checker(), "linear", filter_, "repeat")
    size = (256, 160)
    pos = np.array([0.0, 1.0, 0.0])
    state = frame([plane(unlit(texture=tex, repeat=(50, 50)), size=(400.0, 400.0))],
                  size=size, ambient=1.0, antialias=aa,
                  cam=camera(position=pos, target=(0.0, 0.6, -10.0), fov=60.0, far=1000.0))
    image = render(state)[..., 0].astype(float)
    d = pixel_rays(pos, (0.0, 0.6, -10.0), 60.0, size)
    t = np.where(d[..., 1] < 0, -pos[1] / np.minimum(d[..., 1], -1e-12), np.inf)
    dist = t * np.linalg.norm(d, axis=2)
    # the floor, a margin of rows short of the horizon (the far plane ends it)
    on = dist < 150
    return image, dist, on


def test_trilinear_checkerboard_to_the_horizon_does_not_alias():
    image, dist, on = horizon("trilinear")
    values = image[on]
    order = np.argsort(dist[on])
    near, far = np.array_split(values[order], 2)
    assert abs(far.mean() - 127.5) <= 0.02 * 127.5
    # eight bands from near to far: the near ones resolve the checks (full contrast);
    # over the far half, where they shrink below a pixel, the variance falls band by band
    bands = [b.var() for b in np.array_split(values[order], 8)]
    assert all(a > b for a, b in zip(bands[4:], bands[5:])), bands
    assert bands[-1] < 0.05 * bands[0]


def test_without_mip_maps_the_far_checkerboard_aliases():
    """The same floor under bilinear (level 0 only) keeps its full contrast far away:
    what the trilinear test would see without the pyramid."""
    image, dist, on = horizon("bilinear")
    values = image[on][np.argsort(dist[on])]
    bands = [b.var() for b in np.array_split(values, 8)]
    assert bands[-1] > 0.5 * bands[0]


def test_wraps_repeat_clamp_and_mirror():
    pix = distinct_texels(4)
    # u from -1 to 2 across a plane seen from straight above (orthographic)
    results = {}
    for wrap in ("repeat", "clamp", "mirror"):
        tex = build_texture(pix, "linear", "nearest", wrap)
        mat = unlit(texture=tex, repeat=(3, 1), offset=(-1, 0))
        state = frame([plane(mat)], size=(120, 8), ambient=1.0,
                      cam=camera(position=(0, 5, 0), target=(0, 0, 0), up=(0, 0, -1),
                                 projection="orthographic", height=2.0 / 15))
        results[wrap] = render(state)[4]
    # column of pixel x: s = 3 (x + 1/2) / 120 - 1, texel floor(4 s) before the wrap
    s = 3 * (np.arange(120) + 0.5) / 120 - 1
    i = np.floor(4 * s).astype(int)
    row = (1 - 0.5) * 4  # v = 1/2 at the middle row: texel row 2
    expect = {"repeat": i % 4, "clamp": np.clip(i, 0, 3),
              "mirror": np.where(i % 8 < 4, i % 8, 7 - i % 8)}
    for wrap, cols in expect.items():
        assert (results[wrap] == pix[int(row), cols]).all(), wrap


def test_every_shading_model_is_textured_and_lines_are_not():
    pix = np.zeros((2, 2, 3), np.uint8)
    pix[:, 0] = (255, 0, 0)  # left half red, right half blue
    pix[:, 1] = (0, 0, 255)
    tex = build_texture(pix, "linear", "nearest", "repeat")
    cam = camera(position=(0, 5, 0), target=(0, 0, 0), up=(0, 0, -1),
                 projection="orthographic", height=2.5)
    for shading in ("flat", "gouraud", "phong", "blinn-phong"):
        img = render(frame([plane(unlit(shading, texture=tex))], size=(40, 40),
                           ambient=1.0, cam=cam))
        assert img[20, 10].tolist() == [255, 0, 0], shading
        assert img[20, 30].tolist() == [0, 0, 255], shading
    img = render(frame([plane(unlit("wireframe", texture=tex))], size=(40, 40),
                       ambient=1.0, cam=cam))
    drawn = img[(img != 0).any(axis=2)]
    assert len(drawn) and (drawn == 255).all()  # the material's white, not the texture


def test_the_texel_multiplies_the_diffuse_color_not_the_specular():
    pix = np.full((1, 1, 3), 128, np.uint8)
    tex = build_texture(pix, "linear", "nearest", "repeat")
    cam = camera(position=(0, 5, 0), target=(0, 0, 0), up=(0, 0, -1),
                 projection="orthographic", height=2.5)
    from builders import directional

    def shade(texture, specular):
        # lit from straight above, seen from straight above: D = 1, R.V = 1
        mat = dataclasses.replace(unlit("phong", texture=texture, color=(0.6, 0.4, 0.2)),
                                  diffuse=0.5, specular=specular, shininess=1)
        return render(frame([plane(mat)], size=(20, 20), ambient=0.25, cam=cam,
                            lights=[directional((0, -1, 0))]))[10, 10].astype(float)

    base = shade(None, 0.0)
    textured = shade(tex, 0.0)
    assert np.allclose(textured, np.floor(base * 128 / 255 + 0.5), atol=1)
    # the specular term is added, not multiplied: the same with and without the texture
    assert np.allclose(shade(tex, 0.3) - textured, shade(None, 0.3) - base, atol=1)


def test_offset_and_repeat_move_the_texel():
    pix = distinct_texels(4)
    tex = build_texture(pix, "linear", "nearest", "repeat")
    cam = camera(position=(0, 5, 0), target=(0, 0, 0), up=(0, 0, -1),
                 projection="orthographic", height=2.0)
    plain = render(frame([plane(unlit(texture=tex))], size=(64, 64), ambient=1.0, cam=cam))
    shifted = render(frame([plane(unlit(texture=tex, offset=(0.25, 0.0)))], size=(64, 64),
                           ambient=1.0, cam=cam))
    # s = u + 1/4: the texel one column to the right (16 pixels a texel)
    assert (shifted[:, :48] == plain[:, 16:]).all()
    tiled = render(frame([plane(unlit(texture=tex, repeat=(2, 2)))], size=(64, 64),
                         ambient=1.0, cam=cam))
    assert (tiled[:32, :32] == plain[::2, ::2]).all()


# ---------------------------------------------------------------- mesh files

BOARD = """\
version: 1
output: {{size: [64, 64], fps: 1, duration: 1s}}
render: {{shading: phong, ambient: 1, antialias: 1, encoding: linear}}
camera: {{position: [{cx}, {cy}, 2], look_at: [{cx}, {cy}, 0], fov: 45}}
materials:
  m: {{color: white, diffuse: 1, specular: 0{more}}}
objects:
  thing: {{mesh: {{file: {mesh}}}, material: m}}
"""


def footprint(folder, mesh: str, center=(0.0, 0.0), more: str = "") -> np.ndarray:
    path = folder / "scene.yaml"
    path.write_text(BOARD.format(cx=center[0], cy=center[1], mesh=mesh, more=more))
    return render(animator.timeline(load(path)).at(0))


def at(image, point, center=(0.0, 0.0)):
    """The pixel showing world point (x, y, 0) (the board's camera, 2 units away)."""
    half = 2 * np.tan(np.radians(22.5))
    x = int((point[0] - center[0]) / half * 32 + 32)
    y = int(32 - (point[1] - center[1]) / half * 32)
    return image[y, x].tolist()


QUARTERS = np.zeros((8, 8, 3), np.uint8)
QUARTERS[:4, :4] = (255, 0, 0)  # top-left red, top-right green
QUARTERS[:4, 4:] = (0, 255, 0)
QUARTERS[4:, :4] = (0, 0, 255)  # bottom-left blue, bottom-right white
QUARTERS[4:, 4:] = (255, 255, 255)


def test_an_obj_with_its_mtl_texture_shows_it_where_its_uvs_say(tmp_path):
    (tmp_path / "m").mkdir()
    (tmp_path / "m" / "quad.obj").write_text(QUAD_OBJ)
    (tmp_path / "m" / "quad.mtl").write_text(QUAD_MTL)
    (tmp_path / "m" / "skin.png").write_bytes(png_bytes(QUARTERS))
    image = footprint(tmp_path, "m/quad.obj")
    assert at(image, (-0.5, 0.5)) == [255, 0, 0]
    assert at(image, (0.5, 0.5)) == [0, 255, 0]
    assert at(image, (-0.5, -0.5)) == [0, 0, 255]
    assert at(image, (0.5, -0.5)) == [255, 255, 255]


def test_a_glb_with_an_embedded_texture(tmp_path):
    (tmp_path / "t.glb").write_bytes(glb(**TRIANGLE, normals=[[0, 0, 1]] * 3,
                                         image=png_bytes(QUARTERS)))
    # UVs (OpenGL's, flipped from glTF's): (0, 1), (1, 0.75), (0, 0) at the corners
    image = footprint(tmp_path, "t.glb", center=(0.4, 0.4))
    # uv = a (0, 1) + b (1, 0.75) at P = (b, c): uv (0.25, 0.75) -> red, (0.25, 0.25)
    # -> blue, (0.6, 0.6) -> green
    assert at(image, (0.25, 0.1875), (0.4, 0.4)) == [255, 0, 0]
    assert at(image, (0.25, 0.6875), (0.4, 0.4)) == [0, 0, 255]
    assert at(image, (0.6, 0.16), (0.4, 0.4)) == [0, 255, 0]


def test_a_ply_with_texture_coordinates_takes_the_materials_texture(tmp_path):
    (tmp_path / "t.ply").write_text(PLY.format(u="s", v="t"))
    (tmp_path / "q.png").write_bytes(png_bytes(QUARTERS))
    # corners (0, 0, 0), (1, 0, 0), (0, 1, 0) with UVs (0, 0), (1, 0.5), (0, 1):
    # uv = (b, a 0 + 0.5 b + c) at P = (b, c)
    image = footprint(tmp_path, "t.ply", center=(0.4, 0.4),
                      more=", texture: {file: q.png, filter: nearest}")
    assert at(image, (0.2, 0.1), (0.4, 0.4)) == [0, 0, 255]  # uv (0.2, 0.2)
    assert at(image, (0.2, 0.6), (0.4, 0.4)) == [255, 0, 0]  # uv (0.2, 0.7)
    assert at(image, (0.6, 0.05), (0.4, 0.4)) == [255, 255, 255]  # uv (0.6, 0.35)
    assert at(image, (0.55, 0.4), (0.4, 0.4)) == [0, 255, 0]  # uv (0.55, 0.675)


# ---------------------------------------------------------------- alpha


def edge_scene(aa: int, transparent: bool = True):
    """A flat gray quad seen orthographically (1 unit = 16 pixels), two of its edges
    slanted, over a transparent background."""
    v = np.array([[-1.31, -1.17, 0], [1.23, -1.41, 0], [1.37, 1.29, 0], [-1.13, 1.19, 0]], float)
    quad = ObjectState(name="q", world=np.eye(4), vertices=v,
                       faces=np.array([[0, 1, 2], [0, 2, 3]], np.int32),
                       vertex_normals=np.tile([0.0, 0.0, 1.0], (4, 1)),
                       edges=np.zeros((0, 2), np.int32),
                       material=material("flat", color=(0.5, 0.25, 0.75), diffuse=1.0))
    state = frame([quad], size=(64, 64), ambient=1.0, antialias=aa, transparent=transparent,
                  cam=camera(projection="orthographic", height=4.0))
    return state, v


def sample_coverage(v, aa, size=64, height=4.0):
    """The share of each pixel's aa x aa sample points inside the quad, in the test."""
    scale = size / height
    sx = (v[:, 0] * scale + size / 2)
    sy = (size / 2 - v[:, 1] * scale)
    offs = (np.arange(aa) + 0.5) / aa
    px = (np.arange(size)[:, None] + offs[None, :]).reshape(-1)
    X, Y = np.meshgrid(px, px)
    inside = np.ones(X.shape, bool)
    for k in range(4):
        x0, y0, x1, y1 = sx[k], sy[k], sx[(k + 1) % 4], sy[(k + 1) % 4]
        # counter-clockwise in the world is clockwise on screen (y down)
        inside &= (x1 - x0) * (Y - y0) - (y1 - y0) * (X - x0) <= 0
    return inside.reshape(size, aa, size, aa).mean(axis=(1, 3))


@pytest.mark.parametrize("aa", [2, 4])
def test_alpha_is_the_covered_share_of_the_antialias_samples(aa):
    state, v = edge_scene(aa)
    image = render(state)
    assert image.shape == (64, 64, 4)
    cov = sample_coverage(v, aa)
    alpha = image[..., 3].astype(float)
    assert (alpha[cov == 0] == 0).all()
    assert (alpha[cov == 1] == 255).all()
    edge = (cov > 0) & (cov < 1)
    assert edge.sum() > 50
    assert np.abs(alpha[edge] - 255 * cov[edge]).max() <= 1.0
    # colors: the mean over the covered samples only: the quad's own color at its edges
    inner = image[32, 32, :3].astype(int)
    assert (np.abs(image[edge][:, :3].astype(int) - inner) <= 1).all()
    # where nothing is drawn: alpha 0 (and black)
    assert (image[cov == 0][:, :3] == 0).all()


def test_an_opaque_frame_keeps_three_channels_and_its_edges():
    state, v = edge_scene(2, transparent=False)
    image = render(state)
    assert image.shape == (64, 64, 3)
    buffers = render_buffers(dataclasses.replace(state, transparent=True))
    assert buffers.image.shape == (64, 64, 4)


# ---------------------------------------------------------------- dither


def gradient(encoding: str, dither: bool, width: int = 512, lo: int = 100, hi: int = 104):
    """A slow horizontal gradient across the whole frame (a 2 x 1 texture, bilinear,
    its texel centers at the frame's left and right edges) and, per column, the exact
    level (the float before rounding) the renderer rounds."""
    pix = np.array([[[lo] * 3, [hi] * 3]], np.uint8)
    tex = build_texture(pix, encoding, "bilinear", "clamp")
    h = 64
    v = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], float)
    uv = np.array([[0.25, 0], [0.75, 0], [0.75, 1], [0.25, 1]], float)
    quad = ObjectState(name="q", world=np.eye(4), vertices=v * [1, h / width, 1],
                       faces=np.array([[0, 1, 2], [0, 2, 3]], np.int32),
                       vertex_normals=np.tile([0.0, 0.0, 1.0], (4, 1)),
                       edges=np.zeros((0, 2), np.int32), material=unlit(texture=tex),
                       uvs=uv)
    state = frame([quad], size=(width, h), ambient=1.0, encoding=encoding, dither=dither,
                  cam=camera(projection="orthographic", height=2.0 * h / width))
    image = render(state)[..., 0].astype(float)
    decode = srgb_decode if encoding == "srgb" else (lambda x: x)
    a, b = decode(lo / 255), decode(hi / 255)
    t = (np.arange(width) + 0.5) / width
    linear = a + (b - a) * t
    exact = 255 * (srgb_encode(linear) if encoding == "srgb" else linear)
    return image, np.broadcast_to(exact, image.shape)


def widest_band(image: np.ndarray) -> int:
    """The widest run of columns over which the 8 x 8 local mean (what the eye sees of
    a fine pattern) does not change."""
    k = 8
    cols = image[: image.shape[0] // k * k].reshape(-1, k, image.shape[1]).mean(axis=1)
    windows = np.stack([cols[:, i:i + k].mean(axis=1) for i in range(image.shape[1] - k + 1)], 1)
    same = np.all(np.isclose(windows[:, 1:], windows[:, :-1]), axis=0)
    run = best = 0
    for s in same:
        run = run + 1 if s else 0
        best = max(best, run)
    return best + 1


def test_dither_breaks_a_slow_gradients_bands_and_keeps_its_mean():
    plain, exact = gradient("srgb", False)
    assert widest_band(plain) > 50  # 4 levels over 512 columns: bands 100 wide
    image, exact = gradient("srgb", True)
    assert widest_band(image) <= 8
    assert np.abs(image - exact).max() <= 1.0  # at most one level from the exact value
    blocks = (image - exact).reshape(4, 16, 32, 16).mean(axis=(1, 3))
    assert np.abs(blocks).max() <= 0.1
    again, _ = gradient("srgb", True)
    assert (again == image).all()  # the same fixed pattern every frame


def test_linear_without_dither_rounds_exactly():
    image, exact = gradient("linear", False)
    assert (image == np.floor(exact + 0.5)).all()


@pytest.mark.parametrize("filt", ["nearest", "bilinear", "trilinear"])
def test_repeat_on_power_of_two_sides_gives_the_texels_of_the_general_wrap(filt):
    """Where a level's side is a power of two, repeat wraps texel indices by a bitwise
    and (sampling.pack_textures' masks); with the masks cleared the kernel takes the
    floating-point wrap every other size takes: the same texels to the bit, at negative
    and far coordinates and over a pyramid's levels."""
    from animator.render import sampling

    rng = np.random.default_rng(7)
    tex = build_texture(rng.integers(0, 256, (64, 32, 3), dtype=np.uint8), "srgb", filt,
                        "repeat")
    buf, ttab, tlev = sampling.pack_textures([tex])
    assert (tlev[:, 5] == tlev[:, 1] - 1).all() and (tlev[:, 6] == tlev[:, 2] - 1).all()
    general = tlev.copy()
    general[:, 5:7] = -1.0
    for _ in range(20):
        # planes of u / w, v / w and 1 / w over the pixels of a row: steep and shallow
        scale = 10.0 ** rng.uniform(-4, -1, 6)
        tpl = np.column_stack([rng.uniform(-40, 40, 6), rng.normal(size=6) * scale,
                               rng.normal(size=6) * scale, rng.uniform(-40, 40, 6),
                               rng.normal(size=6) * scale, rng.normal(size=6) * scale,
                               rng.uniform(0.5, 2.0, 6), rng.normal(size=6) * 1e-4,
                               rng.normal(size=6) * 1e-4])
        ids = rng.integers(0, 6, 300).astype(np.int32)
        a = np.zeros((3, 256), np.float32)
        b = np.zeros((3, 256), np.float32)
        for out, table in ((a, tlev), (b, general)):
            sampling.texel_run(256, 20, 3.0, ids, tpl, 0, 0, -2.5, 7.0, 3.0, -2.0, buf, ttab,
                               table, out)
        assert np.array_equal(a.view(np.uint32), b.view(np.uint32))
        assert len(np.unique(a[0])) > 50  # many texels, not one


def _bilinear_reference(buf, lev, s, t):
    """The documented bilinear filter on one level (tlev row `lev`), wrap repeat, in
    float64: texel centers at half-integers, row 0 the image's top."""
    off, w, h = int(lev[0]), int(lev[1]), int(lev[2])
    img = buf[off:off + w * h * 3].reshape(h, w, 3).astype(float)
    x = s * w - 0.5
    y = (1.0 - t) * h - 0.5
    x0, y0 = int(np.floor(x)), int(np.floor(y))
    fx, fy = x - x0, y - y0
    rows = (y0 % h, (y0 + 1) % h)
    cols = (x0 % w, (x0 + 1) % w)
    return ((1 - fy) * ((1 - fx) * img[rows[0], cols[0]] + fx * img[rows[0], cols[1]])
            + fy * ((1 - fx) * img[rows[1], cols[0]] + fx * img[rows[1], cols[1]]))


def test_trilinear_mixes_the_two_levels_its_footprint_names():
    """sampling.texel_run's trilinear pixels against the filter written out here with
    the C library's log2: lod = log2 rho (rho the larger screen derivative of the
    texel coordinates), level 0 alone at lod <= 0, the last alone at lod >= its index,
    else levels floor(lod) and floor(lod) + 1 mixed by lod's fraction."""
    import math

    from animator.render import sampling

    rng = np.random.default_rng(11)
    tex = build_texture(rng.integers(0, 256, (64, 64, 3), dtype=np.uint8), "linear",
                        "trilinear", "repeat")
    buf, ttab, tlev = sampling.pack_textures([tex])
    nlev = len(tex.levels)
    seen = set()
    for scale in (1e-4, 3e-3, 1e-2, 4e-2, 0.3, 2.0):  # magnified, mid-pyramid, past the last
        tpl = np.array([[rng.uniform(0, 2), scale, 0.3 * scale, rng.uniform(0, 2),
                         -0.2 * scale, scale, 1.0, 1e-4, 2e-4]])
        ids = np.zeros(64, np.int32)
        out = np.zeros((3, 64), np.float32)
        fy = 5.0
        sampling.texel_run(40, 10, fy, ids, tpl, 0, 0, 0.0, 0.0, 1.0, 1.0, buf, ttab, tlev,
                           out)
        for k in range(40):
            fx = 10.0 + k
            U, V, W = (tpl[0, 3 * i] + tpl[0, 3 * i + 2] * fy + tpl[0, 3 * i + 1] * fx
                       for i in range(3))
            u, v = U / W, V / W
            ux, uy = (tpl[0, 1] - u * tpl[0, 7]) / W, (tpl[0, 2] - u * tpl[0, 8]) / W
            vx, vy = (tpl[0, 4] - v * tpl[0, 7]) / W, (tpl[0, 5] - v * tpl[0, 8]) / W
            rho = max(math.hypot(ux * 64, vx * 64), math.hypot(uy * 64, vy * 64))
            lod = math.log2(rho)
            if lod <= 0:
                want, where = _bilinear_reference(buf, tlev[0], u, v), "finest"
            elif lod >= nlev - 1:
                want, where = _bilinear_reference(buf, tlev[nlev - 1], u, v), "last"
            else:
                lv, f = int(lod), lod - int(lod)
                want = ((1 - f) * _bilinear_reference(buf, tlev[lv], u, v)
                        + f * _bilinear_reference(buf, tlev[lv + 1], u, v))
                where = "mixed"
            seen.add(where)
            assert np.allclose(out[:, k], want, atol=2e-5), (scale, k, lod)
    assert seen == {"finest", "mixed", "last"}


def test_log2_normal_is_the_c_librarys_log2_within_four_units_in_the_last_place():
    """Trilinear's level of detail takes its logarithm from sampling.log2_normal (the
    exponent's bits and a series on the mantissa): within 4 ulp of math.log2 over
    positive normal numbers, and exact at powers of two (a level's own footprint)."""
    import math

    from hypothesis import given, settings, strategies as st
    from numba import njit

    from animator.render import sampling

    log2 = njit(lambda x: sampling.log2_normal(x))

    @settings(max_examples=3000, deadline=None)
    @given(st.floats(min_value=2.2250738585072014e-308, max_value=1.7e308))
    def close(x):
        want = math.log2(x)
        assert abs(log2(x) - want) <= 4 * math.ulp(want), x

    close()
    for e in range(-1022, 1024, 7):
        assert log2(2.0 ** e) == e
    xs = 1.0 + np.linspace(-0.3, 0.45, 20001)  # around 1, where log2 is near 0
    got = np.array([log2(x) for x in xs])
    want = np.log2(xs)
    assert (np.abs(got - want) <= 4 * np.spacing(np.abs(want))).all()
