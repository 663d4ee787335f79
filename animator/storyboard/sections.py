"""The scene-wide sections: output, render, camera, lights and materials."""
from __future__ import annotations

from fractions import Fraction

from animator import properties
from animator.errors import Location
from animator.properties import LIGHT_TYPES, MAX_SIZE
from animator.storyboard import units
from animator.storyboard.context import Context
from animator.storyboard import media
from animator.storyboard.eases import ease as read_ease
from animator.storyboard.model import (
    Camera, Light, Material, Output, RenderSettings, ShadowSettings, TrackOptions,
)
from animator.storyboard.names import one_of, suggestion
from animator.storyboard.paths import check_output_file
from animator.storyboard.reader import check_keys, mapping
from animator.storyboard.units import fail, is_null, written_null
from animator.storyboard.values import look_at, read_value  # noqa: F401 (look_at re-exported)
from animator.storyboard.yaml_source import Map, Node, Scalar, Seq, render

OUTPUT_KEYS = properties.keys("output")
RENDER_KEYS = properties.keys("render")
SHADOW_KEYS = properties.keys("render.shadows")
CAMERA_KEYS = properties.keys("camera")
LIGHT_KEYS = properties.keys("light")
MATERIAL_KEYS = properties.keys("material")
CAMERA_TRACKS = properties.keyable("camera")
TRACK_KEYS = properties.keys("track")


def _value(node: Map, key: str, what: str) -> Node | None:
    """The value of `key`, or None when absent; written-but-empty is an error."""
    if key not in node:
        return None
    value = node.get(key)
    if is_null(value):
        raise fail(value, f"{what} has no value; write one or leave the key out")
    return value


# ---------------------------------------------------------------- output

def read_output(node: Node | None, ctx: Context) -> tuple[Output, Node | None]:
    """Output without its duration (which needs the key frames), and the duration node."""
    out = mapping(node, "output", loc=where(node, ctx), example="{size: [640, 480]}")
    check_keys(out, "output", OUTPUT_KEYS)
    fields: dict = {}
    if (v := _value(out, "size", "output.size")) is not None:
        fields["size"] = frame_size(v)
    if (v := _value(out, "fps", "output.fps")) is not None:
        fields["fps"] = ctx.fps = units.fps(v)
    if (v := _value(out, "loop", "output.loop")) is not None:
        fields["loop"] = units.boolean(v, "output.loop")
    if "background" in out:
        fields["background"] = media.read_background(out.get("background"))
    if (v := _value(out, "file", "output.file")) is not None:
        text = units.string(v, "output.file")
        problem = check_output_file(text)
        if problem:
            raise fail(v, problem)
        fields["file"] = text
    if (v := _value(out, "quality", "output.quality")) is not None:
        fields["quality"] = read_value(properties.get("output", "quality"), v, "output.quality")
    if (v := _value(out, "audio", "output.audio")) is not None:
        fields["audio"] = media.read_audio(v, ctx)
    duration = _value(out, "duration", "output.duration")
    return Output(**fields), duration


def where(node: Node | None, ctx: Context) -> Location:
    """The node's location, or the top of the file for a section not written."""
    return node.loc if node is not None else Location(ctx.file, 1, 1)


def frame_size(node: Node) -> tuple[int, int]:
    message = (f"output.size must be [width, height] with 2 positive integers, "
               f"got {render(node)}")
    if not isinstance(node, Seq) or len(node.items) != 2:
        raise fail(node, message)
    size = []
    for item in node.items:
        if not (isinstance(item, Scalar) and item.kind == "number"
                and isinstance(item.value, Fraction) and item.value.denominator == 1
                and item.value > 0):
            raise fail(item, message)
        if item.value > MAX_SIZE:
            raise fail(item, f"output.size must be at most {MAX_SIZE} x {MAX_SIZE} pixels, "
                             f"got {render(node)}")
        size.append(int(item.value))
    return (size[0], size[1])


def read_duration(node: Node, ctx: Context) -> Fraction:
    return units.time(node, "output.duration", ctx.fps)


# ---------------------------------------------------------------- render

