"""Every property a storyboard can set, and every enum of the format, written once.

The loader reads values by these entries (kind, bounds, choices), the JSON Schema is
built from them (types, defaults, descriptions), the timeline takes each keyable
property's value kind and physical bounds from them, the frame state's lights and
materials have their fields from them, and the CLI and messages list them. Adding a
keyable property is a line here; the renderer's use of it (render/shading.py) and a
test are the rest.

A `Property` belongs to an owner: `output`, `render`, `render.shadows` (the keys of
`render.shadows: {...}`), `camera`, `light`, `material`, `object` or `track` (the
options of one property's track). Its `kind` says how the value is written and read:

  number, integer   a number, within its bounds (`low`/`high`, open or closed)
  vector            [x, y, z] (`nonzero`: not [0, 0, 0])
  uv                [u, v] (one number: both), for texture offsets and repeats
  scale             one number or [x, y, z]
  euler             Euler degrees [x, y, z], each angle tweened on its own
  quaternion        {axis, angle} or {quaternion}: tweened by slerp
  direction         a non-zero [x, y, z] whose length means nothing (great circles)
  color             "#rrggbb", a CSS name or [r, g, b] in 0..1 (sRGB)
  choice            one of `choices`
  boolean           true or false
  target            a point [x, y, z] or an object's name
  time, fps, size, string, ease, special
                    read by the loader's own code for that key

Eases and output formats are registered where they are implemented
(animator.tweening.easing.names(), animator.output.video.SUFFIXES), so that adding one
is a change in that one file.

This module imports nothing of animator: everything else may import it.
"""
from __future__ import annotations

from dataclasses import dataclass, field, make_dataclass
from fractions import Fraction
from typing import Any

# ---------------------------------------------------------------- enums

SHADINGS = ("wireframe", "hidden-line", "flat", "gouraud", "phong", "blinn-phong")
LIGHT_TYPES = ("directional", "point", "spot")
CURVES = ("linear", "smooth", "step", "tcb", "bezier")
LOOPS = ("hold", "cycle", "ping-pong")
#: Bezier handle types (Blender's Auto Clamped, Auto, Vector); a key's handle_left /
#: handle_right make that side a free handle.
HANDLE_TYPES = ("auto-clamped", "auto", "vector")
#: Blender's Auto Handle Smoothing: Continuous Acceleration, or None.
SMOOTHINGS = ("continuous", "none")
#: A track's playback direction (Web Animations' playback direction).
DIRECTIONS = ("normal", "reverse", "alternate", "alternate-reverse")
#: Where a stagger starts (GSAP's `from` for a list).
STAGGER_FROM = ("start", "end", "center", "edges", "random")
#: The local axes an aim may point (and keep up): +-x, +-y, +-z.
AIM_AXES = ("x", "-x", "y", "-y", "z", "-z", "+x", "+y", "+z")
PACES = ("uniform",)
QUALITIES = ("draft", "good", "best")
PROJECTIONS = ("perspective", "orthographic")
CULLS = ("back", "none")
ENCODINGS = ("srgb", "linear")
TONES = ("radiometric", "printer")
ROTATION_ORDERS = ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx")
TEXTURE_FILTERS = ("nearest", "bilinear", "trilinear")
TEXTURE_WRAPS = ("repeat", "clamp", "mirror")
#: The keys of a material's `texture:` mapping (the file, and how it is laid on).
TEXTURE_KEYS = ("file", "repeat", "offset", "filter", "wrap")
#: The word `output.background` takes for straight alpha from coverage.
TRANSPARENT = "transparent"
#: Names no object, light or material may take (they mean something in a key frame).
RESERVED = ("camera", "at", "label", "ease", "name", "stagger", "groups", "cut_to")
#: Entity names: letters, digits, '_' and '-', starting with a letter.
NAME_PATTERN = "^[A-Za-z][A-Za-z0-9_-]*$"
#: Keys of a key frame that are not entity names.
KEYFRAME_KEYS = ("at", "label", "ease", "name", "cut_to")
#: Keys of a keyed value's wrapper ({value: ..., ease: ...} or {by: ..., ease: ...}).
WRAPPER_KEYS = ("value", "by", "ease", "handles", "handle_left", "handle_right")
#: Keys of a morph weight's wrapper: not morph names.
MORPH_RESERVED = ("value", "ease", "by")
#: The frame rate's bounds (frames per second): from one frame every ten seconds (a
#: slide show) to 1000.
MIN_FPS = Fraction(1, 10)
MAX_FPS = 1000
#: The latest time a storyboard may write (`at`, `output.duration`), in seconds: a day.
MAX_TIME = 86400
#: The largest coordinate or length a storyboard may write, in scene units (positions,
#: points, directions, primitive sizes, mesh file vertices, camera near, far and
#: height, light range): far beyond any scene, far inside what float arithmetic holds.
MAX_COORDINATE = 1e9
#: The largest scale factor (each component of an object's scale, either sign).
MAX_SCALE = 1e6
#: The largest morph weight, either sign: a weight scales its target's offsets as a
#: scale does (and keys near the float limit overflowed the tween between them).
MAX_MORPH_WEIGHT = 1e6
#: The farthest a vertex may get from the origin once scales, parents and morphs are
#: applied (checked on frames spread over the video, animator.extent).
MAX_WORLD = 1e12
#: The smallest orthographic view height (2 / height must stay a sane number).
MIN_HEIGHT = 1e-6
#: The shortest direction (a light's, the camera's up, an orientation's axis): its
#: length means nothing, but the squares of a far shorter one's components vanish on
#: the way to a unit vector (the lighting was NaN).
MIN_DIRECTION = 1e-9
#: The narrowest field of view, in degrees; under FOV_WARN the loader warns (radians?).
MIN_FOV = 0.01
FOV_WARN = 5
#: A bare number of seconds (no unit) above this for `at` or `output.duration` is
#: warned about: probably milliseconds or frames.
BARE_TIME_WARN = 600
#: The most faces the objects of one storyboard may have together, and about how many
#: bytes each face costs when a frame is drawn (its vertices, normals, edges and the
#: renderer's buffers), for the message.
MAX_SCENE_FACES = 20_000_000
BYTES_PER_FACE = 400
#: The largest output width or height, in pixels.
MAX_SIZE = 8192
#: The most iterations a track may play, short of infinite (a day of 1 ms iterations is
#: 86,400,000; a count of a thousand digits overflowed).
MAX_ITERATIONS = 10 ** 9
#: The fastest track noise, per second: the highest frame rate (faster noise changes
#: more than once between any two frames; far faster overflowed to NaN).
MAX_NOISE_FREQUENCY = MAX_FPS

