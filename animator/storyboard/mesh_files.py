"""Loading mesh files safely: OBJ, STL, PLY, OFF, glTF and GLB.

What a loaded mesh is (Mesh in model.py): the file's shared vertices, in the file's
order, and its triangles, as the file winds them. So:

- OBJ is read by our own small reader: `v` lines become the vertices, in order (none
  dropped, none split), `f` lines the faces (1-based and negative indices, polygons
  fanned into triangles). Texture coordinates, normals, groups and materials are
  ignored: animator takes materials from the storyboard, and splitting vertices along
  UV seams (as trimesh's OBJ importer does) would break smooth shading and morphs.
  `mtllib` is never followed; it (and the textures it names) must still be inside
  the storyboard's folder.
- PLY and OFF go through trimesh with `process=False`: vertices as written.
- STL has no shared vertices (each triangle lists its own corners), so its corners are
  merged where they coincide exactly (trimesh's `merge_vertices`): otherwise nothing
  could be smooth-shaded. Vertex order then follows first use; use another format for
  morph targets.
- glTF/GLB go through trimesh with `process=False` and a resolver that refuses any
  file outside the storyboard's folder; a scene is flattened into one mesh with each
  node's world transform applied (winding flipped under mirroring transforms), and
  only triangle geometry is kept.

Mesh.digest is the sha256 of the mesh file's own bytes. Every failure, including any
exception from trimesh on a malformed file, is a StoryboardError at the caller's
location (the `file:` key's value).
"""
from __future__ import annotations

import hashlib
import io
from pathlib import Path
from urllib.parse import unquote

import numpy as np

from animator import properties
from animator.errors import Location, StoryboardError
from animator.storyboard import paths, units
from animator.storyboard.model import Mesh
from animator.storyboard.names import suggestion

MAX_FACES = 5_000_000
MAX_COORDINATE = properties.MAX_COORDINATE
FORMATS = {".obj": "OBJ", ".stl": "STL", ".ply": "PLY", ".off": "OFF",
           ".gltf": "glTF", ".glb": "GLB"}


class MeshFileError(Exception):
    """A problem inside a mesh file (the loader adds the storyboard location)."""


def load_mesh_file(text: str, folder: Path, loc: Location | None) -> Mesh:
    """Load the mesh file `text` (relative to `folder`, the storyboard's folder)."""
    folder = folder.resolve()

    def fail(message: str) -> StoryboardError:
        return StoryboardError(message, loc)

    problem = paths.check_relative_inside(text, folder, folder, "mesh file")
    if problem:
        raise fail(problem)
    path = folder / text
    if not path.exists():
        hint = ""
        if path.parent.is_dir():
            try:
                siblings = [p.name for p in path.parent.iterdir()]
            except OSError:
                siblings = []
            hint = suggestion(path.name, siblings)
        raise fail(f"mesh file '{text}' does not exist (looked in {path.parent}){hint}")
    if path.is_dir():
        raise fail(f"mesh file '{text}' is a folder, not a file")
    if not path.is_file():  # a FIFO or a device would block or never end: never opened
        raise fail(f"mesh file '{text}' is not a regular file (a pipe, device or socket); "
                   "give a mesh file")
    kind = FORMATS.get(path.suffix.lower())
    if kind is None:
        raise fail(f"mesh file '{text}' has an unsupported format '{path.suffix}'; "
                   "use OBJ, STL, PLY, OFF, glTF or GLB (.obj .stl .ply .off .gltf .glb)")
    try:
        data = path.read_bytes()
    except OSError as error:
        raise fail(f"mesh file '{text}' cannot be read: {error.strerror or error}") from None

    try:
        if kind == "OBJ":
            _check_obj_references(data, path, folder)
            vertices, faces = parse_obj(data)
        elif kind in ("glTF", "GLB"):
            _check_gltf_references(data, path, folder, binary=kind == "GLB")
            vertices, faces = _load_gltf(data, path, folder, kind)
        else:
            _check_declared_size(data, kind)
            vertices, faces = _load_simple(data, kind)
        vertices, faces = validate(vertices, faces)
    except MeshFileError as error:
        raise fail(f"mesh file '{text}': {error}") from None
    except StoryboardError:
        raise
    except Exception as error:  # trimesh on a malformed file: never a traceback
        raise fail(f"mesh file '{text}' could not be read as {kind}: "
                   f"{type(error).__name__}: {error}") from None
    return make_mesh(vertices, faces, text, hashlib.sha256(data).hexdigest())


