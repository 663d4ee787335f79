"""Key frames: times in order, labels, eases, and one Key per keyed property.

`ease` may be written on the key frame, on one entity in it, or on one property as
`{value: ..., ease: ...}` (a mapping with a `value` key is always this wrapper); the
nearest wins, default `linear`. Morph weights are keyed as `morph: {squash: 0.7}`
(targets "ball.morph.squash"); each weight may be wrapped too.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from animator import properties
from animator.storyboard import units
from animator.storyboard.context import Context
from animator.storyboard.eases import ease as read_ease
from animator.storyboard.model import Camera, Key, Keyframe, Light, Material
from animator.storyboard.names import article, one_of, suggestion
from animator.storyboard.objects import ObjectDraft, object_value
from animator.storyboard.reader import check_keys
from animator.storyboard.sections import (
    CAMERA_KEYS, LIGHT_KEYS, camera_value, light_value, material_value, wrong_light_key,
)
from animator.storyboard.units import fail, is_null
from animator.storyboard.yaml_source import Map, Node, Seq, kind_name

KEYFRAME_KEYS = properties.KEYFRAME_KEYS
#: entity kind -> the keys of its definition that key frames cannot key
NOT_KEYABLE = {kind: properties.not_keyable(kind) + (("tracks",) if kind == "object" else ())
               for kind in ("object", "light", "material", "camera")}


@dataclass
class Scene:
    """What key frames may name."""

    objects: dict[str, ObjectDraft]
    lights: dict[str, Light]
    materials: dict[str, Material]
    camera: Camera | None = None

    def tracks(self, name: str, kind: str) -> dict:
        """The `tracks:` options an entity defines."""
        if kind == "object":
            return self.objects[name].fields.get("tracks", {})
        holder = {"light": self.lights.get(name), "material": self.materials.get(name),
                  "camera": self.camera}[kind]
        return getattr(holder, "tracks", None) or {}

    def kind(self, name: str) -> str | None:
        if name == "camera":
            return "camera"
        if name in self.objects:
            return "object"
        if name in self.lights:
            return "light"
        if name in self.materials and "." not in name:
            return "material"
        return None

    def names(self) -> list[str]:
        return (["camera"] + list(self.objects) + list(self.lights) +
                [m for m in self.materials if "." not in m])


def read_keyframes(node: Node | None, ctx: Context, scene: Scene,
                   duration: tuple[Fraction, Node] | None) -> tuple[Keyframe, ...]:
    if is_null(node):
        return ()
    if not isinstance(node, Seq):
        raise fail(node, "keyframes must be a list of key frames, each like "
                         f"'- at: 1s', got {kind_name(node)}")
    reader = _Reader(ctx, scene)
    result = []
    previous: tuple[Fraction, Node] | None = None
    for index, item in enumerate(node.items):
        keyframe, at_node = reader.keyframe(index, item)
        if previous is not None and keyframe.time < previous[0]:
            raise fail(at_node, f"key frame at {units.time_text(at_node)} comes before the "
                                f"previous one at {units.time_text(previous[1])}; key frames "
                                "must be in time order")
        if duration is not None and keyframe.time > duration[0]:
            raise fail(at_node, f"key frame at {units.time_text(at_node)} comes after the end "
                                f"of the video (output.duration "
                                f"{units.time_text(duration[1])}, line {duration[1].loc.line})")
        previous = (keyframe.time, at_node)
        result.append(keyframe)
    return tuple(result)


class _Reader:
    def __init__(self, ctx: Context, scene: Scene):
        self.ctx = ctx
        self.scene = scene
        self.warned_pace: set[str] = set()

    def keyframe(self, index: int, node: Node) -> tuple[Keyframe, Node]:
        number = index + 1
        if not isinstance(node, Map):
            raise fail(node, f"key frame {number} must be a mapping like "
                             f"{{at: 1s, ball: {{position: [0, 1, 0]}}}}, got {kind_name(node)}")
        if "at" not in node:
            raise fail(node, f"key frame {number} needs 'at', its time, e.g. at: 1.5s")
        at_node = node.get("at")
        time = units.time(at_node, "key frame time (at)", self.ctx.fps)  # type: ignore[arg-type]
        here = f"key frame at {units.time_text(at_node)}"  # type: ignore[arg-type]
        label = None
        if "label" in node and not is_null(node.get("label")):
            label = units.string(node.get("label"), f"label of {here}", allow_numbers=True)
        frame_ease = None
        if "ease" in node:
            frame_ease = read_ease(node.get("ease"), f"ease of {here}")
        keys: list[Key] = []
        for name, entry in node.entries.items():
            if name in KEYFRAME_KEYS:
                continue
            kind = self.scene.kind(name)
            if kind is None:
                options = self.scene.names() + list(KEYFRAME_KEYS)
                hint = suggestion(name, options)
                if not hint:
                    hint = ("; a key frame names objects, lights, materials or camera "
                            f"(this storyboard has {one_of(self.scene.names())})")
                raise fail(entry.key_loc, f"unknown name '{name}' in {here}{hint}")
            keys.extend(self.entity(name, kind, entry.value, entry.key_loc, time, here,
                                    frame_ease))
        self.check_near_far(keys, here)
        return Keyframe(time=time, label=label, keys=tuple(keys), location=node.loc), at_node

    def entity(self, name: str, kind: str, node: Node | None, loc, time: Fraction,
               here: str, frame_ease: str | None) -> list[Key]:
        keyable = self.keyable(name, kind)
        if not isinstance(node, Map):
            raise fail(node if node is not None else loc,
                       f"{name} in {here} must be a mapping of properties like "
                       f"{{{keyable[0]}: ...}}, got {kind_name(node)}")
        self.check_properties(name, kind, node, here, keyable)
        entity_ease = frame_ease
        if "ease" in node:
            entity_ease = read_ease(node.get("ease"), f"ease of {name} in {here}")
        if len(node.entries) == ("ease" in node):
            self.ctx.warn(loc, f"{here} names {name} but keys none of its properties")
        keys = []
        for prop, entry in node.entries.items():
            if prop == "ease":
                continue
            value_node, ease = self.unwrap(entry.value, f"{name}.{prop} in {here}", entity_ease)
            if kind == "object" and prop == "morph":
                keys.extend(self.morph_keys(name, value_node, entry.key_loc, time, here, ease))
                continue
            target = f"{name}.{prop}"
            value = self.value(name, kind, prop, value_node, f"{target} in {here}")
            if kind == "object" and prop in ("rotation", "orientation"):
                self.scene.objects[name].use_rotation(prop, entry.key_loc, here,
                                                      f"{here} keys")
            self.check_pace(name, kind, prop, ease, entry.key_loc)
            keys.append(Key(target=target, time=time, value=value, ease=ease or "linear",
                            location=entry.key_loc))
        return keys

    def keyable(self, name: str, kind: str) -> tuple[str, ...]:
        light_type = self.scene.lights[name].type if kind == "light" else None
        return properties.keyable(kind, light_type)

    def check_properties(self, name: str, kind: str, node: Map, here: str,
                         keyable: tuple[str, ...]) -> None:
        special = {}
        noun = f"{kind} '{name}'" if kind != "camera" else "the camera"
        for prop in NOT_KEYABLE[kind]:
            special[prop] = (f"{prop} of {noun} cannot be keyed; keyable: {one_of(keyable)}")
        if kind == "light":
            for prop in LIGHT_KEYS:
                problem = wrong_light_key(self.scene.lights[name].type, prop, name)
                if problem:
                    special[prop] = f"{here}: {problem}"
        if kind == "camera":
            for prop in CAMERA_KEYS:
                special.setdefault(prop, f"{prop} of the camera cannot be keyed")
        check_keys(node, f"{name} in {here}", ("ease",) + keyable, special)

    def unwrap(self, node: Node | None, what: str, ease: str | None):
        """`{value: v, ease: e}` -> (v, e); anything else -> (node, ease)."""
        if isinstance(node, Map) and "value" in node:
            check_keys(node, f"the {{value: ..., ease: ...}} of {what}", ("value", "ease"))
            if "ease" in node:
                ease = read_ease(node.get("ease"), f"ease of {what}")
            return node.get("value"), ease
        if isinstance(node, Map) and "ease" in node and len(node.entries) == 1:
            raise fail(node, f"{what} has an ease but no value; write "
                             "{value: ..., ease: ...}")
        return node, ease

    def value(self, name: str, kind: str, prop: str, node: Node | None, what: str):
        if is_null(node):
            raise fail(node, f"{what} has no value")
        if kind == "object":
            return object_value(prop, node, what)
        if kind == "light":
            return light_value(prop, node, what)
        if kind == "material":
            return material_value(prop, node, what, self.ctx)
        value = camera_value(prop, node, "camera up" if prop == "up" else what, self.ctx)
        if prop == "look_at" and isinstance(value, str):
            check_look_at(value, node, self.scene.objects, self.ctx)
        return value

    def morph_keys(self, name: str, node: Node | None, loc, time: Fraction, here: str,
                   ease: str | None) -> list[Key]:
        morphs = self.scene.objects[name].fields.get("morphs", {})
        what = f"{name}.morph in {here}"
        if not isinstance(node, Map):
            raise fail(node if node is not None else loc,
                       f"{what} must map morph names to weights like {{squash: 0.7}}, "
                       f"got {kind_name(node)}")
        keys = []
        for morph, entry in node.entries.items():
            if morph not in morphs:
                hint = (suggestion(morph, morphs) or f"; its morphs are {one_of(morphs)}"
                        if morphs else "; it has no morphs (define them under morphs:)")
                raise fail(entry.key_loc, f"object '{name}' has no morph '{morph}'{hint}")
            target = f"{name}.morph.{morph}"
            value_node, weight_ease = self.unwrap(entry.value, f"{target} in {here}", ease)
            if is_null(value_node):
                raise fail(value_node or entry.key_loc, f"{target} in {here} has no value")
            weight = units.number(value_node, f"{target} in {here}")  # type: ignore[arg-type]
            self.check_pace(name, "object", f"morph.{morph}", weight_ease, entry.key_loc)
            keys.append(Key(target=target, time=time, value=weight,
                            ease=weight_ease or "linear", location=entry.key_loc))
        return keys

    def check_pace(self, name: str, kind: str, prop: str, ease: str | None, loc) -> None:
        if ease is None:
            return
        options = self.scene.tracks(name, kind).get(prop)
        target = f"{name}.{prop}"
        if options is not None and options.pace == "uniform" and target not in self.warned_pace:
            self.warned_pace.add(target)
            self.ctx.warn(loc, f"{target} has pace: uniform, so the eases on its keys are "
                               "ignored; its track's own ease shapes the motion")

    def check_near_far(self, keys: list[Key], here: str) -> None:
        values = {k.target: k for k in keys if k.target in ("camera.near", "camera.far")}
        if len(values) == 2 and values["camera.far"].value <= values["camera.near"].value:
            raise fail(values["camera.far"].location,
                       f"camera.far in {here} must be greater than camera.near "
                       f"({values['camera.near'].value:g}), got {values['camera.far'].value:g}")


def check_look_at(name: str, node: Node, objects: dict, ctx: Context) -> None:
    if name not in objects:
        kind = ctx.kinds.get(name)
        also = f" ('{name}' is {article(kind)})" if kind else suggestion(name, objects)
        raise fail(node, f"camera look_at '{name}' is not an object's name{also}; "
                         "look_at takes a point [x, y, z] or an object's name")

