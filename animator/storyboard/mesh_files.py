"""Loading mesh files safely: OBJ, STL, PLY, OFF, glTF and GLB.

What a loaded mesh is (Mesh in model.py): the file's shared vertices, in the file's
order, and its triangles, as the file winds them; and what each face corner carries
besides its vertex: texture coordinates (UVs, OpenGL's convention: (0, 0) the image's
bottom-left) and the file's own normals, when the file has them; and the file's base
color texture. So:

- OBJ is read by our own small reader: `v` lines become the vertices, in order (none
  dropped, none split), `f` lines the faces (1-based and negative indices, polygons
  fanned into triangles), their `vt` and `vn` indices the corners' UVs and normals
  (kept per corner: splitting vertices along UV seams, as trimesh's OBJ importer
  does, would break morphs; the render mesh splits them, scene/mesh.py). `mtllib`
  files are read for `newmtl` and `map_Kd` only: the texture of the first material
  the faces use (`usemtl`) that has one (with no `usemtl`, the first `map_Kd`). A
  missing MTL file is a warning; a missing, unreadable or non-PNG/JPEG texture an error
  naming the MTL line. Groups, smoothing groups and other maps are ignored (the maps'
  paths must still stay inside the storyboard's folder).
- PLY and OFF go through trimesh with `process=False`: vertices as written. A PLY's
  `nx ny nz` are its normals; its texture coordinates (`texture_u texture_v`, `u v`,
  `s t` per vertex, or a `texcoord` list per face) its UVs.
- STL has no shared vertices (each triangle lists its own corners), so its corners are
  merged where they coincide exactly (trimesh's `merge_vertices`): otherwise nothing
  could be smooth-shaded. Vertex order then follows first use; use another format for
  morph targets.
- glTF/GLB go through trimesh with `process=False` and a resolver that refuses any
  file outside the storyboard's folder; a scene is flattened into one mesh with each
  node's world transform applied (winding flipped under mirroring transforms; normals
  by the inverse transpose), and only triangle geometry is kept. `TEXCOORD_0` is
  flipped to OpenGL's V (trimesh does it: v = 1 - v); `NORMAL` is kept. The base
  color texture is the first primitive's material's `baseColorTexture` (an image file,
  a `data:` URI or a buffer view of the GLB), with its sampler's wrap when wrapS and
  wrapT agree.

Mesh.digest is the sha256 of the mesh file's own bytes. Every failure, including any
exception from trimesh on a malformed file, is a StoryboardError at the caller's
location (the `file:` key's value).
"""
from __future__ import annotations

import base64
import binascii
import hashlib
import io
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from urllib.parse import unquote

import numpy as np

from animator import properties
from animator.errors import Location, StoryboardError, StoryboardWarning
from animator.storyboard import paths, textures, units
from animator.storyboard.model import Mesh, TextureImage

MAX_FACES = 5_000_000
MAX_COORDINATE = properties.MAX_COORDINATE
FORMATS = {".obj": "OBJ", ".stl": "STL", ".ply": "PLY", ".off": "OFF",
           ".gltf": "glTF", ".glb": "GLB"}


class MeshFileError(Exception):
    """A problem inside a mesh file (the loader adds the storyboard location)."""


@dataclass
class Loaded:
    """What a mesh file holds, before it becomes a Mesh."""

    vertices: np.ndarray
    faces: np.ndarray
    corner_uvs: np.ndarray | None = None  # (M, 3, 2)
    corner_normals: np.ndarray | None = None  # (M, 3, 3)
    texture: TextureImage | None = None
    references: list[str] = field(default_factory=list)  # relative to the folder
    warnings: list[str] = field(default_factory=list)


