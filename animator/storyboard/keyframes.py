"""Key frames: times, names, labels, cuts, eases, groups with their stagger, and one Key
per keyed property (and group member).

`at` is absolute, relative to the previous key frame (`"+0.5s"`) or to a named one
(`drop`, `"drop - 200ms"`; animator.storyboard.times); resolved times must be in list
order. `ease` may be written on the key frame, on one entity in it, or on one property
as `{value: ..., ease: ...}` (a mapping with a `value` or `by` key is always this
wrapper, which may also carry a Bezier key's `handles`, `handle_left` and
`handle_right`); the nearest wins, default `linear`. `{by: delta}` keys the
property's value at its previous key plus delta. A group keys each member, at the key
frame's time plus the member's stagger offset (animator.storyboard.stagger). Morph
weights are keyed as `morph: {squash: 0.7}` (targets "ball.morph.squash"); each
weight may be wrapped too. `cut_to: NAME` makes that camera live from the key frame's
time.

After reading, two warnings look at each track as a whole: an ease written on the key
frame (or entity) that stops a smooth or bezier curve at an inner key or eases its
ends a second time, and eases on a `pace: uniform` track, which are ignored.
"""
from __future__ import annotations

import difflib
import warnings
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from animator import properties
from animator.errors import Location
from animator.storyboard import units
from animator.storyboard.context import Context
from animator.storyboard.eases import ease as read_ease
from animator.storyboard.groups import Group
from animator.storyboard.model import Camera, Key, Keyframe, Light, Material
from animator.storyboard.names import article, name_problem, one_of, suggestion
from animator.storyboard.objects import ObjectDraft, object_value
from animator.storyboard.reader import check_keys
from animator.storyboard.sections import (
    CAMERA_KEYS, LIGHT_KEYS, camera_value, cone_problem, light_value, material_value,
    wrong_light_key,
)
from animator.storyboard.stagger import offsets as stagger_offsets
from animator.storyboard.times import Named, at_time, signed_time
from animator.storyboard.units import fail, is_null
from animator.storyboard.values import uv
from animator.storyboard.yaml_source import Map, Node, Scalar, Seq, kind_name

KEYFRAME_KEYS = properties.KEYFRAME_KEYS
WRAPPER_KEYS = properties.WRAPPER_KEYS
#: entity kind -> the keys of its definition that key frames cannot key
NOT_KEYABLE = {kind: properties.not_keyable(kind) + (("tracks",) if kind == "object" else ())
               for kind in ("object", "light", "material", "camera")}
STAGGER_KEYS = ("each", "amount", "from", "seed")
#: Slopes of an ease at its ends below this count as "the motion stops there".
_STILL = 0.05


@dataclass
class Scene:
    """What key frames may name."""

    objects: dict[str, ObjectDraft]
    lights: dict[str, Light]
    materials: dict[str, Material]
    camera: Camera | None = None
    cameras: dict[str, Camera] = field(default_factory=dict)
    groups: dict[str, Group] = field(default_factory=dict)

    def tracks(self, name: str, kind: str) -> dict:
        """The `tracks:` options an entity defines."""
        if kind == "object":
            return self.objects[name].fields.get("tracks", {})
        if kind == "camera":
            holder = self.camera if name == "camera" else self.cameras.get(name)
        else:
            holder = {"light": self.lights.get(name),
                      "material": self.materials.get(name)}[kind]
        return getattr(holder, "tracks", None) or {}

    def kind(self, name: str) -> str | None:
        if name == "camera" or name in self.cameras:
            return "camera"
        if name in self.objects:
            return "object"
        if name in self.lights:
            return "light"
        if name in self.materials and "." not in name:
            return "material"
        if name in self.groups:
            return "group"
        return None

    def names(self) -> list[str]:
        return (["camera"] + list(self.cameras) + list(self.objects) + list(self.lights) +
                [m for m in self.materials if "." not in m] + list(self.groups))

    def defined(self, name: str, kind: str, prop: str) -> Any:
        """A property's defined value (or default): where `{by: ...}` starts from."""
        if kind == "object":
            if prop.startswith("morph."):
                return 0.0
            value = self.objects[name].fields.get(prop)
            return value if value is not None else properties.get("object", prop).default
        holder = {"light": self.lights.get(name), "material": self.materials.get(name),
                  "camera": self.camera if name == "camera" else self.cameras.get(name)}[kind]
        if kind == "material" and prop.startswith("texture."):  # in the material's texture:
            texture = holder.texture
            part = prop.partition(".")[2]
            return getattr(texture, part) if texture is not None else \
                properties.get("material", prop).default
        return getattr(holder, prop)


