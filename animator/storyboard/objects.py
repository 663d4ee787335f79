"""Objects: mesh, material, transform, parent, smoothing, morph targets and tracks.

Reading happens in two steps: `read_objects` checks each definition into an
`ObjectDraft`; once the key frames are read (they may key `orientation` on an object
that defines neither rotation nor orientation), `finish_objects` fixes each object's
rotation form and returns the Objects ordered so that every object comes after its
parent and after the object it aims at (an aim needs its target's world position).

`mesh: none` makes an empty: a transform with nothing to draw (pivots, rigs).
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass, field

import numpy as np

from animator import properties
from animator.errors import Location
from animator.storyboard import units
from animator.storyboard.context import Context
from animator.storyboard.meshes import PRIMITIVES, mesh_from_node, primitive_faces
from animator.storyboard.model import Aim, Material, Mesh, Object, TrackOptions
from animator.storyboard.names import article, NAME_RE, one_of, suggestion
from animator.storyboard.reader import check_keys, mapping
from animator.storyboard.sections import read_material, read_tracks
from animator.storyboard.values import read_value
from animator.storyboard.units import fail, is_null
from animator.storyboard.yaml_source import Map, Node, Scalar, Seq, kind_name

OBJECT_KEYS = properties.keys("object") + ("tracks",)
ROTATION_ORDERS = properties.ROTATION_ORDERS
KEYABLE = properties.keyable("object")
MORPH_RESERVED = properties.MORPH_RESERVED


@dataclass
class RotationUse:
    form: str  # "rotation" | "orientation"
    loc: Location
    where: str  # "line 4" or "key frame at 2s", for messages


@dataclass
class ObjectDraft:
    name: str
    loc: Location  # of the object's name
    fields: dict = field(default_factory=dict)
    parent_loc: Location | None = None
    rotation_use: RotationUse | None = None

    def use_rotation(self, form: str, loc: Location, where: str, keyed: str) -> None:
        """Record that `form` is used (keyed: how the message names this use)."""
        use = self.rotation_use
        if use is None:
            self.rotation_use = RotationUse(form, loc, where)
            return
        if use.form != form:
            raise fail(loc, f"{keyed} {form} of object '{self.name}', which uses "
                            f"{use.form} ({use.where}); an object uses one of rotation and "
                            "orientation, not both")


def object_value(prop: str, node: Node, what: str):
    """One keyable object property's value (definition and key frames)."""
    return read_value(properties.get("object", prop), node, what)


def _value(node: Map, key: str, what: str) -> Node:
    value = node.get(key)
    if is_null(value):
        raise fail(value, f"{what} has no value; write one or leave the key out")
    return value  # type: ignore[return-value]


def read_objects(node: Node | None, ctx: Context,
                 materials: dict[str, Material]) -> dict[str, ObjectDraft]:
    """Check every object definition; inline materials are added to `materials`."""
    if node is None:
        return {}
    section = mapping(node, "objects", example="{ball: {mesh: icosphere}}")
    _check_scene_faces(section)  # before any mesh is built
    drafts = {}
    faces = 0
    for name, entry in section.entries.items():
        drafts[name] = read_object(name, entry.value, entry.key_loc, ctx, materials)
        faces += len(drafts[name].fields["mesh"].faces)  # mesh files too, once read
        if faces > properties.MAX_SCENE_FACES:
            raise fail(entry.key_loc, _too_many_faces(name, faces))
    for draft in drafts.values():
        parent = draft.fields.get("parent")
        if parent is not None and parent not in drafts:
            kind = ctx.kinds.get(parent)
            also = f" ('{parent}' is {article(kind)})" if kind else suggestion(parent, drafts)
            raise fail(draft.parent_loc, f"object '{draft.name}' has parent '{parent}', "
                                         f"which is not an object{also}")
        aim = draft.fields.get("aim")
        if aim is not None and isinstance(aim.at, str) and aim.at not in drafts:
            kind = ctx.kinds.get(aim.at)
            also = (f" ('{aim.at}' is {article(kind)}; aim takes an object's name or a "
                    "point)" if kind else suggestion(aim.at, drafts))
            raise fail(aim.at_location, f"object '{draft.name}' aims at '{aim.at}', which "
                                        f"is not an object{also}")
    return drafts


