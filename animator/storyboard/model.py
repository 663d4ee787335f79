"""The plain, immutable data that a validated storyboard becomes.

The loader (animator.storyboard.loader) builds these from YAML; the timeline
(animator.timeline(storyboard), animator.tweening.compile) reads only these: a
Storyboard is plain data and compiles nothing itself. Defaults here are the contract's
defaults (STORYBOARD.md, version 1). Colors are kept as written: sRGB in 0..1 (the
timeline linearises them when `render.encoding` is `srgb`). Vectors are tuples of
floats; angles are degrees; times are exact Fractions of a second.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

from animator import properties
from animator.errors import Location
from animator.tweening.options import TrackOptions  # noqa: F401 (the model's, re-exported)

Vec3 = tuple[float, float, float]
Color = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]  # (w, x, y, z), unit length



def _model(name: str, owner: str, doc: str, **options: Any) -> type:
    """A frozen dataclass of this module with a field per definable property of
    `owner` (animator.properties.record)."""
    return properties.record(name, owner, __name__, doc, **options)


_TRACKS = ("tracks", dict, field(default_factory=dict))  # property -> TrackOptions

#: The video: size, fps (a Fraction), duration (a Fraction: the time of the last key
#: frame unless written), loop, background (sRGB), file (None: renders/NAME.mp4),
#: quality.
Output = _model("Output", "output", "output: the video's size, rate, length and file.",
                defaults={"duration": Fraction(0)})
#: How frames are drawn: shading, ambient, cull, antialias, encoding, tone, line_color
#: (None: each material's color).
RenderSettings = _model("RenderSettings", "render", "render: how frames are drawn.")
#: The camera: position, look_at (a point or an object's name), up, fov (vertical
#: degrees), near, far, projection, height (orthographic), and its tracks.
Camera = _model("Camera", "camera", "The camera.", last=(_TRACKS,))
#: A light: its name, type and the properties of animator.properties (direction is
#: the way the light travels, not normalised), and its tracks.
Light = _model("Light", "light", "A light.", first=(("name", str),), last=(_TRACKS,))
#: A material: its name, color (sRGB), diffuse, specular, shininess, shading (None:
#: render.shading) and the rest of animator.properties, and its tracks.
Material = _model("Material", "material", "A material.", first=(("name", str),),
                  last=(_TRACKS,))


@dataclass(frozen=True, eq=False)
class Mesh:
    """The topology mesh, as loaded: shared vertices and faces indexing into them."""

    vertices: np.ndarray  # (N, 3) float64
    faces: np.ndarray  # (M, 3) int64, counter-clockwise seen from outside
    source: str  # e.g. "icosphere(subdivisions=3, radius=1)" or "meshes/bunny.obj"
    digest: str = ""  # sha256 of the file bytes for mesh files, "" for primitives


#: An object: its name, mesh (a Mesh), material (a key of Storyboard.materials; inline
#: ones are named "<object>.material"), transform (rotation: Euler degrees, None when
#: `orientation`, a unit (w, x, y, z), is used), parent, visible, smooth (the crease
#: angle in degrees: true -> 180, false -> 0), morphs (name -> (N, 3) vertices) and
#: tracks.
Object = _model("Object", "object", "An object.", first=(("name", str),), last=(_TRACKS,),
                required=("mesh", "material"),
                defaults={"rotation": None, "morphs": field(default_factory=dict)})


@dataclass(frozen=True)
class Key:
    """One keyed value of one property at one time.

    `target` names the track: "ball.position", "sun.color", "clay.shininess",
    "camera.fov", "ball.morph.squash". `value` is as the property's definition holds
    it: a float, a bool, a str (shading, or an object name for camera.look_at), a
    Vec3, a Color, or a Quaternion for `orientation`. `ease` is the spec of the ease
    arriving at this key (the nearest of property, entity, key frame; default linear).
    """

    target: str
    time: Fraction
    value: Any
    ease: str
    location: Location


@dataclass(frozen=True)
class Keyframe:
    time: Fraction
    label: str | None
    keys: tuple[Key, ...]
    location: Location


@dataclass(frozen=True, eq=False)
class Storyboard:
    path: str  # as given by the caller
    name: str  # file stem: the default output is renders/<name>.mp4
    title: str | None
    output: Output
    render: RenderSettings
    camera: Camera
    lights: dict[str, Light]  # with no lights given: one white directional "default-light"
    materials: dict[str, Material]
    objects: dict[str, Object]  # parents come before their children
    keyframes: tuple[Keyframe, ...]
    source_text: str = ""
    # dotted path in the YAML ("output.size", "objects.ball.mesh", "keyframes.2.at")
    # -> where it was written; for errors and warnings found after loading
    locations: dict[str, Location] = field(default_factory=dict)
    # every file the storyboard read besides itself (mesh files and morph targets), as
    # paths: what an output must never overwrite, what --watch watches
    files: tuple[str, ...] = ()

    def where(self, path: str) -> Location | None:
        """The location of a dotted YAML path, or of its nearest written parent."""
        while path:
            if path in self.locations:
                return self.locations[path]
            path = path.rpartition(".")[0]
        return None

    def keys(self) -> list[Key]:
        """Every key of every key frame, in time order."""
        return [k for kf in self.keyframes for k in kf.keys]