def read_render(node: Node | None, ctx: Context) -> RenderSettings:
    r = mapping(node, "render", loc=where(node, ctx), example="{shading: phong}")
    check_keys(r, "render", RENDER_KEYS)
    fields: dict = {}
    for prop in properties.of("render"):
        what = f"render.{prop.name}"
        if prop.name == "line_color":
            if prop.name in r and not written_null(r.get(prop.name)):
                fields[prop.name] = units.color(r.get(prop.name), what)
        elif prop.name == "shadows":
            if (v := _value(r, prop.name, what)) is not None:
                fields[prop.name] = read_shadow_settings(v)
        elif prop.name == "motion_blur":
            if prop.name in r:
                fields[prop.name] = media.read_motion_blur(r.get(prop.name), ctx)
        elif prop.nullable and prop.name in r and written_null(r.get(prop.name)):
            fields[prop.name] = None
        elif (v := _value(r, prop.name, what)) is not None:
            if prop.name == "antialias":
                what += " (the supersampling factor)"
            fields[prop.name] = read_value(prop, v, what)
    return RenderSettings(**fields)


def read_shadow_settings(node: Node) -> ShadowSettings:
    """render.shadows: {map_size, softness}."""
    what = "render.shadows"
    section = mapping(node, what, example="{map_size: 2048, softness: 1}")
    check_keys(section, what, SHADOW_KEYS)
    fields: dict = {}
    for prop in properties.of("render.shadows"):
        if (v := _value(section, prop.name, f"{what}.{prop.name}")) is not None:
            fields[prop.name] = read_value(prop, v, f"{what}.{prop.name}")
    return ShadowSettings(**fields)


# ---------------------------------------------------------------- camera

def camera_value(prop: str, node: Node, what: str, ctx: Context | None = None):
    """One camera property's value (used by the definition and by key frames)."""
    return read_value(properties.get("camera", prop), node, what, ctx)


def read_camera(node: Node | None, ctx: Context, name: str = "camera",
                loc: Location | None = None) -> Camera:
    """The top-level camera (`name` "camera") or one of `cameras:` (messages name it)."""
    label = "camera" if name == "camera" else f"camera '{name}'"
    cam = mapping(node, label, loc=loc or where(node, ctx),
                  example="{position: [0, 0, 5], look_at: [0, 0, 0]}")
    check_keys(cam, label, CAMERA_KEYS + ("tracks",))
    fields: dict = {}
    for prop in CAMERA_KEYS:
        what = f"{label} up" if prop == "up" else f"{name}.{prop}"
        if (v := _value(cam, prop, f"{name}.{prop}")) is not None:
            fields[prop] = camera_value(prop, v, what, ctx)
    if "tracks" in cam:
        fields["tracks"] = read_tracks(
            cam.get("tracks"), f"{label} tracks", f"the {label}" if name == "camera" else label,
            CAMERA_TRACKS, cam.key_loc("tracks"), ctx,
            problem=lambda p: _not_keyable(p, ("projection",)), owner_kind="camera")
    camera = Camera(**fields)
    if camera.far <= camera.near:
        culprit = cam.get("far") or cam.get("near")
        raise fail(culprit or cam.loc, f"{name}.far must be greater than {name}.near "
                                     f"({camera.near:g}), got {camera.far:g}")
    if isinstance(camera.look_at, tuple) and camera.look_at == camera.position:
        ctx.warn(cam.loc, f"the {label} is at the point it looks at "
                          f"{list(camera.position)}; it has no view direction")
    return camera


def read_cameras(node: Node | None, ctx: Context) -> dict[str, Camera]:
    """`cameras:`: more cameras by name, each with the keys of `camera`."""
    section = mapping(node, "cameras", loc=where(node, ctx),
                      example="{closeup: {position: [2, 1, 3], look_at: ball}}")
    return {name: read_camera(entry.value, ctx, name, entry.key_loc)
            for name, entry in section.entries.items()}


# ---------------------------------------------------------------- lights

def light_value(prop: str, node: Node, what: str):
    return read_value(properties.get("light", prop), node, what)


def wrong_light_key(kind: str, prop: str, name: str) -> str | None:
    """Why `prop` does not belong to a light of type `kind`, or None."""
    if prop not in properties.keys("light") or properties.get("light", prop).has_light_type(kind):
        return None
    types = properties.light_types_with(prop)
    if prop == "direction" and kind == "point":
        return (f"light '{name}' is a point light, so it has no direction (it shines "
                f"every way); direction is for {_lights_of(types)}")
    return (f"light '{name}' is {_light_noun(kind)}, so it has no {prop}; {prop} is for "
            f"{_lights_of(types)}")