def _too_many_faces(name: str, faces: int) -> str:
    gigabytes = faces * properties.BYTES_PER_FACE / 2**30
    return (f"object '{name}' brings the scene to {faces:,} faces (about {gigabytes:.0f} GB "
            f"to draw a frame); a storyboard may have at most "
            f"{properties.MAX_SCENE_FACES:,} faces in all: use fewer subdivisions or "
            "sections, or fewer objects")


def _check_scene_faces(section: Map) -> None:
    """The primitives' faces, counted from their parameters before anything is built:
    refused at the object that takes the scene past MAX_SCENE_FACES."""
    faces = 0
    for name, entry in section.entries.items():
        if isinstance(entry.value, Map) and "mesh" in entry.value:
            faces += primitive_faces(entry.value.get("mesh")) or 0
            if faces > properties.MAX_SCENE_FACES:
                raise fail(entry.key_loc, _too_many_faces(name, faces))


def read_object(name: str, node: Node | None, loc: Location, ctx: Context,
                materials: dict[str, Material]) -> ObjectDraft:
    what = f"object '{name}'"
    obj = mapping(node, what, loc=loc, example="{mesh: icosphere, position: [0, 1, 0]}")
    check_keys(obj, what, OBJECT_KEYS)
    draft = ObjectDraft(name, loc)
    f = draft.fields
    if "mesh" not in obj:
        raise fail(loc, f"{what} needs a mesh, e.g. mesh: icosphere or "
                        "mesh: {file: meshes/x.obj} (or mesh: none for an empty)")
    mesh_node = obj.get("mesh")
    empty = isinstance(mesh_node, Scalar) and mesh_node.kind == "str" and \
        mesh_node.text == "none"
    if empty:
        f["mesh"] = EMPTY_MESH
        f["material"] = None
        if "material" in obj:
            ctx.warn(obj.key_loc("material"), f"{what} is an empty (mesh: none): it draws "
                                              "nothing, so its material is not used")
        if "morphs" in obj:
            raise fail(obj.key_loc("morphs"), f"{what} is an empty (mesh: none): it has no "
                                              "vertices to morph")
    else:
        if isinstance(mesh_node, Scalar) and mesh_node.kind == "str" and \
                mesh_node.text not in PRIMITIVES and \
                difflib.get_close_matches(mesh_node.text, ["none"], cutoff=0.75):
            raise fail(mesh_node, f"{what} mesh '{mesh_node.text}' is not a primitive; did "
                                  "you mean 'none' (an empty: nothing to draw)?")
        f["mesh"] = mesh_from_node(mesh_node, f"{what} mesh", obj.key_loc("mesh"),
                                   ctx.meshes)
        f["material"] = _material(name, obj, ctx, materials)
    for prop in ("position", "scale", "visible", "cast_shadows", "receive_shadows"):
        if prop in obj:
            f[prop] = object_value(prop, _value(obj, prop, f"{what} {prop}"),
                                   f"{what} {prop}")
    for form in ("rotation", "orientation"):
        if form in obj:
            if "rotation" in obj and "orientation" in obj:
                later = max(obj.key_loc("rotation"), obj.key_loc("orientation"),
                            key=lambda l: (l.line, l.col))
                raise fail(later, f"object '{name}' sets both rotation and orientation; "
                                  "use one")
            f[form] = object_value(form, _value(obj, form, f"{what} {form}"),
                                   f"{what} {form}")
            key_loc = obj.key_loc(form)
            draft.rotation_use = RotationUse(form, key_loc, f"line {key_loc.line}")
    if "rotation_order" in obj:
        f["rotation_order"] = units.choice(_value(obj, "rotation_order", f"{what} "
                                                  "rotation_order"),
                                           f"{what} rotation_order", ROTATION_ORDERS)
    if "parent" in obj and not is_null(obj.get("parent")):
        parent_node = obj.get("parent")
        parent = units.string(parent_node, f"{what} parent")
        if parent == name:
            raise fail(parent_node, f"object '{name}' cannot be its own parent")
        f["parent"] = parent
        draft.parent_loc = parent_node.loc
    if "smooth" in obj:
        f["smooth"] = _smooth(_value(obj, "smooth", f"{what} smooth"), what)
    if "aim" in obj:
        f["aim"] = _aim(obj.get("aim"), name, obj.key_loc("aim"))
    morph_normals: dict = {}
    if "morphs" in obj:
        f["morphs"] = _morphs(obj.get("morphs"), name, f["mesh"], obj.key_loc("morphs"), ctx,
                              morph_normals)
    _file_normals(f, obj, name, morph_normals, ctx)
    if "tracks" in obj:
        f["tracks"] = _tracks(obj.get("tracks"), name, f.get("morphs", {}),
                              obj.key_loc("tracks"), ctx)
    return draft


