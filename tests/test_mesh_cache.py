"""The on-disk cache of built meshes (animator/scene/mesh_cache.py): what it gives back
is what building gives, a cache that cannot be written or read still draws, and a warm
still imports neither trimesh nor scipy's spatial / networkx."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from animator.scene import mesh as scene_mesh
from animator.scene.mesh import build_render_mesh, corner_angles
from animator.storyboard import meshes
from animator.storyboard.meshes import PRIMITIVES, primitive

ROOT = Path(__file__).resolve().parent.parent

CASES = [
    ("icosphere", {}), ("icosphere", {"subdivisions": 0, "radius": 0.5}),
    ("icosphere", {"subdivisions": 4, "radius": 2.5}),
    ("uv_sphere", {}), ("uv_sphere", {"radius": 0.3, "segments": 7, "rings": 5}),
    ("box", {}), ("box", {"size": (2.0, 0.5, 3.25)}),
    ("cylinder", {}), ("cylinder", {"radius": 2.0, "height": 0.1, "sections": 5}),
    ("cone", {}), ("cone", {"radius": 1.5, "height": 4.0, "sections": 3}),
    ("torus", {}), ("torus", {"major_radius": 3.0, "minor_radius": 1.0,
                              "major_sections": 9, "minor_sections": 4}),
    ("capsule", {}), ("capsule", {"radius": 0.25, "height": 0.5, "sections": 6, "rings": 3}),
    ("plane", {}), ("plane", {"size": (3.0, 0.75)}),
]


@pytest.fixture
def cache_dir(tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "cache"
    monkeypatch.setenv("ANIMATOR_CACHE_DIR", str(folder))
    return folder


def _no_building(monkeypatch) -> None:
    """Building a primitive or splitting a mesh fails: only the cache can answer."""
    def refuse(*args, **kwargs):
        raise AssertionError("built instead of read from the cache")

    monkeypatch.setattr(meshes, "_BUILDERS", {name: refuse for name in PRIMITIVES})
    monkeypatch.setattr(scene_mesh, "_split", refuse)


def _same(a, b) -> None:
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype and a.shape == b.shape
    assert a.tobytes() == b.tobytes()  # bit for bit


def _render_arrays(rm) -> dict:
    return {name: getattr(rm, name) for name in (
        "topo_faces", "corner_vertex", "render_to_topo", "faces", "edges", "face_edges",
        "corner_fan", "render_to_fan", "uvs", "file_normals")}


@pytest.mark.parametrize("name, params", CASES)
def test_a_cached_primitive_and_its_render_mesh_are_the_built_ones(name, params, cache_dir,
                                                                   monkeypatch):
    built = primitive(name, cache=False, **params)
    first = primitive(name, **params)  # builds and stores
    assert list((cache_dir / "meshes").glob("primitive-*.npz"))
    smooth = {crease: build_render_mesh(built.vertices, built.faces, crease,
                                        built.corner_uvs, cache=False)
              for crease in (30.0, 180.0)}
    for crease in smooth:
        build_render_mesh(first.vertices, first.faces, crease, first.corner_uvs)
    _no_building(monkeypatch)
    again = primitive(name, **params)
    for field in ("vertices", "faces", "corner_uvs"):
        _same(getattr(again, field), getattr(built, field))
    assert again.source == built.source
    assert not again.vertices.flags.writeable
    for crease, plain in smooth.items():
        cached = build_render_mesh(again.vertices, again.faces, crease, again.corner_uvs)
        for field, value in _render_arrays(plain).items():
            got = getattr(cached, field)
            assert (got is None) == (value is None), field
            if value is not None:
                _same(got, value)
        _same(cached.normals(again.vertices), plain.normals(built.vertices))


def test_the_crease_angle_and_the_uvs_are_part_of_the_key(cache_dir, monkeypatch):
    box = primitive("box")
    sharp = build_render_mesh(box.vertices, box.faces, 30.0)
    smooth = build_render_mesh(box.vertices, box.faces, 180.0)
    seams = build_render_mesh(box.vertices, box.faces, 180.0, box.corner_uvs)
    assert (sharp.vertex_count, smooth.vertex_count, seams.vertex_count) == (24, 8, 20)
    _no_building(monkeypatch)
    assert build_render_mesh(box.vertices, box.faces, 30.0).vertex_count == 24
    assert build_render_mesh(box.vertices, box.faces, 180.0).vertex_count == 8
    assert build_render_mesh(box.vertices, box.faces, 180.0, box.corner_uvs).vertex_count == 20


def test_a_corrupt_entry_is_built_again_and_replaced(cache_dir):
    built = primitive("uv_sphere", cache=False, segments=9, rings=6)
    primitive("uv_sphere", segments=9, rings=6)
    rm = build_render_mesh(built.vertices, built.faces, 30.0, built.corner_uvs)
    entries = sorted((cache_dir / "meshes").glob("*.npz"))
    assert len(entries) == 2
    for path in entries:
        data = bytearray(path.read_bytes())
        data[len(data) // 2] ^= 0xFF  # one flipped byte: the zip's CRC no longer holds
        path.write_bytes(bytes(data))
    again = primitive("uv_sphere", segments=9, rings=6)
    _same(again.vertices, built.vertices)
    _same(again.corner_uvs, built.corner_uvs)
    _same(build_render_mesh(again.vertices, again.faces, 30.0, again.corner_uvs).faces,
          rm.faces)
    for path in entries:  # rewritten whole
        with np.load(path) as entry:
            assert all(entry[name] is not None for name in entry.files)
    (entries[0]).write_bytes(b"")  # cut short to nothing
    _same(primitive("uv_sphere", segments=9, rings=6).faces, built.faces)


def test_an_entry_of_the_wrong_shape_is_not_used(cache_dir):
    built = primitive("cone", cache=False, sections=5)
    primitive("cone", sections=5)
    (path,) = (cache_dir / "meshes").glob("primitive-*.npz")
    with np.load(path) as entry:
        arrays = {name: entry[name] for name in entry.files}
    arrays["faces"] = arrays["faces"][:-1]  # a well-formed file that does not fit
    with open(path, "wb") as f:
        np.savez(f, **arrays)
    _same(primitive("cone", sections=5).faces, built.faces)


def test_a_cache_that_cannot_be_written_is_skipped(tmp_path, monkeypatch):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("a file where the cache folder would be")
    monkeypatch.setenv("ANIMATOR_CACHE_DIR", str(blocker))
    built = primitive("torus", cache=False, major_sections=6, minor_sections=5)
    mesh = primitive("torus", major_sections=6, minor_sections=5)
    _same(mesh.vertices, built.vertices)
    rm = build_render_mesh(mesh.vertices, mesh.faces, 30.0, mesh.corner_uvs)
    assert rm.vertex_count > 0
    assert blocker.read_text().startswith("a file")


def test_the_cache_folder_follows_the_environment(tmp_path, monkeypatch):
    from animator.scene.mesh_cache import cache_folder

    monkeypatch.setenv("ANIMATOR_CACHE_DIR", str(tmp_path / "own"))
    assert cache_folder() == tmp_path / "own"
    monkeypatch.delenv("ANIMATOR_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_folder() == tmp_path / "xdg" / "animator"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_folder() == tmp_path / "home" / ".cache" / "animator"


def test_the_folder_is_pruned_to_its_budget_oldest_first(cache_dir, monkeypatch):
    from animator.scene import mesh_cache

    primitive("box", size=(1.0, 2.0, 3.0))
    (old,) = (cache_dir / "meshes").glob("*.npz")
    os.utime(old, (1, 1))
    monkeypatch.setattr(mesh_cache, "MAX_BYTES", old.stat().st_size + 10)
    primitive("box", size=(3.0, 2.0, 1.0))
    left = list((cache_dir / "meshes").glob("*.npz"))
    assert len(left) == 1 and left[0] != old


def test_corner_angles_are_trimeshs_bit_for_bit():
    import trimesh

    rng = np.random.default_rng(7)
    tris = rng.normal(size=(500, 3, 3))
    tris[:5, 1] = tris[:5, 0]  # degenerate: two corners at one point
    tris[5:10, 2] = tris[5:10, 0] + 2 * (tris[5:10, 1] - tris[5:10, 0])  # collinear
    tris[10] = 0.0
    _same(corner_angles(tris), trimesh.triangles.angles(tris))
    assert (corner_angles(tris)[:5] == 0).all()


STILL = """
import sys
from animator.api import load, render_frame
image = render_frame(load(sys.argv[1]), 0)
sys.stdout.buffer.write(image.tobytes())
print(" ".join(m for m in ("trimesh", "networkx", "scipy.spatial", "scipy.optimize")
                if m in sys.modules), file=sys.stderr)