def _light_noun(kind: str) -> str:
    return {"directional": "directional", "point": "a point light"}.get(kind, f"a {kind} light")


def _lights_of(types: tuple[str, ...]) -> str:
    """'point lights (type: point)', 'directional and spot lights (type: directional or
    spot)'."""
    if types == ("directional",):
        return "directional lights"
    return (f"{' and '.join(types)} lights (type: {' or '.join(types)})")


def read_light(name: str, node: Node | None, ctx: Context, loc) -> Light:
    what = f"light '{name}'"
    light = mapping(node, what, loc=loc, example="{type: directional, direction: [1, -1, -1]}")
    check_keys(light, what, LIGHT_KEYS + ("tracks",))
    kind = "directional"
    if (v := _value(light, "type", f"{what} type")) is not None:
        kind = units.choice(v, f"{what} type", LIGHT_TYPES)
    fields: dict = {"type": kind}
    if "tracks" in light:
        keyable = properties.keyable("light", kind)
        fields["tracks"] = read_tracks(
            light.get("tracks"), f"{what} tracks", f"light '{name}'", keyable,
            light.key_loc("tracks"), ctx,
            problem=lambda p: wrong_light_key(kind, p, name) or _not_keyable(
                p, properties.not_keyable("light")), owner_kind="light")
    for prop in LIGHT_KEYS:
        if prop == "type":
            continue
        if prop not in light:
            continue
        problem = wrong_light_key(kind, prop, name)
        if problem:
            raise fail(light.key_loc(prop), problem)
        v = light.get(prop) if prop == "color" else _value(light, prop, f"{what} {prop}")
        fields[prop] = light_value(prop, v, f"{what} {prop}")
    result = Light(name=name, **fields)
    if kind == "spot" and not result.outer_angle > result.inner_angle:
        culprit = "outer_angle" if "outer_angle" in light else "inner_angle"
        raise fail(light.get(culprit), cone_problem(what, result.inner_angle,
                                                    result.outer_angle))
    return result


def cone_problem(what: str, inner: float, outer: float) -> str:
    """The message for a spot whose outer_angle is not above its inner_angle."""
    return (f"{what} outer_angle ({outer:g}) must be above its inner_angle ({inner:g}): the "
            "light fades from full at inner_angle to nothing at outer_angle")


def read_lights(node: Node | None, ctx: Context) -> dict[str, Light]:
    section = mapping(node, "lights", loc=where(node, ctx),
                      example="{sun: {type: directional, direction: [1, -1, -1]}}")
    lights = {name: read_light(name, entry.value, ctx, entry.key_loc)
              for name, entry in section.entries.items()}
    if not lights:
        lights["default-light"] = Light(name="default-light")
    return lights


# ---------------------------------------------------------------- materials

def material_value(prop: str, node: Node, what: str, ctx: Context | None = None):
    return read_value(properties.get("material", prop), node, what, ctx)


def read_material(name: str, node: Node | None, ctx: Context, loc, what: str,
                  keyable: bool = True) -> Material:
    """A material; `keyable` is False for an object's inline material, which key
    frames cannot name, so it has no tracks."""
    mat = mapping(node, what, loc=loc, example="{color: tomato, shininess: 16}")
    special = {} if keyable else {"tracks": (
        f"{what} is written inline, so key frames cannot name it and it has no tracks; "
        "define it under materials to key it")}
    check_keys(mat, what, MATERIAL_KEYS + (("tracks",) if keyable else ()), special)
    fields: dict = {}
    if "tracks" in mat:
        fields["tracks"] = read_tracks(mat.get("tracks"), f"{what} tracks",
                                       f"material '{name}'", properties.keyable("material"),
                                       mat.key_loc("tracks"), ctx,
                                       problem=lambda p: _not_keyable(p, ("texture",)),
                                       owner_kind="material")
    for prop in MATERIAL_KEYS:
        if prop not in mat:
            continue
        if prop == "texture":
            node = mat.get(prop)
            fields[prop] = (None if written_null(node) else
                            media.read_texture(_value(mat, prop, f"{what} texture"), what, ctx))
        elif properties.get("material", prop).kind == "color":
            fields[prop] = material_value(prop, mat.get(prop), f"{what} {prop}", ctx)
        elif properties.get("material", prop).nullable and is_null(mat.get(prop)):
            fields[prop] = None  # explicitly: use render.shading
        elif (v := _value(mat, prop, f"{what} {prop}")) is not None:
            fields[prop] = material_value(prop, v, f"{what} {prop}", ctx)
    return Material(name=name, **fields)


