"""What mesh files carry besides positions: UVs (OBJ `vt`, glTF `TEXCOORD_0` with its V
flipped to OpenGL's, PLY texture coordinates), base color textures (OBJ + MTL
`map_Kd`, glTF `baseColorTexture`, embedded images included) and their own normals
(OBJ `vn`, glTF `NORMAL`, PLY `nx ny nz`), used unless the object writes `smooth`."""
from __future__ import annotations

import io
import json
import os
import struct
import textwrap

import numpy as np
import pytest
from PIL import Image

import animator
from animator.errors import StoryboardError, StoryboardWarning
from animator.storyboard import load
from animator.storyboard.mesh_files import read_obj

QUADRANTS = np.array([[[255, 0, 0], [0, 255, 0]], [[0, 0, 255], [255, 255, 255]]], np.uint8)


def png_bytes(pixels=QUADRANTS) -> bytes:
    out = io.BytesIO()
    Image.fromarray(pixels).save(out, "PNG")
    return out.getvalue()


def board(folder, mesh: str, more: str = "") -> "os.PathLike":
    path = folder / "scene.yaml"
    path.write_text(textwrap.dedent(f"""\
        objects:
          thing:
            mesh: {{file: {mesh}}}
        {more}"""))
    return path


QUAD_OBJ = """\
mtllib quad.mtl
v -1 -1 0
v 1 -1 0
v 1 1 0
v -1 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 3 0 4
usemtl plain
usemtl skin
f 1/1/1 2/2/1 3/3/1 4/4/1
"""
QUAD_MTL = """\
newmtl plain
Kd 1 1 1
newmtl skin
Kd 1 1 1
map_Kd -o 0 0 0 skin.png
"""


@pytest.fixture
def obj_folder(tmp_path):
    (tmp_path / "m").mkdir()
    (tmp_path / "m" / "quad.obj").write_text(QUAD_OBJ)
    (tmp_path / "m" / "quad.mtl").write_text(QUAD_MTL)
    (tmp_path / "m" / "skin.png").write_bytes(png_bytes())
    return tmp_path


# ---------------------------------------------------------------- OBJ

def test_obj_keeps_its_uvs_per_corner_and_its_texture(obj_folder):
    mesh = load(board(obj_folder, "m/quad.obj")).objects["thing"].mesh
    assert mesh.faces.tolist() == [[0, 1, 2], [0, 2, 3]]  # the quad fanned
    assert mesh.corner_uvs.tolist() == [[[0, 0], [1, 0], [1, 1]], [[0, 0], [1, 1], [0, 1]]]
    assert np.allclose(mesh.corner_normals, [0.6, 0, 0.8])
    assert mesh.texture is not None and mesh.texture.source == "m/skin.png"
    assert mesh.texture.pixels.tolist() == QUADRANTS.tolist()
    assert set(mesh.references) == {"m/quad.mtl", "m/skin.png"}


def test_obj_vt_indices_are_independent_of_v(obj_folder):
    obj = read_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\nvt 0.25 0.75 0\n"
                   b"f 1/2 2/1 3/-1\nf 3 2 1\n")
    assert obj.corner_uvs.tolist() == [[[0.25, 0.75], [0.5, 0.5], [0.25, 0.75]],
                                       [[0, 0], [0, 0], [0, 0]]]
    assert obj.corner_normals is None  # not every corner has a vn


def test_obj_uv_and_normal_indices_out_of_range_are_errors(tmp_path):
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/2 2/1 3/1\n")
    with pytest.raises(StoryboardError, match="line 5: a face refers to texture "
                                              "coordinate 2, but only 1 come before it"):
        load(board(tmp_path, "bad.obj"))


def test_obj_without_usemtl_takes_the_first_map_and_a_missing_mtl_warns(tmp_path):
    (tmp_path / "a.obj").write_text("mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\n"
                                    "f 1/1 2/1 3/1\n")
    (tmp_path / "a.mtl").write_text("newmtl one\nmap_Kd t.png\n")
    (tmp_path / "t.png").write_bytes(png_bytes())
    assert load(board(tmp_path, "a.obj")).objects["thing"].mesh.texture.source == "t.png"
    (tmp_path / "b.obj").write_text("mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.warns(StoryboardWarning, match="line 1: its material file 'gone.mtl' does "
                                               "not exist"):
        mesh = load(board(tmp_path, "b.obj")).objects["thing"].mesh
    assert mesh.texture is None and mesh.corner_uvs is None


def test_an_mtl_texture_that_is_not_an_image_names_the_mtl_line(obj_folder):
    (obj_folder / "m" / "skin.png").write_text("not a png")
    with pytest.raises(StoryboardError) as info:
        load(board(obj_folder, "m/quad.obj"))
    assert info.value.location.line == 3
    assert "its material file 'quad.mtl' line 5: texture 'skin.png'" in str(info.value)
    assert "must be PNG or JPEG" in str(info.value)


# ---------------------------------------------------------------- glTF / GLB

