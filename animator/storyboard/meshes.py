"""Meshes: the contract's primitives, and `mesh:` specs (a name, a name with
parameters, or `{file: ...}`).

Every primitive is centered on the origin with its axis along +Y (trimesh builds them
along Z; we turn Z to +Y with a proper rotation, so the winding stays counter-clockwise
seen from outside). Defaults are the contract's; a few extra parameters (marked "ext")
set resolutions the contract leaves open:

    icosphere  subdivisions 3, radius 1                       (20 * 4^s faces)
    uv_sphere  radius 1, segments 32, rings 16                (Blender's UV sphere)
    box        size [1, 1, 1] (or one number for a cube)
    cylinder   radius 0.5, height 1, sections 32
    cone       radius 0.5, height 1, sections 32              (apex +Y, base -Y)
    torus      major_radius 1, minor_radius 0.25,
               major_sections 32, minor_sections 32 (ext)     (ring in the XZ plane)
    capsule    radius 0.5, height 2 (overall, >= 2 radius),
               sections 32, rings 8 per hemisphere (ext)
    plane      size [10, 10] (x, z; or one number)            (XZ plane, faces +Y)

Limits: subdivisions 0..8; segments, rings and sections 3..1024; sizes and radii > 0.

Every primitive has the contract's UVs, per face corner (primitive_uvs.py).

trimesh builds them; a primitive once built is kept on disk (scene/mesh_cache.py, keyed
by its name and parameters and the source of the modules that build it), so a warm run
reads its arrays back and does not import trimesh.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from animator.errors import Location, StoryboardError
from animator.properties import MAX_COORDINATE
from animator.scene.mesh_cache import ArrayCache
from animator.storyboard import mesh_files, primitive_uvs as _uv_module, units
from animator.storyboard.mesh_files import MAX_FACES, load_mesh_file, make_mesh
from animator.storyboard.model import Mesh
from animator.storyboard.names import one_of, suggestion
from animator.storyboard.primitive_uvs import primitive_uvs
from animator.storyboard.yaml_source import Map, Node, Scalar, kind_name, render

__all__ = ["PRIMITIVES", "primitive", "load_mesh_file", "mesh_from_node", "MeshCache"]

MAX_SUBDIVISIONS = 8
MIN_SECTIONS, MAX_SECTIONS = 3, 1024

# Z (trimesh's axis) -> +Y: a rotation of -90 degrees about X: (x, y, z) -> (x, z, -y)
_Z_TO_Y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


@dataclass(frozen=True)
class Param:
    name: str
    kind: str  # "length" (> 0) | "count" (3..1024) | "subdivisions" | "size3" | "size2"
    default: object


PRIMITIVES: dict[str, tuple[Param, ...]] = {
    "icosphere": (Param("subdivisions", "subdivisions", 3), Param("radius", "length", 1.0)),
    "uv_sphere": (Param("radius", "length", 1.0), Param("segments", "count", 32),
                  Param("rings", "count", 16)),
    "box": (Param("size", "size3", (1.0, 1.0, 1.0)),),
    "cylinder": (Param("radius", "length", 0.5), Param("height", "length", 1.0),
                 Param("sections", "count", 32)),
    "cone": (Param("radius", "length", 0.5), Param("height", "length", 1.0),
             Param("sections", "count", 32)),
    "torus": (Param("major_radius", "length", 1.0), Param("minor_radius", "length", 0.25),
              Param("major_sections", "count", 32), Param("minor_sections", "count", 32)),
    "capsule": (Param("radius", "length", 0.5), Param("height", "length", 2.0),
                Param("sections", "count", 32), Param("rings", "count", 8)),
    "plane": (Param("size", "size2", (10.0, 10.0)),),
}


# ---------------------------------------------------------------- building

def _turn_z_to_y(vertices: np.ndarray) -> np.ndarray:
    vertices = np.asarray(vertices, dtype=np.float64) @ _Z_TO_Y.T
    low, high = vertices[:, 1].min(), vertices[:, 1].max()
    vertices[:, 1] -= (low + high) / 2  # centered along the axis
    return vertices


def _icosphere(subdivisions, radius):
    from trimesh.creation import icosphere
    m = icosphere(subdivisions=subdivisions, radius=radius)
    return m.vertices, m.faces


def _uv_sphere(radius, segments, rings):
    from trimesh.creation import revolve
    theta = np.linspace(0.0, np.pi, rings + 1)
    line = np.column_stack((np.sin(theta), -np.cos(theta))) * radius
    line[0, 0] = line[-1, 0] = 0.0  # exact poles
    m = revolve(line, sections=segments)
    return _turn_z_to_y(m.vertices), m.faces


def _box(size):
    from trimesh.creation import box
    m = box(extents=size)
    return m.vertices, m.faces


def _cylinder(radius, height, sections):
    from trimesh.creation import cylinder
    m = cylinder(radius=radius, height=height, sections=sections)
    return _turn_z_to_y(m.vertices), m.faces


def _cone(radius, height, sections):
    from trimesh.creation import cone
    m = cone(radius=radius, height=height, sections=sections)
    return _turn_z_to_y(m.vertices), m.faces


def _torus(major_radius, minor_radius, major_sections, minor_sections):
    from trimesh.creation import torus
    m = torus(major_radius, minor_radius, major_sections=major_sections,
              minor_sections=minor_sections)
    return _turn_z_to_y(m.vertices), m.faces


def _capsule(radius, height, sections, rings):
    from trimesh.creation import revolve
    theta = np.concatenate((np.linspace(-np.pi / 2, 0.0, rings + 1),
                            np.linspace(0.0, np.pi / 2, rings + 1)))
    line = np.column_stack((np.cos(theta), np.sin(theta))) * radius
    line[0, 0] = line[-1, 0] = 0.0  # exact poles
    half = len(line) // 2
    straight = (height - 2 * radius) / 2  # half the cylinder between the hemispheres
    line[:half, 1] -= straight
    line[half:, 1] += straight
    m = revolve(line, sections=sections)
    return _turn_z_to_y(m.vertices), m.faces


def _plane(size):
    w, d = size[0] / 2, size[1] / 2
    vertices = np.array([[-w, 0, -d], [w, 0, -d], [w, 0, d], [-w, 0, d]], dtype=np.float64)
    faces = np.array([[0, 2, 1], [0, 3, 2]], dtype=np.int64)  # normals +Y
    return vertices, faces


_BUILDERS: dict[str, Callable] = {
    "icosphere": _icosphere, "uv_sphere": _uv_sphere, "box": _box, "cylinder": _cylinder,
    "cone": _cone, "torus": _torus, "capsule": _capsule, "plane": _plane,
}


def _fmt(value) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def _face_count(name: str, p: dict) -> int:
    """How many faces primitive `name` with parameters `p` has (before building it)."""
    if name == "icosphere":
        return 20 * 4 ** p["subdivisions"]
    if name == "uv_sphere":
        return 2 * p["segments"] * (p["rings"] - 1)
    if name == "torus":
        return 2 * p["major_sections"] * p["minor_sections"]
    if name == "capsule":
        return 2 * p["sections"] * (2 * p["rings"])
    if name == "cylinder":
        return 4 * p["sections"]
    if name == "cone":
        return 2 * p["sections"]
    return {"box": 12, "plane": 2}[name]


#: where primitive() keeps what it built: keyed by the code that builds primitives
BUILT = ArrayCache("primitive", [__file__, _uv_module.__file__, mesh_files.__file__])


def primitive(name: str, cache: bool = True, **params) -> Mesh:
    """Build a primitive from Python values (already validated; defaults filled in),
    or read it back from the disk cache (`cache=False`: built here, not kept)."""
    spec = PRIMITIVES[name]
    values = {p.name: params.get(p.name, p.default) for p in spec}
    unknown = set(params) - set(values)
    if unknown:
        raise TypeError(f"{name} takes no parameter(s) {sorted(unknown)}")
    source = f"{name}(" + ", ".join(f"{k}={_fmt(v)}" for k, v in values.items()) + ")"
    key = repr((name, [(k, type(v).__name__, v) for k, v in values.items()]))
    stored = BUILT.load(key) if cache else None
    if stored is not None and _fits(stored):
        vertices, faces, uvs = stored["vertices"], stored["faces"], stored["corner_uvs"]
    else:
        vertices, faces = _built_at_unit_size(name, values)
        uvs = primitive_uvs(name, values, vertices, faces)
        if cache:
            BUILT.store(key, {"vertices": np.asarray(vertices, dtype=np.float64),
                              "faces": np.asarray(faces, dtype=np.int64), "corner_uvs": uvs})
    return make_mesh(vertices, faces, source, corner_uvs=uvs)


#: the largest length under which a primitive is built at unit size (_built_at_unit_size)
UNIT_BELOW = 0.1


def _built_at_unit_size(name: str, values: dict) -> tuple[np.ndarray, np.ndarray]:
    """The primitive's vertices and faces. trimesh's tolerances are absolute, so it
    drops the faces of a small primitive as degenerate (a uv_sphere of radius 1e-3
    lost a quarter of them, one of 3e-4 all; at 0.01 every primitive keeps them): one
    whose largest length is under UNIT_BELOW is built with that length 1 and scaled
    down (its vertices are linear in its lengths). Larger ones are built as they are,
    so the vertices of the usual sizes stay exactly what trimesh makes of them."""
    lengths = {p.name: values[p.name] for p in PRIMITIVES[name] if p.kind != "count"
               and p.kind != "subdivisions"}
    largest = max(max(v) if isinstance(v, tuple) else v for v in lengths.values())
    if largest >= UNIT_BELOW:
        return _BUILDERS[name](**values)
    unit = {k: tuple(c / largest for c in v) if isinstance(v, tuple) else v / largest
            for k, v in lengths.items()}
    vertices, faces = _BUILDERS[name](**{**values, **unit})
    return np.asarray(vertices, dtype=np.float64) * largest, faces


def _fits(stored: dict) -> bool:
    """A cache entry of the right arrays: the builders' dtypes and shapes, indices in
    range."""
    v, f, uv = (stored.get(k) for k in ("vertices", "faces", "corner_uvs"))
    return (v is not None and f is not None and uv is not None
            and v.dtype == np.float64 and v.ndim == 2 and v.shape[1:] == (3,)
            and f.dtype == np.int64 and f.ndim == 2 and f.shape[1:] == (3,) and len(f)
            and uv.dtype == np.float64 and uv.shape == (len(f), 3, 2)
            and f.min() >= 0 and f.max() < len(v))


# ---------------------------------------------------------------- reading specs

class MeshCache:
    """Meshes already built or loaded during one storyboard load, shared by objects."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.files: dict[str, Mesh] = {}
        self.primitives: dict[str, Mesh] = {}

    def file(self, text: str, loc: Location) -> Mesh:
        if text not in self.files:
            self.files[text] = load_mesh_file(text, self.folder, loc)
        return self.files[text]

    def primitive(self, name: str, values: dict) -> Mesh:
        key = repr((name, sorted(values.items())))
        if key not in self.primitives:
            self.primitives[key] = primitive(name, **values)
        return self.primitives[key]