def read_materials(node: Node | None, ctx: Context) -> dict[str, Material]:
    section = mapping(node, "materials", loc=where(node, ctx),
                      example="{clay: {color: tomato}}")
    return {name: read_material(name, entry.value, ctx, entry.key_loc, f"material '{name}'")
            for name, entry in section.entries.items()}


# ---------------------------------------------------------------- tracks

def read_tracks(node: Node | None, what: str, owner: str, keyable, loc, ctx: Context,
                problem=None, owner_kind: str | None = None) -> dict[str, TrackOptions]:
    """A `tracks:` mapping: keyable property -> its options (curve, pace, loop, ...).

    `owner` names the entity in messages ("light 'sun'"); `problem(prop)` may explain
    why a property does not belong to this entity (a directional light's range);
    `owner_kind` ("object", "light", ...) finds each property's kind, which decides
    whether it takes curve: bezier and noise.
    """
    section = mapping(node, what, loc=loc, example=f"{{{keyable[0]}: {{curve: smooth}}}}")
    tracks = {}
    for prop, entry in section.entries.items():
        if prop not in keyable:
            why = problem(prop) if problem else None
            if why:
                raise fail(entry.key_loc, f"tracks.{prop}: {why}")
            hint = suggestion(prop, keyable) or f"; keyable: {one_of(keyable)}"
            raise fail(entry.key_loc, f"'{prop}' in {what} is not a keyable property of "
                                      f"{owner}{hint}")
        spec = None
        if owner_kind is not None:
            spec = properties.get(owner_kind, "morph" if prop.startswith("morph.") else prop)
        tracks[prop] = track_options(entry.value, f"{what}.{prop}", entry.key_loc, ctx, spec)
    return tracks


def _not_keyable(prop: str, fixed: tuple[str, ...]) -> str | None:
    if prop in fixed:
        if prop == "texture":
            return ("the texture's file cannot be keyed, so it takes no track options; "
                    "texture.offset and texture.repeat can")
        return f"{prop} cannot be keyed, so it takes no track options"
    return None


#: The tween kinds a curve: bezier shapes (per channel), and those noise moves.
BEZIER_KINDS = ("number", "vector", "euler", "color")
NOISE_KINDS = ("number", "vector", "euler", "color", "target")
NOISE_KEYS = ("amplitude", "frequency", "seed", "octaves")
MAX_OCTAVES = 8


def track_options(node: Node | None, what: str, loc: Location, ctx: Context,
                  spec: properties.Property | None = None) -> TrackOptions:
    """One property's track options; `spec` (its entry in animator.properties), when
    given, is checked against curve: bezier and noise."""
    opts = mapping(node, what, loc=loc, example="{curve: smooth}")
    check_keys(opts, what, TRACK_KEYS)
    fields: dict = {"location": loc}
    for key in TRACK_KEYS:
        if key not in opts:
            continue
        prop = properties.get("track", key)
        if prop.nullable and is_null(opts.get(key)):
            fields[key] = None
            continue
        v = _value(opts, key, f"{what} {key}")
        if prop.kind == "ease":
            fields[key] = read_ease(v, f"{what} ease")
        elif key == "delay":
            fields[key] = units.time(v, f"{what} delay", ctx.fps)
        elif key == "iterations":
            fields[key] = _iterations(v, f"{what} iterations")
        elif key == "noise":
            fields[key] = _noise(v, f"{what} noise", spec)
        else:
            fields[key] = read_value(prop, v, f"{what} {key}")
        if key in ("tension", "continuity", "bias") and not -1 <= fields[key] <= 1:
            ctx.warn(v.loc, f"{what} {key} is {v.text}; Kochanek-Bartels parameters "
                            "are usually in -1..1")
    if fields.get("curve", "linear") != "tcb":
        for key in ("tension", "continuity", "bias"):
            if key in opts:
                ctx.warn(opts.key_loc(key), f"{what} {key} only shapes curve: tcb; it is "
                                            "ignored here")
    if fields.get("curve") == "bezier" and spec is not None and \
            spec.tween_kind not in BEZIER_KINDS:
        advice = ("it switches at its keys whatever the curve" if spec.tween_kind ==
                  "discrete" else "use linear, smooth, step or tcb")
        raise fail(opts.get("curve"), f"{what} curve: bezier shapes numbers, vectors, "
                                      f"rotation and colors channel by channel; "
                                      f"{spec.name} is {_kind_noun(spec)}: {advice}")
    if fields.get("curve", "linear") != "bezier":
        for key in ("handles", "smoothing"):
            if key in opts:
                ctx.warn(opts.key_loc(key), f"{what} {key} only shapes curve: bezier; it is "
                                            "ignored here")
    if "loop" in opts:
        for key in ("iterations", "direction"):
            if key in opts:
                raise fail(opts.key_loc(key), f"{what} has both loop (line "
                           f"{opts.key_loc('loop').line}) and {key}: loop is the shorthand "
                           "(cycle: iterations: infinite; ping-pong: and direction: "
                           f"alternate); write one or the other")
    if "ease" in opts and fields.get("pace") != "uniform":
        ctx.warn(opts.key_loc("ease"), f"{what} ease only shapes a track with pace: uniform "
                                       "(eases otherwise go on the key frames); it is "
                                       "ignored here")
    return TrackOptions(**fields)


