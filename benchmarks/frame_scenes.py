"""Frame-rendering benchmark scenes as FrameStates, and median milliseconds per frame.

    python benchmarks/frame_scenes.py [--runs 21] [--scene dense]

Scenes (Phong, antialias 1, white material diffuse 0.8 specular 0.5 shininess 8, ambient
0.25, one directional light along (1, -1, -1), black background, vertical fov 45):
  sphere      icosphere subdivisions 4 (5,120 faces), radius 1, camera at (0, 0, 3), 1280x720
  sphere-640  the same at 640x480
  dense       icosphere subdivisions 6 (81,920 faces), 1280x720
  crowd       100 icospheres subdivisions 2, radius 0.4, on a 10 x 10 grid spaced 1.0 in
              the XY plane centered on the origin, camera at (0, 0, 12), 1280x720

Shadow scenes (`shadow_scenes()`, each with and without shadows):
  dense-floor   the dense sphere on an 8 x 8 floor (its top at y = -1), camera at
                (0, 1.2, 3.6) looking at (0, -0.3, 0); the light along (1, -1, -1) with
                shadows
  crowd-spot    the crowd before a 14 x 14 backdrop at z = -1.2; the light along
                (1, -1, -1) and a spot at (2, 3, 9) toward (0, 0, -1.2), outer angle 35,
                inner 25, range 20, with shadows
  point-floor   dense-floor under a point light at (1.5, 3, 1), range 20, with shadows
                (a cube of six maps)

Texture scene (`textured_sphere_frame()`):
  dense + 1024^2 trilinear texture   the dense scene, its sphere's UVs the sphere's
                longitude and latitude, sampling a 1024 x 1024 checkerboard of 16 x 16
                texel squares (trilinear, repeat 4 x 2)

`build_scenes()` returns {name: FrameState} for other scripts; `sphere_frame()` builds
one sphere scene of any subdivision, size and shading.
The states are made with the tests' FrameState builders (tests/builders.py).
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import sys
import time
from functools import lru_cache
from pathlib import Path

import numpy as np
import trimesh

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "tests"))  # tests/builders.py: the FrameState builders

from animator.scene.state import CameraState, FrameState, MaterialState, ObjectState  # noqa: E402
from builders import (  # noqa: E402
    camera, directional, frame, material, obj, point_light, spot_light,
)

MATERIAL = material("phong", specular=0.5)
LIGHT = directional((1, -1, -1))


def _camera(z: float) -> CameraState:
    """The scenes' camera: at (0, 0, z) looking at the origin."""
    return camera(position=(0, 0, z))


@lru_cache(maxsize=None)
def _icosphere(subdivisions: int, radius: float) -> trimesh.Trimesh:
    return trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)


def _sphere(name: str, subdivisions: int, radius: float, at=(0.0, 0.0, 0.0),
            material: MaterialState = MATERIAL) -> ObjectState:
    world = np.eye(4)
    world[:3, 3] = at
    return obj(_icosphere(subdivisions, radius), material, world=world, name=name)


def _frame(size, camera: CameraState, objects) -> FrameState:
    """The scenes' frame: sRGB, ambient 0.25, back faces culled, LIGHT."""
    return frame(objects, size=size, cam=camera, lights=(LIGHT,), encoding="srgb")


def sphere_frame(subdivisions: int = 6, size=(1280, 720), shading: str = "phong") -> FrameState:
    """One unit icosphere seen from (0, 0, 3): the dense scene at subdivisions 6."""
    material = dataclasses.replace(MATERIAL, shading=shading)
    return _frame(size, _camera(3.0), [_sphere("ball", subdivisions, 1.0, material=material)])