def _read_param(param: Param, node: Node, prim: str) -> object:
    what = f"{prim} {param.name}"
    if param.kind == "length":
        return units.number(node, what, low=0, low_open=True, high=MAX_COORDINATE)
    if param.kind == "count":
        return units.integer(node, what, MIN_SECTIONS, MAX_SECTIONS)
    if param.kind == "subdivisions":
        value = units.integer(node, what, 0)
        if value > MAX_SUBDIVISIONS:
            raise units.fail(node, f"icosphere subdivisions must be at most "
                                   f"{MAX_SUBDIVISIONS} ({20 * 4 ** MAX_SUBDIVISIONS:,} "
                                   f"faces), got {node.text}")
        return value
    count = 3 if param.kind == "size3" else 2
    shape = "[x, y, z]" if count == 3 else "[x, z]"
    if isinstance(node, Scalar) and node.kind == "number":
        s = units.number(node, what, low=0, low_open=True, high=MAX_COORDINATE)
        return (s,) * count
    values = units.numbers(node, what, count, shape, MAX_COORDINATE)
    for item, v in zip(node.items, values):  # type: ignore[union-attr]
        if v <= 0:
            raise units.fail(item, f"{what} must be {shape} with positive numbers, "
                                   f"got {render(node)}")
    return tuple(values)


