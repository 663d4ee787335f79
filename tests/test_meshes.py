"""Meshes: primitives (axes, sizes, face counts), mesh files in every format, the
safety rules for paths and references, and broken files."""
from __future__ import annotations

import base64
import hashlib
import json
import os
import struct
import textwrap

import numpy as np
import pytest
import trimesh

from animator.errors import StoryboardError, StoryboardWarning
from animator.storyboard import load
from animator.storyboard.mesh_files import parse_obj
from animator.storyboard.meshes import PRIMITIVES, primitive


def tm(mesh) -> trimesh.Trimesh:
    return trimesh.Trimesh(np.array(mesh.vertices), np.array(mesh.faces), process=False)


def board(folder, text: str):
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "scene.yaml"
    path.write_text(textwrap.dedent(text).lstrip("\n"))
    return path


def one_mesh(folder, mesh_yaml: str):
    """The mesh of the one object of a storyboard `objects: {thing: {mesh: ...}}`."""
    sb = load(board(folder, f"objects:\n  thing:\n    mesh: {mesh_yaml}\n"))
    return sb.objects["thing"].mesh


def mesh_error(folder, mesh_yaml: str, *fragments: str, line: int = 3, col: int | None = None):
    if col is None and mesh_yaml.startswith("{file: "):
        col = 18  # the file's path: "    mesh: {file: " is 17 characters
    path = board(folder, f"objects:\n  thing:\n    mesh: {mesh_yaml}\n")
    with pytest.raises(StoryboardError) as info:
        load(path)
    err = info.value
    assert err.location is not None and err.location.line == line, str(err)
    if col is not None:
        assert err.location.col == col, str(err)
    for fragment in fragments:
        assert fragment in err.message, f"{fragment!r} not in {err.message!r}"
    return err


# ---------------------------------------------------------------- primitives

def test_default_face_counts():
    counts = {name: len(primitive(name).faces) for name in PRIMITIVES}
    assert counts == {"icosphere": 1280, "uv_sphere": 960, "box": 12, "cylinder": 128,
                      "cone": 64, "torus": 2048, "capsule": 1024, "plane": 2}
    assert len(primitive("uv_sphere").vertices) == 482  # Blender's 32 x 16 UV sphere


@pytest.mark.parametrize("name, low, high", [
    ("icosphere", (-1, -1, -1), (1, 1, 1)),
    ("uv_sphere", (-1, -1, -1), (1, 1, 1)),
    ("box", (-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)),
    ("cylinder", (-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)),
    ("cone", (-0.5, -0.5, -0.5), (0.5, 0.5, 0.5)),
    ("torus", (-1.25, -0.25, -1.25), (1.25, 0.25, 1.25)),
    ("capsule", (-0.5, -1, -0.5), (0.5, 1, 0.5)),
    ("plane", (-5, 0, -5), (5, 0, 5)),
])
def test_default_bounds_are_centered(name, low, high):
    mesh = primitive(name)
    assert mesh.vertices.dtype == np.float64 and mesh.faces.dtype == np.int64
    assert np.allclose(mesh.vertices.min(axis=0), low, atol=1e-9)
    assert np.allclose(mesh.vertices.max(axis=0), high, atol=1e-9)
    assert mesh.digest == "" and mesh.source.startswith(name + "(")


@pytest.mark.parametrize("scale", [1e-3, 3e-4, 1e-9, 1e-300])
@pytest.mark.parametrize("name", list(PRIMITIVES))
def test_a_small_primitive_keeps_every_face_and_its_shape(name, scale):
    # trimesh's tolerances are absolute: at 1e-3 a uv_sphere lost a quarter of its faces,
    # at 3e-4 all of them, and validate crashed on the empty mesh
    values = {p.name: p.default if p.kind in ("count", "subdivisions") else
              tuple(c * scale for c in p.default) if isinstance(p.default, tuple) else
              p.default * scale for p in PRIMITIVES[name]}
    small, unit = primitive(name, cache=False, **values), primitive(name, cache=False)
    np.testing.assert_array_equal(small.faces, unit.faces)
    np.testing.assert_allclose(small.vertices, unit.vertices * scale, rtol=1e-9,
                               atol=1e-12 * scale)


@pytest.mark.parametrize("spec, source", [
    ("{cylinder: {radius: 1e-9}}", "cylinder(radius=1e-09, height=1, sections=32)"),
    ("{torus: {minor_radius: 1e-320}}",
     "torus(major_radius=1, minor_radius=1e-320, major_sections=32, minor_sections=32)"),
])
def test_a_primitive_too_thin_to_have_faces_is_refused_at_its_line(tmp_path, spec, source):
    # trimesh dropped every triangle: validate crashed on the empty mesh, exit 1
    err = mesh_error(tmp_path, spec, col=12)
    assert err.message == (f"{source} has no faces: its smallest length is too small beside "
                           "its largest, and trimesh drops every triangle that thin; make it "
                           "less extreme (the object's scale can stretch it)")


