"""A JSON Schema (draft 2020-12) of the storyboard format, version 1.

`animator schema` prints it; `docs/storyboard.schema.json` is the same text,
committed, so editors can validate and complete storyboards with the
yaml-language-server modeline on a storyboard's first line:

    # yaml-language-server: $schema=../docs/storyboard.schema.json

(the path is relative to the storyboard's file). The schema says what the contract
(STORYBOARD.md) says: every key, its default, the enums, and a description. It is
deliberately no stricter than `animator validate`: whatever animator accepts, the
schema accepts. A few rules need the whole file (names used before they are defined,
key frames in time order, a parent or aim cycle, a light keyed with a property of the
other type, stagger only on groups, Bezier handles only on curve: bezier tracks) and
only `animator validate` checks them.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from fractions import Fraction
from typing import Any

from animator import properties
from animator.properties import (
    AIM_AXES, HANDLE_TYPES, LIGHT_TYPES, MORPH_RESERVED, NAME_PATTERN, RESERVED, SHADINGS,
    STAGGER_FROM, TIME_DIGITS, TIME_PATTERN, TIME_PATTERN_NONNEGATIVE, Property,
)

SCHEMA_URI = "https://json-schema.org/draft/2020-12/schema"
# YAML 1.1's booleans, which animator reads as booleans (editors read YAML 1.2)
YAML11_BOOLEANS = [w for word in ("yes", "no", "on", "off")
                   for w in (word, word.capitalize(), word.upper())]


def _ref(name: str) -> dict:
    return {"$ref": f"#/$defs/{name}"}


def _number(description: str, default: Any = None, *, minimum: float | None = None,
            maximum: float | None = None, exclusive_minimum: float | None = None,
            exclusive_maximum: float | None = None) -> dict:
    schema: dict[str, Any] = {"type": "number", "description": description}
    if minimum is not None:
        schema["minimum"] = minimum
    if maximum is not None:
        schema["maximum"] = maximum
    if exclusive_minimum is not None:
        schema["exclusiveMinimum"] = exclusive_minimum
    if exclusive_maximum is not None:
        schema["exclusiveMaximum"] = exclusive_maximum
    if default is not None:
        schema["default"] = default
    return schema


def _with(schema: dict, description: str, default: Any = None) -> dict:
    """A $ref (or any schema) with its own description and default."""
    out = dict(schema)
    out["description"] = description
    if default is not None:
        out["default"] = default
    return out


def _enum(values: list[str], description: str, default: str | None = None) -> dict:
    schema: dict[str, Any] = {"enum": list(values), "description": description}
    if default is not None:
        schema["default"] = default
    return schema


def _mapping(properties: dict, description: str, *, required: list[str] | None = None,
             nullable: bool = False) -> dict:
    schema: dict[str, Any] = {"type": "object", "description": description,
                              "properties": properties, "additionalProperties": False}
    if required:
        schema["required"] = required
    if nullable:
        return {"description": description, "anyOf": [{"type": "null"}, schema]}
    return schema


def _names(value: dict, description: str) -> dict:
    """A section mapping names to definitions (empty or null: none)."""
    return {
        "description": description,
        "anyOf": [
            {"type": "null"},
            {"type": "object",
             "propertyNames": {"pattern": NAME_PATTERN, "not": {"enum": list(RESERVED)}},
             "additionalProperties": value},
        ],
    }


def _tracks(properties: list[str], who: str) -> dict:
    """A `tracks:` mapping: keyable property -> its track options."""
    return {"type": "object", "description": f"Track options per keyable property of {who}",
            "propertyNames": {"enum": properties} if properties else {},
            "additionalProperties": _ref("track")}


# color defaults as the contract writes them
_COLOR_NAMES = {(1.0, 1.0, 1.0): "white", (0.0, 0.0, 0.0): "black"}


def _json_default(prop: Property) -> Any:
    """A property's default as the schema shows it (None: no default shown)."""
    value = prop.default
    if value is None:
        return None
    if prop.kind == "color":
        return _COLOR_NAMES.get(tuple(value), list(value))
    if prop.kind == "scale" and len(set(value)) == 1:
        value = value[0]
    if isinstance(value, tuple):
        return [int(v) if float(v).is_integer() else v for v in value]
    if isinstance(value, Fraction):
        return int(value) if value.denominator == 1 else str(value)
    if isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def _bounded(prop: Property) -> dict:
    schema: dict[str, Any] = {"type": "integer" if prop.kind == "integer" else "number"}
    for bound, open_, closed, opened in ((prop.low, prop.low_open, "minimum", "exclusiveMinimum"),
                                         (prop.high, prop.high_open, "maximum",
                                          "exclusiveMaximum")):
        if bound is not None:
            schema[opened if open_ else closed] = bound
    return schema