#: The time grammar: a number of seconds, optionally signed and with an exponent, and
#: an optional unit (s, ms, or f: frames at output.fps). The loader, the command line
#: and the JSON Schema all use this one pattern.
TIME_DIGITS = r"(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
TIME_UNITS = ("s", "ms", "f")
TIME_PATTERN = rf"^\s*(?P<num>[-+]?{TIME_DIGITS})\s*(?P<unit>s|ms|f)?\s*$"
#: Times as the JSON Schema admits them: never negative (no leading '-').
TIME_PATTERN_NONNEGATIVE = rf"^\s*\+?{TIME_DIGITS}\s*(?:s|ms|f)?\s*$"


# ---------------------------------------------------------------- properties

#: A value kind's tween kind: how the timeline moves it between keys.
TWEEN_KINDS = {
    "number": "number", "integer": "number", "vector": "vector", "scale": "vector",
    "uv": "vector",
    "euler": "euler", "quaternion": "quaternion", "direction": "direction",
    "color": "color", "choice": "discrete", "boolean": "discrete", "target": "target",
}
#: The tween kinds the timeline moves continuously (the rest switch at their keys).
CONTINUOUS = ("number", "vector", "euler", "color", "quaternion", "direction")
#: Below this, an open lower bound of 0 is kept when a tween overshoots it (range,
#: near, far, height stay above 0; fov stays inside (0, 180)).
OPEN_MARGIN = 1e-9