def test_a_small_cone_validates_and_draws(tmp_path, capsys):
    from animator.cli import main

    path = board(tmp_path, """
        output: {size: [16, 12]}
        objects:
          tip: {mesh: {cone: {radius: 3e-4, height: 3e-4}}}
        camera: {position: [0, 0, 1e-3], near: 1e-5}
    """)
    assert main(["validate", str(path)]) == 0  # a ValueError traceback, exit 1, before
    assert main(["still", str(path), "-o", str(tmp_path / "tip.png"), "-q"]) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("name", ["icosphere", "uv_sphere", "box", "cylinder", "cone",
                                  "torus", "capsule"])
def test_closed_primitives_wind_outward(name):
    mesh = tm(primitive(name))
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume > 0  # counter-clockwise seen from outside


def test_axes_point_along_y(tmp_path):
    cyl = one_mesh(tmp_path, "{cylinder: {radius: 0.25, height: 3, sections: 6}}")
    assert np.allclose(cyl.vertices.min(axis=0)[1], -1.5)
    assert np.allclose(cyl.vertices.max(axis=0)[1], 1.5)
    assert np.abs(cyl.vertices[:, [0, 2]]).max() == pytest.approx(0.25)
    assert len(cyl.faces) == 4 * 6

    cone = primitive("cone", radius=1.0, height=2.0, sections=8)
    apex = cone.vertices[np.argmax(cone.vertices[:, 1])]
    assert np.allclose(apex, (0, 1, 0))
    base = cone.vertices[np.isclose(cone.vertices[:, 1], -1)]
    assert len(base) >= 8 and np.allclose(np.hypot(base[:, 0], base[:, 2]).max(), 1)

    torus = tm(primitive("torus", major_radius=2.0, minor_radius=0.5))
    assert np.allclose(torus.bounds, [[-2.5, -0.5, -2.5], [2.5, 0.5, 2.5]])
    ring = np.hypot(torus.vertices[:, 0], torus.vertices[:, 2])
    assert ring.min() == pytest.approx(1.5) and ring.max() == pytest.approx(2.5)

    capsule = primitive("capsule", radius=0.5, height=3.0)
    assert np.ptp(capsule.vertices[:, 1]) == pytest.approx(3.0)  # overall height
    assert np.ptp(capsule.vertices[:, 0]) == pytest.approx(1.0)

    plane = tm(primitive("plane", size=(4.0, 2.0)))
    assert np.allclose(plane.face_normals, (0, 1, 0))
    assert np.allclose(plane.bounds, [[-2, 0, -1], [2, 0, 1]])


def test_primitive_parameters_from_a_storyboard(tmp_path):
    ico = one_mesh(tmp_path, "{icosphere: {subdivisions: 2, radius: 3}}")
    assert len(ico.faces) == 320 and np.allclose(np.linalg.norm(ico.vertices, axis=1), 3)
    assert ico.source == "icosphere(subdivisions=2, radius=3)"
    box = one_mesh(tmp_path, "{box: {size: [1, 2, 3]}}")
    assert np.allclose(np.ptp(box.vertices, axis=0), (1, 2, 3))
    cube = one_mesh(tmp_path, "{box: {size: 2}}")
    assert np.allclose(np.ptp(cube.vertices, axis=0), (2, 2, 2))
    uv = one_mesh(tmp_path, "{uv_sphere: {segments: 5, rings: 3}}")
    assert len(uv.faces) == 2 * 5 * 2 and len(uv.vertices) == 5 * 2 + 2
    plain = one_mesh(tmp_path, "{icosphere: }")
    assert len(plain.faces) == 1280
    plane = one_mesh(tmp_path, "{plane: {size: [2, 6]}}")
    assert np.allclose(np.ptp(plane.vertices, axis=0), (2, 0, 6))


def test_objects_share_one_mesh_per_spec(tmp_path):
    sb = load(board(tmp_path, """
        objects:
          a: {mesh: icosphere}
          b: {mesh: {icosphere: {subdivisions: 3}}}
    """))
    assert sb.objects["a"].mesh is sb.objects["b"].mesh
    assert not sb.objects["a"].mesh.vertices.flags.writeable


