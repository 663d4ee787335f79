"""Builders shared by the tests (and benchmarks/frame_scenes.py).

- `small_board(**overrides)`: the small storyboard most tests start from, as YAML text;
- `storyboard(...)` and `mesh(...)`: Storyboards built in code, for tests that should not
  depend on YAML;
- `material`, `camera`, `directional`, `point_light`, `spot_light`, `obj`, `frame`:
  FrameStates and their parts, for tests (and benchmarks) that drive the renderer
  without a storyboard.
"""
from __future__ import annotations

import json
import textwrap
from fractions import Fraction
from typing import Any

import numpy as np
import trimesh
import yaml

from animator.errors import Location
from animator.scene.state import (
    CameraState, FrameState, LightState, MaterialState, ObjectState,
)
from animator.storyboard.model import (
    Camera, Key, Keyframe, Light, Material, Mesh, Object, Output, RenderSettings, Storyboard,
)

# ---------------------------------------------------------------- the small storyboard


class Yaml(str):
    """YAML text written into `small_board`'s output as it is: a one-line text after its
    key, a block (dedented, then indented two spaces) under it."""


#: The small storyboard's sections, in the order `small_board` writes them (None: left out).
SMALL_BOARD: dict[str, Any] = {
    "version": 1,
    "title": None,
    "output": {"size": [64, 48], "fps": 10, "duration": "1s"},
    "render": None,
    "camera": {"position": [0, 0, 4]},
    "lights": None,
    "materials": None,
    "objects": {"ball": {"mesh": {"icosphere": {"subdivisions": 1}},
                         "material": {"color": "tomato"}}},
    "keyframes": [{"at": "0s"}, {"at": "1s", "ball": {"position": [1, 0, 0]}}],
}
_ENTRY_SECTIONS = ("lights", "materials", "objects")  # one line per named entry


def small_board(**overrides: Any) -> str:
    """The small storyboard as YAML text: a tomato ball moving 1 unit right in 1 s, 64x48
    at 10 fps (11 frames). With no overrides its lines are, exactly:

        1  version: 1
        2  output: {size: [64, 48], fps: 10, duration: 1s}
        3  camera: {position: [0, 0, 4]}
        4  objects:
        5    ball: {mesh: {icosphere: {subdivisions: 1}}, material: {color: tomato}}
        6  keyframes:
        7    - at: 0s
        8    - at: 1s
        9      ball: {position: [1, 0, 0]}

    Each keyword names a top-level section (see SMALL_BOARD; other names are written
    after them, in the order given). Its value:
      None        leaves the section out;
      a dict      is merged into the default section (if there is one), recursively:
                  its keys replace or add to the default's, a key whose value is None
                  is removed;
      Yaml(text)  is written as it is;
      anything else (a list, a number, a string) replaces the section.
    Lines stay predictable, so tests can assert errors' line numbers: one line per
    section, except lights, materials and objects (a line per entry under the section's
    name) and keyframes (a line `- at: ...` per key frame, then a line per other key).
    Values are written in YAML's flow style; a string is written plain, or in double
    quotes where plain YAML would read it as something else (e.g. "#ff0000").
    """
    sections = dict(SMALL_BOARD)
    for name, value in overrides.items():
        sections[name] = _merged(sections.get(name), value)
    lines = []
    for name, value in sections.items():
        if value is None:
            continue
        if isinstance(value, Yaml) and "\n" in value.strip("\n"):
            body = textwrap.dedent(value).strip("\n")
            lines += [f"{name}:"] + [f"  {line}" if line else line for line in body.splitlines()]
        elif name in _ENTRY_SECTIONS and isinstance(value, dict):
            lines += [f"{name}:"] + [f"  {k}: {_flow(v)}" for k, v in value.items()]
        elif name == "keyframes" and isinstance(value, list):
            lines.append(f"{name}:")
            for key_frame in value:
                for i, (k, v) in enumerate(key_frame.items()):
                    lines.append(f"{'  - ' if i == 0 else '    '}{k}: {_flow(v)}")
        else:
            lines.append(f"{name}: {_flow(value)}")
    return "\n".join(lines) + "\n"


def _merged(default: Any, override: Any) -> Any:
    """`override` merged into `default` as small_board's docstring says."""
    if not isinstance(override, dict):
        return override
    merged = dict(default) if isinstance(default, dict) else {}
    for key, value in override.items():
        if value is None:
            merged.pop(key, None)
        else:
            merged[key] = _merged(merged.get(key), value)
    return merged


