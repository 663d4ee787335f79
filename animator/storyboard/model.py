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

@dataclass(frozen=True, eq=False)
class TextureImage:
    """A decoded PNG or JPEG image: its pixels as written (sRGB), alpha left out."""

    pixels: np.ndarray  # (H, W, 3) uint8, read-only; row 0 is the image's top
    source: str  # "textures/oak.png", or "meshes/duck.glb (image 0)" for an embedded one
    digest: str  # sha256 of the encoded bytes
    wrap: str = "repeat"  # a mesh file's own sampler (glTF wrapS = wrapT), else repeat

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in texels."""
        return (int(self.pixels.shape[1]), int(self.pixels.shape[0]))


@dataclass(frozen=True, eq=False)
class TextureSpec:
    """A material's `texture:`: the image and how it is laid on. `offset` and `repeat`
    are the defined values of the keyable texture.offset and texture.repeat."""

    image: TextureImage
    offset: tuple[float, float] = (0.0, 0.0)
    repeat: tuple[float, float] = (1.0, 1.0)
    filter: str = "trilinear"  # nearest | bilinear | trilinear
    wrap: str = "repeat"  # repeat | clamp | mirror


@dataclass(frozen=True)
class MotionBlur:
    """render.motion_blur: `samples` renders per frame over `shutter` frame intervals."""

    samples: int = 1
    shutter: Fraction = Fraction(1, 2)


@dataclass(frozen=True, eq=False)
class Audio:
    """output.audio: a sound file (relative to the storyboard's folder, and where it
    is), the audio's time at frame 0, and a linear gain."""

    file: str
    path: str  # absolute, symlinks resolved
    offset: Fraction = Fraction(0)
    volume: float = 1.0


#: The video: size, fps (a Fraction), duration (a Fraction: the time of the last key
#: frame unless written), loop, background (sRGB, or "transparent"), file (None:
#: renders/NAME.mp4), quality, audio (an Audio or None).
Output = _model("Output", "output", "output: the video's size, rate, length and file.",
                defaults={"duration": Fraction(0)})
#: render.shadows: map_size (texels along a shadow map's side), softness (the filter
#: radius in texels).
ShadowSettings = _model("ShadowSettings", "render.shadows",
                        "render.shadows: how shadow maps are drawn and filtered.")
#: How frames are drawn: shading, ambient, cull, antialias, encoding, tone, line_color
#: (None: each material's color), dither (None: true under srgb), motion_blur (a
#: MotionBlur; samples 1 is off), shadows (ShadowSettings).
RenderSettings = _model("RenderSettings", "render", "render: how frames are drawn.",
                        defaults={"motion_blur": field(default_factory=MotionBlur),
                                  "shadows": field(default_factory=ShadowSettings)})
#: The camera: position, look_at (a point or an object's name), up, fov (vertical
#: degrees), near, far, projection, height (orthographic), and its tracks.
Camera = _model("Camera", "camera", "The camera.", last=(_TRACKS,))
#: A light: its name, type and the properties of animator.properties (direction is
#: the way the light travels, not normalised), and its tracks.
Light = _model("Light", "light", "A light.", first=(("name", str),), last=(_TRACKS,))
#: A material: its name, color (sRGB), diffuse, specular, shininess, shading (None:
#: render.shading), texture (a TextureSpec or None) and the rest of animator.properties,
#: and its tracks.
Material = _model("Material", "material", "A material.", first=(("name", str),),
                  last=(_TRACKS,))


@dataclass(frozen=True, eq=False)
class Mesh:
    """The topology mesh, as loaded: shared vertices and faces indexing into them, and
    what a face corner carries besides its vertex: UVs, the file's normals."""

    vertices: np.ndarray  # (N, 3) float64
    faces: np.ndarray  # (M, 3) int64, counter-clockwise seen from outside
    source: str  # e.g. "icosphere(subdivisions=3, radius=1)" or "meshes/bunny.obj"
    digest: str = ""  # sha256 of the file bytes for mesh files, "" for primitives
    # (M, 3, 2) float64 per face corner, OpenGL's UV space ((0, 0) the image's
    # bottom-left); None: the file has none
    corner_uvs: np.ndarray | None = None
    # (M, 3, 3) float64 unit, the file's own normals per face corner; None: none
    corner_normals: np.ndarray | None = None
    texture: TextureImage | None = None  # the file's base color texture
    # files the mesh file brought in (MTL files, textures), relative to the storyboard
    references: tuple[str, ...] = ()