@pytest.mark.parametrize("spec, fragments, col", [
    ("{icosphere: {subdivisions: 12}}",
     ["icosphere subdivisions must be at most 8 (1,310,720 faces), got 12"], 38),
    ("{icosphere: {subdivisions: -1}}", ["at least 0"], 38),
    ("{uv_sphere: {segments: 2}}", ["uv_sphere segments", "[3, 1024]", "got 2"], 34),
    ("{uv_sphere: {rings: 5000}}", ["uv_sphere rings", "[3, 1024]"], 31),
    ("{cylinder: {sections: 4096}}", ["1024"], 33),
    ("{torus: {major_sections: 2}}", ["[3, 1024]"], 36),
    ("{cone: {sections: 2.5}}", ["whole number"], 29),
    ("{cylinder: {radius: 0}}", ["cylinder radius must be in (0, 1e9]"], 31),
    ("{box: {size: [1, 0, 1]}}", ["positive numbers"], 28),
    ("{box: {size: [1, 1]}}", ["[x, y, z] with 3 numbers"], 24),
    ("{plane: {size: [1, 2, 3]}}", ["[x, z] with 2 numbers"], 26),
    ("{capsule: {radius: 1, height: 1}}", ["at least 2 * radius = 2"], 41),
    ("{icosphere: {radius: 1, subdivision: 2}}", ["did you mean 'subdivisions'"], 35),
    ("icosfere", ["'icosfere' is not a primitive; did you mean 'icosphere'?"], 11),
    ("bunny.obj", ["write {file: bunny.obj}"], 11),
    ("{sphere: {}}", ["not a primitive"], 12),
    ("{icosphere: {}, box: {}}", ["exactly one"], 11),
    ("[1, 2]", ["must be a primitive name"], 11),
    ("{icosphere: 3}", ["must be a mapping"], 23),
])
def test_primitive_errors(tmp_path, spec, fragments, col):
    mesh_error(tmp_path, spec, *fragments, col=col)


# ---------------------------------------------------------------- mesh files

BOX_OBJ = """\
# a unit cube, quads, with texture coordinates and normals
mtllib cube.mtl
o cube
v -0.5 -0.5 0.5
v 0.5 -0.5 0.5
v -0.5 0.5 0.5
v 0.5 0.5 0.5
v -0.5 0.5 -0.5
v 0.5 0.5 -0.5
v -0.5 -0.5 -0.5
v 0.5 -0.5 -0.5
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
usemtl red
s 1
f 1/1/1 2/2/1 4/3/1 3/4/1
f 3/1 4/2 6/3 5/4
f 5//1 6//1 8//1 7//1
f -2 -1 -7 -8
f 2 8 6 4
f 7 1 3 5
"""


def test_obj_keeps_the_files_vertices_and_winding(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "cube.obj").write_text(BOX_OBJ)
    (tmp_path / "meshes" / "cube.mtl").write_text("newmtl red\nKd 1 0 0\nmap_Kd tex.png\n")
    from PIL import Image

    Image.new("RGB", (2, 2), "red").save(tmp_path / "meshes" / "tex.png")
    mesh = one_mesh(tmp_path, "{file: meshes/cube.obj}")
    assert mesh.vertices.shape == (8, 3)  # not split along UV seams
    assert mesh.corner_uvs.shape == (12, 3, 2)  # the UVs are kept per corner
    assert mesh.texture is not None and mesh.texture.source == "meshes/tex.png"
    assert mesh.vertices[0].tolist() == [-0.5, -0.5, 0.5]
    assert mesh.vertices[7].tolist() == [0.5, -0.5, -0.5]
    assert mesh.faces.shape == (12, 3)
    assert mesh.faces[:2].tolist() == [[0, 1, 3], [0, 3, 2]]
    assert mesh.faces[6:8].tolist() == [[6, 7, 1], [6, 1, 0]]  # negative indices
    cube = tm(mesh)
    assert cube.is_watertight and cube.volume == pytest.approx(1.0)
    data = (tmp_path / "meshes" / "cube.obj").read_bytes()
    assert mesh.digest == hashlib.sha256(data).hexdigest()
    assert mesh.source == "meshes/cube.obj"


@pytest.mark.parametrize("file_type", ["stl", "stl_ascii", "ply", "off", "glb", "obj"])
def test_formats_through_trimesh_exporters(tmp_path, file_type):
    source = trimesh.creation.icosphere(subdivisions=1)
    data = source.export(file_type=file_type)
    ext = "stl" if file_type.startswith("stl") else file_type
    path = tmp_path / f"ball.{ext}"
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    mesh = one_mesh(tmp_path, f"{{file: ball.{ext}}}")
    assert mesh.faces.shape == (80, 3)
    assert len(mesh.vertices) == 42  # STL corners are merged back into shared vertices
    loaded = tm(mesh)
    assert loaded.is_watertight and loaded.volume == pytest.approx(source.volume, rel=1e-5)
    assert mesh.digest == hashlib.sha256(path.read_bytes()).hexdigest()


def test_gltf_with_external_buffers(tmp_path):
    files = trimesh.Scene([trimesh.creation.box()]).export(file_type="gltf")
    for name, data in files.items():
        (tmp_path / "model" / name).parent.mkdir(exist_ok=True)
        (tmp_path / "model" / name).write_bytes(data)
    mesh = one_mesh(tmp_path, "{file: model/model.gltf}")
    assert mesh.faces.shape == (12, 3) and len(mesh.vertices) == 8