@dataclass(frozen=True)
class Property:
    """One settable property: who has it, how it is written, its default and bounds."""

    owner: str
    name: str
    kind: str
    default: Any = None
    doc: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    unit: str = ""
    choices: tuple[str, ...] = ()
    keyable: bool = False
    #: set in a definition (False: only keyed, like morph weights)
    definable: bool = True
    #: light properties: the light types that have it (None: every type)
    light_types: tuple[str, ...] | None = None
    #: null is accepted and means "use the default" (or "inherit")
    nullable: bool = False
    #: vectors: [0, 0, 0] is refused
    nonzero: bool = False
    #: `{by: delta}` adds to the previous key (positions, rotations, scales, numbers)
    additive: bool = False
    #: a value above this is legal but warned about, with `warn_text`
    warn_above: float | None = None
    warn_text: str = ""
    #: not keyable, yet a frame state holds it (a material's texture)
    in_state: bool = False

    @property
    def field(self) -> str:
        """Its field name in the models and frame states: `texture.offset` is
        `texture_offset` (its track is still `tiles.texture.offset`)."""
        return self.name.replace(".", "_")
    #: a value below this is legal but warned about, with `warn_below_text`
    warn_below: float | None = None
    warn_below_text: str = ""

    @property
    def tween_kind(self) -> str | None:
        """How the timeline tweens it: number, vector, euler, quaternion, direction,
        color, discrete, target (None: not a value the timeline keeps)."""
        return TWEEN_KINDS.get(self.kind)

    @property
    def bounds(self) -> tuple[float | None, float | None]:
        """The physical bounds a tween is kept inside where it overshoots (a `back`
        ease): the written bounds, an open end moved inward by OPEN_MARGIN."""
        low, high = self.low, self.high
        if low is not None and self.low_open:
            low = low + max(OPEN_MARGIN, abs(low) * OPEN_MARGIN)
        if high is not None and self.high_open:
            high = high - max(OPEN_MARGIN, abs(high) * OPEN_MARGIN)
        return low, high

    def has_light_type(self, light_type: str) -> bool:
        return self.light_types is None or light_type in self.light_types


def _p(owner: str, name: str, kind: str, default: Any = None, doc: str = "",
       **more: Any) -> Property:
    return Property(owner, name, kind, default, doc, **more)


_KEY = dict(keyable=True)
_ADD = dict(keyable=True, additive=True)
#: points and lengths: every component (or the number) within MAX_COORDINATE
_POINT = dict(low=-MAX_COORDINATE, high=MAX_COORDINATE)
_REFLECTIVITY = ("reflectivities above 1 reflect more light than arrives")

