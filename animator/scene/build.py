"""From property values at one time to a FrameState: matrices, morphs, normals.

A SceneTemplate holds what never changes during a storyboard (meshes prepared for
drawing, parents, the render settings), as plain arrays so a compiled timeline
pickles. `build_frame_state` combines it with the values of every property at one
time: it applies parents (glTF's world = parent * T * R * S), blends morph targets
on the topology mesh, and recomputes normals only when a morph moved vertices.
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
class ObjectTemplate:
    name: str
    parent: str | None
    rotation_order: str
    uses_orientation: bool
    material: str
    topo_vertices: np.ndarray  # (N, 3)
    morph_deltas: dict[str, np.ndarray]  # morph name -> target - base, (N, 3)
    render_mesh: RenderMesh
    base_positions: np.ndarray  # render vertices, unmorphed
    base_normals: np.ndarray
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
    objects: tuple[ObjectTemplate, ...]  # parents first
    lights: tuple[tuple[str, str], ...]  # (name, type)
    materials: tuple[str, ...]
    textures: dict[str, Texture] = field(default_factory=dict)  # material -> its texture
    transparent: bool = False  # output.background: transparent
    dither: bool = False  # render.dither, resolved
    # render.motion_blur: renders per frame and the shutter in frame intervals (an
    # exact Fraction); samples 1 is off
    blur_samples: int = 1
    blur_shutter: Any = 0.5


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


def world_matrices(template: SceneTemplate, values: dict[str, Any]) -> dict[str, np.ndarray]:
    """Object name -> 4x4 object-to-world matrix, parents applied."""
    worlds: dict[str, np.ndarray] = {}
    for obj in template.objects:
        local = np.eye(4)
        local[:3, :3] = rotation_matrix(values, obj) * np.asarray(values[f"{obj.name}.scale"])
        local[:3, 3] = values[f"{obj.name}.position"]
        worlds[obj.name] = worlds[obj.parent] @ local if obj.parent else local
    return worlds


@dataclass(frozen=True)
class TargetBlend:
    """A point between two targets (each a point or an object's name) at progress u:
    what a target tweened between object names is at a time, before the objects'
    world positions are known (resolve_point turns it into the point)."""

    a: Any
    b: Any
    u: float


def resolve_point(value: Any, worlds: dict[str, np.ndarray]) -> np.ndarray:
    """A point, an object's name meaning its world position, or a TargetBlend of two."""
    if isinstance(value, TargetBlend):
        a = resolve_point(value.a, worlds)
        b = resolve_point(value.b, worlds)
        return a + (b - a) * value.u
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
    )


def build_frame_state(template: SceneTemplate, values: dict[str, Any]) -> FrameState:
    """The FrameState for one time, from the value of every property at that time
    (camera.look_at may name objects: it is resolved here, with the world matrices)."""
    worlds = world_matrices(template, values)
    materials = {name: MaterialState(**{
        p.field: (template.textures.get(name) if p.in_state
                  else _state_value(p, values[f"{name}.{p.name}"]))
        for p in _MATERIAL_FIELDS})
        for name in template.materials}
    objects = []
    for obj in template.objects:
        world = worlds[obj.name]
        if not values[f"{obj.name}.visible"] or abs(np.linalg.det(world[:3, :3])) < 1e-12:
            continue  # hidden, or scaled to nothing
        objects.append(_object_state(obj, values, world, materials))
    lights = tuple(
        LightState(type=kind, **{p.name: _state_value(p, values[f"{name}.{p.name}"])
                                 for p in _LIGHT_FIELDS if p.name != "type"})
        for name, kind in template.lights
    )
    position = np.asarray(values["camera.position"], dtype=np.float64)
    target = resolve_point(values["camera.look_at"], worlds)
    if np.linalg.norm(target - position) < 1e-12:  # looking at itself: keep looking down -Z
        target = position + np.array([0.0, 0.0, -1.0])
    near = max(float(values["camera.near"]), 1e-6)
    camera = CameraState(
        position=position, target=target,
        up=np.asarray(values["camera.up"], dtype=np.float64),
        fov=float(values["camera.fov"]), near=near,
        far=max(float(values["camera.far"]), near * (1 + 1e-6)),
        projection=str(values["camera.projection"]),
        height=float(values["camera.height"]),
    )
    return FrameState(
        size=template.size, background=template.background, ambient=template.ambient,
        cull=template.cull, antialias=template.antialias, encoding=template.encoding,
        tone=template.tone, line_color=template.line_color, camera=camera,
        lights=lights, objects=tuple(objects), transparent=template.transparent,
        dither=template.dither,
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