@dataclass(frozen=True)
class _Wrapped:
    """A keyed value as written: the value (or `by`), its ease, and its handles."""

    value: Node | None
    by: Node | None
    ease: str | None
    ease_location: Location | None
    ease_level: str | None
    handles: str | None = None
    handles_node: Node | None = None
    handle_left: Node | None = None
    handle_right: Node | None = None
    by_location: Location | None = None


@dataclass
class _Last:
    value: Any
    time: Fraction
    location: Location
    staggered: bool = False  # its time a group member's share of a stagger


def _key_frame_names(items: list, ctx: Context) -> dict[str, Named]:
    """Every key frame's `name`, checked: valid and unique."""
    names: dict[str, Named] = {}
    for index, item in enumerate(items):
        if not isinstance(item, Map) or "name" not in item:
            continue
        node = item.get("name")
        if not isinstance(node, Scalar) or node.kind != "str":
            raise fail(node if node is not None else item.key_loc("name"),
                       f"the name of key frame {index + 1} must be a name like drop, got "
                       f"{kind_name(node)}")
        problem = name_problem(node.text)
        if problem:
            raise fail(node, f"key frame name {problem}")
        if node.text in names:
            first = names[node.text]
            raise fail(node, f"two key frames are named '{node.text}' (lines "
                             f"{first.location.line} and {node.loc.line}); key frame names "
                             "must be unique")
        names[node.text] = Named(node.text, node.loc, index)
    return names


def read_keyframes(node: Node | None, ctx: Context, scene: Scene,
                   duration: tuple[Fraction, Node] | None) -> tuple[Keyframe, ...]:
    if is_null(node):
        return ()
    if not isinstance(node, Seq):
        raise fail(node, "keyframes must be a list of key frames, each like "
                         f"'- at: 1s', got {kind_name(node)}")
    reader = _Reader(ctx, scene, _key_frame_names(node.items, ctx))
    result = []
    previous: tuple[Fraction, Node] | None = None
    for index, item in enumerate(node.items):
        keyframe, at_node = reader.keyframe(index, item, previous[0] if previous else None)
        if previous is not None and keyframe.time < previous[0]:
            raise fail(at_node, f"key frame at {_shown(at_node, keyframe.time)} comes before "
                                f"the previous one at {_shown(previous[1], previous[0])}; key "
                                "frames must be in time order")
        if duration is not None:
            if keyframe.time > duration[0]:
                raise fail(at_node, f"key frame at {_shown(at_node, keyframe.time)} comes "
                                    f"after the end of the video (output.duration "
                                    f"{units.time_text(duration[1])}, line "
                                    f"{duration[1].loc.line})")
            late = [k for k in keyframe.keys if k.time > duration[0]]
            if late:
                raise fail(late[-1].location, f"{late[-1].target}'s key lands at "
                           f"{_seconds(late[-1].time)} (its share of the stagger), after the "
                           f"end of the video (output.duration "
                           f"{units.time_text(duration[1])}, line {duration[1].loc.line})")
        previous = (keyframe.time, at_node)
        result.append(keyframe)
    reader.warn_eases([k for kf in result for k in kf.keys])
    return tuple(result)


def _number_text(x: float) -> str:
    """A value as people write numbers: 15 significant digits at most (so a sum just past
    a bound does not print as the bound), 1e308 rather than 1e+308."""
    return f"{x:.15g}".replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")


def _seconds(t: Fraction) -> str:
    return f"{t.numerator} s" if t.denominator == 1 else f"{float(t):.6g} s"


def _shown(at_node: Node, time: Fraction) -> str:
    """A key frame's time as written, with what it resolves to when that differs."""
    written = units.time_text(at_node)
    text = at_node.text.strip() if isinstance(at_node, Scalar) else ""
    if text.startswith("+") or text[:1].isalpha():
        return f"{written} ({_seconds(time)})"
    return written


