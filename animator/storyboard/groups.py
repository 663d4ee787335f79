"""`groups:`: names for lists of objects, lights or materials, keyed together.

    groups:
      boxes: [box1, box2, box3, box4]

A group in a key frame keys each of its members (animator.storyboard.keyframes), at
the key frame's time plus the member's share of the group's `stagger`. A group's
members are of one kind, each listed once; its name shares the namespace of
objects, lights, materials and cameras.
"""
from __future__ import annotations

from dataclasses import dataclass

from animator.errors import Location
from animator.storyboard.context import Context
from animator.storyboard.names import article, suggestion
from animator.storyboard.reader import mapping
from animator.storyboard.units import fail
from animator.storyboard.yaml_source import Node, Scalar, Seq, kind_name

KINDS = ("object", "light", "material")


@dataclass(frozen=True)
class Group:
    name: str
    kind: str  # "object" | "light" | "material"
    members: tuple[str, ...]
    location: Location  # of the group's name


def read_groups(node: Node | None, ctx: Context, known: dict[str, list[str]]
                ) -> dict[str, Group]:
    """Every group; `known`: kind -> the names defined of that kind (materials
    without the inline ones)."""
    section = mapping(node, "groups", example="{boxes: [box1, box2, box3]}")
    groups = {}
    for name, entry in section.entries.items():
        groups[name] = _group(name, entry.value, entry.key_loc, ctx, known)
    return groups


def _group(name: str, node: Node | None, loc: Location, ctx: Context,
           known: dict[str, list[str]]) -> Group:
    what = f"group '{name}'"
    if not isinstance(node, Seq) or not node.items:
        raise fail(node if node is not None else loc,
                   f"{what} must be a list of names of objects, lights or materials, like "
                   f"[box1, box2, box3], got "
                   f"{'an empty list' if isinstance(node, Seq) else kind_name(node)}")
    kind = None
    first = None
    members: list[str] = []
    everything = [n for names in known.values() for n in names]
    for item in node.items:
        if not isinstance(item, Scalar) or item.kind != "str":
            raise fail(item, f"{what} lists names, got {kind_name(item)}")
        member = item.text
        member_kind = next((k for k in KINDS if member in known.get(k, ())), None)
        if member_kind is None:
            other = ctx.kinds.get(member)
            if other in ("camera", "group"):
                raise fail(item, f"{what} lists '{member}', which is {article(other)}; a "
                                 "group holds objects, lights or materials")
            raise fail(item, f"{what} lists '{member}', which is not an object, light or "
                             f"material{suggestion(member, everything)}")
        if kind is None:
            kind, first = member_kind, member
        elif member_kind != kind:
            raise fail(item, f"{what} mixes {kind}s and {member_kind}s ('{first}' is "
                             f"{article(kind)}, '{member}' {article(member_kind)}); a group "
                             "holds names of one kind")
        if member in members:
            raise fail(item, f"{what} lists '{member}' twice; each member once")
        members.append(member)
    return Group(name=name, kind=kind, members=tuple(members), location=loc)  # type: ignore[arg-type]