def load_mesh_file(text: str, folder: Path, loc: Location | None) -> Mesh:
    """Load the mesh file `text` (relative to `folder`, the storyboard's folder)."""
    folder = folder.resolve()

    def fail(message: str) -> StoryboardError:
        return StoryboardError(message, loc)

    problem = paths.check_relative_inside(text, folder, folder, "mesh file")
    if problem:
        raise fail(problem)
    path = folder / text
    # (a "did you mean" among the mesh files there: not, say, the MTL beside an OBJ)
    problem = paths.missing_problem(text, path, "mesh file", FORMATS)
    if problem:
        raise fail(problem)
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
        data = paths.read_regular(path)
    except paths.NotRegularFile:
        raise fail(f"mesh file '{text}' is not a regular file (a FIFO, socket or device "
                   "cannot be read as one)") from None
    except OSError as error:
        raise fail(f"mesh file '{text}' cannot be read: {error.strerror or error}") from None

    try:
        if kind == "OBJ":
            _check_obj_references(data, path, folder)
            loaded = _load_obj(data, path, folder)
        elif kind in ("glTF", "GLB"):
            _check_gltf_references(data, path, folder, binary=kind == "GLB")
            loaded = _load_gltf(data, path, folder, kind)
        else:
            _check_declared_size(data, kind)
            loaded = _load_simple(data, kind)
        loaded.vertices, loaded.faces = validate(loaded.vertices, loaded.faces)
        _check_corners(loaded)
    except (MeshFileError, textures.TextureFileError) as error:
        raise fail(f"mesh file '{text}': {error}") from None
    except StoryboardError:
        raise
    except Exception as error:  # trimesh on a malformed file: never a traceback
        raise fail(f"mesh file '{text}' could not be read as {kind}: "
                   f"{_reader_said(error, kind)}") from None
    for message in loaded.warnings:
        warnings.warn(f"{loc}: mesh file '{text}': {message}" if loc else message,
                      StoryboardWarning, stacklevel=3)
    return make_mesh(loaded.vertices, loaded.faces, text, hashlib.sha256(data).hexdigest(),
                     corner_uvs=loaded.corner_uvs, corner_normals=loaded.corner_normals,
                     texture=loaded.texture, references=tuple(loaded.references))


def make_mesh(vertices: np.ndarray, faces: np.ndarray, source: str, digest: str = "", *,
              corner_uvs: np.ndarray | None = None, corner_normals: np.ndarray | None = None,
              texture: TextureImage | None = None, references: tuple[str, ...] = ()) -> Mesh:
    """A Mesh with read-only float64 vertices and int64 faces (meshes are shared), and
    read-only float64 corner UVs (M, 3, 2) and unit corner normals (M, 3, 3)."""
    vertices = np.array(vertices, dtype=np.float64, order="C")
    faces = np.array(faces, dtype=np.int64, order="C")
    vertices.setflags(write=False)
    faces.setflags(write=False)
    if corner_uvs is not None:
        corner_uvs = np.array(corner_uvs, dtype=np.float64, order="C").reshape(-1, 3, 2)
        corner_uvs.setflags(write=False)
    if corner_normals is not None:
        corner_normals = _unit_normals(corner_normals, vertices, faces)
        corner_normals.setflags(write=False)
    return Mesh(vertices=vertices, faces=faces, source=source, digest=digest,
                corner_uvs=corner_uvs, corner_normals=corner_normals, texture=texture,
                references=references)