def glb(positions, indices, texcoords, normals=None, image=None, sampler=None,
        image_uri=None) -> bytes:
    """A minimal GLB: one mesh, one primitive, one material with a base color texture
    (an image in the GLB's buffer, or at `image_uri`)."""
    binary = bytearray()
    views, accessors = [], []

    def view(data: bytes, target=None) -> int:
        offset = len(binary)
        binary.extend(data + b"\0" * (-len(data) % 4))
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(data),
                      **({"target": target} if target else {})})
        return len(views) - 1

    def accessor(array, component, kind, target) -> int:
        array = np.ascontiguousarray(array)
        entry = {"bufferView": view(array.tobytes(), target), "componentType": component,
                 "count": len(array), "type": kind}
        if kind == "VEC3":
            entry["min"] = array.min(axis=0).tolist()
            entry["max"] = array.max(axis=0).tolist()
        accessors.append(entry)
        return len(accessors) - 1

    attributes = {
        "POSITION": accessor(np.asarray(positions, np.float32), 5126, "VEC3", 34962),
        "TEXCOORD_0": accessor(np.asarray(texcoords, np.float32), 5126, "VEC2", 34962)}
    if normals is not None:
        attributes["NORMAL"] = accessor(np.asarray(normals, np.float32), 5126, "VEC3", 34962)
    index = accessor(np.asarray(indices, np.uint16).reshape(-1), 5123, "SCALAR", 34963)
    texture = {"source": 0}
    document = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": attributes, "indices": index,
                                    "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [texture],
    }
    if sampler is not None:
        texture["sampler"] = 0
        document["samplers"] = [sampler]
    if image_uri is not None:
        document["images"] = [{"uri": image_uri}]
    else:
        document["images"] = [{"bufferView": view(image or png_bytes()),
                               "mimeType": "image/png"}]
    document.update({"buffers": [{"byteLength": len(binary)}], "bufferViews": views,
                     "accessors": accessors})
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    chunks = (struct.pack("<II", len(text), 0x4E4F534A) + text +
              struct.pack("<II", len(binary), 0x004E4942) + bytes(binary))
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


TRIANGLE = dict(positions=[[0, 0, 0], [1, 0, 0], [0, 1, 0]], indices=[[0, 1, 2]],
                texcoords=[[0.0, 0.0], [1.0, 0.25], [0.0, 1.0]])


def test_glb_uvs_are_flipped_to_opengl_and_its_embedded_texture_is_found(tmp_path):
    (tmp_path / "t.glb").write_bytes(glb(**TRIANGLE, normals=[[0, 0, 1]] * 3,
                                         sampler={"wrapS": 33071, "wrapT": 33071}))
    mesh = load(board(tmp_path, "t.glb")).objects["thing"].mesh
    # glTF's (0, 0) is the image's top-left: v = 1 - v_gltf
    assert np.allclose(mesh.corner_uvs, [[[0, 1], [1, 0.75], [0, 0]]])
    assert np.allclose(mesh.corner_normals, [[[0, 0, 1]] * 3])
    assert mesh.texture.pixels.tolist() == QUADRANTS.tolist()
    assert mesh.texture.source == "t.glb (image 0)" and mesh.texture.wrap == "clamp"
    state = animator.timeline(load(board(tmp_path, "t.glb"))).at(0)
    assert state.objects[0].material.texture.wrap == "clamp"


def test_glb_node_transforms_move_normals_by_the_inverse_transpose(tmp_path):
    data = glb(**TRIANGLE, normals=[[1, 1, 0]] * 3)
    json_length = struct.unpack_from("<I", data, 12)[0]
    document = json.loads(data[20:20 + json_length])
    document["nodes"][0]["scale"] = [2, 1, 1]
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    chunks = struct.pack("<II", len(text), 0x4E4F534A) + text + data[20 + json_length:]
    (tmp_path / "s.glb").write_bytes(struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks)
    mesh = load(board(tmp_path, "s.glb")).objects["thing"].mesh
    assert np.allclose(mesh.corner_normals[0, 0], np.array([0.5, 1, 0]) / np.hypot(0.5, 1))


def test_a_gltf_image_that_is_missing_names_the_gltf_line(tmp_path):
    data = glb(**TRIANGLE, image_uri="skin.png")
    json_length = struct.unpack_from("<I", data, 12)[0]
    document = json.loads(data[20:20 + json_length])
    import base64

    binary = data[20 + json_length + 8:]
    document["buffers"] = [{"byteLength": len(binary), "uri": "data:application/"
                            "octet-stream;base64," + base64.b64encode(binary).decode()}]
    (tmp_path / "t.gltf").write_text(json.dumps(document, indent=1))
    line = next(i for i, text in enumerate((tmp_path / "t.gltf").read_text().splitlines(), 1)
                if '"skin.png"' in text)
    with pytest.raises(StoryboardError) as info:
        load(board(tmp_path, "t.gltf"))
    assert info.value.location.line == 3
    assert f"line {line}, image 0: texture 'skin.png' does not exist" in str(info.value)
    (tmp_path / "skin.png").write_bytes(png_bytes())
    mesh = load(board(tmp_path, "t.gltf")).objects["thing"].mesh
    assert mesh.texture.source == "skin.png" and mesh.references == ("skin.png",)


