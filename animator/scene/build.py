"""From property values at one time to a FrameState: matrices, morphs, normals.

A SceneTemplate holds what never changes during a storyboard (meshes prepared for
drawing, parents, aims, the cameras, the render settings), as plain arrays so a
compiled timeline pickles. `build_frame_state` combines it with the values of every
property at one time: it applies parents (glTF's world = parent * T * R * S), then
aims (Blender's Track To: the world rotation is replaced, world position and scale
kept), blends morph targets on the topology mesh, and recomputes normals only when a
morph moved vertices. Object names are resolved to world positions here only: camera
look_at targets and aim targets. Empties (`mesh: none`) have a world matrix and are
not drawn.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from animator import properties
from animator.scene.mesh import RenderMesh
from animator.scene.texture import Texture
from animator.scene.state import CameraState, FrameState, LightState, MaterialState, ObjectState


@dataclass(frozen=True, eq=False)
class AimTemplate:
    """An object's aim: `at` an object's name or a (3,) point, or `along` its path;
    `axis` and `up` the local unit axes that point and stay up."""

    at: str | np.ndarray | None
    along: bool
    axis: np.ndarray  # (3,)
    up: np.ndarray  # (3,)


@dataclass(frozen=True, eq=False)
class ObjectTemplate:
    name: str
    parent: str | None
    rotation_order: str
    uses_orientation: bool
    material: str | None  # None for an empty
    topo_vertices: np.ndarray  # (N, 3)
    morph_deltas: dict[str, np.ndarray]  # morph name -> target - base, (N, 3)
    render_mesh: RenderMesh | None  # None for an empty: nothing to draw
    base_positions: np.ndarray | None  # render vertices, unmorphed
    base_normals: np.ndarray | None
    aim: AimTemplate | None = None
    # the mesh file's base color texture: used when the object's material has none
    mesh_texture: Texture | None = None
    # with the file's own normals (render_mesh.file_normals): morph name -> the
    # target's normals minus the base's, per render vertex (N, 3)
    morph_normal_deltas: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class SceneTemplate:
    size: tuple[int, int]
    background: np.ndarray  # working space
    ambient: float
    cull: str
    antialias: int
    encoding: str
    tone: str
    line_color: np.ndarray | None
    objects: tuple[ObjectTemplate, ...]  # parents (and aim targets) first
    lights: tuple[tuple[str, str], ...]  # (name, type)
    materials: tuple[str, ...]
    shadow_map_size: int = 2048  # render.shadows
    shadow_softness: float = 1.0
    shadings: frozenset[str] | None = None  # every shading a material takes (FrameState)
    textures: dict[str, Texture] = field(default_factory=dict)  # material -> its texture
    transparent: bool = False  # output.background: transparent
    dither: bool = False  # render.dither, resolved
    # render.motion_blur: renders per frame and the shutter in frame intervals (an
    # exact Fraction); samples 1 is off
    blur_samples: int = 1
    blur_shutter: Any = 0.5
    cameras: tuple[str, ...] = ("camera",)  # "camera", then those of `cameras:`
    along: tuple[str, ...] = ()  # objects aimed along their path, parents first
    #: the tracks that move world matrices (positions, rotations, orientations, scales)
    transform_tracks: tuple[str, ...] = ()


def rotation_matrix(values: dict[str, Any], obj: ObjectTemplate) -> np.ndarray:
    """3x3 rotation of an object: Euler degrees in its order, or a (w, x, y, z) quaternion."""
    if obj.uses_orientation:
        return quaternion_matrices(np.asarray(values[f"{obj.name}.orientation"],
                                              dtype=np.float64)[None])[0]
    angles = np.asarray(values[f"{obj.name}.rotation"], dtype=np.float64)
    return euler_matrices(obj.rotation_order, angles[None])[0]


# Rotations as scipy.spatial.transform.Rotation computes them (from_euler through
# quaternions, then as_matrix), operation for operation, so the matrices are the same
# to the last bit (tests/test_scene.py checks it) without importing scipy.spatial.
_AXIS_INDEX = {"x": 0, "y": 1, "z": 2}


def _compose(p: tuple, q: tuple) -> tuple:
    """The quaternion product p q of (x, y, z, w) component arrays, as scipy's
    compose_quat writes it (the cross product's terms as numpy.cross computes them)."""
    px, py, pz, pw = p
    qx, qy, qz, qw = q
    cx, cy, cz = py * qz - pz * qy, pz * qx - px * qz, px * qy - py * qx
    return (pw * qx + qw * px + cx, pw * qy + qw * py + cy, pw * qz + qw * pz + cz,
            pw * qw - px * qx - py * qy - pz * qz)


def _quaternion_to_matrix(x, y, z, w) -> np.ndarray:
    """(m,) components of unit (x, y, z, w) quaternions -> (m, 3, 3)."""
    x2, y2, z2, w2 = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    m = np.empty((len(x), 3, 3))
    m[:, 0, 0] = x2 - y2 - z2 + w2
    m[:, 0, 1] = 2 * (xy - zw)
    m[:, 0, 2] = 2 * (xz + yw)
    m[:, 1, 0] = 2 * (xy + zw)
    m[:, 1, 1] = -x2 + y2 - z2 + w2
    m[:, 1, 2] = 2 * (yz - xw)
    m[:, 2, 0] = 2 * (xz - yw)
    m[:, 2, 1] = 2 * (yz + xw)
    m[:, 2, 2] = -x2 - y2 + z2 + w2
    return m


def euler_matrices(order: str, angles: np.ndarray) -> np.ndarray:
    """(m, 3) Euler angles in degrees about x, y, z -> (m, 3, 3) rotations in `order`
    (lowercase: extrinsic, "xyz" turns about world X, then Y, then Z: R = Rz Ry Rx)."""
    angles = np.asarray(angles, dtype=np.float64).reshape(-1, 3)
    zero = np.zeros(len(angles))
    q = None
    for a in order:
        half = angles[:, _AXIS_INDEX[a]] * (np.pi / 180.0) / 2.0
        parts = [zero, zero, zero, np.cos(half)]
        parts[_AXIS_INDEX[a]] = np.sin(half)
        q = tuple(parts) if q is None else _compose(tuple(parts), q)
    return _quaternion_to_matrix(*q)


def quaternion_matrices(wxyz: np.ndarray) -> np.ndarray:
    """(m, 4) quaternions (w, x, y, z), normalised here -> (m, 3, 3) rotations."""
    q = np.asarray(wxyz, dtype=np.float64).reshape(-1, 4)[:, [1, 2, 3, 0]]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return _quaternion_to_matrix(q[:, 0], q[:, 1], q[:, 2], q[:, 3])


def world_matrices(template: SceneTemplate, values: dict[str, Any],
                   directions: dict[str, Any] | None = None) -> dict[str, np.ndarray]:
    """Object name -> 4x4 object-to-world matrix, parents and aims applied.

    `directions`: the world direction each object aimed along its path moves in (from
    the timeline, which knows other times); one missing or None keeps its rotation."""
    worlds: dict[str, np.ndarray] = {}
    for obj in template.objects:
        local = np.eye(4)
        local[:3, :3] = rotation_matrix(values, obj) * np.asarray(values[f"{obj.name}.scale"])
        local[:3, 3] = values[f"{obj.name}.position"]
        world = worlds[obj.parent] @ local if obj.parent else local
        if obj.aim is not None:
            world = _aimed(world, obj.aim, worlds, (directions or {}).get(obj.name))
        worlds[obj.name] = world
    return worlds


#: Where the up axis goes when the aimed axis is along world Y (as the camera's up).
_FALLBACK_UP = np.array([0.0, 0.0, -1.0])


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.cross of 3-vectors (..., 3), written out: the same numbers (a1 b2 - a2 b1, ...),
    without np.cross's axis handling, which costs 30-70 us a call on the few vectors
    of a frame (aims, the camera checks)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a.ndim == 1 and b.ndim == 1:  # two vectors: plain floats
        a0, a1, a2 = a.tolist()
        b0, b1, b2 = b.tolist()
        return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def aim_rotation(direction: np.ndarray, axis: np.ndarray, up: np.ndarray) -> np.ndarray | None:
    """The rotation taking local `axis` to world `direction` with local `up` as near
    world +Y as it can be (Blender's Track To); None for a zero direction."""
    rotations, ok = aim_rotations(np.asarray(direction, dtype=np.float64)[None], axis, up)
    return rotations[0] if ok[0] else None


def aim_rotations(directions: np.ndarray, axis: np.ndarray, up: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """aim_rotation for (m, 3) directions: (m, 3, 3) rotations, and which rows had a
    direction (a zero one gives the identity, marked False)."""
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    norm = np.linalg.norm(d, axis=1)
    ok = norm > 1e-12
    d = np.where(ok[:, None], d / np.where(ok, norm, 1.0)[:, None], [0.0, 0.0, -1.0])
    y = np.array([0.0, 1.0, 0.0])
    p = y - (d @ y)[:, None] * d
    flat = np.linalg.norm(p, axis=1) < 1e-9  # looking straight up or down
    fallback = _FALLBACK_UP - (d @ _FALLBACK_UP)[:, None] * d
    p = np.where(flat[:, None], fallback, p)
    p = p / np.linalg.norm(p, axis=1, keepdims=True)
    world = np.stack([d, p, cross3(d, p)], axis=-1)
    local = np.column_stack([axis, up, cross3(axis, up)])
    return world @ local.T, ok


def dependencies(template: SceneTemplate, name: str) -> set[str]:
    """The objects whose transforms decide object `name`'s world matrix: itself, its
    parents, what they aim at (and theirs)."""
    by_name = {obj.name: obj for obj in template.objects}
    needed: set[str] = set()
    todo = [name]
    while todo:
        n = todo.pop()
        if n in needed:
            continue
        needed.add(n)
        obj = by_name[n]
        if obj.parent:
            todo.append(obj.parent)
        if obj.aim is not None and isinstance(obj.aim.at, str):
            todo.append(obj.aim.at)
    return needed


def world_positions(template: SceneTemplate, values: dict[str, Any], count: int,
                    name: str, directions: dict[str, Any] | None = None) -> np.ndarray:
    """(count, 3): object `name`'s world position at `count` times at once; `values`
    holds (count, d) arrays for the properties that change (others one value), as the
    timeline samples them. Only `name` and what it depends on (its parents, what they
    aim at) are worked out; `directions` as in world_matrices (one per object)."""
    needed = dependencies(template, name)
    worlds: dict[str, np.ndarray] = {}
    for obj in template.objects:
        if obj.name not in needed:
            continue
        local = np.broadcast_to(np.eye(4), (count, 4, 4)).copy()
        local[:, :3, :3] = _rotations(values, obj, count) * \
            _rows(values[f"{obj.name}.scale"], count)[:, None, :]
        local[:, :3, 3] = _rows(values[f"{obj.name}.position"], count)
        world = worlds[obj.parent] @ local if obj.parent else local
        if obj.aim is not None:
            position = world[:, :3, 3]
            if obj.aim.along:
                direction = (directions or {}).get(obj.name)
                d = None if direction is None else np.broadcast_to(direction, (count, 3))
            else:
                target = worlds[obj.aim.at][:, :3, 3] if isinstance(obj.aim.at, str) \
                    else np.broadcast_to(obj.aim.at, (count, 3))
                d = target - position
            if d is not None:
                rotations, ok = aim_rotations(d, obj.aim.axis, obj.aim.up)
                scale = np.linalg.norm(world[:, :3, :3], axis=1)
                world = world.copy()
                world[ok, :3, :3] = rotations[ok] * scale[ok, None, :]
        worlds[obj.name] = world
    return worlds[name][:, :3, 3].copy()


def _rows(value: Any, count: int) -> np.ndarray:
    v = np.asarray(value, dtype=np.float64)
    return np.broadcast_to(v, (count, v.shape[-1])) if v.ndim == 1 else v


def _rotations(values: dict[str, Any], obj: ObjectTemplate, count: int) -> np.ndarray:
    """(count, 3, 3) rotations of an object (rotation_matrix for many times)."""
    if obj.uses_orientation:
        return quaternion_matrices(_rows(values[f"{obj.name}.orientation"], count))
    return euler_matrices(obj.rotation_order, _rows(values[f"{obj.name}.rotation"], count))


def _aimed(world: np.ndarray, aim: AimTemplate, worlds: dict[str, np.ndarray],
           direction: Any) -> np.ndarray:
    """A world matrix with its rotation replaced by the aim's (position and the
    scale along its own axes kept)."""
    position = world[:3, 3]
    if aim.along:
        if direction is None:
            return world
        d = np.asarray(direction, dtype=np.float64)
    else:
        target = worlds[aim.at][:3, 3] if isinstance(aim.at, str) else aim.at
        d = np.asarray(target, dtype=np.float64) - position
    rotation = aim_rotation(d, aim.axis, aim.up)
    if rotation is None:
        return world
    scale = np.linalg.norm(world[:3, :3], axis=0)
    out = world.copy()
    out[:3, :3] = rotation * scale
    return out


@dataclass(frozen=True)
class TargetBlend:
    """A point between two targets (each a point or an object's name) at progress u,
    plus an `offset` (a track's noise; None: none): what a target tweened between
    object names is at a time, before the objects' world positions are known
    (resolve_point turns it into the point)."""

    a: Any
    b: Any
    u: float
    offset: Any = None


def resolve_point(value: Any, worlds: dict[str, np.ndarray]) -> np.ndarray:
    """A point, an object's name meaning its world position, or a TargetBlend of two."""
    if isinstance(value, TargetBlend):
        a = resolve_point(value.a, worlds)
        b = resolve_point(value.b, worlds)
        point = a + (b - a) * value.u
        return point if value.offset is None else point + np.asarray(value.offset)
    if isinstance(value, str):
        return worlds[value][:3, 3].copy()
    return np.asarray(value, dtype=np.float64)


def resolve_target(template: SceneTemplate, values: dict[str, Any], value: Any) -> np.ndarray:
    """A target's world point, with every property's value at the same time: object
    names need the objects' world matrices, which are computed only then."""
    if isinstance(value, (str, TargetBlend)):
        return resolve_point(value, world_matrices(template, values))
    return np.asarray(value, dtype=np.float64)


def _object_state(obj: ObjectTemplate, values: dict[str, Any], world: np.ndarray,
                  materials: dict[str, MaterialState]) -> ObjectState:
    positions, normals = obj.base_positions, obj.base_normals
    weights = {m: float(values[f"{obj.name}.morph.{m}"]) for m in obj.morph_deltas}
    deformed = any(w != 0.0 for w in weights.values())
    if deformed:
        topo = obj.topo_vertices.copy()
        for m, w in weights.items():
            if w != 0.0:
                topo += w * obj.morph_deltas[m]
        positions = obj.render_mesh.positions(topo)
        if obj.render_mesh.file_normals is not None:  # the files' normals, blended
            blended = obj.base_normals.copy()
            for m, w in weights.items():
                if w != 0.0 and m in obj.morph_normal_deltas:
                    blended += w * obj.morph_normal_deltas[m]
            length = np.linalg.norm(blended, axis=1, keepdims=True)
            normals = np.where(length > 1e-300, blended / np.maximum(length, 1e-300),
                               obj.base_normals)
        else:
            normals = obj.render_mesh.normals(topo)
    material = materials[obj.material]
    if material.texture is None and obj.mesh_texture is not None:
        material = replace(material, texture=obj.mesh_texture)
    return ObjectState(
        name=obj.name, world=world, vertices=positions, faces=obj.render_mesh.faces,
        vertex_normals=normals, edges=obj.render_mesh.edges, material=material,
        face_edges=obj.render_mesh.face_edges, uvs=obj.render_mesh.uvs,
        cast_shadows=bool(values[f"{obj.name}.cast_shadows"]),
        receive_shadows=bool(values[f"{obj.name}.receive_shadows"]),
        deformed=deformed,
    )


def build_frame_state(template: SceneTemplate, values: dict[str, Any], *,
                      camera: str = "camera", directions: dict[str, Any] | None = None
                      ) -> FrameState:
    """The FrameState for one time, from the value of every property at that time,
    seen through the live `camera` (look_at and aims may name objects: they are
    resolved here, with the world matrices; `directions`: see world_matrices)."""
    worlds = world_matrices(template, values, directions)
    materials = {name: MaterialState(**{
        p.field: (template.textures.get(name) if p.in_state
                  else _state_value(p, values[f"{name}.{p.name}"]))
        for p in _MATERIAL_FIELDS})
        for name in template.materials}
    objects = []
    for obj in template.objects:
        world = worlds[obj.name]
        if obj.render_mesh is None:
            continue  # an empty: nothing to draw
        if not values[f"{obj.name}.visible"] or abs(np.linalg.det(world[:3, :3])) < 1e-12:
            continue  # hidden, or scaled to nothing
        objects.append(_object_state(obj, values, world, materials))
    lights = tuple(
        LightState(type=kind, **{p.name: _state_value(p, values[f"{name}.{p.name}"])
                                 for p in _LIGHT_FIELDS if p.name != "type"})
        for name, kind in template.lights
    )
    return frame_state(template, camera_state(values, worlds, camera), lights, objects)


def frame_state(template: SceneTemplate, camera: CameraState, lights: tuple[LightState, ...],
                objects) -> FrameState:
    """The FrameState of a time: the template's frame-wide settings (written once here,
    for build_frame_state and FrameBuilder alike), with the camera, lights and objects."""
    return FrameState(
        size=template.size, background=template.background, ambient=template.ambient,
        cull=template.cull, antialias=template.antialias, encoding=template.encoding,
        tone=template.tone, line_color=template.line_color,
        camera=camera, lights=lights, objects=tuple(objects),
        transparent=template.transparent, dither=template.dither,
        shadow_map_size=template.shadow_map_size, shadow_softness=template.shadow_softness,
        shadings=template.shadings,
    )


def camera_state(values: dict[str, Any], worlds: dict[str, np.ndarray],
                 name: str = "camera") -> CameraState:
    """The CameraState of the camera called `name` (its properties are `NAME.*`)."""
    position = np.asarray(values[f"{name}.position"], dtype=np.float64)
    target = resolve_point(values[f"{name}.look_at"], worlds)
    if np.linalg.norm(target - position) < 1e-12:  # looking at itself: keep looking down -Z
        target = position + np.array([0.0, 0.0, -1.0])
    near = max(float(values[f"{name}.near"]), 1e-6)
    return CameraState(
        position=position, target=target,
        up=np.asarray(values[f"{name}.up"], dtype=np.float64),
        fov=float(values[f"{name}.fov"]), near=near,
        far=max(float(values[f"{name}.far"]), near * (1 + 1e-6)),
        projection=str(values[f"{name}.projection"]),
        height=float(values[f"{name}.height"]),
    )


_MATERIAL_FIELDS = properties.state_fields("material")
_LIGHT_FIELDS = properties.state_fields("light")


def _state_value(prop: properties.Property, value: Any) -> Any:
    """A property's value as a frame state holds it: floats, float64 arrays (unit
    vectors for directions), strings."""
    kind = prop.tween_kind
    if kind == "number":
        return float(value)
    if kind == "direction":
        return _unit(np.asarray(value, dtype=np.float64))
    if kind in ("vector", "color", "euler"):
        return np.asarray(value, dtype=np.float64)
    if prop.kind == "choice":
        return str(value)
    return value


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v)
    return v / n if n > 0 else np.array([1.0, -1.0, -1.0]) / np.sqrt(3.0)


# --------------------------------------------------------------------------- #
# Every object at once
# --------------------------------------------------------------------------- #
def _fast_object_state(proto: ObjectState, world: np.ndarray,
                       material: MaterialState | None = None) -> ObjectState:
    """A copy of `proto` with another world matrix (and material): ObjectState's fields
    written straight into a new instance, a tenth of the dataclass's own __init__,
    which a frame of a hundred objects would otherwise pay a hundred times."""
    new = object.__new__(ObjectState)
    fields = new.__dict__
    fields.update(proto.__dict__)
    fields["world"] = world
    if material is not None:
        fields["material"] = material
    return new


class FrameBuilder:
    """build_frame_state for one SceneTemplate, with every object at once: the local
    matrices of all objects in a few numpy calls (one per rotation order), world
    matrices one depth of parents (and aim targets) at a time, and what does not
    change between frames built once: the materials and lights whose properties are
    not keyed (`dynamic` names the properties that are), every object's unmorphed
    ObjectState but its world matrix. It gives the same FrameState as
    build_frame_state (tests/test_batch.py)."""

    def __init__(self, template: SceneTemplate, dynamic: frozenset[str] | set[str]):
        self.template = template
        objects = template.objects
        self.names = [o.name for o in objects]
        self.index = index = {name: i for i, name in enumerate(self.names)}
        self.parent = np.array([index[o.parent] if o.parent else -1 for o in objects],
                               dtype=np.int64)
        depth: list[int] = []
        for o in objects:  # parents and aim targets come first
            d = depth[index[o.parent]] + 1 if o.parent else 0
            if o.aim is not None and isinstance(o.aim.at, str):
                d = max(d, depth[index[o.aim.at]] + 1)
            depth.append(d)
        depth_array = np.array(depth, dtype=np.int64)
        self.levels = [np.flatnonzero(depth_array == d) for d in range(max(depth, default=-1) + 1)]
        self.level_parented = [level[self.parent[level] >= 0] for level in self.levels]
        self.level_roots = [level[self.parent[level] < 0] for level in self.levels]
        self.level_aims = [[i for i in level.tolist() if objects[i].aim is not None]
                           for level in self.levels]
        self.position_names = [f"{n}.position" for n in self.names]
        self.scale_names = [f"{n}.scale" for n in self.names]
        self.visible_names = [f"{n}.visible" for n in self.names]
        self.by_order: dict[str, tuple[np.ndarray, list[str]]] = {}
        oriented = [i for i, o in enumerate(objects) if o.uses_orientation]
        self.oriented = (np.array(oriented, dtype=np.int64),
                         [f"{self.names[i]}.orientation" for i in oriented])
        for i, o in enumerate(objects):
            if not o.uses_orientation:
                self.by_order.setdefault(o.rotation_order, ([], []))
                self.by_order[o.rotation_order][0].append(i)
                self.by_order[o.rotation_order][1].append(f"{o.name}.rotation")
        self.by_order = {k: (np.array(a, dtype=np.int64), b) for k, (a, b) in self.by_order.items()}
        self.drawn = [i for i, o in enumerate(objects) if o.render_mesh is not None]
        self.morphed = {i for i in self.drawn if objects[i].morph_deltas}
        self.dynamic_materials = {
            name for name in template.materials
            if any(f"{name}.{p.name}" in dynamic for p in _MATERIAL_FIELDS if not p.in_state)}
        self.dynamic_lights = {
            name for name, _ in template.lights
            if any(f"{name}.{p.name}" in dynamic for p in _LIGHT_FIELDS if p.name != "type")}
        self.drawn_array = np.array(self.drawn, dtype=np.int64)
        self.drawn_visible = [self.visible_names[i] for i in self.drawn]
        #: drawn objects whose ObjectState changes only in its world matrix (not
        #: morphed, its material and its shadow switches not keyed)
        #: drawn objects whose shadow switches are keyed (built the long way)
        self.switched = {i for i in self.drawn if any(
            f"{self.names[i]}.{p}" in dynamic for p in ("cast_shadows", "receive_shadows"))}
        self.fast = {i for i in self.drawn if i not in self.morphed and i not in self.switched
                     and objects[i].material not in self.dynamic_materials}
        self._materials: dict[str, MaterialState] = {}
        self._lights: dict[str, LightState] = {}
        self._protos: dict[int, ObjectState] = {}

    # ---------------------------------------------------------------- matrices
    def local_matrices(self, values: dict[str, Any]) -> np.ndarray:
        """(n, 4, 4) every object's T R S."""
        n = len(self.names)
        local = np.zeros((n, 4, 4))
        local[:, 3, 3] = 1.0
        rotation = np.empty((n, 3, 3))
        for order, (rows, names) in self.by_order.items():
            rotation[rows] = euler_matrices(order, np.array([values[k] for k in names],
                                                            dtype=np.float64).reshape(-1, 3))
        rows, names = self.oriented
        if len(rows):
            rotation[rows] = quaternion_matrices(
                np.array([values[k] for k in names], dtype=np.float64).reshape(-1, 4))
        scale = np.array([values[k] for k in self.scale_names], dtype=np.float64).reshape(n, 3)
        local[:, :3, :3] = rotation * scale[:, None, :]
        local[:, :3, 3] = np.array([values[k] for k in self.position_names],
                                   dtype=np.float64).reshape(n, 3)
        return local

    def world_matrices(self, values: dict[str, Any],
                       directions: dict[str, Any] | None = None) -> np.ndarray:
        """(n, 4, 4) object-to-world matrices, parents and aims applied (as
        world_matrices), one depth at a time."""
        world = self.local_matrices(values)
        objects = self.template.objects
        for parented, aims in zip(self.level_parented, self.level_aims):
            if len(parented):
                world[parented] = world[self.parent[parented]] @ world[parented]
            for i in aims:
                aim = objects[i].aim
                worlds = {aim.at: world[self.index[aim.at]]} \
                    if isinstance(aim.at, str) else {}
                world[i] = _aimed(world[i], aim, worlds, (directions or {}).get(self.names[i]))
        return world

    # ---------------------------------------------------------------- states
    def _material(self, name: str, values: dict[str, Any]) -> MaterialState:
        found = self._materials.get(name)
        if found is None or name in self.dynamic_materials:
            found = MaterialState(**{
                p.field: (self.template.textures.get(name) if p.in_state
                          else _state_value(p, values[f"{name}.{p.name}"]))
                for p in _MATERIAL_FIELDS})
            self._materials[name] = found
        return found

    def _light(self, name: str, kind: str, values: dict[str, Any]) -> LightState:
        found = self._lights.get(name)
        if found is None or name in self.dynamic_lights:
            found = LightState(type=kind, **{p.name: _state_value(p, values[f"{name}.{p.name}"])
                                            for p in _LIGHT_FIELDS if p.name != "type"})
            self._lights[name] = found
        return found

    def _object(self, i: int, values: dict[str, Any], world: np.ndarray,
                materials: dict[str, MaterialState]) -> ObjectState:
        """Object i's ObjectState the long way (morphed, its shadow switches keyed, or
        its material keyed), or
        the first time (then kept: later frames copy it with their world matrix)."""
        obj = self.template.objects[i]
        if i in self.morphed or i in self.switched:
            return _object_state(obj, values, world, materials)
        proto = self._protos.get(i)
        if proto is None:
            proto = self._protos[i] = _object_state(obj, values, world, materials)
            return proto
        material = materials[obj.material]
        if material.texture is None and obj.mesh_texture is not None:
            material = replace(material, texture=obj.mesh_texture)
        return _fast_object_state(proto, world, material)

    def build(self, values: dict[str, Any], *, camera: str = "camera",
              directions: dict[str, Any] | None = None) -> FrameState:
        """The FrameState (build_frame_state) from every property's value at one time."""
        template = self.template
        world = self.world_matrices(values, directions)
        materials = {name: self._material(name, values) for name in template.materials}
        drawn = self.drawn
        objects: list[ObjectState] = []
        if drawn:
            shown = np.array([bool(values[k]) for k in self.drawn_visible], dtype=bool) & \
                ~(np.abs(np.linalg.det(world[drawn, :3, :3])) < 1e-12)  # not scaled to nothing
            protos, fast, new = self._protos, self.fast, object.__new__
            append = objects.append
            for i in self.drawn_array[shown].tolist():
                proto = protos.get(i)
                if proto is not None and i in fast:  # all but its world matrix as before
                    state = new(ObjectState)
                    fields = state.__dict__
                    fields.update(proto.__dict__)
                    fields["world"] = world[i]
                    append(state)
                else:
                    append(self._object(i, values, world[i], materials))
        lights = tuple(self._light(name, kind, values) for name, kind in template.lights)
        worlds = dict(zip(self.names, world))
        return frame_state(template, camera_state(values, worlds, camera), lights, objects)