#: The mesh of an empty (`mesh: none`): no vertices, no faces.
EMPTY_MESH = Mesh(vertices=np.zeros((0, 3)), faces=np.zeros((0, 3), dtype=np.int64),
                  source="none")
AIM_KEYS = ("at", "along", "axis", "up")


def _axis(node: Node, what: str) -> str:
    """'x', '-x', ... (a leading '+' is dropped)."""
    text = units.choice(node, what, properties.AIM_AXES)
    return text[1:] if text.startswith("+") else text


def _aim(node: Node | None, name: str, loc: Location) -> Aim:
    what = f"object '{name}' aim"
    aim = mapping(node, what, loc=loc, example="{at: ball, axis: -z, up: y}")
    check_keys(aim, what, AIM_KEYS)
    if ("at" in aim) == ("along" in aim):
        raise fail(aim,
                   f"{what} needs either at (an object's name or a point [x, y, z]) or "
                   "along: path, e.g. {at: ball} or {along: path}")
    at = None
    if "at" in aim:
        target = _value(aim, "at", f"{what} at")
        if isinstance(target, Scalar) and target.kind == "str":
            if target.text == name:
                raise fail(target, f"object '{name}' cannot aim at itself; aim at another "
                                   "object or a point")
            at = target.text
        elif isinstance(target, Seq):
            at = units.vec3(target, f"{what} at")
        else:
            raise fail(target, f"{what} at must be an object's name or a point [x, y, z], "
                               f"got {kind_name(target)}")
        at_loc = target.loc
    else:
        along = _value(aim, "along", f"{what} along")
        if not (isinstance(along, Scalar) and along.kind == "str" and along.text == "path"):
            raise fail(along, f"{what} along must be path (the way the object moves), got "
                              f"{kind_name(along)}")
        at_loc = along.loc
    axis = _axis(_value(aim, "axis", f"{what} axis"), f"{what} axis") if "axis" in aim \
        else "-z"
    up = _axis(_value(aim, "up", f"{what} up"), f"{what} up") if "up" in aim else "y"
    if axis.lstrip("-") == up.lstrip("-"):
        culprit = aim.key_loc("up") if "up" in aim else aim.key_loc("axis")
        raise fail(culprit, f"{what} up ({up}) must not lie along its axis ({axis}): the up "
                            "axis is the one kept near world +Y while the axis points")
    return Aim(at=at, along="along" in aim, axis=axis, up=up, location=loc, at_location=at_loc)


def _material(name: str, obj: Map, ctx: Context, materials: dict[str, Material]) -> str:
    inline = f"{name}.material"
    node = obj.get("material")
    if is_null(node):
        materials[inline] = Material(name=inline)
        return inline
    if isinstance(node, Map):
        materials[inline] = read_material(inline, node, ctx, node.loc,
                                          f"the material of object '{name}'", keyable=False)
        return inline
    if isinstance(node, Scalar) and node.kind == "str":
        if node.text not in materials or "." in node.text:
            kind = ctx.kinds.get(node.text)
            also = (f" ('{node.text}' is {article(kind)})" if kind else
                    suggestion(node.text, [m for m in materials if "." not in m]))
            raise fail(node, f"object '{name}' uses material '{node.text}', which is not "
                             f"defined under materials{also}")
        return node.text
    raise fail(node, f"object '{name}' material must be a material's name or an inline "
                     f"material like {{color: tomato}}, got {kind_name(node)}")


def _smooth(node: Node, what: str) -> float:
    if isinstance(node, Scalar) and node.kind == "bool":
        return 180.0 if node.value else 0.0
    if isinstance(node, Scalar) and node.kind == "number":
        return units.number(node, f"{what} smooth (a crease angle)", low=0, high=180,
                            unit="degrees")
    raise fail(node, f"{what} smooth must be true, false or a crease angle in degrees "
                     f"(0..180), got {kind_name(node)}")