def make_mesh(vertices: np.ndarray, faces: np.ndarray, source: str, digest: str = "") -> Mesh:
    """A Mesh with read-only float64 vertices and int64 faces (meshes are shared)."""
    vertices = np.array(vertices, dtype=np.float64, order="C")
    faces = np.array(faces, dtype=np.int64, order="C")
    vertices.setflags(write=False)
    faces.setflags(write=False)
    return Mesh(vertices=vertices, faces=faces, source=source, digest=digest)


def validate(vertices, faces) -> tuple[np.ndarray, np.ndarray]:
    """Faces present, (M, 3) triangles, indices in range, finite vertices, <= MAX_FACES."""
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise MeshFileError(f"its vertices are not 3D points (shape {vertices.shape})")
    if faces.size == 0:
        raise MeshFileError("it has no faces (a point cloud or empty mesh cannot be drawn)")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise MeshFileError(f"its faces are not triangles (shape {faces.shape})")
    if len(faces) > MAX_FACES:
        raise MeshFileError(f"it has {len(faces):,} faces; at most {MAX_FACES:,} are allowed")
    if not np.issubdtype(faces.dtype, np.integer):
        raise MeshFileError("its face indices are not integers")
    faces = faces.astype(np.int64)
    low, high = int(faces.min()), int(faces.max())
    if low < 0 or high >= len(vertices):
        bad = low if low < 0 else high
        raise MeshFileError(f"a face refers to vertex {bad}, but the file has "
                            f"{len(vertices)} vertices (indices 0..{len(vertices) - 1})")
    if not np.isfinite(vertices).all():
        raise MeshFileError("some vertex coordinates are not finite (NaN or infinity)")
    if len(vertices) and np.abs(vertices).max() > MAX_COORDINATE:
        limit = units.limit_text(MAX_COORDINATE)
        raise MeshFileError(f"a vertex coordinate is {units.limit_text(np.abs(vertices).max())}"
                            f"; coordinates must stay within -{limit} and {limit} (the limit "
                            "of coordinates)")
    return vertices, faces


# ---------------------------------------------------------------- OBJ