def _flow(value: Any) -> str:
    """`value` in YAML's flow style, on one line."""
    if isinstance(value, Yaml):
        return str(value)
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_flow(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    if value is None or isinstance(value, bool):
        return {None: "null", True: "true", False: "false"}[value]
    if isinstance(value, str):
        try:
            plain = yaml.safe_load(f"{{k: {value}}}") == {"k": value}
        except yaml.YAMLError:
            plain = False
        return value if plain else json.dumps(value)
    return str(value)


# ---------------------------------------------------------------- storyboards in code

HERE = Location("test.yaml", 1, 1)


def mesh(kind: str = "box") -> Mesh:
    m = trimesh.creation.box() if kind == "box" else trimesh.creation.icosphere(2)
    return Mesh(vertices=np.asarray(m.vertices, float), faces=np.asarray(m.faces, np.int64),
                source=kind)


def storyboard(keyframes=(), objects=None, lights=None, materials=None, camera=None,
               output=None, render=None, name="test") -> Storyboard:
    """keyframes: [(time, {"ball.position": value or (value, ease)})]."""
    objects = objects if objects is not None else {"ball": Object(name="ball", mesh=mesh(), material="clay")}
    materials = materials if materials is not None else {"clay": Material(name="clay")}
    lights = lights if lights is not None else {"sun": Light(name="sun")}
    frames = []
    for time, entries in keyframes:
        time = Fraction(time)
        keys = []
        for target, value in entries.items():
            value, ease = value if isinstance(value, tuple) and len(value) == 2 and isinstance(value[1], str) else (value, "linear")
            keys.append(Key(target=target, time=time, value=value, ease=ease, location=HERE))
        frames.append(Keyframe(time=time, label=None, keys=tuple(keys), location=HERE))
    duration = max((f.time for f in frames), default=Fraction(0))
    out = output or Output(size=(64, 48), duration=duration)
    return Storyboard(path="test.yaml", name=name, title=None, output=out,
                      render=render or RenderSettings(), camera=camera or Camera(),
                      lights=lights, materials=materials, objects=objects,
                      keyframes=tuple(frames))


# ---------------------------------------------------------------- FrameStates


def material(shading: str = "flat", color=(1.0, 1.0, 1.0), diffuse: float = 0.8,
             specular: float = 0.0, shininess: float = 8.0, emission=(0.0, 0.0, 0.0),
             emission_strength: float = 1.0) -> MaterialState:
    """A material; white, matte, flat and not emissive unless told otherwise."""
    return MaterialState(color=np.array(color, float), diffuse=diffuse, specular=specular,
                         shininess=shininess, shading=shading,
                         emission=np.array(emission, float),
                         emission_strength=emission_strength)


def camera(position=(0, 0, 3), target=(0, 0, 0), up=(0, 1, 0), fov: float = 45.0,
           near: float = 0.1, far: float = 100.0, projection: str = "perspective",
           height: float = 2.0) -> CameraState:
    """A camera; by default 3 units up +Z looking at the origin, vertical fov 45."""
    return CameraState(position=np.array(position, float), target=np.array(target, float),
                       up=np.array(up, float), fov=fov, near=near, far=far,
                       projection=projection, height=height)


def directional(direction, color=(1, 1, 1), intensity: float = 1.0,
                shadows: bool = False) -> LightState:
    """A directional light travelling along `direction` (normalised here)."""
    d = np.array(direction, float)
    return LightState(type="directional", direction=d / np.linalg.norm(d),
                      position=np.zeros(3), color=np.array(color, float),
                      intensity=intensity, range=10.0, shadows=shadows)


def point_light(position, range_: float = 10.0, color=(1, 1, 1),
                intensity: float = 1.0, shadows: bool = False) -> LightState:
    """A point light at `position`."""
    return LightState(type="point", direction=np.array([0.0, -1.0, 0.0]),
                      position=np.array(position, float), color=np.array(color, float),
                      intensity=intensity, range=range_, shadows=shadows)


def spot_light(position, direction, inner: float = 0.0, outer: float = 45.0,
               range_: float = 10.0, color=(1, 1, 1), intensity: float = 1.0,
               shadows: bool = False) -> LightState:
    """A spot light at `position` pointing along `direction` (normalised here), its cone
    of half-angles `inner` (full intensity) and `outer` (nothing beyond) in degrees."""
    d = np.array(direction, float)
    return LightState(type="spot", direction=d / np.linalg.norm(d),
                      position=np.array(position, float), color=np.array(color, float),
                      intensity=intensity, range=range_, inner_angle=inner,
                      outer_angle=outer, shadows=shadows)


def obj(mesh: trimesh.Trimesh, mat: MaterialState, world=None, split: bool = False,
        edges=None, name: str = "thing") -> ObjectState:
    """An ObjectState; split=True gives every face its own vertices (sharp creases)."""
    world = np.eye(4) if world is None else np.asarray(world, float)
    topo_edges = mesh.edges_unique if edges is None else edges
    if split:
        v = mesh.vertices[mesh.faces].reshape(-1, 3)
        f = np.arange(len(v)).reshape(-1, 3)
        n = np.repeat(mesh.face_normals, 3, axis=0)
        first = np.zeros(len(mesh.vertices), int)
        first[mesh.faces.ravel()[::-1]] = np.arange(len(v))[::-1]
        e = first[topo_edges]
    else:
        v, f, n, e = mesh.vertices, mesh.faces, mesh.vertex_normals, topo_edges
    return ObjectState(name=name, world=world, vertices=np.asarray(v, float),
                       faces=np.asarray(f, np.int32), vertex_normals=np.asarray(n, float),
                       edges=np.asarray(e, np.int32).reshape(-1, 2), material=mat)


def frame(objects, size=(64, 48), lights=None, cam: CameraState | None = None,
          **kw: Any) -> FrameState:
    """A FrameState of `objects`: linear encoding, ambient 0.25, back faces culled, one
    directional light along (1, -1, -1) and `camera()` unless told otherwise (`kw`
    replaces any other field)."""
    args = dict(size=size, background=np.zeros(3), ambient=0.25, cull="back", antialias=1,
                encoding="linear", tone="radiometric", line_color=None,
                camera=cam or camera(),
                lights=tuple(lights) if lights is not None else (directional((1, -1, -1)),),
                objects=tuple(objects))
    args.update(kw)
    return FrameState(**args)