class _Reader:
    def __init__(self, ctx: Context, scene: Scene, names: dict[str, Named]):
        self.ctx = ctx
        self.scene = scene
        self.names = names
        self.times: dict[str, Fraction] = {}  # names resolved so far
        self.warned_pace: set[str] = set()
        # each spot light's cone (inner_angle, outer_angle) as its latest keys leave it
        self.cones = {name: (light.inner_angle, light.outer_angle)
                      for name, light in scene.lights.items() if light.type == "spot"}
        self.last: dict[str, _Last] = {}  # target -> its previous key

    # --- one key frame --------------------------------------------------------------
    def keyframe(self, index: int, node: Node, previous: Fraction | None
                 ) -> tuple[Keyframe, Node]:
        number = index + 1
        if not isinstance(node, Map):
            raise fail(node, f"key frame {number} must be a mapping like "
                             f"{{at: 1s, ball: {{position: [0, 1, 0]}}}}, got {kind_name(node)}")
        if "at" not in node:
            raise fail(node, f"key frame {number} needs 'at', its time, e.g. at: 1.5s")
        at_node = node.get("at")
        time = at_time(at_node, "key frame time (at)", self.ctx.fps, previous, self.names,
                       index, self.times)
        here = f"key frame at {units.time_text(at_node)}"  # type: ignore[arg-type]
        name = None
        if "name" in node:
            name = node.get("name").text  # type: ignore[union-attr]  # checked up front
            self.times[name] = time
        label = None
        if "label" in node and not is_null(node.get("label")):
            label = units.string(node.get("label"), f"label of {here}", allow_numbers=True)
        frame_ease = None
        frame_ease_loc = None
        if "ease" in node:
            frame_ease = read_ease(node.get("ease"), f"ease of {here}")
            frame_ease_loc = node.key_loc("ease")
        cut_to = self.cut_to(node.get("cut_to"), here) if "cut_to" in node else None
        keys: list[Key] = []
        for entity, entry in node.entries.items():
            if entity in KEYFRAME_KEYS:
                continue
            kind = self.scene.kind(entity)
            if kind is None:
                options = self.scene.names() + list(KEYFRAME_KEYS)
                hint = suggestion(entity, options)
                if not hint:
                    hint = ("; a key frame names objects, lights, materials, cameras or "
                            f"groups (this storyboard has {one_of(self.scene.names())})")
                raise fail(entry.key_loc, f"unknown name '{entity}' in {here}{hint}")
            keys.extend(self.entity(entity, kind, entry.value, entry.key_loc, time, here,
                                    frame_ease, frame_ease_loc))
        self.check_near_far(keys, here)
        self.check_cones(keys, here)
        return Keyframe(time=time, label=label, keys=tuple(keys), location=node.loc,
                        name=name, cut_to=cut_to), at_node

    def cut_to(self, node: Node | None, here: str) -> str:
        cameras = ["camera"] + list(self.scene.cameras)
        if not isinstance(node, Scalar) or node.kind != "str":
            raise fail(node, f"cut_to of {here} must name a camera ({one_of(cameras)}), "
                             f"got {kind_name(node)}")
        if node.text not in cameras:
            kind = self.scene.kind(node.text)
            also = (f": '{node.text}' is {article(kind)}" if kind else
                    suggestion(node.text, cameras) or f"; the cameras are {one_of(cameras)}")
            raise fail(node, f"cut_to of {here} names '{node.text}', which is not a camera"
                             f"{also} (more cameras go under cameras:)")
        return node.text

    # --- one entity (or group) ------------------------------------------------------
    def entity(self, name: str, kind: str, node: Node | None, loc, time: Fraction,
               here: str, frame_ease: str | None, frame_ease_loc: Location | None
               ) -> list[Key]:
        group = self.scene.groups.get(name) if kind == "group" else None
        members = group.members if group else (name,)
        member_kind = group.kind if group else kind
        keyable = self.keyable(members[0], member_kind)
        if not isinstance(node, Map):
            raise fail(node if node is not None else loc,
                       f"{name} in {here} must be a mapping of properties like "
                       f"{{{keyable[0]}: ...}}, got {kind_name(node)}")
        for member in members:
            self.check_properties(member, member_kind, node, here, group)
        entity_ease, entity_level, entity_ease_loc = frame_ease, "keyframe", frame_ease_loc
        if frame_ease is None:
            entity_level = None
        if "ease" in node:
            entity_ease = read_ease(node.get("ease"), f"ease of {name} in {here}")
            entity_level, entity_ease_loc = "entity", node.key_loc("ease")
        shares = [Fraction(0)] * len(members)
        if "stagger" in node:
            if group is None:
                raise fail(node.key_loc("stagger"), f"stagger spreads the keys of a group's "
                           f"members, and '{name}' is {article(kind)}; list the names under "
                           "groups: and key the group")
            shares = self.stagger(node.get("stagger"), len(members), f"{name} in {here}")
        written = [p for p in node.entries if p not in ("ease", "stagger")]
        if not written:
            self.ctx.warn(loc, f"{here} names {name} but keys none of its properties")
        keys = []
        for prop in written:
            entry = node.entries[prop]
            wrapped = self.unwrap(entry.value, f"{name}.{prop} in {here}", entity_ease,
                                  entity_ease_loc, entity_level,
                                  mapped=prop in ("morph", "texture"))
            for member, share in zip(members, shares):
                if member_kind == "object" and prop == "morph":
                    if wrapped.by is not None:
                        raise fail(wrapped.by, f"{name}.morph in {here}: write by on each "
                                               "weight, like morph: {squash: {by: 0.5}}")
                    keys.extend(self.morph_keys(member, wrapped.value, entry.key_loc,
                                                time + share, here, wrapped, group, share))
                    continue
                if member_kind == "material" and prop == "texture":
                    if wrapped.by is not None:
                        raise fail(wrapped.by, f"{name}.texture in {here}: write by on "
                                               "offset or repeat, like texture: {offset: "
                                               "{by: [0.5, 0]}}")
                    keys.extend(self.texture_keys(member, wrapped.value, entry.key_loc,
                                                  time + share, here, wrapped, group, share))
                    continue
                keys.append(self.key(member, member_kind, prop, wrapped, entry.key_loc,
                                     time + share, here, group, share))
        return keys

    def stagger(self, node: Node | None, count: int, what: str) -> list[Fraction]:
        """Each member's offset: `stagger: 0.1s` (each) or {each | amount, from, seed}."""
        fps = self.ctx.fps
        if not isinstance(node, Map):
            if is_null(node):
                raise fail(node, f"stagger of {what} has no value; write a time like 0.1s "
                                 "or {amount: 0.6s, from: center}")
            each = units.time(node, f"stagger of {what}", fps)  # type: ignore[arg-type]
            return stagger_offsets(count, each=each)
        check_keys(node, f"stagger of {what}", STAGGER_KEYS)
        if "each" in node and "amount" in node:
            raise fail(node.key_loc("amount"), f"stagger of {what} has both each and amount; "
                       "write one (each: the time between members; amount: the whole spread)")
        if "each" not in node and "amount" not in node:
            raise fail(node, f"stagger of {what} needs each (the time between members) or "
                             "amount (the whole spread), e.g. {amount: 0.6s, from: center}")
        each = amount = None
        if "each" in node:
            each = units.time(node.get("each"), f"stagger of {what} each", fps)  # type: ignore[arg-type]
        if "amount" in node:
            amount = units.time(node.get("amount"), f"stagger of {what} amount", fps)  # type: ignore[arg-type]
        origin = "start"
        if "from" in node:
            origin = units.choice(node.get("from"), f"stagger of {what} from",  # type: ignore[arg-type]
                                  properties.STAGGER_FROM)
        seed = 0
        if "seed" in node:
            seed = units.integer(node.get("seed"), f"stagger of {what} seed", 0)  # type: ignore[arg-type]
            if origin != "random":
                self.ctx.warn(node.key_loc("seed"), f"stagger of {what} seed only orders "
                                                   "from: random; it is ignored here")
        return stagger_offsets(count, each=each, amount=amount, origin=origin, seed=seed)

    def keyable(self, name: str, kind: str) -> tuple[str, ...]:
        light_type = self.scene.lights[name].type if kind == "light" else None
        return properties.keyable(kind, light_type)

    def check_properties(self, name: str, kind: str, node: Map, here: str,
                         group: Group | None = None) -> None:
        keyable = self.keyable(name, kind)
        special = {}
        noun = (f"{kind} '{name}'" if kind != "camera" else
                "the camera" if name == "camera" else f"camera '{name}'")
        via = f" (a member of group '{group.name}')" if group else ""
        for prop in NOT_KEYABLE[kind]:
            special[prop] = (f"{prop} of {noun}{via} cannot be keyed; keyable: "
                             f"{one_of(keyable)}")
        if kind == "light":
            for prop in LIGHT_KEYS:
                problem = wrong_light_key(self.scene.lights[name].type, prop, name)
                if problem:
                    special[prop] = f"{here}: {problem}{via}"
        if kind == "camera":
            for prop in CAMERA_KEYS:
                special.setdefault(prop, f"{prop} of {noun} cannot be keyed")
        nested = ("texture",) if kind == "material" else ()  # texture: {offset: ...}
        check_keys(node, f"{group.name if group else name} in {here}",
                   ("ease", "stagger") + keyable + nested, special)

    def unwrap(self, node: Node | None, what: str, ease: str | None,
               ease_loc: Location | None, level: str | None, mapped: bool = False
               ) -> _Wrapped:
        """`{value: v, ease: e, ...}` or `{by: d, ...}` -> its parts; anything else is
        the value itself with the entity's (or key frame's) ease. `mapped`: the value
        itself may be a mapping (morph weights)."""
        if isinstance(node, Map) and ("value" in node or "by" in node):
            check_keys(node, f"the {{value: ..., ease: ...}} of {what}", WRAPPER_KEYS)
            if "value" in node and "by" in node:
                raise fail(node.key_loc("by"), f"{what} has both value and by; write value "
                                               "(the value itself) or by (added to the "
                                               "previous key's)")
            if "ease" in node:
                ease = read_ease(node.get("ease"), f"ease of {what}")
                ease_loc, level = node.key_loc("ease"), "property"
            handles = None
            if "handles" in node:
                handles = units.choice(node.get("handles"), f"handles of {what}",  # type: ignore[arg-type]
                                       properties.HANDLE_TYPES)
            return _Wrapped(node.get("value"), node.get("by"), ease, ease_loc, level,
                            handles, node.get("handles"), node.get("handle_left"),
                            node.get("handle_right"),
                            node.key_loc("by") if "by" in node else None)
        if isinstance(node, Map) and node.entries and \
                all(k in WRAPPER_KEYS for k in node.entries):
            written = one_of(node.entries)
            raise fail(node, f"{what} has {written} but no value; write "
                             "{value: ..., ease: ...} (or {by: ..., ease: ...})")
        if isinstance(node, Map) and not mapped and \
                not set(node.keys()) & {"axis", "angle", "quaternion"}:
            # a mapping where no mapping is a value: a wrapper with a misspelt key
            for key in node.keys():
                if key not in WRAPPER_KEYS:
                    hint = suggestion(key, WRAPPER_KEYS) or "".join(
                        f"; did you mean '{m}'?" for m in
                        difflib.get_close_matches(key, WRAPPER_KEYS, n=1, cutoff=0.5))
                    raise fail(node.key_loc(key), f"unknown key '{key}' in the "
                               f"{{value: ..., ease: ...}} of {what}"
                               f"{hint or '; it takes ' + one_of(WRAPPER_KEYS)}")
        return _Wrapped(node, None, ease, ease_loc, level)

    # --- one key --------------------------------------------------------------------
    def key(self, name: str, kind: str, prop: str, w: _Wrapped, loc: Location,
            time: Fraction, here: str, group: Group | None, share: Fraction) -> Key:
        target = f"{name}.{prop}"
        what = f"{target} in {here}"
        if kind == "object" and prop in ("rotation", "orientation"):
            aim = self.scene.objects[name].fields.get("aim")
            if aim is not None:
                raise fail(loc, f"{here} keys {prop} of object '{name}', which is aimed "
                                f"(aim, line {aim.location.line}): its aim sets its "
                                "rotation; key what it aims at instead, or remove the aim")
        delta = None
        if w.by is not None:
            value, delta = self.added(name, kind, prop, w.by, what, w.by_location)
        else:
            value = self.value(name, kind, prop, w.value, what)
        if kind == "object" and prop in ("rotation", "orientation"):
            self.scene.objects[name].use_rotation(prop, loc, here, f"{here} keys")
        handles, left, right = self.handles(name, kind, prop, w, what)
        self.check_order(target, time, loc, group)
        self.last[target] = _Last(value, time, loc, group is not None)
        self.check_pace(name, kind, prop, w.ease, loc)
        return Key(target=target, time=time, value=value, ease=w.ease or "linear",
                   location=loc, delta=delta, group=group.name if group else None,
                   offset=share, handles=handles, handle_left=left, handle_right=right,
                   ease_location=w.ease_location, ease_level=w.ease_level)

    def check_order(self, target: str, time: Fraction, loc: Location,
                    group: Group | None) -> None:
        before = self.last.get(target)
        if before is not None and time < before.time:
            why = (f" (its share of group '{group.name}''s stagger)" if group else "")
            fix = "shorten the stagger or move the key frame" if group or before.staggered \
                else "move one of the two key frames"
            raise fail(loc, f"{target} is keyed at {_seconds(time)}{why}, before its "
                            f"previous key at {_seconds(before.time)} (line "
                            f"{before.location.line}); one property's keys must stay in time "
                            f"order: {fix}")

    def property_of(self, kind: str, prop: str) -> properties.Property:
        return properties.get("object", "morph") if prop.startswith("morph.") else \
            properties.get(kind, prop)

    def added(self, name: str, kind: str, prop: str, node: Node | None, what: str,
              at: Location | None = None) -> tuple[Any, Any]:
        """`{by: delta}`: the previous key's value (or the definition's) plus delta."""
        spec = self.property_of(kind, prop)
        if not spec.additive:
            can = one_of([p for p in properties.additive(kind)
                          if p in self.keyable(name, kind)])
            raise fail(at or node,
                       f"{what}: by adds to the previous key's value, and {prop} cannot be "
                       f"added to (by works for position, rotation, scale and numbers; "
                       f"here: {can}); write the value itself with value:")
        if is_null(node):
            raise fail(node, f"{what} by has no value")
        target = f"{name}.{prop}"
        previous = self.last[target].value if target in self.last else \
            self.scene.defined(name, kind, prop)
        by_what = f"{what} by"
        if spec.kind in ("number", "integer"):
            delta = units.number(node, by_what)  # type: ignore[arg-type]
            value = float(previous) + delta
            low, high = spec.low, spec.high
            too_low = low is not None and (value <= low if spec.low_open else value < low)
            too_high = high is not None and (value >= high if spec.high_open else value > high)
            if too_low or too_high:
                from animator.storyboard.units import _range_text  # the loader's wording

                raise fail(node, f"{by_what} {node.text} takes {prop} from "  # type: ignore[union-attr]
                                 f"{_number_text(float(previous))} to "
                                 f"{_number_text(value)}, but it must be "
                                 f"{_range_text(low, high, spec.low_open, spec.high_open, spec.unit)}")
            return value, delta
        if spec.kind == "scale":
            delta = units.scale(node, by_what)  # type: ignore[arg-type]
        elif spec.kind == "uv":
            delta = uv(node, by_what)  # type: ignore[arg-type]
        else:
            delta = units.vec3(node, by_what)  # type: ignore[arg-type]
        value = tuple(float(a) + float(b) for a, b in zip(previous, delta))
        return value, delta

    def value(self, name: str, kind: str, prop: str, node: Node | None, what: str):
        if is_null(node):
            raise fail(node, f"{what} has no value")
        if kind == "object" and prop.startswith("morph."):
            return units.number(node, what, low=-properties.MAX_MORPH_WEIGHT,  # type: ignore[arg-type]
                                high=properties.MAX_MORPH_WEIGHT)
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

    def handles(self, name: str, kind: str, prop: str, w: _Wrapped, what: str):
        """A Bezier key's handle type and free handles, checked against its track."""
        if w.handles is None and w.handle_left is None and w.handle_right is None:
            return None, None, None
        options = self.scene.tracks(name, kind).get(prop)
        curve = options.curve if options is not None else "linear"
        if curve != "bezier":
            node = w.handles_node or w.handle_left or w.handle_right
            owner = "the camera" if name == "camera" else f"{kind} '{name}'"
            raise fail(node, f"{what}: handles shape a curve: bezier track, and {name}.{prop} "
                             f"has curve {curve}; give {owner} tracks: "
                             f"{{{prop}: {{curve: bezier}}}}")
        spec = self.property_of(kind, prop)
        left = self.free_handle(w.handle_left, "handle_left", spec, what) \
            if w.handle_left is not None else None
        right = self.free_handle(w.handle_right, "handle_right", spec, what) \
            if w.handle_right is not None else None
        return w.handles, left, right

    def free_handle(self, node: Node, side: str, spec: properties.Property, what: str):
        """[time offset, value offset] -> (Fraction, tuple of floats)."""
        width = 1 if spec.kind in ("number", "integer") else 2 if spec.kind == "uv" else 3
        shape = ("a number" if width == 1 else "[u, v]" if width == 2 else
                 "[r, g, b]" if spec.kind == "color" else "[x, y, z]")
        example = ("[-0.3s, 0.5]" if width == 1 else "[-0.3s, [0, 0.5]]" if width == 2 else
                   "[-0.3s, [0, 0.5, 0]]")
        if side == "handle_right":
            example = example.replace("-0.3s", "0.25s")
        if not isinstance(node, Seq) or len(node.items) != 2:
            raise fail(node, f"{side} of {what} must be [time offset, value offset] like "
                             f"{example}, got {kind_name(node)}")
        time_node, value_node = node.items
        dt = signed_time(time_node, f"{side} time of {what}", self.ctx.fps)
        if side == "handle_left" and dt > 0:
            raise fail(time_node, f"{side} time of {what} must be 0 or less (the left handle "
                                  f"reaches back from its key), got {units.time_text(time_node)}")
        if side == "handle_right" and dt < 0:
            raise fail(time_node, f"{side} time of {what} must be 0 or more (the right handle "
                                  f"reaches on from its key), got {units.time_text(time_node)}")
        label = f"{side} value offset of {what}"
        if width == 1:
            offset: tuple = (units.number(value_node, label),)
        elif spec.kind == "scale":
            offset = units.scale(value_node, label)
        elif spec.kind == "color":
            offset = tuple(units.numbers(value_node, label, 3, "[r, g, b]"))
        elif spec.kind == "uv":
            offset = tuple(units.numbers(value_node, label, 2, "[u, v]"))
        else:
            if not isinstance(value_node, Seq):
                raise fail(value_node, f"{label} must be {shape} (the property's shape), got "
                                       f"{kind_name(value_node)}")
            offset = units.vec3(value_node, label)
        return dt, offset

    def morph_keys(self, name: str, node: Node | None, loc, time: Fraction, here: str,
                   outer: _Wrapped, group: Group | None, share: Fraction) -> list[Key]:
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
            prop = f"morph.{morph}"
            w = self.unwrap(entry.value, f"{name}.{prop} in {here}", outer.ease,
                            outer.ease_location, outer.ease_level)
            if w.by is None and is_null(w.value):
                raise fail(w.value or entry.key_loc, f"{name}.{prop} in {here} has no value")
            keys.append(self.key(name, "object", prop, w, entry.key_loc, time, here, group,
                                 share))
        return keys

    def texture_keys(self, name: str, node: Node | None, loc, time: Fraction, here: str,
                     outer: _Wrapped, group: Group | None, share: Fraction) -> list[Key]:
        """`texture: {offset: [u, v], repeat: [u, v]}` in a key frame (targets
        "tiles.texture.offset", "tiles.texture.repeat")."""
        what = f"{name}.texture in {here}"
        keyable = [p.partition(".")[2] for p in properties.keyable("material")
                   if p.startswith("texture.")]
        if not isinstance(node, Map):
            raise fail(node if node is not None else loc,
                       f"{what} must map {one_of(keyable)} to values like "
                       f"{{offset: [0.5, 0]}}, got {kind_name(node)}")
        ease, ease_loc, level = outer.ease, outer.ease_location, outer.ease_level
        if "ease" in node:
            ease = read_ease(node.get("ease"), f"ease of {what}")
            ease_loc, level = node.key_loc("ease"), "entity"
        keys = []
        for part, entry in node.entries.items():
            if part == "ease":
                continue
            if part not in keyable:
                if part in properties.TEXTURE_KEYS:
                    raise fail(entry.key_loc, f"{name}.texture {part} cannot be keyed (it is "
                                              f"the texture's definition); keyable: "
                                              f"{one_of(keyable)}")
                raise fail(entry.key_loc, f"unknown key '{part}' in {what}"
                                          f"{suggestion(part, keyable) or '; keyable: ' + one_of(keyable)}")
            prop = f"texture.{part}"
            w = self.unwrap(entry.value, f"{name}.{prop} in {here}", ease, ease_loc, level)
            if w.by is None and is_null(w.value):
                raise fail(w.value or entry.key_loc, f"{name}.{prop} in {here} has no value")
            keys.append(self.key(name, "material", prop, w, entry.key_loc, time, here, group,
                                 share))
        return keys

    # --- checks ---------------------------------------------------------------------
    def check_pace(self, name: str, kind: str, prop: str, ease: str | None, loc) -> None:
        if ease is None:
            return
        options = self.scene.tracks(name, kind).get(prop)
        target = f"{name}.{prop}"
        if options is not None and options.pace == "uniform" and target not in self.warned_pace:
            self.warned_pace.add(target)
            line = f" (line {options.location.line})" if options.location else ""
            self.ctx.warn(loc, f"{target} has pace: uniform{line}, so the eases on its keys "
                               "are ignored; its track's own ease shapes the motion. To ease "
                               "each segment instead, remove pace: uniform; to shape the "
                               "whole path, give its track an ease")

    def check_cones(self, keys: list[Key], here: str) -> None:
        """A spot's outer_angle stays above its inner_angle at every key (each key
        frame's values, with the latest earlier keys of the other angle)."""
        for key in keys:
            name, _, prop = key.target.partition(".")
            if name in self.cones and prop in ("inner_angle", "outer_angle"):
                inner, outer = self.cones[name]
                self.cones[name] = (key.value, outer) if prop == "inner_angle" \
                    else (inner, key.value)
        for key in keys:
            name, _, prop = key.target.partition(".")
            if name in self.cones and prop in ("inner_angle", "outer_angle"):
                inner, outer = self.cones[name]
                if not outer > inner:
                    raise fail(key.location, cone_problem(f"light '{name}' in {here}:", inner,
                                                          outer))

    def check_near_far(self, keys: list[Key], here: str) -> None:
        cameras = {k.target.partition(".")[0] for k in keys
                   if k.target.endswith((".near", ".far"))}
        for camera in cameras:
            values = {k.target.partition(".")[2]: k for k in keys
                      if k.target in (f"{camera}.near", f"{camera}.far")}
            if len(values) == 2 and values["far"].value <= values["near"].value:
                raise fail(values["far"].location,
                           f"{camera}.far in {here} must be greater than {camera}.near "
                           f"({values['near'].value:g}), got {values['far'].value:g}")

    def warn_eases(self, keys: list[Key]) -> None:
        """An ease written on the key frame (or the entity) shapes every property keyed
        there. On a smooth or bezier curve it stops the motion at an inner key (an
        ease whose slope at that end is 0), or eases the curve's flat ends a second
        time: warn once per track, at the ease, naming the track's line."""
        by_target: dict[str, list[Key]] = {}
        for key in keys:
            by_target.setdefault(key.target, []).append(key)
        for target, track_keys in by_target.items():
            name, _, prop = target.partition(".")
            kind = self.scene.kind(name)
            options = self.scene.tracks(name, kind).get(prop) if kind else None
            if options is None or options.curve not in ("smooth", "bezier") or \
                    options.pace == "uniform" or options.loop != "hold" or \
                    options.iterations != 1:
                continue
            message = _ease_problem(target, options, track_keys)
            if message:
                where, text = message
                self.ctx.warn(where, text)