def _kind_noun(spec: properties.Property) -> str:
    return {"quaternion": "an orientation (slerped)", "direction": "a direction",
            "discrete": "switched, not tweened", "target": "a target (a point or a name)"
            }.get(spec.tween_kind or "", "not tweened")


def _iterations(node: Node, what: str) -> Fraction | float:
    """A number greater than 0 (fractions allowed), or `infinite`."""
    import math

    if isinstance(node, Scalar) and node.kind == "str" and node.text.strip() == "infinite":
        return math.inf
    if isinstance(node, Scalar) and node.kind == "number" and not isinstance(node.value, float):
        value = units.exact(node, what)
        if 0 < value <= properties.MAX_ITERATIONS:
            return value
    hint = suggestion(node.text, ["infinite"]) if isinstance(node, Scalar) else ""
    raise fail(node, f"{what} must be a number greater than 0 (2.5 plays two and a half "
                     f"times) and at most {properties.MAX_ITERATIONS:,}, or infinite, got "
                     f"{render(node)}{hint}")


def _noise(node: Node, what: str, spec: properties.Property | None):
    """`noise: {amplitude, frequency, seed, octaves}` -> NoiseOptions."""
    from animator.tweening.options import NoiseOptions

    if spec is not None and spec.tween_kind not in NOISE_KINDS:
        raise fail(node, f"{what}: noise moves numbers, vectors, rotation, colors and "
                         f"look_at channel by channel; {spec.name} is {_kind_noun(spec)}")
    opts = mapping(node, what, example="{amplitude: 0.05, frequency: 2}")
    check_keys(opts, what, NOISE_KEYS)
    if "amplitude" not in opts:
        raise fail(opts, f"{what} needs an amplitude, e.g. {{amplitude: 0.05, frequency: 2}}")
    width = 1 if spec is None or spec.tween_kind == "number" else 3
    a = _value(opts, "amplitude", f"{what} amplitude")
    if isinstance(a, Seq) and width == 3:
        amplitude = tuple(units.numbers(a, f"{what} amplitude", 3, "[x, y, z]"))
        bad = next((item for item, x in zip(a.items, amplitude) if x < 0), None)
        if bad is not None:
            raise fail(bad, f"{what} amplitude must be at least 0, got {bad.text}")
    else:
        if isinstance(a, Seq):
            raise fail(a, f"{what} amplitude must be one number for {spec.name if spec else 'it'}, "
                          f"got {render(a)}")
        amplitude = (units.number(a, f"{what} amplitude", low=0),)
    fields: dict = {"amplitude": amplitude}
    if (v := _value(opts, "frequency", f"{what} frequency")) is not None:
        fields["frequency"] = units.number(v, f"{what} frequency (per second)", low=0,
                                           low_open=True, high=properties.MAX_NOISE_FREQUENCY)
    if (v := _value(opts, "seed", f"{what} seed")) is not None:
        fields["seed"] = units.integer(v, f"{what} seed", 0)
    if (v := _value(opts, "octaves", f"{what} octaves")) is not None:
        fields["octaves"] = units.integer(v, f"{what} octaves", 1, MAX_OCTAVES)
    return NoiseOptions(**fields)