PROPERTIES: tuple[Property, ...] = (
    # output
    _p("output", "size", "size", (640, 480),
       "[width, height] in pixels, each 1 to 8192; MP4 needs both even"),
    _p("output", "fps", "fps", Fraction(30),
       "Frames per second, from 1/10 to 1000: a number or a fraction N/D such as "
       "30000/1001", low=MIN_FPS, high=MAX_FPS),
    _p("output", "duration", "time", None,
       "The video's length; default: the time of the last key frame (0 gives one frame)",
       low=0, high=MAX_TIME, unit="s"),
    _p("output", "loop", "boolean", False,
       "true leaves out the last frame so the video loops seamlessly"),
    _p("output", "background", "color", (0.0, 0.0, 0.0),
       "The background color, or transparent: straight alpha from coverage (PNG, WebM, "
       "MOV, GIF)"),
    _p("output", "file", "string", None,
       "Where `animator render` writes, relative to the current directory (no '..', not "
       "absolute); default renders/<name>.mp4. The suffix picks the format"),
    _p("output", "quality", "choice", "good", "Encoder settings: draft, good or best",
       choices=QUALITIES),
    _p("output", "audio", "special", None,
       "A sound track: a file, or {file, offset, volume}; muxed into MP4 (AAC) and WebM "
       "(Opus), cut at the video's end, silence after the sound ends"),
    # render
    _p("render", "shading", "choice", "phong", "How faces are drawn, unless a material says",
       choices=SHADINGS),
    _p("render", "ambient", "number", 0.25, "The share of the ambient term f_amb",
       low=0, high=1),
    _p("render", "cull", "choice", "back",
       "back: faces seen from behind are not drawn; none: they are, lit as seen from the "
       "eye", choices=CULLS),
    _p("render", "antialias", "integer", 1, "Supersampling: N x N samples per pixel",
       low=1, high=4),
    _p("render", "encoding", "choice", "srgb",
       "srgb: light in linear light and apply the sRGB curve; linear: the lecture's plain "
       "8-bit arithmetic", choices=ENCODINGS),
    _p("render", "tone", "choice", "radiometric",
       "printer inverts every final value (black = 255)", choices=TONES),
    _p("render", "line_color", "color", None,
       "The color of wireframe and hidden-line edges; null: each material's color",
       nullable=True),
    _p("render", "dither", "boolean", None,
       "A fixed pattern of at most half a level added before 8-bit rounding, so slow "
       "gradients do not band; null: true under encoding srgb, false under linear",
       nullable=True),
    _p("render", "motion_blur", "special", None,
       "{samples, shutter}: each frame the mean, in linear light, of `samples` renders "
       "spread over `shutter` frame intervals (samples 1: off; it costs samples renders "
       "a frame)"),
    _p("render", "shadows", "special", None,
       "Shadow maps for the lights with shadows: true: {map_size, softness}"),
    # render.shadows
    _p("render.shadows", "map_size", "integer", 2048,
       "Texels along each side of a shadow map (a point light's cube: half as many per "
       "face), 64 to 8192", low=64, high=8192),
    _p("render.shadows", "softness", "number", 1.0,
       "The percentage-closer filter's radius in shadow-map texels (0: hard edges), 0 to 8",
       low=0, high=8),
    # camera
    _p("camera", "position", "vector", (0.0, 0.0, 5.0), "Where the camera is", **_POINT,
       **_ADD),
    _p("camera", "look_at", "target", (0.0, 0.0, 0.0),
       "A point, or an object's name (its world position)", **_POINT, **_KEY),
    _p("camera", "up", "vector", (0.0, 1.0, 0.0),
       "Up; when parallel to the view, [0, 0, -1] is used", nonzero=True, **_POINT, **_KEY),
    _p("camera", "fov", "number", 45.0, "Vertical field of view in degrees (perspective)",
       low=MIN_FOV, high=180, high_open=True, unit="degrees", warn_below=FOV_WARN,
       warn_below_text="fov is in degrees, so this is a very narrow view", **_ADD),
    _p("camera", "near", "number", 0.1, "The near plane's distance", low=0, low_open=True,
       high=MAX_COORDINATE, **_ADD),
    _p("camera", "far", "number", 100.0, "The far plane's distance, greater than near",
       low=0, low_open=True, high=MAX_COORDINATE, **_ADD),
    _p("camera", "projection", "choice", "perspective",
       "perspective or orthographic (not keyable)", choices=PROJECTIONS),
    _p("camera", "height", "number", 2.0, "The orthographic view height in scene units",
       low=MIN_HEIGHT, high=MAX_COORDINATE, **_ADD),
    # lights
    _p("light", "type", "choice", "directional", "directional, point or spot (not keyable)",
       choices=LIGHT_TYPES),
    _p("light", "direction", "direction", (1.0, -1.0, -1.0),
       "The way the light travels (a spot: the axis of its cone)",
       light_types=("directional", "spot"), **_POINT, **_KEY),
    _p("light", "position", "vector", (0.0, 0.0, 0.0), "Where the light is",
       light_types=("point", "spot"), **_POINT, **_ADD),
    _p("light", "range", "number", 10.0, "Falloff 1 / (1 + (d / range)^2)",
       low=0, low_open=True, high=MAX_COORDINATE, light_types=("point", "spot"), **_ADD),
    _p("light", "inner_angle", "number", 0.0,
       "The spot's half-angle of full intensity in degrees, below outer_angle",
       low=0, high=90, high_open=True, unit="degrees", light_types=("spot",), **_ADD),
    _p("light", "outer_angle", "number", 45.0,
       "The spot's cone: its half-angle in degrees, no light beyond it",
       low=0, high=90, low_open=True, unit="degrees", light_types=("spot",), **_ADD),
    _p("light", "color", "color", (1.0, 1.0, 1.0), "The light's color", low=0, **_KEY),
    _p("light", "intensity", "number", 1.0, "Multiplies the color", low=0, **_ADD),
    _p("light", "shadows", "boolean", False,
       "Objects between the light and a surface shadow it (a shadow map; switches when "
       "keyed)", **_KEY),
    # materials
    _p("material", "color", "color", (1.0, 1.0, 1.0), "The material's color", low=0,
       **_KEY),
    _p("material", "diffuse", "number", 0.8, "The lecture's reflectivity (above 1 warns)",
       low=0, warn_above=1, warn_text=_REFLECTIVITY, **_ADD),
    _p("material", "specular", "number", 0.5,
       "The second reflectivity, for highlights (above 1 warns)", low=0, warn_above=1,
       warn_text=_REFLECTIVITY, **_ADD),
    _p("material", "shininess", "number", 8.0, "The highlight exponent n", low=0, **_ADD),
    _p("material", "shading", "choice", None,
       "Overrides render.shading; null: render.shading (switches when keyed)",
       choices=SHADINGS, nullable=True, **_KEY),
    _p("material", "emission", "color", (0.0, 0.0, 0.0),
       "Light the surface gives off itself, unlit and unshadowed", low=0, **_KEY),
    _p("material", "emission_strength", "number", 1.0, "Multiplies the emission", low=0,
       **_ADD),
    _p("material", "texture", "special", None,
       "An image (PNG or JPEG) multiplying the color: a file, or {file, repeat, offset, "
       "filter, wrap}", in_state=True),
    _p("material", "texture.offset", "uv", (0.0, 0.0),
       "Added to the UVs after repeat: the texel at uv * repeat + offset", definable=False,
       **_ADD),
    _p("material", "texture.repeat", "uv", (1.0, 1.0),
       "How many times the image repeats across the UV square, in u and v",
       definable=False, **_ADD),
    # objects
    _p("object", "mesh", "special", None,
       "A primitive's name, a primitive with parameters, or {file: path}"),
    _p("object", "material", "special", None,
       "A material's name, an inline material, or null (the default material)"),
    _p("object", "position", "vector", (0.0, 0.0, 0.0), "Position", **_POINT, **_ADD),
    _p("object", "rotation", "euler", (0.0, 0.0, 0.0),
       "Euler degrees [x, y, z], applied in rotation_order (xyz: R = Rz Ry Rx)", **_ADD),
    _p("object", "orientation", "quaternion", None,
       "One rotation: {axis: [x, y, z], angle: degrees} or {quaternion: [w, x, y, z]}; "
       "tweens by slerp along the shortest arc", **_KEY),
    _p("object", "rotation_order", "choice", "xyz", "The order of the Euler rotations",
       choices=ROTATION_ORDERS),
    _p("object", "scale", "scale", (1.0, 1.0, 1.0), "Scale: one number or [x, y, z]",
       low=-MAX_SCALE, high=MAX_SCALE, **_ADD),
    _p("object", "parent", "special", None, "Another object's name; null: none"),
    _p("object", "visible", "boolean", True, "Drawn or not (not inherited; switches)",
       **_KEY),
    _p("object", "cast_shadows", "boolean", True,
       "Shadows lights with shadows (not inherited; switches)", **_KEY),
    _p("object", "receive_shadows", "boolean", True,
       "Darkened by shadows (not inherited; switches)", **_KEY),
    _p("object", "smooth", "special", 30.0,
       "true (smooth everywhere), false (nothing), or a crease angle in degrees"),
    _p("object", "morphs", "special", None,
       "Morph targets by name: meshes with the same vertices in the same order"),
    _p("object", "morph", "number", 0.0, "Morph weights by name, e.g. {squash: 0.7}",
       low=-MAX_MORPH_WEIGHT, high=MAX_MORPH_WEIGHT, definable=False, **_ADD),
    _p("object", "aim", "special", None,
       "Turn the object to point at something: {at: NAME or [x, y, z], axis: -z, up: y} "
       "(Blender's Track To) or {along: path, axis, up}; its rotation is then not keyed"),
    # track options
    _p("track", "curve", "choice", "linear",
       "The path through the keys: linear, smooth (never overshoots its keys), step, or "
       "tcb (Kochanek-Bartels)", choices=CURVES),
    _p("track", "pace", "choice", None,
       "uniform: constant speed along the curve from the first key to the last (the "
       "keys' eases are then ignored); null: no pacing", choices=PACES, nullable=True),
    _p("track", "ease", "ease", "linear", "The track's own ease (with pace: uniform)"),
    _p("track", "loop", "choice", "hold",
       "After the last key: hold the value, cycle, or ping-pong", choices=LOOPS),
    _p("track", "clamp", "boolean", False, "Keep eased values inside the range of the two "
                                           "keys"),
    _p("track", "tension", "number", 0.0, "Kochanek-Bartels tension (curve: tcb), usually "
                                          "-1..1"),
    _p("track", "continuity", "number", 0.0, "Kochanek-Bartels continuity (curve: tcb), "
                                             "usually -1..1"),
    _p("track", "bias", "number", 0.0, "Kochanek-Bartels bias (curve: tcb), usually -1..1"),
    _p("track", "handles", "choice", "auto-clamped",
       "curve: bezier: the keys' handle type (a key's own handles, handle_left and "
       "handle_right override it)", choices=HANDLE_TYPES),
    _p("track", "smoothing", "choice", "continuous",
       "curve: bezier: Blender's Auto Handle Smoothing, continuous (Continuous "
       "Acceleration) or none", choices=SMOOTHINGS),
    _p("track", "delay", "time", Fraction(0),
       "The keys play this much later; before, the value the first iteration starts from "
       "holds"),
    _p("track", "iterations", "special", Fraction(1),
       "How many times the keys play (fractions allowed), or infinite"),
    _p("track", "direction", "choice", "normal",
       "normal, reverse, alternate or alternate-reverse (as in CSS animations)",
       choices=DIRECTIONS),
    _p("track", "noise", "special", None,
       "Smooth noise added to every channel: {amplitude, frequency: 1, seed: 0, "
       "octaves: 1}"),
)