def _file_normals(f: dict, obj: Map, name: str, morph_normals: dict, ctx: Context) -> None:
    """A mesh file's own normals are used unless the object writes `smooth` (the
    contract's default since December 2026); with morphs, only if every target carries
    normals for the same faces (they are blended with the weights)."""
    mesh = f["mesh"]
    if mesh.corner_normals is None or "smooth" in obj:
        return
    if "morphs" in f:
        lacking = [m for m in f["morphs"] if morph_normals.get(m) is None
                   or morph_normals[m].shape != mesh.corner_normals.shape]
        if lacking:
            ctx.warn(obj.key_loc("morphs"),
                     f"object '{name}': its mesh file has normals but morph "
                     f"{one_of(lacking)} has none for the same faces, so the file's normals "
                     "are not used (the crease rule of smooth is, as for a file without "
                     "normals); give every target normals, or write smooth to say so")
            return
        f["morph_normals"] = {m: morph_normals[m] for m in f["morphs"]}
    f["file_normals"] = True


def _morphs(node: Node | None, name: str, mesh, loc: Location, ctx: Context,
            normals: dict | None = None) -> dict:
    what = f"object '{name}' morphs"
    section = mapping(node, what, loc=loc, example="{squash: {file: meshes/squashed.obj}}")
    morphs = {}
    for morph, entry in section.entries.items():
        if not NAME_RE.match(morph) or morph in MORPH_RESERVED:
            raise fail(entry.key_loc, f"'{morph}' cannot name a morph: use letters, digits, "
                                      "'_' and '-', starting with a letter (and not "
                                      f"{one_of(MORPH_RESERVED)})")
        spec = mapping(entry.value, f"morph '{morph}' of object '{name}'", loc=entry.key_loc,
                       example="{file: meshes/squashed.obj}")
        check_keys(spec, f"morph '{morph}' of object '{name}'", ("file",))
        if "file" not in spec:
            raise fail(entry.key_loc, f"morph '{morph}' of object '{name}' needs a file: "
                                      "{file: meshes/squashed.obj}")
        file_node = _value(spec, "file", f"morph '{morph}' file")
        target = ctx.meshes.file(units.string(file_node, f"morph '{morph}' file"),
                                 file_node.loc)
        if len(target.vertices) != len(mesh.vertices):
            raise fail(file_node, f"morph '{morph}' of object '{name}' has "
                                  f"{len(target.vertices)} vertices but the object's mesh "
                                  f"has {len(mesh.vertices)}; a morph target needs the same "
                                  "vertices in the same order")
        if target.faces.shape != mesh.faces.shape or (target.faces != mesh.faces).any():
            ctx.warn(file_node.loc, f"morph '{morph}' of object '{name}' has the same number "
                                    "of vertices as the mesh but different faces: its "
                                    "vertices are probably in another order, and the morph "
                                    "will tear the mesh")
        morphs[morph] = target.vertices
        if normals is not None:
            normals[morph] = target.corner_normals
    return morphs


def _tracks(node: Node | None, name: str, morphs: dict, loc: Location,
            ctx: Context) -> dict[str, TrackOptions]:
    allowed = [p for p in KEYABLE if p != "morph"] + [f"morph.{m}" for m in morphs]

    def morph_problem(prop: str) -> str | None:
        if not (prop.startswith("morph.") or prop == "morph"):
            return None
        hint = (f"; object '{name}' has morphs {one_of(morphs)}" if morphs else
                f"; object '{name}' has no morphs")
        return f"write tracks of morph weights as 'morph.<name>'{hint}"

    return read_tracks(node, f"object '{name}' tracks", "an object", allowed, loc, ctx,
                       problem=morph_problem, owner_kind="object")


# ---------------------------------------------------------------- finishing