"""


def test_a_warm_still_of_the_sphere_imports_no_trimesh(tmp_path):
    board = tmp_path / "sphere.yaml"
    board.write_text(textwrap.dedent("""\
        version: 1
        output: {size: [64, 48], fps: 30, duration: 1s}
        render: {shading: phong}
        camera: {position: [0, 0, 3], look_at: [0, 0, 0], fov: 45}
        lights: {sun: {type: directional, direction: [1, -1, -1]}}
        materials: {white: {color: white, specular: 0.5}}
        objects:
          ball: {mesh: {icosphere: {subdivisions: 2}}, material: white, smooth: true}
          box: {mesh: {uv_sphere: {segments: 8, rings: 4}}, material: white,
                position: [1, 0, 0]}
        """))
    env = dict(os.environ, ANIMATOR_CACHE_DIR=str(tmp_path / "cache"),
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    runs = [subprocess.run([sys.executable, "-c", STILL, str(board)], env=env, cwd=tmp_path,
                           capture_output=True, check=True) for _ in range(2)]
    cold, warm = runs
    assert "trimesh" in cold.stderr.decode()  # the first still builds the meshes
    assert warm.stderr.decode().strip() == ""
    assert warm.stdout == cold.stdout  # the same picture
    assert len(set(warm.stdout)) > 2  # and a picture of something