OWNERS = ("output", "render", "render.shadows", "camera", "light", "material", "object",
          "track")
_BY_KEY = {(p.owner, p.name): p for p in PROPERTIES}
assert len(_BY_KEY) == len(PROPERTIES), "a property is written twice"


def get(owner: str, name: str) -> Property:
    """The property `name` of `owner`; KeyError if there is none."""
    return _BY_KEY[(owner, name)]


def of(owner: str) -> tuple[Property, ...]:
    """Every property of `owner`, in the table's order."""
    return tuple(p for p in PROPERTIES if p.owner == owner)


def keys(owner: str) -> tuple[str, ...]:
    """The keys a definition of `owner` may write (without `tracks`)."""
    return tuple(p.name for p in PROPERTIES if p.owner == owner and p.definable)


def keyable(owner: str, light_type: str | None = None) -> tuple[str, ...]:
    """The keyable properties of `owner` (of a light of `light_type`, if given)."""
    return tuple(p.name for p in PROPERTIES if p.owner == owner and p.keyable
                 and (light_type is None or p.has_light_type(light_type)))


def not_keyable(owner: str) -> tuple[str, ...]:
    """The keys a definition of `owner` writes that key frames cannot key."""
    return tuple(p.name for p in PROPERTIES if p.owner == owner and p.definable
                 and not p.keyable)