def value_schema(prop: Property) -> dict:
    """The schema of a value of `prop` (by its kind in animator.properties)."""
    kind = prop.kind
    if kind in ("number", "integer"):
        return _bounded(prop)
    if kind in ("vector", "euler"):
        return _ref("nonzero_vector" if prop.nonzero else "vector")
    if kind == "direction":
        return _ref("nonzero_vector")
    if kind in ("scale", "color", "boolean", "orientation", "ease", "uv"):
        return _ref(kind)
    if kind == "quaternion":
        return _ref("orientation")
    if kind == "choice":
        return _ref("shading") if prop.choices == SHADINGS else {"enum": list(prop.choices)}
    if kind == "target":
        return {"anyOf": [_ref("vector"), {"type": "string", "pattern": NAME_PATTERN}]}
    raise AssertionError(f"{prop.owner}.{prop.name}: {kind} has a schema of its own")


def property_schema(prop: Property) -> dict:
    """The schema of `prop` in a definition: its value's, with its description and
    default (and null where null means the default)."""
    schema = dict(value_schema(prop))
    if prop.nullable:
        schema = {"anyOf": [schema, {"type": "null"}]}
    schema["description"] = prop.doc
    default = _json_default(prop)
    if default is not None:
        schema["default"] = default
    return schema


def _definition(owner: str, special: dict[str, dict] | None = None) -> dict[str, dict]:
    """The schemas of the definable properties of `owner` (special ones as given)."""
    special = special or {}
    return {p.name: special[p.name] if p.name in special else property_schema(p)
            for p in properties.of(owner) if p.definable}


def _ease_names() -> list[str]:
    from animator.tweening import easing

    return [n for n in easing.names() if "(" not in n]


def _suffixes() -> list[str]:
    from animator.output.video import SUFFIXES

    return list(SUFFIXES)


def _color_names() -> list[str]:
    from animator.storyboard.css_colors import CSS_COLORS

    return sorted(CSS_COLORS)


