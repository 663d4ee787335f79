"""Compiling a storyboard: Storyboard -> Timeline (one Track per keyed property).

`timeline(storyboard)` is what `animator.timeline` is: it compiles a Storyboard once
(the result is kept while the Storyboard lives) and returns the Timeline, plain data
that samples any time and pickles for workers. The value kinds and physical bounds of
every property come from animator.properties; the static scene (render meshes,
parents, render settings) becomes the Timeline's SceneTemplate.
"""
from __future__ import annotations

import weakref
from fractions import Fraction
from typing import TYPE_CHECKING, Any

import numpy as np

from animator import properties
from animator.scene.build import AimTemplate, ObjectTemplate, SceneTemplate
from animator.scene.color import srgb_to_linear
from animator.scene.mesh import build_render_mesh
from animator.scene.texture import Texture, build_texture
from animator.tweening import curves
from animator.tweening.options import TrackOptions
from animator.tweening.track import Timeline, Track

if TYPE_CHECKING:
    from animator.storyboard.model import Storyboard


def is_empty(obj) -> bool:
    """`mesh: none` (animator.storyboard.model.is_empty; the timeline does not import
    the storyboard layer)."""
    return obj.mesh.source == "none" and len(obj.mesh.faces) == 0

_compiled: "weakref.WeakKeyDictionary[Storyboard, Timeline]" = weakref.WeakKeyDictionary()


def timeline(storyboard: Storyboard) -> Timeline:
    """The storyboard's compiled Timeline, compiled once per Storyboard object."""
    found = _compiled.get(storyboard)
    if found is None:
        found = _compiled[storyboard] = compile_timeline(storyboard)
    return found


def _working_color(color, encoding: str) -> np.ndarray:
    c = np.asarray(color, dtype=np.float64)
    return srgb_to_linear(c) if encoding == "srgb" else c


def _prepare(kind: str, value: Any, encoding: str) -> Any:
    """A key's value as the timeline keeps it."""
    if kind == "color":
        return _working_color(value, encoding)
    if kind == "direction":  # directions are kept (and sampled) as unit vectors
        return curves.unit(np.asarray(value, dtype=np.float64))
    if kind in ("vector", "euler", "quaternion"):
        return np.asarray(value, dtype=np.float64)
    if kind == "number":
        return float(value)
    if kind == "target":
        return value if isinstance(value, str) else np.asarray(value, dtype=np.float64)
    return value


def _tracked(owner: str) -> tuple[properties.Property, ...]:
    """The properties of `owner` the timeline keeps a value of: the keyable ones, and
    (for the camera) its projection, which the frame state reads."""
    return tuple(p for p in properties.of(owner) if p.tween_kind is not None and p.definable
                 and (p.keyable or owner == "camera"))


#: The keyable material properties written inside `texture:` (not definable alone).
_TEXTURE_VALUES = tuple(p for p in properties.of("material") if p.keyable and not p.definable)


def _base_values(sb: Storyboard) -> tuple[dict[str, Any], dict[str, str], dict[str, tuple]]:
    """Every property's defined value, its tween kind, and its physical bounds."""
    enc = sb.render.encoding
    base: dict[str, Any] = {}
    kinds: dict[str, str] = {}
    bounds: dict[str, tuple] = {}

    def put(name: str, prop: properties.Property, value: Any) -> None:
        kinds[name], bounds[name] = prop.tween_kind, prop.bounds
        base[name] = _prepare(prop.tween_kind, value, enc)

    keyed = {k.target for k in sb.keys()}
    for o in sb.objects.values():
        for prop in _tracked("object"):
            name = f"{o.name}.{prop.name}"
            if prop.name == "orientation":
                if o.orientation is not None or name in keyed:
                    put(name, prop, o.orientation if o.orientation is not None
                        else (1.0, 0.0, 0.0, 0.0))
            elif prop.name == "rotation":
                if not (o.orientation is not None or f"{o.name}.orientation" in keyed):
                    put(name, prop, o.rotation or prop.default)
            else:
                put(name, prop, getattr(o, prop.name))
        morph = properties.get("object", "morph")
        for m in o.morphs:
            put(f"{o.name}.morph.{m}", morph, morph.default)
    for light in sb.lights.values():
        for prop in _tracked("light"):
            put(f"{light.name}.{prop.name}", prop, getattr(light, prop.name))
    for mat in sb.materials.values():
        for prop in _tracked("material"):
            value = getattr(mat, prop.name)
            if prop.name == "shading" and value is None:
                value = sb.render.shading
            put(f"{mat.name}.{prop.name}", prop, value)
        for prop in _TEXTURE_VALUES:  # texture.offset, texture.repeat: in `texture:`
            part = prop.name.partition(".")[2]
            value = getattr(mat.texture, part) if mat.texture is not None else prop.default
            put(f"{mat.name}.{prop.name}", prop, value)
    for name, camera in [("camera", sb.camera), *sb.cameras.items()]:
        for prop in _tracked("camera"):
            put(f"{name}.{prop.name}", prop, getattr(camera, prop.name))
    return base, kinds, bounds