def additive(owner: str) -> tuple[str, ...]:
    """The properties of `owner` that `{by: delta}` may key."""
    return tuple(p.name for p in PROPERTIES if p.owner == owner and p.additive)


def light_only(light_type: str) -> tuple[str, ...]:
    """The light properties a light of `light_type` lacks (another type has them)."""
    return tuple(p.name for p in of("light") if not p.has_light_type(light_type))


def light_types_with(name: str) -> tuple[str, ...]:
    """The light types that have property `name`."""
    prop = get("light", name)
    return prop.light_types if prop.light_types is not None else LIGHT_TYPES


def state_fields(owner: str) -> tuple[Property, ...]:
    """What a frame state's light or material holds: its keyable values (a light's
    type too), in the table's order."""
    return tuple(p for p in of(owner) if p.keyable or p.in_state
                 or (owner == "light" and p.name == "type"))


def record(name: str, owner: str, module: str, doc: str, *, first: tuple = (),
           last: tuple = (), required: tuple[str, ...] = (),
           defaults: dict[str, Any] | None = None, only: tuple[Property, ...] | None = None,
           arrays: bool = False) -> type:
    """A frozen dataclass named `name` (of module `module`, so it pickles) with a field
    per definable property of `owner` (or per property of `only`), in the table's order,
    each defaulting to the property's default: a property added to the table is a field
    of every record built from it. `first` / `last`: (name, type[, field]) before and
    after them; `required`: fields without a default; `defaults`: other defaults (a
    value or a dataclasses.field); `arrays`: tuple defaults become float64 arrays."""
    fields: list[tuple] = list(first)
    props = only if only is not None else tuple(p for p in of(owner) if p.definable)
    for prop in props:
        if prop.name in required:
            fields.append((prop.field, Any))
            continue
        default = (defaults or {}).get(prop.name, prop.default)
        if isinstance(default, type(field())):
            fields.append((prop.field, Any, default))
        elif arrays and isinstance(default, tuple):
            import numpy as np

            fields.append((prop.field, Any, field(
                default_factory=lambda d=default: np.array(d, dtype=np.float64))))
        else:
            fields.append((prop.field, Any, field(default=default)))
    fields.extend(last)
    cls = make_dataclass(name, fields, frozen=True,
                         namespace={"__module__": module, "__doc__": doc})
    cls.__qualname__ = name
    return cls
