"""animator.properties, the one table of settable properties: consistent in itself,
documented, and what the loader, the schema, the timeline and the frame state use."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import animator
from animator import properties
from animator.properties import PROPERTIES
from animator.scene.state import LightState, MaterialState
from animator.schema import schema
from animator.storyboard.loader import loads
from animator.storyboard.model import Light, Material

DOCS = Path(__file__).resolve().parent.parent / "docs" / "storyboard.md"
#: docs/storyboard.md's section where an owner's properties are described
SECTIONS = {"output": "## output", "render": "## render", "render.shadows": "## render",
            "camera": "## camera",
            "light": "## lights", "material": "## materials", "object": "## objects",
            "track": "## Curves and tracks"}


def _section(text: str, heading: str) -> str:
    start = text.index(f"\n{heading}\n")
    following = re.search(r"\n## ", text[start + 1:])
    return text[start: start + 1 + following.start()] if following else text[start:]


@pytest.mark.parametrize("prop", PROPERTIES, ids=lambda p: f"{p.owner}.{p.name}")
def test_the_docs_name_every_property_in_its_owner_section(prop):
    section = _section(DOCS.read_text(), SECTIONS[prop.owner])
    assert f"`{prop.name}`" in section, f"{SECTIONS[prop.owner]} does not name `{prop.name}`"


@pytest.mark.parametrize("prop", PROPERTIES, ids=lambda p: f"{p.owner}.{p.name}")
def test_every_property_is_described_and_of_a_known_kind(prop):
    assert prop.doc and prop.owner in properties.OWNERS
    assert prop.kind in (*properties.TWEEN_KINDS, "time", "fps", "size", "string", "ease",
                         "special")
    if prop.kind == "choice":
        assert prop.choices and (prop.default is None or prop.default in prop.choices)
    if prop.keyable:
        assert prop.tween_kind is not None


def test_bounds_keep_open_ends_inside():
    fov = properties.get("camera", "fov")
    low, high = fov.bounds
    assert low == properties.MIN_FOV and 180 - 1e-6 < high < 180  # closed low, open high
    near, _ = properties.get("camera", "near").bounds
    assert 0 < near < 1e-6
    assert properties.get("light", "intensity").bounds == (0, None)
    assert properties.get("object", "position").bounds == (-properties.MAX_COORDINATE,
                                                           properties.MAX_COORDINATE)
    assert properties.get("object", "rotation").bounds == (None, None)


def test_light_types_decide_what_a_light_has():
    assert properties.keyable("light", "point") == ("position", "range", "color", "intensity",
                                                    "shadows")
    assert properties.keyable("light", "directional") == ("direction", "color", "intensity",
                                                          "shadows")
    assert properties.keyable("light", "spot") == (
        "direction", "position", "range", "inner_angle", "outer_angle", "color", "intensity",
        "shadows")
    assert properties.light_only("point") == ("direction", "inner_angle", "outer_angle")
    assert properties.light_only("spot") == ()


def test_the_models_and_the_frame_state_have_a_field_per_property():
    for owner, cls in (("light", Light), ("material", Material)):
        fields = set(cls.__dataclass_fields__)
        assert {p.field for p in properties.of(owner) if p.definable} <= fields
    assert set(LightState.__dataclass_fields__) == {p.field for p in properties.state_fields("light")}
    assert set(MaterialState.__dataclass_fields__) == \
        {p.field for p in properties.state_fields("material")}
    # texture.offset is written inside `texture:`, keyed as tiles.texture.offset, and
    # held by the frame state as texture_offset
    assert "texture_offset" in MaterialState.__dataclass_fields__
    assert "texture" in MaterialState.__dataclass_fields__
    # defaults are the table's: arrays for vectors and colors
    assert np.array_equal(LightState().direction, [1.0, -1.0, -1.0])
    assert Material("m").diffuse == properties.get("material", "diffuse").default


def test_the_schema_describes_each_property_with_the_tables_words():
    s = schema()
    render = s["properties"]["render"]["anyOf"][1]["properties"]
    for prop in properties.of("render"):
        assert render[prop.name]["description"] == prop.doc
    material = s["$defs"]["named_material"]["anyOf"][1]["properties"]
    assert material["shininess"] == {"type": "number", "minimum": 0, "description":
                                     properties.get("material", "shininess").doc,
                                     "default": 8}


def test_the_timeline_keeps_the_tables_kinds_and_bounds():
    sb = loads("""
lights: {sun: {type: directional}}
objects: {ball: {mesh: box}}
keyframes:
  - at: 1s
    sun: {intensity: {value: 2, ease: in-back}}
""", "t.yaml")
    tl = animator.timeline(sb)
    assert tl.kinds["sun.intensity"] == "number" and tl.kinds["sun.direction"] == "direction"
    assert tl.kinds["camera.projection"] == "discrete"
    # in-back undershoots below the start value 1 early on; intensity stays >= 0 only
    # where the tween would go below 0, which it does not here
    assert tl.value("sun.intensity", 0.1) < 1.0
    assert tl.tracks["sun.intensity"].bounds == properties.get("light", "intensity").bounds