def _options(sb: Storyboard, target: str) -> TrackOptions:
    """The `tracks:` options of the entity's definition for this property."""
    entity, _, prop = target.partition(".")
    if entity == "camera" or entity in sb.cameras:
        holder = sb.camera_named(entity)
    else:
        holder = sb.objects.get(entity) or sb.lights.get(entity) or sb.materials.get(entity)
    tracks = getattr(holder, "tracks", None) or {}
    return tracks.get(prop, TrackOptions())


def _noisy(sb: Storyboard) -> list[str]:
    """Every property whose track options ask for noise (keyed or not)."""
    names = []
    holders = [(o.name, o) for o in sb.objects.values()] + \
        [(light.name, light) for light in sb.lights.values()] + \
        [(m.name, m) for m in sb.materials.values()] + \
        [("camera", sb.camera)] + list(sb.cameras.items())
    for name, holder in holders:
        for prop, options in (getattr(holder, "tracks", None) or {}).items():
            if options.noise is not None:
                names.append(f"{name}.{prop}")
    return names


def _key_handles(kind: str, options: TrackOptions, keys: list, implicit: bool,
                 width: int) -> tuple | None:
    """curve: bezier: each key's (left type, right type, free left, free right); a
    free handle's value offsets are in the working space, where the channel tweens
    (linear light for a color under encoding: srgb), one per channel of the track's
    `width` (1 for a number, 2 for texture.offset and texture.repeat, 3 otherwise)."""
    if options.curve != "bezier" or kind not in curves.PER_CHANNEL:
        return None
    default = options.handles
    rows = [(default, default, None, None)] if implicit else []
    for key in keys:
        kind_of = key.handles or default
        left = right = None
        if key.handle_left is not None:
            left = (float(key.handle_left[0]), np.asarray(key.handle_left[1], dtype=np.float64))
        if key.handle_right is not None:
            right = (float(key.handle_right[0]),
                     np.asarray(key.handle_right[1], dtype=np.float64))
        rows.append(("free" if left is not None else kind_of,
                     "free" if right is not None else kind_of, left, right))
    return tuple((lt, rt, _broadcast(lf, width), _broadcast(rf, width))
                 for lt, rt, lf, rf in rows)


def _broadcast(handle, width: int):
    """A free handle's value offsets, one per channel (a single number for them all).
    The loader reads a texture.offset / texture.repeat handle as [x, y, z] for now
    (storyboard/keyframes.py free_handle); only its first `width` numbers are channels."""
    if handle is None:
        return None
    dt, dv = handle
    dv = np.asarray(dv, dtype=np.float64).reshape(-1)
    return dt, np.broadcast_to(dv[:width], (width,)).astype(np.float64)


def _written_colors(sb: Storyboard, kinds: dict[str, str]) -> dict[str, Any]:
    """Every color property's defined value as the storyboard writes it (sRGB)."""
    written = {}
    for name, kind in kinds.items():
        if kind != "color":
            continue
        entity, _, prop = name.partition(".")
        holder = sb.lights.get(entity) or sb.materials.get(entity)
        if holder is not None:
            written[name] = getattr(holder, prop)
    return written


_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def _axis(name: str) -> np.ndarray:
    v = np.array(_AXES[name.lstrip("-")])
    return -v if name.startswith("-") else v


def _aim_template(aim) -> AimTemplate | None:
    if aim is None:
        return None
    at = aim.at if isinstance(aim.at, str) or aim.at is None else \
        np.asarray(aim.at, dtype=np.float64)
    return AimTemplate(at=at, along=aim.along, axis=_axis(aim.axis), up=_axis(aim.up))


