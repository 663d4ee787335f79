"""One property's value, read by its entry in animator.properties.

`read_value(prop, node, what)` reads what a definition or a key frame writes for a
property (its kind, bounds and choices are the table's), so the sections, objects and
key frames read every property the same way, with the same messages.
"""
from __future__ import annotations

from animator.properties import Property
from animator.storyboard import units
from animator.storyboard.context import Context
from animator.storyboard.units import fail
from animator.storyboard.yaml_source import Node, Scalar, Seq, render


def look_at(node: Node, what: str, limit: float | None = None
            ) -> tuple[float, float, float] | str:
    """A point (each coordinate within +-`limit`), or an object's name (checked by the
    caller)."""
    if isinstance(node, Scalar) and node.kind == "str":
        return node.text
    if not isinstance(node, Seq):
        raise fail(node, f"{what} must be a point [x, y, z] or an object's name, "
                         f"got {render(node)}")
    return units.vec3(node, what, limit=limit)


def uv(node: Node, what: str) -> tuple[float, float]:
    """[u, v], or one number for both (texture offsets and repeats)."""
    if isinstance(node, Scalar) and node.kind == "number":
        value = units.number(node, what)
        return (value, value)
    u, v = units.numbers(node, what, 2, "[u, v]")
    return (u, v)


def read_value(prop: Property, node: Node, what: str, ctx: Context | None = None):
    """The value `node` writes for `prop` (a float, a tuple, a str, a bool)."""
    kind = prop.kind
    if kind == "number":
        value = units.number(node, what, low=prop.low, high=prop.high,
                             low_open=prop.low_open, high_open=prop.high_open, unit=prop.unit)
        if prop.warn_above is not None and value > prop.warn_above and ctx is not None:
            ctx.warn(node.loc, f"{what} is {node.text}: {prop.warn_text}")
        if prop.warn_below is not None and value < prop.warn_below and ctx is not None:
            ctx.warn(node.loc, f"{what} is {node.text}: {prop.warn_below_text}"
                               f"{_radians_hint(value) if prop.unit == 'degrees' else ''}")
        return value
    if kind == "integer":
        return units.integer(node, what, prop.low, prop.high)  # type: ignore[arg-type]
    if kind in ("vector", "euler"):
        return units.vec3(node, what, nonzero=prop.nonzero, limit=prop.high)
    if kind == "direction":
        return units.vec3(node, what, nonzero=True, limit=prop.high)
    if kind == "scale":
        return units.scale(node, what, limit=prop.high)
    if kind == "uv":
        return uv(node, what)
    if kind == "quaternion":
        return units.orientation(node, what)
    if kind == "color":
        return units.color(node, what)
    if kind == "choice":
        return units.choice(node, what, prop.choices)
    if kind == "boolean":
        return units.boolean(node, what)
    if kind == "target":
        return look_at(node, what, prop.high)
    raise AssertionError(f"{prop.owner}.{prop.name} ({kind}) is read by its own code")


def _radians_hint(degrees: float) -> str:
    """'; if you meant radians, 0.7 rad is 40.1 degrees' for an angle that reads as one."""
    import math

    if not 0 < degrees <= math.pi or math.degrees(degrees) < 5:
        return ""  # only where the radians would make a usual angle
    return (f"; if you meant radians, {degrees:g} rad is {math.degrees(degrees):.3g} "
            "degrees: write that")