def _slopes(spec: str) -> tuple[float, float] | None:
    """(slope at 0, slope at 1) of an ease, None for one that jumps at an end."""
    from animator.tweening import easing

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            f = easing.get(spec, duration=1.0)
        except (TypeError, ValueError):
            f = easing.get(spec)
    import numpy as np

    d = 1e-4
    v = np.asarray(f(np.array([0.0, d, 1.0 - d, 1.0])), dtype=np.float64)
    if abs(v[1] - v[0]) > 0.01 or abs(v[3] - v[2]) > 0.01:
        return None  # steps, hold: deliberate jumps
    return (v[1] - v[0]) / d, (v[3] - v[2]) / d


def _ease_problem(target: str, options, keys: list[Key]) -> tuple[Location, str] | None:
    implicit = 1 if keys[0].time > 0 else 0
    times = ([Fraction(0)] if implicit else []) + [k.time for k in keys]
    last = len(times) - 1
    curve = options.curve
    line = f" (line {options.location.line})" if options.location else ""
    prop = target.partition(".")[2]
    for j, key in enumerate(keys):
        i = implicit + j
        if key.ease_level not in ("keyframe", "entity") or key.ease == "linear" or i == 0 \
                or times[i] <= times[i - 1]:
            continue
        slopes = _slopes(key.ease)
        if slopes is None:
            continue
        start, end = slopes
        written = ("on the key frame" if key.ease_level == "keyframe" else
                   f"on {target.partition('.')[0]} in the key frame")
        ease_line = f" (line {key.ease_location.line})" if key.ease_location else ""
        inner_end = i < last and times[i + 1] > times[i]
        inner_start = i - 1 > 0 and times[i - 1] > times[i - 2]
        fix = (f"To pass through it, give {prop} its own ease there ({{value: ..., ease: "
               "linear}) or write the key frame's ease only on the properties that need "
               "it; to stop there on purpose, write the ease on the property itself")
        if abs(end) < _STILL and inner_end:
            return key.location, (
                f"{target} has curve: {curve}{line}, and the ease {key.ease} written "
                f"{written}{ease_line} slows it to a stop at its inner key at "
                f"{_seconds(times[i])} instead of moving through. {fix}")
        if abs(start) < _STILL and inner_start:
            return key.location, (
                f"{target} has curve: {curve}{line}, and the ease {key.ease} written "
                f"{written}{ease_line} starts it from rest at its inner key at "
                f"{_seconds(times[i - 1])} instead of moving through. {fix}")
        flat_end = i == last and _flat_end(options, key)
        flat_start = i - 1 == 0 and _flat_end(options, keys[0] if not implicit else None)
        if (abs(end) < _STILL and flat_end) or (abs(start) < _STILL and flat_start):
            which = "into its last key" if abs(end) < _STILL and flat_end else \
                "out of its first key"
            return key.location, (
                f"{target} has curve: {curve}{line}, which already eases in and out of its "
                f"first and last keys, and the ease {key.ease} written {written}{ease_line} "
                f"eases the segment {which} a second time, so it moves more slowly there "
                f"than either would. For the curve's easing alone, give {prop} ease: linear "
                "there; for the ease alone, use curve: linear")
    return None


def _flat_end(options, key: Key | None) -> bool:
    """Does the curve start or end flat at this key (the track holds beyond it)?"""
    if options.curve == "smooth":
        return True
    kind = (key.handles if key is not None and key.handles else options.handles)
    free = key is not None and (key.handle_left is not None or key.handle_right is not None)
    return kind in ("auto-clamped", "auto") and not free


def check_look_at(name: str, node: Node, objects: dict, ctx: Context) -> None:
    if name not in objects:
        kind = ctx.kinds.get(name)
        also = f" ('{name}' is {article(kind)})" if kind else suggestion(name, objects)
        raise fail(node, f"camera look_at '{name}' is not an object's name{also}; "
                         "look_at takes a point [x, y, z] or an object's name")
