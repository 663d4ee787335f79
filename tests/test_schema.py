"""The JSON Schema of the format: valid, faithful to the loader, and committed."""
from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import yaml

from animator.cli import main
from animator.errors import StoryboardError
from animator.schema import schema, schema_text
from animator.storyboard.loader import loads
from builders import small_board

jsonschema = pytest.importorskip("jsonschema")

ROOT = Path(__file__).resolve().parent.parent
STORYBOARDS = sorted((ROOT / "storyboards").glob("*.yaml"))
COMMITTED = ROOT / "docs" / "storyboard.schema.json"
MODELINE = re.compile(r"^# yaml-language-server: \$schema=(\S+)$")

BASE = small_board(
    output={"duration": None}, camera=None,
    lights={"sun": {"type": "directional", "direction": [1, -1, -1]}},
    materials={"clay": {"color": "tomato"}}, objects={"ball": {"material": "clay"}})


@pytest.fixture(scope="module")
def validator():
    s = schema()
    jsonschema.Draft202012Validator.check_schema(s)
    return jsonschema.Draft202012Validator(s)


def errors(validator, text: str) -> list[str]:
    return [e.message for e in validator.iter_errors(yaml.safe_load(text))]


def test_it_is_a_draft_2020_12_schema(validator):
    s = schema()
    assert s["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert s["properties"]["render"]["anyOf"][1]["properties"]["shading"]["default"] == "phong"


@pytest.mark.parametrize("path", STORYBOARDS, ids=lambda p: p.name)
def test_every_storyboard_is_valid(validator, path):
    assert errors(validator, path.read_text()) == []


@pytest.mark.parametrize("path", STORYBOARDS, ids=lambda p: p.name)
def test_a_modeline_points_at_the_committed_schema(path):
    first = path.read_text().splitlines()[0]
    match = MODELINE.match(first)
    if match is None:
        pytest.skip(f"{path.name} has no yaml-language-server line yet")
    assert (path.parent / match.group(1)).resolve() == COMMITTED.resolve()


@pytest.mark.parametrize("name", ["bounce.yaml", "orbit.yaml"])
def test_these_carry_the_modeline(name):
    assert MODELINE.match((ROOT / "storyboards" / name).read_text().splitlines()[0])


def test_the_committed_schema_is_up_to_date():
    assert COMMITTED.read_text() == schema_text(), \
        "regenerate it: animator schema > docs/storyboard.schema.json"


def test_schema_command_prints_it(capsys, tmp_path):
    assert main(["schema"]) == 0
    assert json.loads(capsys.readouterr().out) == schema()
    assert main(["schema", "-o", str(tmp_path / "s.json")]) == 0
    assert (tmp_path / "s.json").read_text() == schema_text()


WRONG = [
    ("a misspelt key", "ball: {mesh: {icosphere: {subdivisions: 1}}, material: clay}",
     "ball: {mesh: icosphere, positon: [0, 1, 0]}"),
    ("an unknown shading", "output: {size: [64, 48], fps: 10}",
     "output: {size: [64, 48], fps: 10}\nrender: {shading: phongg}"),
    ("a size with one number", "size: [64, 48]", "size: [64]"),
    ("a color in 0..255", "clay: {color: tomato}", "clay: {color: [255, 99, 71]}"),
    ("a misspelt color", "clay: {color: tomato}", "clay: {color: tomatoe}"),
    ("rotation and orientation", "material: clay}",
     "material: clay, rotation: [0, 0, 0], orientation: {axis: [0, 1, 0], angle: 90}}"),
    ("a key frame without at", "  - at: 1s\n", "  - label: when?\n"),
    ("a point light with a direction", "sun: {type: directional,", "sun: {type: point,"),
    ("a misspelt ease", "ball: {position: [1, 0, 0]}",
     "ball: {position: {value: [1, 0, 0], ease: out-bounse}}"),
    ("a negative time", "  - at: 1s\n", "  - at: -1s\n"),
    ("a reserved name", "  ball: {mesh:", "  camera: {mesh:"),
    ("a fov of 180", "ball: {position: [1, 0, 0]}", "camera: {fov: 180}"),
    ("an unknown primitive", "icosphere: {subdivisions: 1}", "icosahedron: {subdivisions: 1}"),
    ("too many subdivisions", "subdivisions: 1", "subdivisions: 9"),
    ("version 2", "version: 1", "version: 2"),
    ("an absolute output file", "fps: 10}", "fps: 10, file: /tmp/x.mp4}"),
]


@pytest.mark.parametrize("what,old,new", WRONG, ids=[w[0] for w in WRONG])
def test_wrong_storyboards_fail_the_schema_and_the_loader(validator, what, old, new):
    assert old in BASE
    text = BASE.replace(old, new, 1)
    assert errors(validator, text), f"the schema accepts {what}"
    with pytest.raises(StoryboardError):
        loads(text, "wrong.yaml")


RIGHT = [
    ("a color name in capitals", "clay: {color: tomato}", "clay: {color: Tomato}"),
    ("a YAML 1.1 boolean", "material: clay}", "material: clay, visible: yes}"),
    ("an NTSC rate", "fps: 10}", "fps: 30000/1001}"),
    ("a time in frames", "  - at: 1s\n", "  - at: 10f\n"),
    ("a wrapped value with its ease", "ball: {position: [1, 0, 0]}",
     'ball: {position: {value: [1, 0, 0], ease: "cubic-bezier(0.25, 0.1, 0.25, 1)"}}'),
    ("a primitive with no parameters", "{icosphere: {subdivisions: 1}}", "{icosphere: }"),
    ("an orientation key", "ball: {position: [1, 0, 0]}",
     "ball: {orientation: {axis: [0, 1, 0], angle: 90}}"),
    ("tracks on a material", "clay: {color: tomato}",
     "clay: {color: tomato, tracks: {shininess: {curve: smooth}}}"),
    ("an empty storyboard", BASE, ""),
]


@pytest.mark.parametrize("what,old,new", RIGHT, ids=[r[0] for r in RIGHT])
def test_what_the_loader_accepts_the_schema_accepts(validator, what, old, new):
    text = BASE.replace(old, new, 1)
    loads(text, "right.yaml")  # the loader takes it...
    assert errors(validator, text) == [], f"the schema refuses {what}"


def test_the_enums_are_the_loaders():
    from animator import easing, properties
    from animator.storyboard import objects, sections
    from animator.storyboard.meshes import PRIMITIVES

    s = schema()
    d = s["$defs"]
    assert d["shading"]["enum"] == list(properties.SHADINGS)
    out = s["properties"]["output"]["anyOf"][1]["properties"]
    assert out["quality"]["enum"] == list(properties.QUALITIES)
    assert set(out) == set(sections.OUTPUT_KEYS)
    cam = s["properties"]["camera"]["anyOf"][1]["properties"]
    assert cam["projection"]["enum"] == list(properties.PROJECTIONS)
    assert set(cam) == set(sections.CAMERA_KEYS) | {"tracks"}
    light = s["properties"]["lights"]["anyOf"][1]["additionalProperties"]["anyOf"][1]
    assert light["properties"]["type"]["enum"] == list(properties.LIGHT_TYPES)
    assert set(light["properties"]) == set(sections.LIGHT_KEYS) | {"tracks"}
    material = d["named_material"]["anyOf"][1]["properties"]
    assert set(material) == set(sections.MATERIAL_KEYS) | {"tracks"}
    track = d["track"]["anyOf"][1]["properties"]
    assert track["curve"]["enum"] == list(properties.CURVES)
    assert track["loop"]["enum"] == list(properties.LOOPS)
    assert set(track) == set(sections.TRACK_KEYS)
    obj = s["properties"]["objects"]["anyOf"][1]["additionalProperties"]["properties"]
    assert set(obj) == set(objects.OBJECT_KEYS)
    assert obj["rotation_order"]["enum"] == list(objects.ROTATION_ORDERS)
    assert d["mesh"]["anyOf"][0]["enum"] == list(PRIMITIVES) + ["none"]  # none: an empty
    assert track["handles"]["enum"] == list(properties.HANDLE_TYPES)
    assert track["smoothing"]["enum"] == list(properties.SMOOTHINGS)
    assert track["direction"]["enum"] == list(properties.DIRECTIONS)
    assert d["stagger"]["anyOf"][1]["properties"]["from"]["enum"] == \
        list(properties.STAGGER_FROM)
    eases = d["ease"]["anyOf"][0]["enum"]
    assert set(eases) == {n for n in easing.names() if "(" not in n}