def _unit_normals(normals, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Corner normals made unit length; a zero one takes its face's normal."""
    normals = np.array(normals, dtype=np.float64, order="C").reshape(-1, 3, 3)
    lengths = np.linalg.norm(normals, axis=2, keepdims=True)
    tris = vertices[faces]
    face = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    face_len = np.linalg.norm(face, axis=1, keepdims=True)
    face = np.divide(face, face_len, out=np.tile([0.0, 1.0, 0.0], (len(face), 1)),
                     where=face_len > 0)
    unit = np.divide(normals, lengths, out=np.zeros_like(normals), where=lengths > 1e-300)
    return np.ascontiguousarray(np.where(lengths > 1e-300, unit, face[:, None, :]))


def _check_corners(loaded: Loaded) -> None:
    """Corner attributes of the right shape and finite (else they are dropped: a
    mesh without UVs or normals still draws)."""
    m = len(loaded.faces)
    for name, width in (("corner_uvs", 2), ("corner_normals", 3)):
        value = getattr(loaded, name)
        if value is None:
            continue
        value = np.asarray(value, dtype=np.float64)
        what = "texture coordinates" if width == 2 else "normals"
        if value.shape != (m, 3, width):
            setattr(loaded, name, None)
            loaded.warnings.append(f"its {what} do not match its faces; they are ignored")
        elif not np.isfinite(value).all():
            setattr(loaded, name, None)
            loaded.warnings.append(f"some of its {what} are not finite; they are ignored")
        else:
            setattr(loaded, name, value)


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

@dataclass
class ObjData:
    """What our OBJ reader keeps of a file."""

    vertices: np.ndarray  # (N, 3)
    faces: np.ndarray  # (M, 3)
    corner_uvs: np.ndarray | None  # (M, 3, 2), None if no face corner has a `vt`
    corner_normals: np.ndarray | None  # (M, 3, 3), None unless every corner has a `vn`
    face_materials: list[str | None]  # per face, the `usemtl` in force
    mtllibs: list[tuple[int, str]]  # (line, file name)


def parse_obj(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (`v`) and triangulated faces (`f`) of an OBJ file."""
    obj = read_obj(data)
    return obj.vertices, obj.faces


def _obj_index(word: str, count: int, where: int, what: str) -> int:
    try:
        index = int(word)
    except ValueError:
        raise MeshFileError(f"line {where}: {what} index {word!r} is not an integer") \
            from None
    if index == 0:
        raise MeshFileError(f"line {where}: {what} indices start at 1 (0 is not one)")
    return index - 1 if index > 0 else count + index


def _obj_vertex(word: str, count: int, where: int, ahead: list[tuple[int, int]]) -> int:
    """A face corner's vertex, 0-based, with the index written as the file writes it in
    every message; an index past the vertices read so far is noted in `ahead` (checked
    once the file is read)."""
    try:
        index = int(word)
    except ValueError:
        raise MeshFileError(f"line {where}: face index {word!r} is not an integer") from None
    if index == 0:
        raise MeshFileError(f"line {where}: face indices start at 1 (0 is not a vertex)")
    if index < 0 and count + index < 0:
        before = f"{count} vert{'ex comes' if count == 1 else 'ices come'}"
        raise MeshFileError(f"line {where}: face index {index} counts back past the first "
                            f"vertex (only {before} before this line)")
    if index > count:
        ahead.append((where, index))  # a vertex written later, or none
    return index - 1 if index > 0 else count + index


def read_obj(data: bytes) -> ObjData:
    """Vertices, triangulated faces (polygons fanned from their first corner), the
    corners' `vt` and `vn`, each face's material and the `mtllib` files of an OBJ."""
    text = data.decode("utf-8", "replace")
    vertices: list[list[float]] = []
    uvs: list[tuple[float, float]] = []
    normals: list[tuple[float, float, float]] = []
    faces: list[tuple[int, int, int]] = []
    corner_uv: list[int] = []  # per corner: index into uvs, -1 none
    corner_normal: list[int] = []
    face_materials: list[str | None] = []
    mtllibs: list[tuple[int, str]] = []
    material: str | None = None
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
        head = words[0]
        if head == "v":
            if len(words) < 4:
                raise MeshFileError(f"line {where}: a vertex needs x, y and z")
            try:
                vertices.append([float(words[1]), float(words[2]), float(words[3])])
            except ValueError:
                raise MeshFileError(f"line {where}: vertex coordinates must be numbers, "
                                    f"got {' '.join(words[1:4])!r}") from None
        elif head == "vt":
            try:
                u = float(words[1]) if len(words) > 1 else 0.0
                v = float(words[2]) if len(words) > 2 else 0.0
            except ValueError:
                raise MeshFileError(f"line {where}: texture coordinates must be numbers, "
                                    f"got {' '.join(words[1:3])!r}") from None
            uvs.append((u, v))
        elif head == "vn":
            if len(words) < 4:
                raise MeshFileError(f"line {where}: a normal needs x, y and z")
            try:
                normals.append((float(words[1]), float(words[2]), float(words[3])))
            except ValueError:
                raise MeshFileError(f"line {where}: normal coordinates must be numbers, "
                                    f"got {' '.join(words[1:4])!r}") from None
        elif head == "usemtl":
            material = " ".join(words[1:]) or None
        elif head == "mtllib":
            mtllibs.extend((where, name) for name in words[1:])
        elif head == "f":
            if len(words) < 4:
                raise MeshFileError(f"line {where}: a face needs at least 3 vertices")
            corners = []
            for word in words[1:]:
                parts = word.split("/")
                v = _obj_vertex(parts[0], len(vertices), where, ahead)
                t = (_obj_index(parts[1], len(uvs), where, "texture coordinate")
                     if len(parts) > 1 and parts[1] else -1)
                n = (_obj_index(parts[2], len(normals), where, "normal")
                     if len(parts) > 2 and parts[2] else -1)
                for index, count, what in ((t, len(uvs), "texture coordinate"),
                                           (n, len(normals), "normal")):
                    if index != -1 and not 0 <= index < count:
                        raise MeshFileError(f"line {where}: a face refers to {what} "
                                            f"{index + 1}, but only {count} come before it")
                corners.append((v, t, n))
            for i in range(1, len(corners) - 1):
                tri = (corners[0], corners[i], corners[i + 1])
                faces.append((tri[0][0], tri[1][0], tri[2][0]))
                corner_uv.extend(c[1] for c in tri)
                corner_normal.extend(c[2] for c in tri)
                face_materials.append(material)
            if len(faces) > MAX_FACES:
                raise MeshFileError(f"it has more than {MAX_FACES:,} faces")
    for where, index in ahead:
        if index > len(vertices):
            raise MeshFileError(f"line {where}: face index {index}, but the file has "
                                f"{len(vertices)} vertices (1..{len(vertices)})")
    vertex_array = np.array(vertices, dtype=np.float64).reshape(-1, 3)
    face_array = np.array(faces, dtype=np.int64).reshape(-1, 3)
    m = len(face_array)
    corner_uvs = corner_normals = None
    uv_index = np.array(corner_uv, dtype=np.int64)
    if uvs and (uv_index >= 0).any():
        table = np.vstack([np.array(uvs, dtype=np.float64), [[0.0, 0.0]]])
        corner_uvs = table[uv_index].reshape(m, 3, 2)  # -1: the (0, 0) row
    normal_index = np.array(corner_normal, dtype=np.int64)
    if normals and m and (normal_index >= 0).all():
        corner_normals = np.array(normals, dtype=np.float64)[normal_index].reshape(m, 3, 3)
    return ObjData(vertex_array, face_array, corner_uvs, corner_normals, face_materials,
                   mtllibs)


def _load_obj(data: bytes, path: Path, folder: Path) -> Loaded:
    obj = read_obj(data)
    loaded = Loaded(obj.vertices, obj.faces, obj.corner_uvs, obj.corner_normals)
    maps: dict[str, tuple[Path, int, str]] = {}  # material -> (MTL file, line, texture)
    first_map: tuple[Path, int, str] | None = None
    for line, name in obj.mtllibs:
        mtl = path.parent / name
        if not mtl.is_file():
            loaded.warnings.append(f"line {line}: its material file '{name}' does not "
                                   "exist; its textures are not used")
            continue
        try:
            mtl_data = paths.read_regular(mtl)
        except OSError as error:
            loaded.warnings.append(f"line {line}: its material file '{name}' cannot be "
                                   f"read ({error.strerror or error}); its textures are "
                                   "not used")
            continue
        loaded.references.append(mtl.resolve().relative_to(folder).as_posix())
        for material, (map_line, texture) in paths.mtl_diffuse_maps(mtl_data).items():
            maps.setdefault(material, (mtl, map_line, texture))
            if first_map is None:
                first_map = (mtl, map_line, texture)
    used = list(dict.fromkeys(m for m in obj.face_materials if m is not None))
    textured = [m for m in used if m in maps]
    chosen = maps[textured[0]] if textured else (first_map if not used else None)
    if len({maps[m][2] for m in textured}) > 1:
        loaded.warnings.append(f"its faces use {len(textured)} materials with textures "
                               f"({', '.join(textured)}); only the first, "
                               f"'{textured[0]}', is used")
    if chosen is not None and loaded.corner_uvs is None:
        loaded.warnings.append(f"its material file '{chosen[0].name}' names texture "
                               f"'{chosen[2]}' (line {chosen[1]}), but it has no texture "
                               "coordinates (vt); the texture is not used")
    elif chosen is not None:
        mtl, map_line, texture = chosen
        try:
            loaded.texture = textures.load(texture, folder, base=mtl.parent)
        except textures.TextureFileError as error:
            raise MeshFileError(f"its material file '{mtl.name}' line {map_line}: "
                                f"{error}") from None
        loaded.references.append(loaded.texture.source)
    return loaded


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


#: Errors whose text is about the reader's own code, not the file (trimesh's asserts,
#: a variable it never set, numpy refusing a ragged list).
_READER_INTERNAL = (AssertionError, NameError, AttributeError, TypeError)


def _reader_said(error: Exception, kind: str) -> str:
    """What a reader's exception says about the file, in our words when its own are
    empty or about the reader's code."""
    said = str(error).strip()
    if not said or isinstance(error, _READER_INTERNAL):
        return f"the file is not a valid {kind} (its reader found it malformed)"
    if isinstance(error, KeyError):  # a field the format requires, missing
        return (f"the file is not a valid {kind} (its reader looked for "
                f"{error.args[0]!r} and found none)")
    if isinstance(error, IndexError):  # an index (an accessor's, a view's) out of range
        return (f"the file is not a valid {kind} (one of its indices points past the "
                "end of what it indexes)")
    return f"{type(error).__name__}: {said}"


def _load_simple(data: bytes, kind: str) -> Loaded:
    import trimesh

    options = {"fix_texture": False} if kind == "PLY" else {}
    loaded = trimesh.load(io.BytesIO(data), file_type=kind.lower(), process=False,
                          **options)
    if isinstance(loaded, trimesh.Scene):
        vertices, faces = _flatten_scene(loaded)[:2]
        return Loaded(vertices, faces)
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshFileError("it has no faces (a point cloud or empty mesh cannot be drawn)")
    vertices, faces = np.asarray(loaded.vertices), np.asarray(loaded.faces)
    if kind == "STL" and len(faces):
        if not np.isfinite(vertices).all():
            raise MeshFileError("some vertex coordinates are not finite (NaN or infinity)")
        loaded.merge_vertices()
        vertices, faces = np.asarray(loaded.vertices), np.asarray(loaded.faces)
    result = Loaded(vertices, faces)
    if kind == "PLY":
        result.corner_uvs, result.corner_normals = _ply_corners(loaded, faces)
    return result


def _ply_corners(loaded, faces: np.ndarray):
    """A PLY's corner UVs and normals, from its raw elements (as trimesh read them)."""
    elements = loaded.metadata.get("_ply_raw") or {}
    vertex = (elements.get("vertex") or {}).get("data")
    m = len(faces)
    if m == 0 or vertex is None or len(faces.shape) != 2:
        return None, None
    faces = faces.astype(np.int64)

    def column(name):
        try:
            return np.asarray(vertex[name], dtype=np.float64).reshape(-1)
        except (KeyError, ValueError, TypeError, IndexError):
            return None

    uvs = None
    face_data = (elements.get("face") or {}).get("data")
    texcoord = None
    try:
        texcoord = face_data["texcoord"]
        texcoord = texcoord["f1"] if getattr(texcoord, "dtype", None) is not None and \
            texcoord.dtype.names else texcoord
        texcoord = np.asarray(texcoord, dtype=np.float64)
    except (KeyError, ValueError, TypeError, IndexError):
        texcoord = None
    if texcoord is not None and texcoord.shape == (m, 6):
        uvs = texcoord.reshape(m, 3, 2)
    else:
        for u_name, v_name in (("texture_u", "texture_v"), ("u", "v"), ("s", "t")):
            u, v = column(u_name), column(v_name)
            if u is not None and v is not None and len(u) == len(loaded.vertices):
                uvs = np.stack((u, v), axis=1)[faces]
                break
    normals = None
    nx, ny, nz = column("nx"), column("ny"), column("nz")
    if nx is not None and ny is not None and nz is not None and \
            len(nx) == len(loaded.vertices):
        normals = np.stack((nx, ny, nz), axis=1)[faces]
    return uvs, normals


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


def _load_gltf(data: bytes, path: Path, folder: Path, kind: str) -> Loaded:
    import trimesh

    # the base color texture first: its problems are named with their glTF line
    document = paths.gltf_json(data, kind == "GLB")
    texture, messages = _gltf_base_color(document, data, path, folder, kind)
    resolver = _folder_resolver(path.parent, folder)
    loaded = trimesh.load(io.BytesIO(data), file_type=kind.lower(), resolver=resolver,
                          process=False)
    if isinstance(loaded, trimesh.Trimesh):
        scene = trimesh.Scene(loaded)
    elif isinstance(loaded, trimesh.Scene):
        scene = loaded
    else:
        raise MeshFileError("it has no faces (a point cloud or empty mesh cannot be drawn)")
    vertices, faces, uvs, normals = _flatten_scene(scene)
    result = Loaded(vertices, faces, uvs, normals, texture)
    result.warnings.extend(messages)
    if result.texture is not None:
        if not result.texture.source.startswith(path.resolve().relative_to(folder).as_posix()):
            result.references.append(result.texture.source)
        if result.corner_uvs is None:
            result.warnings.append("its material has a base color texture but its "
                                   "primitives have no TEXCOORD_0; the texture is not used")
            result.texture = None
    return result


def _flatten_scene(scene):
    """All triangle geometry of a scene in world space, in node order, as one mesh:
    vertices, faces, corner UVs (None if no geometry has any) and corner normals (None
    unless every geometry has them)."""
    import trimesh

    all_vertices, all_faces, all_uvs, all_normals, offset = [], [], [], [], 0
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        geometry = scene.geometry.get(name)
        if not isinstance(geometry, trimesh.Trimesh) or len(geometry.faces) == 0:
            continue
        vertices = np.asarray(geometry.vertices, dtype=np.float64)
        faces = np.asarray(geometry.faces, dtype=np.int64)
        matrix = np.asarray(transform, dtype=np.float64)
        uv = getattr(geometry.visual, "uv", None)
        uvs = (np.asarray(uv, dtype=np.float64)[faces] if uv is not None
               and np.shape(uv) == (len(vertices), 2) else None)
        normals = None
        if "vertex_normals" in geometry._cache.cache:  # the file's own (NORMAL)
            given = np.asarray(geometry.vertex_normals, dtype=np.float64)
            if given.shape == vertices.shape:
                normals = given @ np.linalg.inv(matrix[:3, :3])  # inverse transpose
                normals = normals[faces]
        vertices = vertices @ matrix[:3, :3].T + matrix[:3, 3]
        if np.linalg.det(matrix[:3, :3]) < 0:  # a mirror: keep faces counter-clockwise
            faces = faces[:, ::-1]
            uvs = uvs[:, ::-1] if uvs is not None else None
            normals = normals[:, ::-1] if normals is not None else None
        all_vertices.append(vertices)
        all_faces.append(faces + offset)
        all_uvs.append(uvs)
        all_normals.append(normals)
        offset += len(vertices)
    if not all_faces:
        raise MeshFileError("it has no faces (a point cloud or empty mesh cannot be drawn)")
    corner_uvs = None
    if any(u is not None for u in all_uvs):
        corner_uvs = np.concatenate([u if u is not None else np.zeros((len(f), 3, 2))
                                     for u, f in zip(all_uvs, all_faces)])
    corner_normals = None
    if all(n is not None for n in all_normals):
        corner_normals = np.concatenate(all_normals)
    return np.concatenate(all_vertices), np.concatenate(all_faces), corner_uvs, corner_normals


#: glTF sampler wrap codes -> animator's wraps.
GLTF_WRAPS = {33071: "clamp", 33648: "mirror", 10497: "repeat"}


def _gltf_base_color(document: dict, data: bytes, path: Path, folder: Path,
                     kind: str) -> tuple[TextureImage | None, list[str]]:
    """The base color texture of the first primitive whose material has one."""
    messages: list[str] = []
    materials = _list(document, "materials")
    used: list[int] = []
    for mesh in _list(document, "meshes"):
        for primitive in _list(mesh, "primitives"):
            index = primitive.get("material") if isinstance(primitive, dict) else None
            if isinstance(index, int) and 0 <= index < len(materials):
                pbr = materials[index].get("pbrMetallicRoughness") \
                    if isinstance(materials[index], dict) else None
                info = pbr.get("baseColorTexture") if isinstance(pbr, dict) else None
                if isinstance(info, dict) and isinstance(info.get("index"), int):
                    used.append(info["index"])
    if not used:
        return None, messages
    if len(set(used)) > 1:
        messages.append(f"its primitives use {len(set(used))} base color textures; only "
                        f"the first (texture {used[0]}) is used")
    if any(info.get("texCoord", 0) not in (0, None) for info in _base_color_infos(document)):
        messages.append("a base color texture uses a texCoord other than TEXCOORD_0; "
                        "TEXCOORD_0 is used")
    texture = _item(document, "textures", used[0], "texture")
    source = texture.get("source")
    image = _item(document, "images", source, "image")
    wrap = "repeat"
    sampler_index = texture.get("sampler")
    if isinstance(sampler_index, int):
        sampler = _item(document, "samplers", sampler_index, "sampler")
        s_wrap, t_wrap = sampler.get("wrapS", 10497), sampler.get("wrapT", 10497)
        if s_wrap == t_wrap and s_wrap in GLTF_WRAPS:
            wrap = GLTF_WRAPS[s_wrap]
        elif s_wrap != t_wrap:
            messages.append("its base color texture's sampler wraps u and v differently; "
                            "both repeat")
    where = f"image {source}"
    uri = image.get("uri")
    name = path.name
    if isinstance(uri, str) and not uri.startswith("data:"):
        line = _json_line(data, kind, uri)
        if line:
            where = f"line {line}, {where}"
        try:
            found = textures.load(unquote(uri), folder, base=path.parent)
        except textures.TextureFileError as error:
            raise MeshFileError(f"{where}: {error}") from None
        return replace(found, wrap=wrap), messages
    if isinstance(uri, str):
        encoded = _data_uri(uri, where)
    elif isinstance(image.get("bufferView"), int):
        encoded = _buffer_view(document, data, path, folder, kind, image["bufferView"], where)
    else:
        raise MeshFileError(f"{where} has neither a uri nor a bufferView")
    rel = path.resolve().relative_to(folder).as_posix()
    try:
        return textures.image(encoded, f"{name} {where}", f"{rel} ({where})", wrap), messages
    except textures.TextureFileError as error:
        raise MeshFileError(f"{where}: {error}") from None


def _base_color_infos(document: dict) -> list[dict]:
    infos = []
    for material in _list(document, "materials"):
        pbr = material.get("pbrMetallicRoughness") if isinstance(material, dict) else None
        info = pbr.get("baseColorTexture") if isinstance(pbr, dict) else None
        if isinstance(info, dict):
            infos.append(info)
    return infos


def _list(holder: dict, key: str) -> list:
    value = holder.get(key) if isinstance(holder, dict) else None
    return value if isinstance(value, list) else []


def _item(document: dict, key: str, index, what: str) -> dict:
    items = _list(document, key)
    if not isinstance(index, int) or not 0 <= index < len(items) or \
            not isinstance(items[index], dict):
        raise MeshFileError(f"its base color texture refers to {what} {index!r}, which "
                            f"its {key} do not have")
    return items[index]


def _json_line(data: bytes, kind: str, text: str) -> int | None:
    """The line of a .gltf file where `text` is first written as a JSON string."""
    if kind != "glTF":
        return None
    at = data.find(("\"" + text + "\"").encode("utf-8"))
    return data.count(b"\n", 0, at) + 1 if at >= 0 else None


def _data_uri(uri: str, where: str) -> bytes:
    header, _, payload = uri.partition(",")
    if not header.endswith(";base64"):
        return unquote(payload).encode("latin-1", "replace")
    try:
        return base64.b64decode(payload, validate=False)
    except (binascii.Error, ValueError):
        raise MeshFileError(f"{where}: its data: URI is not valid base64") from None


def _buffer_view(document: dict, data: bytes, path: Path, folder: Path, kind: str,
                 index: int, where: str) -> bytes:
    view = _item(document, "bufferViews", index, "bufferView")
    buffer_index = view.get("buffer")
    buffer = _item(document, "buffers", buffer_index, "buffer")
    uri = buffer.get("uri")
    if isinstance(uri, str) and uri.startswith("data:"):
        content = _data_uri(uri, where)
    elif isinstance(uri, str):
        try:
            content = textures.read_file(unquote(uri), path.parent, folder, "uri")
        except textures.TextureFileError as error:
            raise MeshFileError(f"{where}: {error}") from None
    elif kind == "GLB" and buffer_index == 0:
        content = _glb_binary_chunk(data)
    else:
        raise MeshFileError(f"{where}: buffer {buffer_index} has no uri")
    start = view.get("byteOffset", 0)
    length = view.get("byteLength")
    if not isinstance(start, int) or not isinstance(length, int) or start < 0 or \
            length < 0 or start + length > len(content):
        raise MeshFileError(f"{where}: its bufferView {index} reaches past the end of "
                            f"buffer {buffer_index}")
    return content[start:start + length]


def _glb_binary_chunk(data: bytes) -> bytes:
    """The BIN chunk of a GLB file (b"" if there is none)."""
    import struct

    json_length = struct.unpack_from("<I", data, 12)[0]
    at = 20 + json_length
    if at + 8 > len(data):
        return b""
    length, chunk_type = struct.unpack_from("<II", data, at)
    if chunk_type != 0x004E4942:
        return b""
    return data[at + 8:at + 8 + length]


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