@dataclass(frozen=True)
class Aim:
    """An object's `aim:` (Blender's Track To): its local `axis` points at `at` (an
    object's name, meaning its world position, or a point) or, with `along`, the way
    the object moves; its local `up` axis stays as near world +Y as it can. Axes are
    'x', '-x', 'y', '-y', 'z', '-z'."""

    at: str | Vec3 | None
    along: bool
    axis: str
    up: str
    location: Location | None = None  # of the `aim` key
    at_location: Location | None = None  # of its `at` (or `along`) value


def is_empty(obj) -> bool:
    """An object written `mesh: none`: a transform with nothing to draw."""
    return obj.mesh.source == "none" and len(obj.mesh.faces) == 0


#: An object: its name, mesh (a Mesh; `mesh: none` makes an empty: no vertices, source
#: "none"), material (a key of Storyboard.materials; inline ones are named
#: "<object>.material"; None for an empty), transform (rotation: Euler degrees, None
#: when `orientation`, a unit (w, x, y, z), is used), parent, visible, smooth (the
#: crease angle in degrees: true -> 180, false -> 0), morphs (name -> (N, 3)
#: vertices), aim (an Aim or None), tracks, file_normals (the mesh file's own normals
#: are used: it has them and `smooth` is not written) and morph_normals (name ->
#: (M, 3, 3) the morph target's own corner normals, when file_normals).
Object = _model("Object", "object", "An object.", first=(("name", str),),
                last=(_TRACKS, ("file_normals", bool, field(default=False)),
                      ("morph_normals", dict, field(default_factory=dict))),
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

    `delta`: the `{by: delta}` written (the value is then the previous key's plus it);
    `group` / `offset`: the group this key was keyed through and its member's share of
    the key frame's stagger (the key's time is the key frame's plus `offset`);
    `handles`, `handle_left`, `handle_right` (curve: bezier): the key's own handle type
    and free handles as (time offset, value offsets); `ease_location`: where its ease
    was written (None: the default) and `ease_level` at which level ("property",
    "entity", "keyframe").
    """

    target: str
    time: Fraction
    value: Any
    ease: str
    location: Location
    delta: Any = None
    group: str | None = None
    offset: Fraction = Fraction(0)
    handles: str | None = None
    handle_left: tuple | None = None
    handle_right: tuple | None = None
    ease_location: Location | None = None
    ease_level: str | None = None


@dataclass(frozen=True)
class Keyframe:
    """One key frame: its time (resolved: relative times and names are written out),
    label, keys, where it is written, its `name` and its `cut_to` (the camera live
    from its time on)."""

    time: Fraction
    label: str | None
    keys: tuple[Key, ...]
    location: Location
    name: str | None = None
    cut_to: str | None = None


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
    #: the cameras of `cameras:` (the top-level camera is `camera`, named "camera")
    cameras: dict[str, Camera] = field(default_factory=dict)
    #: group name -> its members, in order (all of one kind)
    groups: dict[str, tuple[str, ...]] = field(default_factory=dict)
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
        """Every key of every key frame, in the order written (each property's keys
        are in time order; a stagger may put one property's key after another's)."""
        return [k for kf in self.keyframes for k in kf.keys]

    def camera_named(self, name: str) -> Camera:
        """The camera called `name` ("camera" is the top-level one)."""
        return self.camera if name == "camera" else self.cameras[name]

    def cuts(self) -> list[tuple[Fraction, str, Location]]:
        """(time, camera, where) of every key frame's cut_to, in order."""
        return [(kf.time, kf.cut_to, kf.location) for kf in self.keyframes if kf.cut_to]

    def live_camera(self, t: Fraction) -> str:
        """The camera live at time t: the last cut_to at or before t, else "camera"."""
        live = "camera"
        for time, name, _ in self.cuts():
            if time <= t:
                live = name
        return live