def parse_obj(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (`v`) and triangulated faces (`f`) of an OBJ file, nothing else."""
    text = data.decode("utf-8", "replace")
    vertices: list[list[float]] = []
    faces: list[tuple[int, int, int]] = []
    ahead: list[tuple[int, int]] = []  # (line, index) of indices past the vertices so far
    pending = ""
    pending_line = 0
    for number, raw in enumerate(text.splitlines(), 1):
        if raw.endswith("\\"):
            if not pending:
                pending_line = number
            pending += raw[:-1] + " "
            continue
        line, where = (pending + raw, pending_line) if pending else (raw, number)
        pending = ""
        hash_at = line.find("#")
        if hash_at >= 0:
            line = line[:hash_at]
        words = line.split()
        if not words:
            continue
        if words[0] == "v":
            if len(words) < 4:
                raise MeshFileError(f"line {where}: a vertex needs x, y and z")
            try:
                vertices.append([float(words[1]), float(words[2]), float(words[3])])
            except ValueError:
                raise MeshFileError(f"line {where}: vertex coordinates must be numbers, "
                                    f"got {' '.join(words[1:4])!r}") from None
        elif words[0] == "f":
            if len(words) < 4:
                raise MeshFileError(f"line {where}: a face needs at least 3 vertices")
            corners = []
            for word in words[1:]:
                try:
                    index = int(word.split("/", 1)[0])
                except ValueError:
                    raise MeshFileError(f"line {where}: face index {word!r} is not an "
                                        "integer") from None
                if index == 0:
                    raise MeshFileError(f"line {where}: face indices start at 1 "
                                        "(0 is not a vertex)")
                if index < 0 and len(vertices) + index < 0:
                    before = f"{len(vertices)} vert{'ex comes' if len(vertices) == 1 else 'ices come'}"
                    raise MeshFileError(f"line {where}: face index {index} counts back past "
                                        f"the first vertex (only {before} before this line)")
                if index > len(vertices):
                    ahead.append((where, index))  # a vertex written later, or none
                corners.append(index - 1 if index > 0 else len(vertices) + index)
            for i in range(1, len(corners) - 1):
                faces.append((corners[0], corners[i], corners[i + 1]))
            if len(faces) > MAX_FACES:
                raise MeshFileError(f"it has more than {MAX_FACES:,} faces")
    for where, index in ahead:
        if index > len(vertices):
            raise MeshFileError(f"line {where}: face index {index}, but the file has "
                                f"{len(vertices)} vertices (1..{len(vertices)})")
    vertex_array = np.array(vertices, dtype=np.float64).reshape(-1, 3)
    face_array = np.array(faces, dtype=np.int64).reshape(-1, 3)
    return vertex_array, face_array


def _check_obj_references(data: bytes, path: Path, folder: Path) -> None:
    for line, name in paths.obj_references(data):
        problem = paths.check_relative_inside(name, path.parent, folder, "mtllib")
        if problem:
            raise MeshFileError(f"line {line}: {problem}")
        mtl = path.parent / name
        if mtl.is_file():
            try:
                mtl_data = mtl.read_bytes()
            except OSError:
                continue  # never loaded anyway
            for mtl_line, texture in paths.mtl_references(mtl_data):
                problem = paths.check_relative_inside(texture, mtl.parent, folder,
                                                      "texture")
                if problem:
                    raise MeshFileError(f"its material file '{name}' line {mtl_line}: "
                                        f"{problem}")


# ---------------------------------------------------------------- trimesh formats

_PLY_SIZES = {"char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2,
              "int16": 2, "uint16": 2, "int": 4, "uint": 4, "int32": 4, "uint32": 4,
              "float": 4, "float32": 4, "double": 8, "float64": 8}


def _check_declared_size(data: bytes, kind: str) -> None:
    """Counts in a header that the file cannot hold are refused before trimesh reads it
    (it would trust them): a binary STL's triangle count, a PLY's element counts."""
    if kind == "STL":
        _check_stl(data)
    elif kind == "PLY":
        _check_ply(data)


def _check_stl(data: bytes) -> None:
    head = data[:512].lstrip().lower()
    if head.startswith(b"solid") and b"facet" in data[:4096].lower():
        return  # ASCII STL: it has no count to trust
    if len(data) < 84:
        raise MeshFileError(f"it is not an STL file: a binary STL has an 84-byte header, "
                            f"this file has {len(data)} bytes")
    count = int.from_bytes(data[80:84], "little")
    if len(data) != 84 + 50 * count:
        raise MeshFileError(f"its header says {count:,} triangles, which take "
                            f"{84 + 50 * count:,} bytes in a binary STL, but the file has "
                            f"{len(data):,} bytes (truncated, or not an STL file)")


def _check_ply(data: bytes) -> None:
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        return  # trimesh says what is wrong
    header = data[:end].decode("ascii", "replace").splitlines()
    body = data[data.find(b"\n", end) + 1:] if b"\n" in data[end:] else b""
    fmt = next((line.split()[1] for line in header if line.startswith("format ")
                and len(line.split()) > 1), "")
    elements: list[tuple[str, int, int]] = []  # name, count, least bytes per element
    for line in header:
        words = line.split()
        if not words:
            continue
        if words[0] == "element" and len(words) == 3 and words[2].isdigit():
            elements.append((words[1], int(words[2]), 0))
        elif words[0] == "property" and elements and len(words) >= 3:
            name, count, least = elements[-1]
            if words[1] == "list" and len(words) >= 5:
                # the length, then (for a face, at least 3) entries
                entries = 3 if name == "face" else 0
                least += _PLY_SIZES.get(words[2], 1) + entries * _PLY_SIZES.get(words[3], 1)
            else:
                least += _PLY_SIZES.get(words[1], 1)
            elements[-1] = (name, count, least)
    for name, count, _ in elements:
        if name == "face" and count > MAX_FACES:
            raise MeshFileError(f"it has {count:,} faces; at most {MAX_FACES:,} are "
                                "allowed")
    declared = " and ".join(f"element {name} {count:,}" for name, count, _ in elements)
    if fmt.startswith("binary"):
        need = sum(count * least for _, count, least in elements)
        if need > len(body):
            raise MeshFileError(f"its header declares {declared}, which take at least "
                                f"{need:,} bytes, but only {len(body):,} follow the header")
    elif fmt == "ascii":
        need = sum(count for _, count, _ in elements)
        lines = sum(1 for line in body.splitlines() if line.strip())
        if need > lines:
            raise MeshFileError(f"its header declares {declared} ({need:,} lines), but only "
                                f"{lines:,} lines follow the header")


def _load_simple(data: bytes, kind: str) -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    loaded = trimesh.load(io.BytesIO(data), file_type=kind.lower(), process=False)
    if isinstance(loaded, trimesh.Scene):
        return _flatten_scene(loaded)
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshFileError("it has no faces (a point cloud or empty mesh cannot be drawn)")
    vertices, faces = np.asarray(loaded.vertices), np.asarray(loaded.faces)
    if kind == "STL" and len(faces):
        if not np.isfinite(vertices).all():
            raise MeshFileError("some vertex coordinates are not finite (NaN or infinity)")
        loaded.merge_vertices()
        vertices, faces = np.asarray(loaded.vertices), np.asarray(loaded.faces)
    return vertices, faces


def _check_gltf_references(data: bytes, path: Path, folder: Path, binary: bool) -> None:
    try:
        document = paths.gltf_json(data, binary)
    except ValueError as error:
        raise MeshFileError(f"it is not a valid {'GLB' if binary else 'glTF'} file: "
                            f"{error}") from None
    for uri in paths.gltf_references(document):
        problem = paths.check_uri(uri, path.parent, folder)
        if problem:
            raise MeshFileError(problem)


def _load_gltf(data: bytes, path: Path, folder: Path, kind: str):
    import trimesh

    resolver = _folder_resolver(path.parent, folder)
    loaded = trimesh.load(io.BytesIO(data), file_type=kind.lower(), resolver=resolver,
                          process=False)
    if isinstance(loaded, trimesh.Trimesh):
        return np.asarray(loaded.vertices), np.asarray(loaded.faces)
    if not isinstance(loaded, trimesh.Scene):
        raise MeshFileError("it has no faces (a point cloud or empty mesh cannot be drawn)")
    return _flatten_scene(loaded)


def _flatten_scene(scene) -> tuple[np.ndarray, np.ndarray]:
    """All triangle geometry of a scene in world space, in node order, as one mesh."""
    import trimesh

    all_vertices, all_faces, offset = [], [], 0
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        geometry = scene.geometry.get(name)
        if not isinstance(geometry, trimesh.Trimesh) or len(geometry.faces) == 0:
            continue
        vertices = np.asarray(geometry.vertices, dtype=np.float64)
        faces = np.asarray(geometry.faces, dtype=np.int64)
        matrix = np.asarray(transform, dtype=np.float64)
        vertices = vertices @ matrix[:3, :3].T + matrix[:3, 3]
        if np.linalg.det(matrix[:3, :3]) < 0:  # a mirror: keep faces counter-clockwise
            faces = faces[:, ::-1]
        all_vertices.append(vertices)
        all_faces.append(faces + offset)
        offset += len(vertices)
    if not all_faces:
        raise MeshFileError("it has no faces (a point cloud or empty mesh cannot be drawn)")
    return np.concatenate(all_vertices), np.concatenate(all_faces)


def _folder_resolver(base: Path, folder: Path):
    """A trimesh resolver serving only files inside `folder` (relative to `base`)."""
    from trimesh.resolvers import Resolver

    class FolderResolver(Resolver):
        def __init__(self, base: Path):
            self.base = base

        def get(self, name: str) -> bytes:
            name = unquote(str(name))
            problem = paths.check_relative_inside(name, self.base, folder, "uri")
            if problem:
                raise MeshFileError(problem)
            target = self.base / name
            if target.exists() and not target.is_file():  # a FIFO would block forever
                raise MeshFileError(f"uri '{name}' is not a regular file (a folder, pipe, "
                                    "device or socket)")
            try:
                return target.read_bytes()
            except OSError as error:
                raise MeshFileError(f"uri '{name}' cannot be read: "
                                    f"{error.strerror or error}") from None

        def write(self, name: str, data) -> None:
            raise MeshFileError("loading a mesh never writes files")

        def namespaced(self, namespace: str):
            return FolderResolver(self.base / namespace)

        def keys(self):
            return []

    return FolderResolver(base)