def primitive_from_node(name: str, node: Node | None, name_loc: Location,
                        cache: MeshCache) -> Mesh:
    mesh = cache.primitive(name, primitive_values(name, node, name_loc))
    if not len(mesh.faces):  # a cylinder of radius 1e-9 and height 1: an empty mesh
        raise units.fail(name_loc, f"{mesh.source} has no faces: its smallest length is too "
                                   "small beside its largest, and trimesh drops every "
                                   "triangle that thin; make it less extreme (the object's "
                                   "scale can stretch it)")
    return mesh


def primitive_values(name: str, node: Node | None, name_loc: Location) -> dict:
    """The checked parameters of primitive `name` (defaults filled in), unbuilt."""
    spec = PRIMITIVES[name]
    names = [p.name for p in spec]
    values: dict = {}
    if not units.is_null(node):
        if not isinstance(node, Map):
            raise units.fail(node, f"the parameters of {name} must be a mapping like "
                                   f"{{{names[0]}: ...}}, got {kind_name(node)}")
        for key in node.keys():
            if key not in names:
                raise units.fail(node.key_loc(key),
                                 f"unknown parameter '{key}' of {name}"
                                 f"{suggestion(key, names) or '; it takes ' + one_of(names)}")
        for param in spec:
            if param.name in node:
                values[param.name] = _read_param(param, node.get(param.name), name)
    full = {p.name: values.get(p.name, p.default) for p in spec}
    if name == "capsule" and full["height"] < 2 * full["radius"]:
        where = node.get("height") if isinstance(node, Map) and "height" in node else node
        raise units.fail(where if where is not None else name_loc,
                         f"capsule height is the overall height and must be at least "
                         f"2 * radius = {_fmt(2 * full['radius'])}, got {_fmt(full['height'])}")
    if name == "torus" and full["minor_radius"] >= full["major_radius"]:
        import warnings
        from animator.errors import StoryboardWarning
        warnings.warn(f"{name_loc}: torus minor_radius {_fmt(full['minor_radius'])} is not "
                      f"smaller than major_radius {_fmt(full['major_radius'])}: the ring "
                      "intersects itself", StoryboardWarning, stacklevel=2)
    faces = _face_count(name, full)
    if faces > MAX_FACES:  # pragma: no cover - the limits above keep primitives smaller
        raise units.fail(name_loc, f"{name} would have {faces:,} faces; at most "
                                   f"{MAX_FACES:,} are allowed")
    return full