def _definitions() -> dict:
    positive = {"type": "number", "exclusiveMinimum": 0}
    count = {"type": "integer", "minimum": 3, "maximum": 1024}
    size3 = {"anyOf": [positive, {"type": "array", "items": positive,
                                  "minItems": 3, "maxItems": 3}]}
    size2 = {"anyOf": [positive, {"type": "array", "items": positive,
                                  "minItems": 2, "maxItems": 2}]}

    def primitive(name: str, params: dict, description: str) -> dict:
        return {"type": "object", "description": description,
                "properties": {name: {"anyOf": [{"type": "null"}, {
                    "type": "object", "properties": params, "additionalProperties": False}]}},
                "required": [name], "additionalProperties": False}

    primitives = {
        "icosphere": ({
            "subdivisions": {"type": "integer", "minimum": 0, "maximum": 8, "default": 3,
                             "description": "20 x 4^subdivisions faces (1280 by default)"},
            "radius": _with(positive, "radius", 1)},
            "a subdivided icosahedron"),
        "uv_sphere": ({
            "radius": _with(positive, "radius", 1),
            "segments": _with(count, "segments around Y", 32),
            "rings": _with(count, "rings from pole to pole (the poles are on +-Y)", 16)},
            "a UV sphere"),
        "box": ({"size": _with(size3, "extents along X, Y and Z; one number: a cube",
                               [1, 1, 1])}, "a box"),
        "cylinder": ({
            "radius": _with(positive, "radius", 0.5),
            "height": _with(positive, "height, from -height/2 to +height/2", 1),
            "sections": _with(count, "sections around Y", 32)}, "a capped cylinder along Y"),
        "cone": ({
            "radius": _with(positive, "radius of the base (at -height/2)", 0.5),
            "height": _with(positive, "height; the apex is at +height/2", 1),
            "sections": _with(count, "sections around Y", 32)}, "a cone along Y"),
        "torus": ({
            "major_radius": _with(positive, "radius of the ring", 1),
            "minor_radius": _with(positive, "radius of the tube", 0.25),
            "major_sections": _with(count, "sections around the ring (animator's)", 32),
            "minor_sections": _with(count, "sections around the tube (animator's)", 32)},
            "a torus, its ring in the XZ plane"),
        "capsule": ({
            "radius": _with(positive, "radius", 0.5),
            "height": _with(positive, "overall height, caps included; at least 2 x radius", 2),
            "sections": _with(count, "sections around Y (animator's)", 32),
            "rings": _with(count, "rings of each hemisphere (animator's)", 8)},
            "a capsule along Y"),
        "plane": ({"size": _with(size2, "[x, z] extents; one number: a square", [10, 10])},
                  "a plane in the XZ plane, facing +Y (two triangles)"),
    }

    material = _definition("material", {"texture": _texture()})

    boolean = {"description": "true or false (YAML 1.1's yes, no, on and off work too)",
               "anyOf": [{"type": "boolean"}, {"enum": YAML11_BOOLEANS}]}

    time_pattern = TIME_PATTERN_NONNEGATIVE
    name_body = NAME_PATTERN.strip("^$")
    duration = rf"{TIME_DIGITS}\s*(?:s|ms|f)?"
    named_time = rf"^\s*{name_body}(\s*[-+]\s*{duration})?\s*$"
    ease_functions = (r"^\s*((in|out|in-out)-(back|elastic)|cubic-bezier|steps|linear|spring)"
                      r"\s*\(.*\)\s*$")
    return {
        "time": {
            "description": "A time: a bare number is seconds; a string may carry a unit: "
                           "1.5s, 500ms, 45f (frames at output.fps). Never negative; exact.",
            "anyOf": [{"type": "number", "minimum": 0},
                      {"type": "string", "pattern": time_pattern}],
        },
        "at": {
            "description": "A key frame's time: a time (1.5s, 500ms, 45f, or a bare number "
                           "of seconds), '+0.5s' (that long after the previous key frame), "
                           "or a key frame's name listed earlier: drop, 'drop + 0.5s', "
                           "'drop - 200ms'",
            "anyOf": [_ref("time"), {"type": "string", "pattern": named_time}],
        },
        "signed_time": {
            "description": "A time that may be negative: -0.3s, 250ms, 6f",
            "anyOf": [{"type": "number"}, {"type": "string", "pattern": TIME_PATTERN}],
        },
        "stagger": {
            "description": "Spread a group's keys (GSAP's stagger): each member's key lands "
                           "at the key frame's time plus its offset. A time is `each` (the "
                           "time between members); or {each | amount, from, seed}",
            "anyOf": [_ref("time"), {
                "type": "object", "additionalProperties": False,
                "properties": {
                    "each": _with(_ref("time"), "The time between neighbouring members"),
                    "amount": _with(_ref("time"), "The whole spread, shared out"),
                    "from": _enum(list(STAGGER_FROM), "Where the stagger starts: start, "
                                  "end, center, edges, or random (by seed)", "start"),
                    "seed": {"type": "integer", "minimum": 0, "default": 0,
                             "description": "The order of from: random"}}}],
        },
        "handle": {
            "description": "A free Bezier handle: [time offset, value offset] from its "
                           "key (the value offset has the property's shape)",
            "type": "array", "minItems": 2, "maxItems": 2,
            "prefixItems": [_ref("signed_time"),
                            {"anyOf": [{"type": "number"}, {
                                "type": "array", "items": {"type": "number"},
                                "minItems": 3, "maxItems": 3}]}],
        },
        "aim": {
            "description": properties.get("object", "aim").doc,
            "type": "object", "additionalProperties": False,
            "properties": {
                "at": {"description": "An object's name (its world position, every frame) "
                                      "or a point",
                       "anyOf": [{"type": "string", "pattern": NAME_PATTERN}, _ref("vector")]},
                "along": {"const": "path",
                          "description": "Point along the way the object moves (held where "
                                         "it stops)"},
                "axis": _enum(list(AIM_AXES), "The local axis that points", "-z"),
                "up": _enum(list(AIM_AXES), "The local axis kept as near world +Y as it can "
                                            "be", "y"),
            },
            "oneOf": [{"required": ["at"]}, {"required": ["along"]}],
        },
        "vector": {"type": "array", "description": "[x, y, z]",
                   "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
        "nonzero_vector": {"type": "array", "description": "[x, y, z], not all zero",
                           "items": {"type": "number"}, "minItems": 3, "maxItems": 3,
                           "not": {"const": [0, 0, 0]}},
        "scale": {"description": "One number (uniform) or [x, y, z]; negative mirrors, "
                                 "0 makes the object vanish",
                  "anyOf": [{"type": "number"}, _ref("vector")]},
        "uv": {"description": "[u, v], or one number for both",
               "anyOf": [{"type": "number"}, {"type": "array", "items": {"type": "number"},
                                              "minItems": 2, "maxItems": 2}]},
        "boolean": boolean,
        "color": {
            "description": 'A color, sRGB as in CSS: "#rrggbb" or "#rgb" (quoted: an '
                           "unquoted # starts a YAML comment), a CSS color name (any case), "
                           "or [r, g, b] with numbers in 0..1",
            "anyOf": [
                {"type": "string", "pattern": "^#([0-9a-fA-F]{3}|[0-9a-fA-F]{6})$"},
                {"enum": _color_names()},
                # the names in other cases: animator ignores case
                {"type": "string", "pattern": "^(?=.*[A-Z])[A-Za-z]+$"},
                {"type": "array", "items": {"type": "number", "minimum": 0, "maximum": 1},
                 "minItems": 3, "maxItems": 3},
            ],
        },
        "ease": {
            "description": "An ease: Penner's in-/out-/in-out- + sine, quad, cubic, quart, "
                           "quint, expo, circ, back, elastic, bounce; linear, hold, the CSS "
                           "keywords and functions cubic-bezier(x1, y1, x2, y2), steps(n, "
                           "jump-*), linear(...), and spring(mass, stiffness, damping, "
                           "velocity). It shapes the motion arriving at its key.",
            "anyOf": [{"enum": _ease_names()},
                      {"type": "string", "pattern": ease_functions}],
        },
        "shading": _enum(SHADINGS, "How faces are drawn"),
        "orientation": {
            "description": "One rotation: {axis: [x, y, z], angle: degrees} or "
                           "{quaternion: [w, x, y, z]} (normalised); tweens by slerp along "
                           "the shortest arc",
            "anyOf": [
                {"type": "object", "properties": {
                    "axis": _ref("nonzero_vector"),
                    "angle": {"type": "number", "description": "degrees"}},
                 "required": ["axis", "angle"], "additionalProperties": False},
                {"type": "object", "properties": {
                    "quaternion": {"type": "array", "items": {"type": "number"},
                                   "minItems": 4, "maxItems": 4,
                                   "not": {"const": [0, 0, 0, 0]},
                                   "description": "[w, x, y, z], not zero"}},
                 "required": ["quaternion"], "additionalProperties": False},
            ],
        },
        "mesh": {
            "description": "A primitive's name, a primitive with parameters, "
                           "{file: path} (OBJ, STL, PLY, OFF, glTF/GLB; relative to the "
                           "storyboard's folder and inside it), or none (an empty: a "
                           "transform with nothing to draw)",
            "anyOf": [
                {"enum": list(primitives) + ["none"]},
                *[primitive(name, params, text) for name, (params, text) in primitives.items()],
                {"type": "object", "properties": {"file": {
                    "type": "string", "minLength": 1,
                    "description": "a mesh file (.obj, .stl, .ply, .off, .gltf, .glb), "
                                   "relative to the storyboard's folder"}},
                 "required": ["file"], "additionalProperties": False},
            ],
        },
        "material": _mapping(material, "A material written inline in an object (key "
                                       "frames cannot name it, so it has no tracks)",
                             nullable=True),
        "named_material": _mapping(
            {**material, "tracks": _tracks(list(properties.keyable("material")),
                                           "the material")},
            "A material; several objects may share it, and keying it changes all of them",
            nullable=True),
        "track": _mapping({
            **_definition("track", {
                "delay": _with(_ref("time"), properties.get("track", "delay").doc, 0),
                "iterations": {"description": properties.get("track", "iterations").doc,
                               "default": 1,
                               "anyOf": [{"type": "number", "exclusiveMinimum": 0,
                                          "maximum": properties.MAX_ITERATIONS},
                                         {"const": "infinite"}]},
                "noise": {"description": properties.get("track", "noise").doc,
                          "type": "object", "additionalProperties": False,
                          "required": ["amplitude"],
                          "properties": {
                              "amplitude": {"description": "How far the noise moves each "
                                                           "channel (one number, or one "
                                                           "per channel)",
                                            "anyOf": [{"type": "number", "minimum": 0},
                                                      {"type": "array", "minItems": 3,
                                                       "maxItems": 3, "items": {
                                                           "type": "number", "minimum": 0}}]},
                              "frequency": {"type": "number", "exclusiveMinimum": 0,
                                            "maximum": properties.MAX_NOISE_FREQUENCY,
                                            "default": 1,
                                            "description": "Lattice points per second"},
                              "seed": {"type": "integer", "minimum": 0, "default": 0,
                                       "description": "The same seed gives the same noise"},
                              "octaves": {"type": "integer", "minimum": 1, "maximum": 8,
                                          "default": 1,
                                          "description": "Layers, each twice as fast and "
                                                         "half as strong"}}},
            }),
        }, "Options of one property's track", nullable=True),
    }


def _texture() -> dict:
    """A material's texture: a file, or the mapping of how it is laid on."""
    doc = properties.get("material", "texture").doc
    file = {"type": "string", "minLength": 1,
            "description": "a PNG or JPEG file, relative to the storyboard's folder"}
    return {"description": doc, "anyOf": [file, {"type": "null"}, {
        "type": "object", "required": ["file"], "additionalProperties": False,
        "properties": {
            "file": file,
            "repeat": property_schema(properties.get("material", "texture.repeat")),
            "offset": property_schema(properties.get("material", "texture.offset")),
            "filter": _enum(properties.TEXTURE_FILTERS, "nearest, bilinear, or trilinear "
                            "(mip-mapped)", "trilinear"),
            "wrap": _enum(properties.TEXTURE_WRAPS, "How UVs outside 0..1 repeat",
                          "repeat"),
        }}]}


def _audio() -> dict:
    doc = properties.get("output", "audio").doc
    file = {"type": "string", "minLength": 1,
            "description": "a sound file ffmpeg decodes (WAV, FLAC, MP3, Ogg, ...), "
                           "relative to the storyboard's folder"}
    return {"description": doc, "anyOf": [file, {"type": "null"}, {
        "type": "object", "required": ["file"], "additionalProperties": False,
        "properties": {
            "file": file,
            "offset": {"description": "The audio's time at frame 0 (negative: silence "
                                      "first)", "default": 0,
                       "anyOf": [{"type": "number"},
                                 {"type": "string", "pattern": properties.TIME_PATTERN}]},
            "volume": {"type": "number", "minimum": 0, "default": 1,
                       "description": "A linear gain"},
        }}]}


def _motion_blur() -> dict:
    return {"description": properties.get("render", "motion_blur").doc,
            "anyOf": [{"type": "null"}, {
                "type": "object", "additionalProperties": False,
                "properties": {
                    "samples": {"type": "integer", "minimum": 1, "maximum": 64,
                                "default": 1, "description": "Renders per frame (1: off)"},
                    "shutter": {"type": "number", "minimum": 0, "maximum": 2,
                                "default": 0.5,
                                "description": "The time the shutter is open, in frame "
                                               "intervals, centred on the frame's time"},
                }}]}


def _background() -> dict:
    prop = properties.get("output", "background")
    return {"description": prop.doc, "default": "black",
            "anyOf": [_ref("color"), {"const": properties.TRANSPARENT}]}


def _keyed(schema: dict) -> dict:
    """A keyed value, or the {value | by, ease, handles, handle_left, handle_right}
    wrapper around it."""
    extras = {"ease": _ref("ease"),
              "handles": _enum(list(HANDLE_TYPES), "This key's Bezier handle type "
                                                   "(curve: bezier)"),
              "handle_left": _with(_ref("handle"), "A free left handle (time offset <= 0)"),
              "handle_right": _with(_ref("handle"), "A free right handle (time offset >= 0)")}
    by = {"description": "Added to the property's value at its previous key",
          "anyOf": [{"type": "number"}, _ref("vector")]}
    return {"anyOf": [schema, {
        "type": "object", "description": "the value with its own ease (and handles)",
        "properties": {"value": schema, **extras},
        "required": ["value"], "additionalProperties": False}, {
        "type": "object", "description": "{by: delta}: the previous key's value plus delta",
        "properties": {"by": by, **extras},
        "required": ["by"], "additionalProperties": False}]}


_OWNER_NOUNS = {"object": "objects", "light": "lights", "material": "materials",
                "camera": "the camera"}


def _keyed_on(name: str) -> str:
    """Who has keyable property `name`: 'objects, point lights, the camera'."""
    who = []
    for owner, noun in _OWNER_NOUNS.items():
        try:
            prop = properties.get(owner, name)
        except KeyError:
            continue
        if not prop.keyable:
            continue
        if owner == "light" and prop.light_types is not None:
            noun = " and ".join(f"{t} lights" for t in prop.light_types)
        who.append(noun)
    return ", ".join(who)


def _keyframe() -> dict:
    keyable: dict[str, tuple[dict, str]] = {}
    for prop in properties.PROPERTIES:
        if not prop.keyable or prop.name in keyable:
            continue
        if prop.name == "morph":
            schema = {"type": "object",
                      "propertyNames": {"pattern": NAME_PATTERN,
                                        "not": {"enum": list(MORPH_RESERVED)}},
                      "additionalProperties": _keyed({"type": "number"})}
            keyable["morph"] = (schema, "objects: morph weights by name, e.g. {squash: 0.7}")
            continue
        keyable[prop.name] = (value_schema(prop), _keyed_on(prop.name))
    texture = {"type": "object", "additionalProperties": False,
               "properties": {
                   "ease": _ref("ease"),
                   **{p.name.partition(".")[2]: _keyed(value_schema(p))
                      for p in properties.of("material") if p.name.startswith("texture.")}}}
    keyable["texture"] = (texture, "materials: texture.offset and texture.repeat, e.g. "
                                   "{offset: [0.5, 0]}")
    entries: dict[str, Any] = {
        "ease": _with(_ref("ease"), "The ease of everything keyed in this entity here"),
        "stagger": _with(_ref("stagger"), "A group only: spread its members' keys"),
    }
    for name, (schema, who) in keyable.items():
        keyed = _keyed(schema) if name != "texture" else dict(schema)
        keyed["description"] = f"Keyable on {who}" if name != "texture" else who
        entries[name] = keyed
    entity = {"type": "object",
              "description": "An object, light, material or camera: the values its "
                             "properties take at this time",
              "properties": entries, "additionalProperties": False}
    return {
        "type": "object",
        "description": "A key frame: its time, and the values properties take then. A "
                       "property not written here is not keyed here: it tweens through.",
        "properties": {
            "at": _with(_ref("at"), "The key frame's time"),
            "name": {"type": "string", "pattern": NAME_PATTERN,
                     "not": {"enum": list(RESERVED)},
                     "description": "A name later key frames' at may use (unique among "
                                    "key frames)"},
            "label": {"type": ["string", "number", "boolean", "null"],
                      "description": "The caption on the storyboard sheet"},
            "cut_to": {"type": "string", "pattern": NAME_PATTERN,
                       "description": "The camera live from this key frame's time on (a "
                                      "cut): camera, or one of cameras:"},
            "ease": _with(_ref("ease"), "The default ease of everything keyed here "
                                        "(shaping the motion arriving here)", "linear"),
        },
        "required": ["at"],
        "propertyNames": {"pattern": NAME_PATTERN},
        "additionalProperties": entity,
    }


def _light() -> dict:
    """A light: its properties, and for each type the ones it lacks refused."""
    light_properties = {**_definition("light"),
                        "tracks": _tracks(list(properties.keyable("light")), "the light")}
    default_type = properties.get("light", "type").default
    rules = []
    for kind in LIGHT_TYPES:
        lacks = list(properties.light_only(kind))
        if not lacks:
            continue
        test: dict[str, Any] = {"properties": {"type": {"const": kind}}}
        if kind != default_type:
            test["required"] = ["type"]
        rules.append({"if": test, "then": {"properties": {
            **{name: False for name in lacks},
            "tracks": {"propertyNames": {"not": {"enum": lacks}}}}}})
    return {
        "description": "A light; with no lights, one white directional light "
                       "('default-light') travels along [1, -1, -1]",
        "anyOf": [{"type": "null"}, {
            "type": "object", "properties": light_properties, "additionalProperties": False,
            "allOf": rules,
        }],
    }


def schema() -> dict:
    """The JSON Schema of the storyboard format, as a dict."""
    size = properties.get("output", "size")
    output = _mapping(_definition("output", {
        "size": {"type": "array", "description": size.doc, "default": list(size.default),
                 "items": {"type": "integer", "minimum": 1, "maximum": properties.MAX_SIZE},
                 "minItems": 2, "maxItems": 2},
        "fps": {"description": properties.get("output", "fps").doc,
                "default": 30,
                "anyOf": [{"type": "number", "minimum": float(properties.MIN_FPS),
                           "maximum": properties.MAX_FPS},
                          {"type": "string",
                           "pattern": r"^\s*(\d+\s*/\s*\d+|\+?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?)"
                                      r"\s*$"}]},
        "duration": _with(_ref("time"), properties.get("output", "duration").doc),
        "background": _background(),
        "audio": _audio(),
        "file": {"type": "string",
                 "description": properties.get("output", "file").doc + ": " + ", ".join(
                     s or "none for a folder of PNG frames" for s in _suffixes()),
                 "minLength": 1, "pattern": r"^(?![/\\~])(?![A-Za-z]:)(?!.*(^|[/\\])\.\.([/\\]|$))"
                                            r".*[^/\\]$"},
    }), "The video: size, frame rate, duration, looping, background, file, quality",
        nullable=True)
    shadows = properties.get("render", "shadows")
    render = _mapping(_definition("render", {
        "shadows": _mapping(_definition("render.shadows"), shadows.doc),
        "motion_blur": _motion_blur(),
    }), "How frames are drawn", nullable=True)
    camera = _mapping({**_definition("camera"),
                       "tracks": _tracks(list(properties.keyable("camera")), "the camera")},
                      "The camera named camera, live at 0 s", nullable=True)
    named_camera = _mapping({**_definition("camera"),
                             "tracks": _tracks(list(properties.keyable("camera")),
                                               "the camera")},
                            "A camera: the keys of camera; keyed under its own name, live "
                            "from a key frame's cut_to", nullable=True)
    groups = {"description": "Groups by name: lists of objects, lights or materials (of one "
                             "kind), keyed together; with stagger, one after another",
              "anyOf": [{"type": "null"}, {
                  "type": "object",
                  "propertyNames": {"pattern": NAME_PATTERN, "not": {"enum": list(RESERVED)}},
                  "additionalProperties": {"type": "array", "minItems": 1, "items": {
                      "type": "string", "pattern": NAME_PATTERN}}}]}
    morph_tracks = "|".join(p for p in properties.keyable("object") if p != "morph")
    obj = {
        "type": "object",
        "description": "An object: a mesh with a material, placed by parent x T x R x S",
        "properties": {
            **_definition("object", {
                "mesh": _ref("mesh"),
                "material": {"description": properties.get("object", "material").doc,
                             "anyOf": [{"type": "string", "pattern": NAME_PATTERN},
                                       _ref("material")]},
                "orientation": _ref("orientation"),
                "aim": _ref("aim"),
                "parent": {"type": ["string", "null"], "pattern": NAME_PATTERN,
                           "description": properties.get("object", "parent").doc},
                "smooth": {"description": properties.get("object", "smooth").doc +
                           ": which faces share vertex normals", "default": 30,
                           "anyOf": [_ref("boolean"),
                                     {"type": "number", "minimum": 0, "maximum": 180}]},
                "morphs": {"type": "object",
                           "description": properties.get("object", "morphs").doc,
                           "propertyNames": {"pattern": NAME_PATTERN,
                                             "not": {"enum": list(MORPH_RESERVED)}},
                           "additionalProperties": {
                               "type": "object", "properties": {"file": {"type": "string"}},
                               "required": ["file"], "additionalProperties": False}},
            }),
            "tracks": {"type": "object", "description": "Track options per property",
                       "propertyNames": {"pattern": rf"^({morph_tracks}|"
                                                    r"morph\.[A-Za-z][A-Za-z0-9_-]*)$"},
                       "additionalProperties": _ref("track")},
        },
        "required": ["mesh"],
        "additionalProperties": False,
        "not": {"required": ["rotation", "orientation"]},
    }
    return {
        "$schema": SCHEMA_URI,
        "title": "animator storyboard, format version 1",
        "description": "A scene (camera, lights, materials, objects) and the key frames "
                       "that animate it. Generated by `animator schema`; the format is "
                       "described in docs/storyboard.md.",
        "type": ["object", "null"],
        "properties": {
            "version": {"const": 1, "description": "The format version (optional): 1"},
            "title": {"type": ["string", "number", "boolean", "null"],
                      "description": "Shown on the storyboard sheet"},
            "output": output,
            "render": render,
            "camera": camera,
            "cameras": _names(named_camera, "More cameras by name (cut to them with a key "
                                            "frame's cut_to)"),
            "lights": _names(_light(), "Lights by name"),
            "materials": _names(_ref("named_material"), "Materials by name"),
            "objects": _names(obj, "Objects by name"),
            "groups": groups,
            "keyframes": {"description": "The key frames, in time order",
                          "anyOf": [{"type": "null"},
                                    {"type": "array", "items": _keyframe()}]},
        },
        "additionalProperties": False,
        "$defs": _definitions(),
    }


def schema_text() -> str:
    """The schema as `animator schema` prints it (and docs/storyboard.schema.json holds)."""
    return json.dumps(schema(), indent=2, ensure_ascii=False) + "\n"


def write_schema(out: str | os.PathLike) -> Path:
    """Write the schema to `out` (the file appears only when complete)."""
    from animator.output.files import atomic_write

    return atomic_write(out, lambda temp: temp.write_text(schema_text(), encoding="utf-8"))