def textured_sphere_frame(size=(1280, 720), texels: int = 1024) -> FrameState:
    """The dense scene with a texels^2 trilinear checkerboard on its sphere."""
    from animator.scene.texture import build_texture

    ball = _sphere("ball", 6, 1.0)
    v = ball.vertices
    uvs = np.column_stack([np.arctan2(v[:, 0], -v[:, 2]) / (2 * np.pi) + 0.5,
                           np.arccos(np.clip(-v[:, 1], -1, 1)) / np.pi])
    board = ((np.indices((texels, texels)) // 16).sum(0) % 2 * 200 + 40).astype(np.uint8)
    rng = np.random.default_rng(1)
    pixels = np.stack([board, board // 2 + rng.integers(0, 40, board.shape, dtype=np.uint8),
                       255 - board], -1).astype(np.uint8)
    tex = build_texture(pixels, "srgb", "trilinear", "repeat", source="checker")
    mat = dataclasses.replace(MATERIAL, texture=tex, texture_repeat=np.array([4.0, 2.0]),
                              texture_offset=np.zeros(2))
    ball = dataclasses.replace(ball, material=mat, uvs=np.ascontiguousarray(uvs))
    return _frame(size, _camera(3.0), [ball])


def squashing(state: FrameState, frames: int = 30) -> list[FrameState]:
    """The scene over `frames` frames with its sphere (the object named "ball")
    squashing and widening as a morph blends it: a new vertex array every frame,
    marked deformed where ObjectState has that field (a tree without it draws the
    same frames)."""
    fields = {f.name for f in dataclasses.fields(ObjectState)}
    out = []
    for k in range(frames):
        squash = 0.3 * np.sin(2.0 * np.pi * k / frames)
        objs = []
        for o in state.objects:
            if o.name == "ball":
                v = o.vertices * np.array([1.0 + 0.5 * squash, 1.0 - squash, 1.0 + 0.5 * squash])
                o = dataclasses.replace(o, vertices=v, **(
                    {"deformed": True} if "deformed" in fields else {}))
            objs.append(o)
        out.append(dataclasses.replace(state, objects=tuple(objs)))
    return out


def turned(state: FrameState, angle_deg: float) -> FrameState:
    """The scene with every object turned about Y (a new world matrix: no reuse of the
    last frame's transforms)."""
    a = np.radians(angle_deg)
    rot = np.eye(4)
    rot[0, 0], rot[0, 2], rot[2, 0], rot[2, 2] = np.cos(a), np.sin(a), -np.sin(a), np.cos(a)
    objs = tuple(dataclasses.replace(o, world=o.world @ rot) for o in state.objects)
    return dataclasses.replace(state, objects=objs)


def _plane(half: float, normal_axis: int, at: float) -> trimesh.Trimesh:
    """A square of side 2 half, facing +Y (normal_axis 1) or +Z (2), at that coordinate."""
    if normal_axis == 1:
        v = [[-half, at, -half], [-half, at, half], [half, at, half], [half, at, -half]]
    else:
        v = [[-half, -half, at], [half, -half, at], [half, half, at], [-half, half, at]]
    return trimesh.Trimesh(np.array(v, float), np.array([[0, 1, 2], [0, 2, 3]]),
                           process=False)


def shadow_scenes(shadows: bool) -> dict[str, FrameState]:
    """The shadow benchmark scenes, their lights with or without shadows."""
    sun = dataclasses.replace(LIGHT, shadows=shadows)
    floor = obj(_plane(4.0, 1, -1.0), MATERIAL, name="floor")
    dense = _sphere("ball", 6, 1.0)
    look = camera(position=(0.0, 1.2, 3.6), target=(0.0, -0.3, 0.0))
    crowd = [_sphere(f"ball{i}{j}", 2, 0.4, (i - 4.5, j - 4.5, 0.0))
             for j in range(10) for i in range(10)]
    backdrop = obj(_plane(7.0, 2, -1.2), MATERIAL, name="backdrop")
    spot = spot_light((2.0, 3.0, 9.0), (-2.0, -3.0, -10.2), inner=25.0, outer=35.0,
                      range_=20.0, shadows=shadows)
    return {
        "dense-floor": frame([floor, dense], size=(1280, 720), cam=look, lights=(sun,),
                             encoding="srgb"),
        "crowd-spot": frame(crowd + [backdrop], size=(1280, 720), cam=_camera(12.0),
                            lights=(LIGHT, spot), encoding="srgb"),
        # a point light's cube of six maps
        "point-floor": frame([floor, dense], size=(1280, 720), cam=look,
                             lights=(point_light((1.5, 3.0, 1.0), range_=20.0,
                                                 shadows=shadows),), encoding="srgb"),
    }


def build_scenes() -> dict[str, FrameState]:
    crowd = [_sphere(f"ball{i}{j}", 2, 0.4, (i - 4.5, j - 4.5, 0.0))
             for j in range(10) for i in range(10)]
    return {
        "sphere": sphere_frame(4),
        "sphere-640": sphere_frame(4, (640, 480)),
        "dense": sphere_frame(6),
        "crowd": _frame((1280, 720), _camera(12.0), crowd),
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=21, help="timed renders per scene")
    parser.add_argument("--scene", action="append", help="only these scenes")
    args = parser.parse_args(argv)

    import numba

    from animator.render import render

    scenes = build_scenes()
    names = args.scene or list(scenes)
    print(f"numba threads {numba.get_num_threads()}, cpu cores {os.cpu_count()}, "
          f"runs {args.runs}")
    for name in names:
        state = scenes[name]
        faces = sum(len(o.faces) for o in state.objects)
        t0 = time.perf_counter()
        render(state)  # warm-up: compile or load the cached kernels, size the buffers
        warm = time.perf_counter() - t0
        times = []
        for _ in range(args.runs):
            t0 = time.perf_counter()
            render(state)
            times.append(time.perf_counter() - t0)
        w, h = state.size
        median = 1e3 * statistics.median(times)
        print(f"{name:11s} {w}x{h} {faces:6d} faces  median {median:7.2f} ms"
              f"  min {1e3 * min(times):7.2f} ms  (warm-up {warm:.2f} s)")


if __name__ == "__main__":
    main()
