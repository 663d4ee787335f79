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
from scipy.spatial.transform import Rotation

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
        w, x, y, z = values[f"{obj.name}.orientation"]
        return Rotation.from_quat([x, y, z, w]).as_matrix()
    # lowercase = extrinsic: "xyz" turns about world X, then Y, then Z (R = Rz Ry Rx)
    order = obj.rotation_order
    angles = np.asarray(values[f"{obj.name}.rotation"], dtype=np.float64)
    index = {"x": 0, "y": 1, "z": 2}
    return Rotation.from_euler(order, [angles[index[a]] for a in order], degrees=True).as_matrix()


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
    world = np.stack([d, p, np.cross(d, p)], axis=-1)
    local = np.column_stack([axis, up, np.cross(axis, up)])
    return world @ local.T, ok


def world_positions(template: SceneTemplate, values: dict[str, Any], count: int,
                    name: str, directions: dict[str, Any] | None = None) -> np.ndarray:
    """(count, 3): object `name`'s world position at `count` times at once; `values`
    holds (count, d) arrays for the properties that change (others one value), as the
    timeline samples them. Only `name` and what it depends on (its parents, what they
    aim at) are worked out; `directions` as in world_matrices (one per object)."""
    by_name = {obj.name: obj for obj in template.objects}
    needed: set[str] = set()

    def need(n: str) -> None:
        if n in needed:
            return
        needed.add(n)
        obj = by_name[n]
        if obj.parent:
            need(obj.parent)
        if obj.aim is not None and isinstance(obj.aim.at, str):
            need(obj.aim.at)

    need(name)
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
        q = _rows(values[f"{obj.name}.orientation"], count)
        return Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix().reshape(count, 3, 3)
    order = obj.rotation_order
    angles = _rows(values[f"{obj.name}.rotation"], count)
    index = {"x": 0, "y": 1, "z": 2}
    picked = angles[:, [index[a] for a in order]]
    return Rotation.from_euler(order, picked, degrees=True).as_matrix().reshape(count, 3, 3)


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
    if any(w != 0.0 for w in weights.values()):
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
    return FrameState(
        size=template.size, background=template.background, ambient=template.ambient,
        cull=template.cull, antialias=template.antialias, encoding=template.encoding,
        tone=template.tone, line_color=template.line_color,
        camera=camera_state(values, worlds, camera), lights=lights, objects=tuple(objects),
        transparent=template.transparent, dither=template.dither,
        shadow_map_size=template.shadow_map_size, shadow_softness=template.shadow_softness,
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