def finish_objects(drafts: dict[str, ObjectDraft]) -> dict[str, Object]:
    """Objects with their rotation form fixed, each after its parent and after the
    object it aims at."""
    _check_cycles(drafts)
    _check_aims(drafts)
    ordered: list[str] = []
    placed: set[str] = set()
    for start in drafts:  # depth first, with a stack of its own (no recursion limit)
        todo = [(start, False)]
        while todo:
            name, ready = todo.pop()
            if ready:
                ordered.append(name)
            elif name not in placed:
                placed.add(name)
                todo.append((name, True))
                todo.extend((first, False) for first in reversed(_needs(drafts[name])))
    objects = {}
    for name in ordered:
        draft = drafts[name]
        fields = dict(draft.fields)
        use = draft.rotation_use
        if use is not None and use.form == "orientation":
            fields.setdefault("orientation", (1.0, 0.0, 0.0, 0.0))
            fields["rotation"] = None
        else:
            fields.setdefault("rotation", (0.0, 0.0, 0.0))
            fields["orientation"] = None
        objects[name] = Object(name=name, **fields)
    return objects


def _needs(draft: ObjectDraft) -> list[str]:
    """The objects whose world matrices this one's needs first."""
    needs = []
    parent = draft.fields.get("parent")
    if parent is not None:
        needs.append(parent)
    aim = draft.fields.get("aim")
    if aim is not None and isinstance(aim.at, str):
        needs.append(aim.at)
    return needs


def _check_aims(drafts: dict[str, ObjectDraft]) -> None:
    """An aim must not depend on itself: aiming at an object that aims back, or at
    one that moves with the aimed object (its child), is a cycle."""
    def edges(name: str) -> list[tuple[str, str]]:
        draft = drafts[name]
        out = []
        parent = draft.fields.get("parent")
        if parent is not None:
            out.append((parent, "parent"))
        aim = draft.fields.get("aim")
        if aim is not None and isinstance(aim.at, str):
            out.append((aim.at, "aim"))
        return out

    done: set[str] = set()
    for start in drafts:
        if start in done:
            continue
        # a depth-first walk with a stack of its own: a chain of thousands of parents
        # is no RecursionError
        path: list[tuple[str, str]] = [(start, "")]  # (object, how it was reached)
        on_path: dict[str, int] = {start: 0}
        todo = [iter(edges(start))]
        while todo:
            step = next(todo[-1], None)
            if step is None:
                todo.pop()
                name, _ = path.pop()
                del on_path[name]
                done.add(name)
                continue
            name, how = step
            if name in done:
                continue
            if name in on_path:
                _cycle_error(drafts, path[on_path[name]:] + [(name, how)])
            on_path[name] = len(path)
            path.append((name, how))
            todo.append(iter(edges(name)))


#: A cycle of more objects than this is named by its first few and its length.
LONGEST_CYCLE_SHOWN = 8


def _elided(parts: list[str], objects: int) -> list[str]:
    """`parts` of a cycle of `objects` objects, past LONGEST_CYCLE_SHOWN the first three,
    their count and the last (so the error stays one readable line)."""
    if objects <= LONGEST_CYCLE_SHOWN:
        return parts
    return parts[:3] + [f"… ({objects:,} objects)"] + parts[-1:]


def _cycle_error(drafts: dict[str, ObjectDraft], cycle: list[tuple[str, str]]) -> None:
    """cycle: [(a, ''), (b, 'aim'), (a, 'aim')]: a aims at b, b aims back at a."""
    steps = []
    lines = []
    for (name, _), (nxt, how) in zip(cycle[:-1], cycle[1:]):
        draft = drafts[name]
        if how == "aim":
            loc = draft.fields["aim"].at_location
            steps.append(f"'{name}' aims at '{nxt}' (line {loc.line})")
        else:
            loc = draft.parent_loc
            steps.append(f"'{name}' is a child of '{nxt}' (line {loc.line})")
        lines.append(loc)
    first_aim = next(i for i, (_, how) in enumerate(cycle[1:]) if how == "aim")
    where = lines[first_aim]
    raise fail(where, "aim cycle: " + ", ".join(_elided(steps, len(steps))) +
               "; an aim needs its target's position first, so an object cannot aim at "
               "one that aims back at it or moves with it")


def _check_cycles(drafts: dict[str, ObjectDraft]) -> None:
    done: set[str] = set()
    for start in drafts:
        chain: list[str] = []
        name: str | None = start
        while name is not None and name not in done:
            if name in chain:
                cycle = chain[chain.index(name):] + [name]
                first = drafts[cycle[0]]
                raise fail(first.parent_loc, "parent cycle: " +
                           " -> ".join(_elided(cycle, len(cycle) - 1)) +
                           "; an object cannot be its own ancestor")
            chain.append(name)
            name = drafts[name].fields.get("parent")
        done.update(chain)