def test_gltf_scene_is_flattened_with_node_transforms(tmp_path):
    scene = trimesh.Scene()
    box = trimesh.creation.box()
    scene.add_geometry(box, node_name="left", transform=trimesh.transformations
                       .translation_matrix([-2, 0, 0]))
    mirror = np.diag([-1.0, 1, 1, 1])
    mirror[:3, 3] = [2, 0, 0]
    scene.add_geometry(box, node_name="right", transform=mirror)
    (tmp_path / "two.glb").write_bytes(scene.export(file_type="glb"))
    mesh = one_mesh(tmp_path, "{file: two.glb}")
    assert mesh.faces.shape == (24, 3)
    assert np.allclose(mesh.vertices.min(axis=0), (-2.5, -0.5, -0.5))
    assert np.allclose(mesh.vertices.max(axis=0), (2.5, 0.5, 0.5))
    both = tm(mesh)
    assert both.volume == pytest.approx(2.0)  # the mirrored box still winds outward


def test_data_uris_are_fine(tmp_path):
    files = trimesh.Scene([trimesh.creation.box()]).export(file_type="gltf")
    document = json.loads(files["model.gltf"])
    for buffer in document["buffers"]:
        payload = base64.b64encode(files[buffer["uri"]]).decode()
        buffer["uri"] = "data:application/octet-stream;base64," + payload
    (tmp_path / "embedded.gltf").write_text(json.dumps(document))
    assert one_mesh(tmp_path, "{file: embedded.gltf}").faces.shape == (12, 3)


# ---------------------------------------------------------------- safety