def _scene_template(sb: Storyboard, tracks: dict[str, Track]) -> SceneTemplate:
    enc = sb.render.encoding
    orientations = _orientation_names(sb)
    built: dict[tuple, Texture] = {}  # one Texture per image, filter and wrap

    def texture(image, filter: str, wrap: str) -> Texture:
        key = (image.digest, filter, wrap)
        if key not in built:
            built[key] = build_texture(image.pixels, enc, filter, wrap, image.source)
        return built[key]

    objects = []
    for o in sb.objects.values():
        mesh = o.mesh
        topo = np.asarray(mesh.vertices, dtype=np.float64)
        rm = base_normals = None
        morph_normals: dict = {}
        if not is_empty(o):
            normals = mesh.corner_normals if o.file_normals else None
            rm = build_render_mesh(mesh.vertices, mesh.faces, o.smooth, mesh.corner_uvs,
                                   normals)
            base_normals = rm.file_normals if rm.file_normals is not None else rm.normals(topo)
            morph_normals = {m: rm.per_vertex(n) - base_normals
                             for m, n in o.morph_normals.items()} if o.file_normals else {}
        objects.append(ObjectTemplate(
            name=o.name, parent=o.parent, rotation_order=o.rotation_order,
            uses_orientation=f"{o.name}.orientation" in orientations,
            material=o.material, topo_vertices=topo,
            morph_deltas={m: np.asarray(v, dtype=np.float64) - topo for m, v in o.morphs.items()},
            render_mesh=rm, base_positions=rm.positions(topo) if rm else None,
            base_normals=base_normals, aim=_aim_template(o.aim),
            mesh_texture=(texture(mesh.texture, "trilinear", mesh.texture.wrap)
                          if rm is not None and mesh.texture is not None
                          and rm.uvs is not None else None),
            morph_normal_deltas=morph_normals,
        ))
    textures = {name: texture(m.texture.image, m.texture.filter, m.texture.wrap)
                for name, m in sb.materials.items() if m.texture is not None}
    dither = sb.render.dither if sb.render.dither is not None else enc == "srgb"
    blur = sb.render.motion_blur
    transparent = sb.output.background == properties.TRANSPARENT
    background = (0.0, 0.0, 0.0) if transparent else sb.output.background
    moving = ("position", "rotation", "orientation", "scale")
    transform_tracks = tuple(name for name in tracks
                             if name.partition(".")[0] in sb.objects
                             and name.partition(".")[2] in moving)
    return SceneTemplate(
        size=tuple(sb.output.size), background=_working_color(background, enc),
        ambient=sb.render.ambient, cull=sb.render.cull, antialias=sb.render.antialias,
        encoding=enc, tone=sb.render.tone,
        line_color=None if sb.render.line_color is None else _working_color(sb.render.line_color, enc),
        objects=tuple(objects),
        lights=tuple((light.name, light.type) for light in sb.lights.values()),
        materials=tuple(sb.materials), textures=textures, transparent=transparent,
        dither=bool(dither), blur_samples=blur.samples, blur_shutter=blur.shutter,
        cameras=("camera",) + tuple(sb.cameras),
        along=tuple(o.name for o in sb.objects.values() if o.aim is not None and o.aim.along),
        transform_tracks=transform_tracks,
        shadow_map_size=sb.render.shadows.map_size,
        shadow_softness=sb.render.shadows.softness,
        shadings=_shadings(sb, tracks),
    )


def _shadings(sb: Storyboard, tracks: dict[str, Track]) -> frozenset[str]:
    """Every shading a material of the storyboard takes: its own or render.shading,
    and each value its keys give it."""
    found = set()
    for mat in sb.materials.values():
        found.add(mat.shading if mat.shading is not None else sb.render.shading)
        track = tracks.get(f"{mat.name}.shading")
        if track is not None:
            found.update(sb.render.shading if v is None else v for v in track.values)
    return frozenset(found)


def _orientation_names(sb: Storyboard) -> set[str]:
    names = {f"{o.name}.orientation" for o in sb.objects.values() if o.orientation is not None}
    names |= {k.target for k in sb.keys() if k.target.endswith(".orientation")}
    return names


def compile_timeline(sb: Storyboard) -> Timeline:
    """Build one track per keyed property from a validated storyboard."""
    base, kinds, bounds = _base_values(sb)
    keyed: dict[str, list] = {}
    for key in sb.keys():  # key frames are in time order; stable within a time
        keyed.setdefault(key.target, []).append(key)
    written = _written_colors(sb, kinds)
    for target in _noisy(sb):  # noise moves a property with no keys too
        keyed.setdefault(target, [])
    tracks = {}
    for target, keys in keyed.items():
        kind = kinds[target]
        times, values, eases, shown = [], [], [], []
        implicit = not keys or keys[0].time > 0
        if implicit:  # the implicit key at 0: the property's defined value
            times.append(Fraction(0))
            values.append(base[target])
            eases.append("linear")
            shown.append(written.get(target))
        for key in keys:
            times.append(key.time)
            values.append(_prepare(kind, key.value, sb.render.encoding))
            eases.append(key.ease)
            shown.append(key.value)
        options = _options(sb, target)
        tracks[target] = Track(
            target=target, kind=kind, times=tuple(times), values=tuple(values),
            eases=tuple(eases), options=options, bounds=bounds[target],
            written=tuple(shown) if kind == "color" else None,
            handles=_key_handles(kind, options, keys, implicit,
                                 int(np.size(values[0]))),
        )
    return Timeline(
        name=sb.name, fps=sb.output.fps, duration=sb.output.duration, loop=sb.output.loop,
        base=base, kinds=kinds, tracks=tracks, scene=_scene_template(sb, tracks),
        written=written, cuts=tuple((time, name) for time, name, _ in sb.cuts()),
    )