def test_an_embedded_image_that_is_not_png_or_jpeg(tmp_path):
    (tmp_path / "t.glb").write_bytes(glb(**TRIANGLE, image=b"RIFF....WEBPVP8 "))
    with pytest.raises(StoryboardError, match=r"image 0: texture .* must be PNG or JPEG"):
        load(board(tmp_path, "t.glb"))


# ---------------------------------------------------------------- PLY

PLY = """\
ply
format ascii 1.0
element vertex 3
property float x
property float y
property float z
property float nx
property float ny
property float nz
property float {u}
property float {v}
element face 1
property list uchar int vertex_indices
end_header
0 0 0 0 0 2 0 0
1 0 0 0 0 2 1 0.5
0 1 0 0 0 2 0 1
3 0 1 2
"""


@pytest.mark.parametrize("names", [("s", "t"), ("texture_u", "texture_v"), ("u", "v")])
def test_ply_texture_coordinates_and_normals(tmp_path, names):
    (tmp_path / "t.ply").write_text(PLY.format(u=names[0], v=names[1]))
    mesh = load(board(tmp_path, "t.ply")).objects["thing"].mesh
    assert mesh.vertices.tolist() == [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    assert np.allclose(mesh.corner_uvs, [[[0, 0], [1, 0.5], [0, 1]]])
    assert np.allclose(mesh.corner_normals, [[[0, 0, 1]] * 3])


# ---------------------------------------------------------------- the file's normals

def test_the_files_normals_are_used_unless_smooth_is_written(obj_folder):
    sb = load(board(obj_folder, "m/quad.obj"))
    assert sb.objects["thing"].file_normals
    assert np.allclose(animator.timeline(sb).at(0).objects[0].vertex_normals, [0.6, 0, 0.8])
    for smooth in ("true", "30", "false"):
        path = obj_folder / "smooth.yaml"
        path.write_text(f"objects:\n  thing:\n    mesh: {{file: m/quad.obj}}\n"
                        f"    smooth: {smooth}\n")
        sb = load(path)
        assert not sb.objects["thing"].file_normals
        state = animator.timeline(sb).at(0)
        assert np.allclose(state.objects[0].vertex_normals, [0, 0, 1]), smooth


def test_a_quad_with_tilted_normals_is_lit_by_them(obj_folder):
    """Light straight into the screen, ambient 0, diffuse 1: I = N.z. The file's normal
    (0.6, 0, 0.8) gives 0.8 (204 of 255); the flat quad's own normal would give 255."""
    text = textwrap.dedent("""\
        output: {size: [32, 32]}
        render: {encoding: linear, ambient: 0, shading: phong}
        camera: {position: [0, 0, 3]}
        lights: {sun: {type: directional, direction: [0, 0, -1]}}
        objects:
          thing:
            mesh: {file: m/quad.obj}
            material: {diffuse: 1, specular: 0}
        """)
    path = obj_folder / "lit.yaml"
    path.write_text(text)
    image = animator.render_frame(load(path), 0)
    # (times the quad's own texture: at its center the mean of its four quadrants, 1/2)
    assert abs(int(image[16, 16, 0]) - 102) <= 1
    path.write_text(text + "    smooth: true\n")
    assert abs(int(animator.render_frame(load(path), 0)[16, 16, 0]) - 128) <= 1


def test_morph_targets_without_normals_turn_the_files_normals_off(obj_folder):
    (obj_folder / "m" / "flat.obj").write_text("v -1 -1 0\nv 1 -1 0\nv 1 1 0.5\nv -1 1 0\n"
                                               "f 1 2 3 4\n")
    path = obj_folder / "morph.yaml"
    path.write_text("objects:\n  thing:\n    mesh: {file: m/quad.obj}\n"
                    "    morphs: {up: {file: m/flat.obj}}\n")
    with pytest.warns(StoryboardWarning, match="morph 'up' has none"):
        sb = load(path)
    assert not sb.objects["thing"].file_normals
    (obj_folder / "m" / "bent.obj").write_text(QUAD_OBJ.replace("vn 3 0 4", "vn 0 0 1")
                                               .replace("mtllib quad.mtl\n", ""))
    path.write_text("objects:\n  thing:\n    mesh: {file: m/quad.obj}\n"
                    "    morphs: {bend: {file: m/bent.obj}}\n"
                    "keyframes:\n  - at: 1s\n    thing: {morph: {bend: 1}}\n")
    tl = animator.timeline(load(path))
    assert np.allclose(tl.at(0).objects[0].vertex_normals, [0.6, 0, 0.8])
    halfway = np.array([0.3, 0, 0.9]) / np.hypot(0.3, 0.9)
    assert np.allclose(tl.at(0.5).objects[0].vertex_normals, halfway)
    assert np.allclose(tl.at(1).objects[0].vertex_normals, [0, 0, 1])