def test_paths_escaping_the_folder(tmp_path):
    folder = tmp_path / "board"
    (folder / "meshes").mkdir(parents=True)
    (tmp_path / "outside.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    mesh_error(folder, "{file: ../outside.obj}", "mesh file '../outside.obj' is outside "
               "the storyboard's folder", col=18)
    mesh_error(folder, "{file: meshes/../../etc/passwd}",
               "mesh file 'meshes/../../etc/passwd' is outside the storyboard's folder")
    mesh_error(folder, f"{{file: {tmp_path / 'outside.obj'}}}", "must be a relative path")
    mesh_error(folder, "{file: /etc/passwd}", "must be a relative path")
    # `..` that stays inside is fine
    (folder / "meshes" / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert len(one_mesh(folder, "{file: meshes/../meshes/tri.obj}").faces) == 1


@pytest.mark.skipif(not hasattr(os, "symlink"), reason="no symlinks")
def test_symlinks_out_of_the_folder(tmp_path):
    folder = tmp_path / "board"
    folder.mkdir()
    (tmp_path / "outside.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (folder / "link.obj").symlink_to(tmp_path / "outside.obj")
    mesh_error(folder, "{file: link.obj}", "'link.obj' is outside the storyboard's folder")
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "elsewhere" / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (folder / "meshes").symlink_to(tmp_path / "elsewhere", target_is_directory=True)
    mesh_error(folder, "{file: meshes/m.obj}", "outside the storyboard's folder")
    # a symlink that stays inside is fine
    (folder / "real.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (folder / "alias.obj").symlink_to(folder / "real.obj")
    assert len(one_mesh(folder, "{file: alias.obj}").faces) == 1


TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


@pytest.mark.parametrize("mtllib, fragment", [
    ("../evil.mtl", "mtllib '../evil.mtl' is outside the storyboard's folder"),
    ("/etc/passwd", "mtllib '/etc/passwd' must be a relative path"),
    ("ok.mtl ../../evil.mtl", "mtllib '../../evil.mtl' is outside"),
])
def test_obj_mtllib_outside(tmp_path, mtllib, fragment):
    folder = tmp_path / "board"
    folder.mkdir()
    (folder / "m.obj").write_text(f"# material\nmtllib {mtllib}\n" + TRI)
    mesh_error(folder, "{file: m.obj}", "mesh file 'm.obj': line 2: " + fragment)


def test_mtl_textures_outside(tmp_path):
    folder = tmp_path / "board"
    folder.mkdir()
    (folder / "m.obj").write_text("mtllib m.mtl\n" + TRI)
    (folder / "m.mtl").write_text("newmtl a\nKd 1 1 1\nmap_Kd -s 1 1 1 ../../secret.png\n")
    mesh_error(folder, "{file: m.obj}", "its material file 'm.mtl' line 3",
               "texture '../../secret.png' is outside")
    (folder / "m.mtl").write_text("newmtl a\nmap_Kd tex.png\nbump -bm 1 /etc/bump.png\n")
    mesh_error(folder, "{file: m.obj}", "texture '/etc/bump.png' must be a relative path")
    (folder / "m.mtl").write_text("newmtl a\nmap_Kd textures/tex.png\n")
    with pytest.warns(StoryboardWarning, match="no texture coordinates"):
        # inside: fine; with no UVs it is never read
        assert len(one_mesh(folder, "{file: m.obj}").faces) == 1


def _gltf_files(tmp_path):
    files = trimesh.Scene([trimesh.creation.box()]).export(file_type="gltf")
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    return json.loads(files["model.gltf"])


@pytest.mark.parametrize("uri, fragment", [
    ("../gltf_buffer_0.bin", "uri '../gltf_buffer_0.bin' is outside the storyboard's folder"),
    ("%2E%2E/gltf_buffer_0.bin", "is outside the storyboard's folder"),
    ("/etc/passwd", "must be a relative path"),
    ("file:///etc/passwd", "not a relative file path"),
    ("https://example.com/x.bin", "remote"),
])
def test_gltf_buffer_uri_outside(tmp_path, uri, fragment):
    document = _gltf_files(tmp_path)
    folder = tmp_path / "board"
    folder.mkdir()
    for name in ("gltf_buffer_0.bin", "gltf_buffer_1.bin"):
        (folder / name).write_bytes((tmp_path / name).read_bytes())
    document["buffers"][0]["uri"] = uri
    (folder / "model.gltf").write_text(json.dumps(document))
    mesh_error(folder, "{file: model.gltf}", "mesh file 'model.gltf': uri", fragment)


def test_gltf_image_uri_outside(tmp_path):
    document = _gltf_files(tmp_path)
    document["images"] = [{"uri": "../../photo.png"}]
    (tmp_path / "model.gltf").write_text(json.dumps(document))
    mesh_error(tmp_path, "{file: model.gltf}", "uri '../../photo.png' is outside")


def test_glb_with_external_uri_outside(tmp_path):
    document = {"asset": {"version": "2.0"}, "buffers": [{"uri": "../x.bin", "byteLength": 4}]}
    chunk = json.dumps(document).encode()
    chunk += b" " * (-len(chunk) % 4)
    data = struct.pack("<4sII", b"glTF", 2, 20 + len(chunk)) + \
        struct.pack("<II", len(chunk), 0x4E4F534A) + chunk
    (tmp_path / "x.glb").write_bytes(data)
    mesh_error(tmp_path, "{file: x.glb}", "uri '../x.bin' is outside")


# ---------------------------------------------------------------- broken files

@pytest.mark.parametrize("name, content, fragment", [
    ("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "has no faces"),
    ("empty.obj", "", "has no faces"),
    ("far.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
     "line 4: face index 9, but the file has 3 vertices (1..3)"),
    ("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "line 4: face indices start at 1"),
    ("neg.obj", "v 0 0 0\nf -1 -2 -3\n",
     "line 2: face index -2 counts back past the first vertex (only 1 vertex comes before"),
    ("word.obj", "v 0 0 0\nf a b c\n", "line 2: face index 'a' is not an integer"),
    ("line.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", "line 3: a face needs at least 3 vertices"),
    ("short.obj", "v 0 0\n", "line 1: a vertex needs x, y and z"),
    ("nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "not finite"),
    ("junk.stl", "\x00\x01 this is not an STL file", "mesh file 'junk.stl'"),
    ("empty.stl", "", "mesh file 'empty.stl'"),
    ("junk.ply", "ply\nformat nonsense\n", "could not be read as PLY"),
    ("junk.off", "OFF\n3 1 0\n0 0 0\n", "could not be read as OFF"),
    ("far.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "mesh file 'far.off'"),
    ("junk.glb", "not a glb", "not a valid GLB file"),
    ("junk.gltf", "{not json", "not a valid glTF file"),
    ("bunny.fbx", "whatever", "unsupported format '.fbx'"),
])
def test_broken_mesh_files(tmp_path, name, content, fragment):
    (tmp_path / name).write_text(content)
    mesh_error(tmp_path, f"{{file: {name}}}", fragment, col=18)


# trimesh says "AssertionError: " (nothing), or a numpy TypeError about strings
@pytest.mark.parametrize("name, content", [
    ("short.gltf", '{"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], '
     '"nodes": [{"mesh": 0}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], '
     '"accessors": [{"bufferView": 0, "count": 3, "type": "VEC3", "componentType": 5126}], '
     '"bufferViews": [{"buffer": 0, "byteLength": 36}], '
     '"buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAA"}]}'),
    ("ragged.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n5 0 1 2 0 1\n"),
])
def test_a_malformed_mesh_file_is_named_in_our_words(tmp_path, name, content):
    (tmp_path / name).write_text(content)
    kind = "glTF" if name.endswith(".gltf") else "OFF"
    err = mesh_error(tmp_path, f"{{file: {name}}}", col=18)
    assert err.message == (f"mesh file '{name}' could not be read as {kind}: the file "
                           f"is not a valid {kind} (its reader found it malformed)")


_MISSING_VIEW = ('{"asset": {"version": "2.0"}, "meshes": [{"primitives": [{"attributes": '
                 '{"POSITION": 0}}]}], "accessors": [{"bufferView": 0, "count": 3, '
                 '"componentType": 5126, "type": "VEC3"}]')


@pytest.mark.parametrize("content, why", [
    (_MISSING_VIEW + ', "bufferViews": [{"buffer": 0, "byteLength": 36}]}',
     "one of its indices points past the end of what it indexes"),
    (_MISSING_VIEW + ', "bufferViews": [{"buffer": 0, "byteLength": 36}], '
     '"buffers": [{"byteLength": 36}]}', "its reader looked for 'uri' and found none"),
])
def test_a_gltf_missing_a_part_is_named_in_our_words(tmp_path, content, why):
    """trimesh's KeyError or IndexError on a glTF without a buffer, or a buffer without its
    data: the message says what is wrong in words, not as a Python exception's name."""
    (tmp_path / "t.gltf").write_text(content)
    err = mesh_error(tmp_path, "{file: t.gltf}", col=18)
    assert err.message == ("mesh file 't.gltf' could not be read as glTF: the file is not "
                           f"a valid glTF ({why})")


def test_ply_with_indices_out_of_range(tmp_path):
    (tmp_path / "bad.ply").write_text(textwrap.dedent("""\
        ply
        format ascii 1.0
        element vertex 3
        property float x
        property float y
        property float z
        element face 1
        property list uchar int vertex_indices
        end_header
        0 0 0
        1 0 0
        0 1 0
        3 0 1 5
    """))
    mesh_error(tmp_path, "{file: bad.ply}", "refers to vertex 5, but the file has 3 vertices")


def test_missing_and_unreadable_mesh_files(tmp_path):
    (tmp_path / "bunny.obj").write_text(TRI)
    mesh_error(tmp_path, "{file: bunny.ojb}", "does not exist", "did you mean 'bunny.obj'?")
    mesh_error(tmp_path, "{file: nowhere/bunny.obj}", "does not exist")
    # the suggestions are mesh files: not the MTL beside an OBJ, however like the name
    (tmp_path / "die.mtl").write_text("newmtl m\n")
    err = mesh_error(tmp_path, "{file: die.stl}", "does not exist")
    assert "did you mean" not in err.message
    (tmp_path / "folder.obj").mkdir()
    mesh_error(tmp_path, "{file: folder.obj}", "is a folder")
    mesh_error(tmp_path, "{file: [a]}", "must be a string")


def test_too_many_faces_in_a_file(tmp_path, monkeypatch):
    from animator.storyboard import mesh_files
    monkeypatch.setattr(mesh_files, "MAX_FACES", 10)
    mesh = trimesh.creation.icosphere(subdivisions=1)
    (tmp_path / "big.ply").write_bytes(mesh.export(file_type="ply"))
    mesh_error(tmp_path, "{file: big.ply}", "it has 80 faces; at most 10 are allowed")


def test_parse_obj_polygons_fan_out():
    vertices, faces = parse_obj(b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 1 0\n"
                                b"f 1 2 3 4 5  # a pentagon\n")
    assert faces.tolist() == [[0, 1, 2], [0, 2, 3], [0, 3, 4]]
    assert vertices.shape == (5, 3)


# ---------------------------------------------------------------- morphs

def test_morph_vertex_count_must_match(tmp_path):
    (tmp_path / "tri.obj").write_text(TRI)
    path = board(tmp_path, """
        objects:
          ball:
            mesh: icosphere
            morphs:
              squash: {file: tri.obj}
    """)
    with pytest.raises(StoryboardError) as info:
        load(path)
    err = info.value
    assert (err.location.line, err.location.col) == (5, 22)
    assert "morph 'squash' of object 'ball' has 3 vertices but the object's mesh has 642" \
        in err.message


def test_morph_with_other_faces_warns(tmp_path):
    (tmp_path / "a.obj").write_text(TRI)
    (tmp_path / "b.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 3 2\n")
    path = board(tmp_path, """
        objects:
          tri:
            mesh: {file: a.obj}
            morphs: {flip: {file: b.obj}}
    """)
    with pytest.warns(UserWarning, match="different faces"):
        sb = load(path)
    assert sb.objects["tri"].morphs["flip"].shape == (3, 3)


def test_morph_errors(tmp_path):
    (tmp_path / "a.obj").write_text(TRI)
    for morphs, fragment in [("{value: {file: a.obj}}", "cannot name a morph"),
                             ("{squash: {path: a.obj}}", "takes 'file'"),
                             ("{squash: {}}", "needs a file"),
                             ("{squash: {file: ../a.obj}}", "outside")]:
        path = board(tmp_path / "b", f"objects:\n  t:\n    mesh: box\n    morphs: {morphs}\n")
        with pytest.raises(StoryboardError) as info:
            load(path)
        assert info.value.location.line == 4 and fragment in info.value.message, info.value


@pytest.mark.parametrize("keys, col, message", [
    ("{morph: {squash: 1e308}}", 28, "must be in [-1e6, 1e6], got 1e308"),
    ("{morph: {squash: -1000001}}", 28, "must be in [-1e6, 1e6], got -1000001"),
    ("{morph: {squash: {by: 999999.5}}}", 33, "by 999999.5 takes morph.squash from 0.7 to "
                                              "1000000.2, but it must be in [-1e6, 1e6]"),
])
def test_morph_weights_stay_within_a_million_either_way(tmp_path, keys, col, message):
    """A weight multiplies its target's offsets as a scale does (MAX_MORPH_WEIGHT); keys
    of +-1e308 overflowed the tween between them, with numpy's warnings and no line."""
    (tmp_path / "tri.obj").write_text(TRI)
    path = board(tmp_path, f"""
        objects:
          ball:
            mesh: {{file: tri.obj}}
            morphs: {{squash: {{file: tri.obj}}}}
        keyframes:
          - at: 0s
            ball: {{morph: {{squash: 0.7}}}}
          - at: 1s
            ball: {keys}
    """)
    with pytest.raises(StoryboardError) as info:
        load(path)
    err = info.value
    assert (err.location.line, err.location.col) == (9, col), err
    assert err.message == "ball.morph.squash in key frame at 1s " + message


@pytest.mark.parametrize("written,meant", [("cube", "box"), ("sphere", "icosphere"),
                                           ("{donut: {}}", "torus")])
def test_common_names_for_primitives_suggest_the_contracts_name(tmp_path, written, meant):
    from animator.errors import StoryboardError, StoryboardWarning
    from animator.storyboard import load

    path = tmp_path / "x.yaml"
    path.write_text(f"objects:\n  a: {{mesh: {written}}}\n")
    with pytest.raises(StoryboardError, match=f"did you mean '{meant}'"):
        load(path)


# ---------------------------------------------------------------- what a fuzz campaign found (issue 19)

QUAD = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"


@pytest.mark.parametrize("faces, fragment", [
    ("f 1 2 99\n", "line 5: face index 99, but the file has 4 vertices (1..4)"),
    ("f -1 -2 -9\n", "line 5: face index -9 counts back past the first vertex (only 4 "
                     "vertices come before this line)"),
    ("f 1 2 3\nf 4 3 1\nf 1 5 2\n", "line 7: face index 5, but the file has 4 vertices"),
])
def test_obj_face_indices_out_of_range_are_named_as_the_file_writes_them(tmp_path, faces,
                                                                          fragment):
    (tmp_path / "q.obj").write_text(QUAD + faces)
    mesh_error(tmp_path, "{file: q.obj}", "mesh file 'q.obj': " + fragment)


def test_obj_faces_may_name_vertices_written_after_them(tmp_path):
    (tmp_path / "late.obj").write_text("f 1 2 3\n" + TRI.replace("f 1 2 3\n", ""))
    assert len(one_mesh(tmp_path, "{file: late.obj}").faces) == 1


def _binary_stl(triangles: int, claimed: int) -> bytes:
    body = b"".join(struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0)
                    for _ in range(triangles))
    return b"\0" * 80 + struct.pack("<I", claimed) + body


@pytest.mark.parametrize("triangles, claimed", [(2, 3), (2, 1), (1, 10**9)])
def test_a_binary_stl_whose_count_does_not_match_its_size_says_so(tmp_path, triangles,
                                                                   claimed):
    (tmp_path / "t.stl").write_bytes(_binary_stl(triangles, claimed))
    err = mesh_error(tmp_path, "{file: t.stl}",
                     f"mesh file 't.stl': its header says {claimed:,} triangles, which take "
                     f"{84 + 50 * claimed:,} bytes in a binary STL, but the file has "
                     f"{84 + 50 * triangles:,} bytes")
    assert "charset" not in err.message and "module" not in err.message


def test_a_binary_stl_of_the_right_size_loads(tmp_path):
    (tmp_path / "t.stl").write_bytes(_binary_stl(2, 2))
    assert len(one_mesh(tmp_path, "{file: t.stl}").faces) == 2


PLY_HEADER = """\
ply
format {fmt} 1.0
element vertex 3
property float x
property float y
property float z
element face {faces}
property list uchar int vertex_indices
end_header
"""


@pytest.mark.parametrize("faces, fragment", [
    (10**9, "it has 1,000,000,000 faces; at most 5,000,000 are allowed"),
    (10, "its header declares element vertex 3 and element face 10, which take at least 166 "
         "bytes, but only 49 follow the header"),
])
def test_a_binary_ply_claiming_more_faces_than_it_holds_is_refused(tmp_path, faces, fragment):
    body = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<B3i", 3, 0, 1, 2)
    (tmp_path / "big.ply").write_bytes(
        PLY_HEADER.format(fmt="binary_little_endian", faces=faces).encode() + body)
    mesh_error(tmp_path, "{file: big.ply}", "mesh file 'big.ply': " + fragment)


def test_an_ascii_ply_claiming_more_faces_than_it_holds_is_refused(tmp_path):
    (tmp_path / "big.ply").write_text(PLY_HEADER.format(fmt="ascii", faces=1000)
                                      + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    mesh_error(tmp_path, "{file: big.ply}", "(1,003 lines), but only 4 lines follow")
    (tmp_path / "ok.ply").write_text(PLY_HEADER.format(fmt="ascii", faces=1)
                                     + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    assert len(one_mesh(tmp_path, "{file: ok.ply}").faces) == 1


def test_mesh_vertices_beyond_the_coordinate_limit_are_refused(tmp_path):
    (tmp_path / "far.obj").write_text("v 0 0 0\nv 1e300 0 0\nv 0 1 0\nf 1 2 3\n")
    mesh_error(tmp_path, "{file: far.obj}", "a vertex coordinate is 1e300; coordinates must "
                                            "stay within -1e9 and 1e9")


def _load_in_a_process(board_path, timeout: float = 60):
    """`animator validate` in its own process: a hang is a failed test, not a stuck run."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    return subprocess.run([sys.executable, "-m", "animator", "validate", str(board_path)],
                          capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "PYTHONPATH": str(root)})


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_as_a_mesh_file_is_refused_without_opening_it(tmp_path):
    os.mkfifo(tmp_path / "pipe.obj")
    path = board(tmp_path, "objects:\n  thing:\n    mesh: {file: pipe.obj}\n")
    done = _load_in_a_process(path)  # reading the FIFO would block forever
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip() == (f"{path}:3:18: mesh file 'pipe.obj' is not a regular file "
                                   "(a pipe, device or socket); give a mesh file")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_as_a_gltf_buffer_is_refused_without_opening_it(tmp_path):
    document = _gltf_files(tmp_path)
    (tmp_path / "gltf_buffer_0.bin").unlink()
    os.mkfifo(tmp_path / "gltf_buffer_0.bin")
    (tmp_path / "model.gltf").write_text(json.dumps(document))
    path = board(tmp_path, "objects:\n  thing:\n    mesh: {file: model.gltf}\n")
    done = _load_in_a_process(path)
    assert done.returncode == 2, done.stderr
    assert "uri 'gltf_buffer_0.bin' is not a regular file" in done.stderr


def _many(count: int, mesh: str) -> str:
    """`count` objects of the mesh `mesh` (with {i}: a parameter that differs), one a line."""
    return "objects:\n" + "".join(f"  o{i}: {{mesh: {mesh.format(i=i)}}}\n"
                                   for i in range(count))


def test_a_scene_of_too_many_faces_is_refused_before_any_mesh_is_built(tmp_path, monkeypatch):
    from animator.storyboard import meshes

    built = []
    for name, build in list(meshes._BUILDERS.items()):
        monkeypatch.setitem(meshes._BUILDERS, name,
                            lambda *a, _b=build, _n=name, **k: built.append(_n) or _b(*a, **k))
    # 20 icospheres of subdivision 8: 1,310,720 faces each, the 16th crosses 20 M
    path = board(tmp_path, _many(20, "{{icosphere: {{subdivisions: 8, radius: 1.{i}}}}}"))
    with pytest.raises(StoryboardError) as info:
        load(path)
    assert str(info.value) == (
        f"{path}:17:3: object 'o15' brings the scene to 20,971,520 faces (about 8 GB to draw "
        "a frame); a storyboard may have at most 20,000,000 faces in all: use fewer "
        "subdivisions or sections, or fewer objects")
    assert built == []
    # 40 tori of 1024 x 1024 sections: 2,097,152 faces each, the 10th crosses it
    path = board(tmp_path, _many(40, "{{torus: {{major_sections: 1024, minor_sections: 1024,"
                                     " major_radius: 1.{i}}}}}"))
    with pytest.raises(StoryboardError, match=r":11:3: object 'o9' brings the scene to "
                                              r"20,971,520 faces"):
        load(path)
    assert built == []


def test_mesh_files_count_towards_the_scene_s_faces(tmp_path, monkeypatch):
    from animator import properties

    monkeypatch.setattr(properties, "MAX_SCENE_FACES", 3)
    (tmp_path / "tri.obj").write_text(TRI)
    path = board(tmp_path, _many(4, "{{file: tri.obj}}"))
    with pytest.raises(StoryboardError, match=r":5:3: object 'o3' brings the scene to 4 faces"):
        load(path)