def primitive_faces(node: Node | None) -> int | None:
    """The face count of a `mesh:` value that names a primitive, worked out without
    building it; None for a mesh file or a value that is not right (its reader says
    why, in its turn)."""
    import warnings

    with warnings.catch_warnings():  # its reader warns, in its turn
        warnings.simplefilter("ignore")
        try:
            if isinstance(node, Scalar) and node.kind == "str" and node.text in PRIMITIVES:
                return _face_count(node.text, primitive_values(node.text, None, node.loc))
            if isinstance(node, Map) and len(node.keys()) == 1 and \
                    node.keys()[0] in PRIMITIVES:
                name = node.keys()[0]
                return _face_count(name, primitive_values(name, node.get(name),
                                                          node.key_loc(name)))
        except StoryboardError:
            return None
    return None


# names people reach for that the contract spells otherwise
PRIMITIVE_ALIASES = {"cube": "box", "sphere": "icosphere", "ico_sphere": "icosphere",
                     "uvsphere": "uv_sphere", "quad": "plane", "ground": "plane",
                     "donut": "torus", "pill": "capsule", "tube": "cylinder"}


def _primitive_hint(name: str, choices: list[str], forms: str) -> str:
    """'; did you mean ...?' by spelling, or by what the name usually means."""
    alias = PRIMITIVE_ALIASES.get(name.lower())
    if alias:
        return f"; did you mean '{alias}'?"
    return suggestion(name, choices) or "; use " + forms


def mesh_from_node(node: Node | None, what: str, loc: Location, cache: MeshCache) -> Mesh:
    """A `mesh:` value: 'icosphere', {icosphere: {...}} or {file: path}."""
    forms = ("a primitive name (" + ", ".join(PRIMITIVES) + "), a primitive with "
             "parameters like {icosphere: {subdivisions: 2}}, or {file: meshes/x.obj}")
    if units.is_null(node):
        raise units.fail(node or loc, f"{what} must be {forms}; got nothing")
    if isinstance(node, Scalar):
        if node.kind == "str" and node.text in PRIMITIVES:
            return primitive_from_node(node.text, None, node.loc, cache)
        text = node.text
        if "." in text or "/" in text:
            raise units.fail(node, f"{what} '{text}' is not a primitive; for a mesh file "
                                   f"write {{file: {text}}}")
        raise units.fail(node, f"{what} '{text}' is not a primitive"
                               f"{_primitive_hint(text, list(PRIMITIVES), forms)}")
    if not isinstance(node, Map):
        raise units.fail(node, f"{what} must be {forms}; got {kind_name(node)}")
    keys = node.keys()
    if len(keys) != 1:
        raise units.fail(node, f"{what} must name exactly one primitive or one file, "
                               f"got {render(node)}")
    key = keys[0]
    value = node.get(key)
    if key == "file":
        path = units.string(value, f"{what} file")
        return cache.file(path, value.loc)
    if key not in PRIMITIVES:
        raise units.fail(node.key_loc(key), f"{what} '{key}' is not a primitive"
                         f"{_primitive_hint(key, list(PRIMITIVES) + ['file'], forms)}")
    return primitive_from_node(key, value, node.key_loc(key), cache)
