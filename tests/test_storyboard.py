"""The storyboard loader: defaults, every key of the contract, exact times, and every
kind of error at its exact line and column."""
from __future__ import annotations

import math
import textwrap
import warnings
from fractions import Fraction

import pytest
from hypothesis import given, settings, strategies as st

import animator
from animator.errors import Location, StoryboardError, StoryboardWarning
from animator.storyboard import load
from animator.storyboard.model import (
    Camera, Light, Material, Output, RenderSettings, Storyboard, TrackOptions,
)


def write(tmp_path, text: str, name: str = "scene.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).lstrip("\n"), encoding="utf-8")
    return path


def load_text(tmp_path, text: str) -> Storyboard:
    return load(write(tmp_path, text))


def error(tmp_path, text: str, line: int, col: int | None = None,
          *fragments: str) -> StoryboardError:
    """Loading `text` fails at `line` (and `col`), with every fragment in the message."""
    path = write(tmp_path, text)
    with pytest.raises(StoryboardError) as info:
        load(path)
    err = info.value
    assert isinstance(err.location, Location), err
    assert err.location.file == str(path)
    assert err.location.line == line, str(err)
    if col is not None:
        assert err.location.col == col, str(err)
    for fragment in fragments:
        assert fragment in err.message, f"{fragment!r} not in {err.message!r}"
    assert str(err).startswith(f"{path}:{line}:")
    return err


# ---------------------------------------------------------------- defaults

def test_minimal_storyboard_gets_every_default(tmp_path):
    sb = load_text(tmp_path, """
        objects:
          ball: {mesh: icosphere}
    """)
    assert sb.name == "scene"
    assert sb.title is None
    assert sb.output == Output()
    assert sb.output.size == (640, 480) and sb.output.fps == 30
    assert sb.output.duration == 0 and sb.output.loop is False
    assert sb.output.background == (0.0, 0.0, 0.0)
    assert sb.output.file is None and sb.output.quality == "good"
    assert sb.render == RenderSettings()
    assert sb.render.shading == "phong" and sb.render.ambient == 0.25
    assert sb.render.cull == "back" and sb.render.antialias == 1
    assert sb.render.encoding == "srgb" and sb.render.tone == "radiometric"
    assert sb.render.line_color is None
    assert sb.camera == Camera()
    assert sb.camera.position == (0, 0, 5) and sb.camera.look_at == (0, 0, 0)
    assert sb.camera.up == (0, 1, 0) and sb.camera.fov == 45
    assert (sb.camera.near, sb.camera.far) == (0.1, 100)
    assert sb.camera.projection == "perspective" and sb.camera.height == 2
    assert sb.lights == {"default-light": Light(name="default-light")}
    assert sb.lights["default-light"].direction == (1, -1, -1)
    assert sb.lights["default-light"].color == (1, 1, 1)
    assert sb.lights["default-light"].intensity == 1
    ball = sb.objects["ball"]
    assert ball.material == "ball.material"
    assert sb.materials == {"ball.material": Material(name="ball.material")}
    m = sb.materials["ball.material"]
    assert (m.color, m.diffuse, m.specular, m.shininess, m.shading) == \
        ((1, 1, 1), 0.8, 0.5, 8, None)
    assert ball.position == (0, 0, 0) and ball.rotation == (0, 0, 0)
    assert ball.orientation is None and ball.rotation_order == "xyz"
    assert ball.scale == (1, 1, 1) and ball.parent is None and ball.visible is True
    assert ball.smooth == 30.0 and ball.morphs == {} and ball.tracks == {}
    assert ball.mesh.faces.shape == (1280, 3)
    assert sb.keyframes == ()
    assert sb.source_text.startswith("objects:")


def test_empty_file_is_an_empty_storyboard(tmp_path):
    sb = load_text(tmp_path, "# nothing yet\n")
    assert sb.objects == {} and sb.keyframes == () and sb.output.duration == 0
    assert list(sb.lights) == ["default-light"]


def test_empty_lights_mapping_gives_the_default_light(tmp_path):
    sb = load_text(tmp_path, "lights: {}\n")
    assert list(sb.lights) == ["default-light"]


# ---------------------------------------------------------------- every key

FULL = """
    version: 1
    title: Every key
    output:
      size: [320, 240]
      fps: 30000/1001
      duration: 90f
      loop: true
      background: "#102030"
      file: renders/full.mp4
      quality: best
    render:
      shading: blinn-phong
      ambient: 0.1
      cull: none
      antialias: 3
      encoding: linear
      tone: printer
      line_color: red
    camera:
      position: [1, 2, 3]
      look_at: ball
      up: [0, 0, 1]
      fov: 35
      near: 0.5
      far: 50
      projection: orthographic
      height: 4
    lights:
      sun: {type: directional, direction: [0, -1, 0], color: [1, 0.5, 0], intensity: 0.7}
      lamp: {type: point, position: [1, 1, 1], range: 3, color: white, intensity: 2}
    materials:
      clay: {color: tomato, diffuse: 0.6, specular: 0.2, shininess: 12, shading: flat}
    objects:
      base:
        mesh: box
        material: clay
      ball:
        mesh: {uv_sphere: {radius: 0.5, segments: 8, rings: 4}}
        material: {color: "#0f0", shininess: 3}
        position: [1, 0, 0]
        rotation: [10, 20, 30]
        rotation_order: zyx
        scale: 2
        parent: base
        visible: false
        smooth: 45
        tracks:
          position: {curve: tcb, tension: 0.5, continuity: -0.5, bias: 0.25, clamp: true,
                     loop: ping-pong}
          rotation: {curve: smooth, pace: uniform, ease: in-out-sine, loop: cycle}
      top:
        mesh: cone
        orientation: {axis: [0, 0, 2], angle: 90}
        scale: [1, 2, 3]
        smooth: true
    keyframes:
      - at: 0
        label: start
      - at: 1s
        label: 42
        ease: in-quad
        ball: {position: [2, 0, 0], rotation: [0, 0, 90], scale: [1, 1, 1], visible: true}
        top: {orientation: {quaternion: [0, 0, 2, 0]}}
        sun: {color: "#ffd0a0", intensity: 0.5, direction: [1, -1, 0]}
        lamp: {position: [0, 2, 0], range: 5}
        clay: {color: [0, 0, 1], diffuse: 0.5, specular: 0.1, shininess: 20, shading: gouraud}
        camera: {position: [0, 0, 9], look_at: [0, 1, 0], up: [0, 1, 0], fov: 60,
                 near: 1, far: 20, height: 3}
"""


@pytest.mark.filterwarnings("ignore:.*pace. uniform:UserWarning")
def test_every_key_is_read(tmp_path):
    sb = load_text(tmp_path, FULL)
    assert sb.title == "Every key"
    o = sb.output
    assert o.size == (320, 240) and o.fps == Fraction(30000, 1001)
    assert o.duration == Fraction(90 * 1001, 30000) and o.loop is True
    assert o.background == (0x10 / 255, 0x20 / 255, 0x30 / 255)
    assert o.file == "renders/full.mp4" and o.quality == "best"
    assert sb.render == RenderSettings("blinn-phong", 0.1, "none", 3, "linear", "printer",
                                       (1.0, 0.0, 0.0))
    assert sb.camera == Camera((1, 2, 3), "ball", (0, 0, 1), 35, 0.5, 50, "orthographic", 4)
    assert sb.lights["sun"] == Light("sun", "directional", direction=(0, -1, 0),
                                     color=(1, 0.5, 0), intensity=0.7)
    assert sb.lights["lamp"] == Light("lamp", "point", position=(1, 1, 1), range=3,
                                      color=(1, 1, 1), intensity=2)
    assert sb.materials["clay"] == Material("clay", (1.0, 99 / 255, 71 / 255), 0.6, 0.2, 12,
                                            "flat")
    assert sb.materials["ball.material"] == Material("ball.material", (0, 1, 0), shininess=3)
    assert "top.material" in sb.materials
    assert list(sb.objects) == ["base", "ball", "top"]
    ball = sb.objects["ball"]
    assert ball.material == "ball.material" and sb.objects["base"].material == "clay"
    assert ball.position == (1, 0, 0) and ball.rotation == (10, 20, 30)
    assert ball.orientation is None and ball.rotation_order == "zyx"
    assert ball.scale == (2, 2, 2) and ball.parent == "base" and ball.visible is False
    assert ball.smooth == 45
    assert ball.mesh.source == "uv_sphere(radius=0.5, segments=8, rings=4)"
    pos, rot = ball.tracks["position"], ball.tracks["rotation"]
    assert (pos.curve, pos.tension, pos.continuity, pos.bias, pos.clamp, pos.loop) == \
        ("tcb", 0.5, -0.5, 0.25, True, "ping-pong")
    assert (rot.curve, rot.pace, rot.ease, rot.loop) == ("smooth", "uniform", "in-out-sine",
                                                         "cycle")
    assert pos.location.line == 48
    top = sb.objects["top"]
    assert top.rotation is None and top.smooth == 180.0 and top.scale == (1, 2, 3)
    w, x, y, z = top.orientation
    assert (w, x, y) == pytest.approx((math.cos(math.pi / 4), 0, 0))
    assert z == pytest.approx(math.sin(math.pi / 4))

    first, second = sb.keyframes
    assert first.time == 0 and first.label == "start" and first.keys == ()
    assert second.time == 1 and second.label == "42"
    keys = {k.target: k for k in second.keys}
    assert set(keys) == {
        "ball.position", "ball.rotation", "ball.scale", "ball.visible", "top.orientation",
        "sun.color", "sun.intensity", "sun.direction", "lamp.position", "lamp.range",
        "clay.color", "clay.diffuse", "clay.specular", "clay.shininess", "clay.shading",
        "camera.position", "camera.look_at", "camera.up", "camera.fov", "camera.near",
        "camera.far", "camera.height"}
    assert all(k.ease == "in-quad" and k.time == 1 for k in second.keys)
    assert keys["ball.visible"].value is True
    assert keys["top.orientation"].value == (0, 0, 1, 0)
    assert keys["sun.color"].value == (1.0, 0xd0 / 255, 0xa0 / 255)
    assert keys["clay.shading"].value == "gouraud"
    assert keys["camera.look_at"].value == (0, 1, 0)
    assert keys["ball.position"].location.line == 62
    assert sb.keys() == list(second.keys)
    assert animator.timeline(sb) is not None  # the model is what the timeline expects


@pytest.mark.filterwarnings("ignore:.*pace. uniform:UserWarning")
def test_locations_of_every_key(tmp_path):
    sb = load_text(tmp_path, FULL)
    assert sb.locations["output.size"].line == 4
    assert sb.locations["output.size"].col == 3
    assert sb.locations["objects.ball.mesh"].line == 38
    assert sb.locations["objects.ball.mesh.uv_sphere.segments"].line == 38
    assert sb.locations["keyframes.1"].line == 59
    assert sb.locations["keyframes.1.ball.position"].line == 62
    assert sb.locations["keyframes.1.ball.position"].col == 12
    assert sb.where("objects.ball.tracks.position.curve.nothing") == \
        sb.locations["objects.ball.tracks.position.curve"]
    assert sb.where("nowhere") is None


# ---------------------------------------------------------------- times

@pytest.mark.parametrize("written, expected", [
    ("0.1", Fraction(1, 10)), ("0.1s", Fraction(1, 10)), ("1.5s", Fraction(3, 2)),
    ("500ms", Fraction(1, 2)), ("2", Fraction(2)), ("15f", Fraction(1, 2)),
    ("'2.5'", Fraction(5, 2)), ("1e1", Fraction(10)), ("0.333", Fraction(333, 1000)),
])
def test_times_are_exact(tmp_path, written, expected):
    sb = load_text(tmp_path, f"keyframes:\n  - at: {written}\n")
    assert sb.keyframes[0].time == expected
    assert isinstance(sb.keyframes[0].time, Fraction)
    assert sb.output.duration == expected


def test_frames_at_an_ntsc_rate(tmp_path):
    sb = load_text(tmp_path, """
        output: {fps: 30000/1001}
        keyframes:
          - at: 45f
    """)
    assert sb.output.fps == Fraction(30000, 1001)
    assert sb.keyframes[0].time == Fraction(45 * 1001, 30000)


@pytest.mark.parametrize("written, expected", [
    ("24", Fraction(24)), ("29.97", Fraction(2997, 100)), ("'24000/1001'", Fraction(24000, 1001)),
])
def test_fps_forms(tmp_path, written, expected):
    assert load_text(tmp_path, f"output: {{fps: {written}}}\n").output.fps == expected


def test_explicit_duration_and_cuts(tmp_path):
    sb = load_text(tmp_path, """
        output: {duration: 5s}
        objects:
          ball: {mesh: icosphere}
        keyframes:
          - at: 1s
            ball: {position: [0, 1, 0]}
          - at: 1s
            label: a cut
            ball: {position: [0, 2, 0]}
    """)
    assert sb.output.duration == 5
    assert [kf.time for kf in sb.keyframes] == [1, 1]


# ---------------------------------------------------------------- values

@pytest.mark.parametrize("written, expected", [
    ("tomato", (1.0, 99 / 255, 71 / 255)),
    ("Tomato", (1.0, 99 / 255, 71 / 255)),
    ("rebeccapurple", (0x66 / 255, 0x33 / 255, 0x99 / 255)),
    ("grey", (128 / 255,) * 3),
    ('"#ff8000"', (1.0, 128 / 255, 0.0)),
    ('"#F80"', (1.0, 136 / 255, 0.0)),
    ("[0.5, 0, 1]", (0.5, 0.0, 1.0)),
])
def test_colors(tmp_path, written, expected):
    sb = load_text(tmp_path, f"output: {{background: {written}}}\n")
    assert sb.output.background == pytest.approx(expected)


def test_all_css_named_colors():
    from animator.storyboard.css_colors import CSS_COLORS
    assert len(CSS_COLORS) == 148
    assert CSS_COLORS["tomato"] == "#ff6347" and CSS_COLORS["lightgoldenrodyellow"] == "#fafad2"


def test_orientation_forms_are_unit_quaternions(tmp_path):
    sb = load_text(tmp_path, """
        objects:
          a: {mesh: box, orientation: {quaternion: [2, 0, 0, 0]}}
          b: {mesh: box, orientation: {axis: [0, 5, 0], angle: 180}}
        keyframes:
          - at: 1
            c: {orientation: {axis: [1, 0, 0], angle: 90}}
    """.replace("        keyframes:", "          c: {mesh: box}\n        keyframes:"))
    assert sb.objects["a"].orientation == (1, 0, 0, 0)
    assert sb.objects["b"].orientation == pytest.approx((0, 0, 1, 0), abs=1e-12)
    c = sb.objects["c"]  # keyed with orientation only: it uses orientation
    assert c.rotation is None and c.orientation == (1, 0, 0, 0)
    (key,) = sb.keys()
    assert key.value == pytest.approx((math.sqrt(0.5), math.sqrt(0.5), 0, 0))


def test_nearest_ease_wins(tmp_path):
    sb = load_text(tmp_path, """
        objects:
          ball: {mesh: icosphere}
          box: {mesh: box}
        keyframes:
          - at: 1
            ease: in-quad
            ball:
              ease: out-bounce
              position: {value: [0, 1, 0], ease: "cubic-bezier(0.1, 0.7, 1.0, 0.1)"}
              scale: 2
            box: {position: [1, 1, 1]}
            camera: {fov: 30}
          - at: 2
            box: {position: [0, 0, 0]}
    """)
    keys = {(k.target, k.time): k for k in sb.keys()}
    assert keys["ball.position", 1].ease == "cubic-bezier(0.1, 0.7, 1.0, 0.1)"
    assert keys["ball.position", 1].value == (0, 1, 0)
    assert keys["ball.scale", 1].ease == "out-bounce"
    assert keys["ball.scale", 1].value == (2, 2, 2)
    assert keys["box.position", 1].ease == "in-quad"
    assert keys["camera.fov", 1].ease == "in-quad"
    assert keys["box.position", 2].ease == "linear"


def test_morph_weights_are_keyed(tmp_path):
    import trimesh
    (tmp_path / "m").mkdir()
    base = trimesh.creation.box()
    (tmp_path / "m" / "base.obj").write_text(base.export(file_type="obj"))
    squashed = base.copy()
    squashed.vertices[:, 1] *= 0.5
    (tmp_path / "m" / "squashed.obj").write_text(squashed.export(file_type="obj"))
    sb = load_text(tmp_path, """
        objects:
          ball:
            mesh: {file: m/base.obj}
            morphs:
              squash: {file: m/squashed.obj}
              stretch: {file: m/squashed.obj}
            tracks:
              morph.squash: {curve: smooth}
        keyframes:
          - at: 1
            ball: {morph: {squash: 0.7, stretch: {value: 0.2, ease: in-sine}}}
          - at: 2
            ball: {morph: {value: {squash: 0}, ease: out-sine}}
    """)
    ball = sb.objects["ball"]
    assert set(ball.morphs) == {"squash", "stretch"}
    assert ball.morphs["squash"].shape == ball.mesh.vertices.shape
    assert ball.tracks["morph.squash"].curve == "smooth"
    keys = [(k.target, k.time, k.value, k.ease) for k in sb.keys()]
    assert keys == [("ball.morph.squash", 1, 0.7, "linear"),
                    ("ball.morph.stretch", 1, 0.2, "in-sine"),
                    ("ball.morph.squash", 2, 0.0, "out-sine")]


def test_parents_come_first(tmp_path):
    sb = load_text(tmp_path, """
        objects:
          moon: {mesh: icosphere, parent: planet}
          planet: {mesh: icosphere, parent: star}
          star: {mesh: icosphere}
          comet: {mesh: icosphere}
    """)
    assert list(sb.objects) == ["star", "planet", "moon", "comet"]


def test_a_chain_of_thousands_of_parents_loads(tmp_path):
    # the aim check and the ordering recursed once per parent: RecursionError, exit 1
    chain = "".join(f"  o{i}: {{mesh: none, parent: o{i + 1}}}\n" for i in range(3000))
    sb = load(write(tmp_path, "objects:\n" + chain + "  o3000: {mesh: box}\n"
                              "  eye: {mesh: box, aim: {at: o0}}\n"))
    assert list(sb.objects)[:2] == ["o3000", "o2999"] and list(sb.objects)[-2:] == ["o0", "eye"]


def test_look_at_an_object_and_keyed_look_at(tmp_path):
    sb = load_text(tmp_path, """
        camera: {look_at: ball}
        objects:
          ball: {mesh: icosphere}
        keyframes:
          - at: 1
            camera: {look_at: ball}
    """)
    assert sb.camera.look_at == "ball"
    assert sb.keys()[0].value == "ball"


def test_yaml_anchors_and_merge_keys(tmp_path):
    sb = load_text(tmp_path, """
        materials:
          base: &base {color: tomato, shininess: 20}
          other: {<<: *base, shininess: 4}
    """)
    assert sb.materials["other"].color == sb.materials["base"].color
    assert sb.materials["other"].shininess == 4


def test_default_light_can_be_keyed(tmp_path):
    sb = load_text(tmp_path, """
        keyframes:
          - at: 1
            default-light: {intensity: 0.5}
    """)
    assert sb.keys()[0].target == "default-light.intensity"


# ---------------------------------------------------------------- errors

def test_yaml_syntax_error(tmp_path):
    error(tmp_path, """
        output:
          size: [640, 480
        objects: {}
    """, 3, None, "YAML syntax error")


def test_yaml_bad_indentation(tmp_path):
    error(tmp_path, """
        output:
          size: [640, 480]
         fps: 30
    """, 3, 2, "YAML syntax error")


def test_tab_indentation(tmp_path):
    error(tmp_path, "output:\n\tsize: [1, 2]\n", 2, 1, "YAML syntax error")


def test_python_tags_are_refused_not_run(tmp_path):
    marker = tmp_path / "pwned"
    error(tmp_path, f"""
        title: !!python/object/apply:os.system ["touch {marker}"]
    """, 1, 8, "!!python/object/apply:os.system", "not allowed")
    assert not marker.exists()
    error(tmp_path, 'title: !!python/name:os.system ""\n', 1, 8, "not allowed")
    error(tmp_path, "title: !custom x\n", 1, 8, "'!custom' is not allowed")
    error(tmp_path, "title: !!binary aGVsbG8=\n", 1, 8, "!!binary")


def test_duplicate_keys(tmp_path):
    error(tmp_path, """
        objects:
          ball:
            mesh: icosphere
            position: [0, 0, 0]
            position: [1, 0, 0]
    """, 5, 5, "duplicate key 'position'", "line 4")


def test_alias_bombs_and_recursion(tmp_path):
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    path = write(tmp_path, "\n".join(lines) + "\n")
    with pytest.raises(StoryboardError, match="aliases"):
        load(path)
    error(tmp_path, "title: &a [*a]\n", 1, None, "recursive")


def test_unknown_top_level_key(tmp_path):
    error(tmp_path, """
        version: 1
        objets: {}
    """, 2, 1, "unknown key 'objets' in the storyboard; did you mean 'objects'?")


def test_unknown_object_key_with_suggestion(tmp_path):
    error(tmp_path, """
        objects:
          ball:
            mesh: icosphere
            positon: [0, 1, 0]
    """, 4, 5, "unknown key 'positon' in object 'ball'; did you mean 'position'?")


def test_unknown_keys_everywhere(tmp_path):
    error(tmp_path, "output: {szie: [1, 2]}\n", 1, 10, "'szie'", "did you mean 'size'")
    error(tmp_path, "render: {shadng: flat}\n", 1, 10, "did you mean 'shading'")
    error(tmp_path, "camera: {fovy: 3}\n", 1, 10, "did you mean 'fov'")
    error(tmp_path, "lights: {sun: {colour: red}}\n", 1, 16, "did you mean 'color'")
    error(tmp_path, "materials: {m: {shinyness: 3}}\n", 1, 17, "did you mean 'shininess'")
    error(tmp_path, "objects: {b: {mesh: box, tracks: {position: {curv: step}}}}\n", 1, 46,
          "did you mean 'curve'")


def test_unknown_names_in_keyframes(tmp_path):
    error(tmp_path, """
        objects:
          ball: {mesh: icosphere}
        keyframes:
          - at: 1
            bal: {position: [0, 0, 0]}
    """, 5, 5, "unknown name 'bal' in key frame at 1s; did you mean 'ball'?")
    error(tmp_path, """
        objects:
          ball: {mesh: icosphere}
        keyframes:
          - at: 1
            ball: {postion: [0, 0, 0]}
    """, 5, 12, "unknown key 'postion'", "did you mean 'position'?")
    error(tmp_path, """
        objects:
          ball: {mesh: icosphere}
        keyframes:
          - at: 1
            ball: {mesh: box}
    """, 5, 12, "mesh of object 'ball' cannot be keyed")
    error(tmp_path, """
        keyframes:
          - at: 1
            camera: {projection: orthographic}
    """, 3, 14, "projection of the camera cannot be keyed")


def test_unknown_material_and_parent_names(tmp_path):
    error(tmp_path, """
        materials: {clay: {}}
        objects:
          ball: {mesh: icosphere, material: cley}
    """, 3, 37, "material 'cley'", "did you mean 'clay'?")
    error(tmp_path, """
        objects:
          ball: {mesh: icosphere, parent: bal}
    """, 2, 35, "parent 'bal'", "did you mean 'ball'?")
    error(tmp_path, """
        camera: {look_at: bal}
        objects:
          ball: {mesh: icosphere}
    """, 1, 19, "look_at 'bal'", "did you mean 'ball'?")


def test_bad_names(tmp_path):
    error(tmp_path, "objects:\n  2ball: {mesh: box}\n", 2, 3, "'2ball' is not a valid name")
    error(tmp_path, "lights:\n  camera: {}\n", 2, 3, "'camera' is reserved")
    error(tmp_path, "materials:\n  a.b: {}\n", 2, 3, "not a valid name")
    error(tmp_path, """
        materials:
          ball: {}
        objects:
          ball: {mesh: box}
    """, 4, 3, "'ball' is used by both a material (line 2) and an object")


@pytest.mark.parametrize("size", ["[640]", "[640, 0]", "[640, -480]", "[640.5, 480]",
                                  "640", "[a, b]", "[640, 480, 3]"])
def test_frame_size_must_be_two_positive_integers(tmp_path, size):
    error(tmp_path, f"output:\n  size: {size}\n", 2, None,
          "output.size must be [width, height] with 2 positive integers, got")


def test_frame_size_message_and_limit(tmp_path):
    error(tmp_path, "output:\n  size: [640]\n", 2, 9,
          "output.size must be [width, height] with 2 positive integers, got [640]")
    error(tmp_path, "output:\n  size: [100000, 480]\n", 2, 10, "at most 8192")


@pytest.mark.parametrize("text, line, col, fragment", [
    ("output: {fps: 0}", 1, 15, "output.fps must be from 1/10"),
    ("output: {fps: 1/0}", 1, 15, "output.fps must be"),
    ("output: {fps: fast}", 1, 15, "output.fps must be"),
    ("output: {loop: 1}", 1, 16, "output.loop must be true or false"),
    ("output: {quality: ultra}", 1, 19, "one of 'draft', 'good' or 'best'"),
    ("output: {file: /tmp/x.mp4}", 1, 16, "must be a relative path"),
    ("output: {file: ../x.mp4}", 1, 16, "must not contain '..'"),
    ("output: {file: renders/../../x.mp4}", 1, 16, "must not contain '..'"),
    ("output: {duration: -1s}", 1, 20, "must not be negative"),
    ("render: {shading: toon}", 1, 19, "render.shading must be one of"),
    ("render: {ambient: 1.5}", 1, 19, "render.ambient must be in [0, 1]"),
    ("render: {antialias: 8}", 1, 21, "in [1, 4]"),
    ("render: {antialias: 2.5}", 1, 21, "whole number"),
    ("render: {cull: front}", 1, 16, "'back' or 'none'"),
    ("render: {encoding: rgb}", 1, 20, "did you mean 'srgb'"),
    ("render: {tone: negative}", 1, 16, "'radiometric' or 'printer'"),
    ("camera: {fov: 180}", 1, 15, "camera.fov must be in [0.01, 180) degrees"),
    ("camera: {fov: '45'}", 1, 15, "without quotes"),
    ("camera: {near: 0}", 1, 16, "camera.near must be in (0, 1e9]"),
    ("camera: {near: 2, far: 1}", 1, 24, "camera.far must be greater than camera.near"),
    ("camera: {height: -1}", 1, 18, "in [1e-6, 1e9]"),
    ("camera: {projection: fisheye}", 1, 22, "'perspective' or 'orthographic'"),
    ("camera: {position: [0, 0]}", 1, 20, "[x, y, z] with 3 numbers, got [0, 0]"),
    ("camera: {position: [0, 0, x]}", 1, 27, "is not a number"),
    ("camera: {up: [0, 0, 0]}", 1, 14, "camera up [0, 0, 0] must not be zero"),
    ("lights: {sun: {direction: [0, 0, 0]}}", 1, 27, "must not be zero"),
    ("lights: {sun: {type: laser}}", 1, 22, "'directional', 'point' or 'spot'"),
    ("lights: {sun: {type: point, range: 0}}", 1, 36, "range must be in (0, 1e9]"),
    ("lights: {sun: {intensity: -1}}", 1, 27, "at least 0"),
    ("lights: {sun: {range: 3}}", 1, 16, "is directional, so it has no range"),
    ("lights: {sun: {type: point, direction: [1, 1, 1]}}", 1, 29, "point light"),
    ("materials: {m: {diffuse: -0.1}}", 1, 26, "at least 0"),
    ("materials: {m: {shading: toon}}", 1, 26, "shading must be one of"),
    ("version: 2", 1, 10, "version must be 1"),
    ("title: [a]", 1, 8, "title must be a string"),
    ("keyframes: {at: 1}", 1, 12, "keyframes must be a list"),
    ("keyframes:\n  - label: x", 2, 5, "key frame 1 needs 'at'"),
    ("keyframes:\n  - at: soon", 2, 9, "must be a time"),
    ("keyframes:\n  - at: -1", 2, 9, "key frame time (at) must not be negative, got -1s"),
    ("keyframes:\n  - at: 1\n    ease: out-bounse", 3, 11,
     "unknown ease 'out-bounse'; did you mean 'out-bounce'?"),
    ("keyframes:\n  - at: 1\n    ease: steps(0)", 3, 11, "steps()"),
    ("keyframes:\n  - at: 1\n    ease: 3", 3, 11, "must be an ease"),
    ("[1, 2]", 1, 1, "a storyboard is a mapping"),
])
def test_value_errors(tmp_path, text, line, col, fragment):
    error(tmp_path, text + "\n", line, col, fragment)


@pytest.mark.parametrize("value", [".nan", ".inf", "-.inf", ".NaN", "1e99999"])
def test_nan_and_infinity_are_rejected(tmp_path, value):
    error(tmp_path, f"camera:\n  fov: {value}\n", 2, 8, "camera.fov")
    error(tmp_path, f"camera:\n  position: [0, {value}, 0]\n", 2, 17)
    error(tmp_path, f"keyframes:\n  - at: {value}\n", 2, 9)
    error(tmp_path, f"objects:\n  b: {{mesh: box, scale: {value}}}\n", 2, 25)


@pytest.mark.parametrize("color, fragment", [
    ('"#12345"', "not a hex color"),
    ('"#ggg"', "not a hex color"),
    ("tomatoe", "did you mean 'tomato'?"),
    ("[1, 0]", "[r, g, b] with 3 numbers"),
    ("[255, 0, 0]", "divide by 255"),
    ("[-0.5, 0, 0]", "components must be in 0..1"),
    ("7", "must be a color"),
])
def test_bad_colors(tmp_path, color, fragment):
    error(tmp_path, f"output:\n  background: {color}\n", 2, None, fragment)


def test_unquoted_hash_color_hints_at_the_comment(tmp_path):
    error(tmp_path, "output:\n  background: #ff0000\n", 2, None, "starts a YAML comment")


def test_key_frames_out_of_order(tmp_path):
    error(tmp_path, """
        keyframes:
          - at: 2s
          - at: 1s
    """, 3, 9, "key frame at 1s comes before the previous one at 2s; "
               "key frames must be in time order")
    error(tmp_path, """
        keyframes:
          - at: 2
          - at: 1500ms
    """, 3, 9, "at 1500ms comes before the previous one at 2s")


def test_key_frame_after_explicit_duration(tmp_path):
    error(tmp_path, """
        output: {duration: 2s}
        keyframes:
          - at: 3s
    """, 3, 9, "comes after the end of the video", "line 1")


def test_unknown_eases_everywhere(tmp_path):
    base = "objects:\n  ball: {mesh: box}\nkeyframes:\n  - at: 1\n"
    error(tmp_path, base + "    ball: {ease: wobble, position: [0, 0, 0]}\n", 5, 18,
          "unknown ease 'wobble'")
    error(tmp_path, base + "    ball: {position: {value: [0, 0, 0], ease: in-out-quadd}}\n",
          5, 47, "did you mean 'in-out-quad'")
    error(tmp_path, base.replace("{mesh: box}", "{mesh: box, tracks: {position: "
                                                "{pace: uniform, ease: nope}}}"),
          2, 62, "unknown ease 'nope'")


def test_wrong_types_in_key_frames(tmp_path):
    base = "objects:\n  ball: {mesh: box}\nkeyframes:\n  - at: 1\n"
    error(tmp_path, base + "    ball: {position: [0, 0]}\n", 5, 22, "with 3 numbers")
    error(tmp_path, base + "    ball: {visible: 1}\n", 5, 21, "true or false")
    error(tmp_path, base + "    ball: [0, 0, 0]\n", 5, 11, "must be a mapping of properties")
    error(tmp_path, base + "    ball: {position: {value: [0, 0, 0], eas: x}}\n", 5, 41,
          "unknown key 'eas'")
    error(tmp_path, base + "    camera: {fov: 200}\n", 5, 19, "[0.01, 180)")
    error(tmp_path, base + "    camera: {up: [0, 0, 0]}\n", 5, 18,
          "camera up [0, 0, 0] must not be zero")
    error(tmp_path, base + "    camera: {near: 5, far: 1}\n", 5, 23, "greater than camera.near")
    error(tmp_path, base + "    ball: {morph: {squash: 1}}\n", 5, 20, "has no morph 'squash'")


def test_degenerate_light_direction_in_key_frames(tmp_path):
    error(tmp_path, """
        lights:
          sun: {direction: [1, -1, -1]}
        keyframes:
          - at: 1
            sun: {direction: [0, 0, 0]}
    """, 5, 22, "sun.direction in key frame at 1s [0, 0, 0] must not be zero")
    error(tmp_path, """
        lights:
          sun: {direction: [1, -1, -1]}
        keyframes:
          - at: 1
            sun: {range: 3}
    """, 5, 11, "is directional, so it has no range")


@pytest.mark.parametrize("text, line, col, message", [
    # its length underflowed to 0 on the way to a unit vector: NaN lighting, no error
    ("lights:\n  sun: {direction: [1e-300, -2e-300, 0]}", 2, 20,
     "light 'sun' direction [1e-300, -2e-300, 0] is too short to point anywhere: its length "
     "must be at least 1e-9 (only its direction counts: [0.5, -1, 0] points the same way)"),
    ("camera: {up: [0, 1e-200, 1e-200]}", 1, 14,
     "camera up [0, 1e-200, 1e-200] is too short to point anywhere: its length must be at "
     "least 1e-9 (only its direction counts: [0, 1, 1] points the same way)"),
    ("keyframes:\n  - at: 1\n    default-light: {direction: [0, 0, -1e-12]}", 3, 32,
     "default-light.direction in key frame at 1s [0, 0, -1e-12] is too short to point "
     "anywhere: its length must be at least 1e-9 (only its direction counts: [0, 0, -1] "
     "points the same way)"),
    # a ZeroDivisionError traceback before
    ("objects:\n  b: {mesh: box, orientation: {axis: [1e-300, 0, 0], angle: 10}}", 2, 38,
     "object 'b' orientation axis [1e-300, 0, 0] is too short to point anywhere: its length "
     "must be at least 1e-9 (only its direction counts: [1, 0, 0] points the same way)"),
])
def test_a_direction_too_short_to_point_anywhere_is_refused(tmp_path, text, line, col,
                                                            message):
    assert error(tmp_path, text + "\n", line, col).message == message


def test_quaternions_and_axes_of_extreme_lengths_are_normalised(tmp_path):
    # their squares over- or underflowed: 'must not be zero' for [1e200, 0, 0, 0]
    sb = load_text(tmp_path, """
        objects:
          a: {mesh: box, orientation: {quaternion: [1e200, 0, 0, 0]}}
          b: {mesh: box, orientation: {quaternion: [1e-300, 0, 0, 0]}}
          c: {mesh: box, orientation: {quaternion: [1e300, 0, 1e300, 0]}}
          d: {mesh: box, orientation: {axis: [0, 1e300, 1e300], angle: 180}}
    """)
    assert sb.objects["a"].orientation == sb.objects["b"].orientation == (1, 0, 0, 0)
    assert sb.objects["c"].orientation == pytest.approx((math.sqrt(0.5), 0, math.sqrt(0.5), 0))
    assert sb.objects["d"].orientation == pytest.approx((0, 0, math.sqrt(0.5), math.sqrt(0.5)),
                                                       abs=1e-12)


def test_parent_cycle(tmp_path):
    error(tmp_path, """
        objects:
          a: {mesh: box, parent: b}
          b: {mesh: box, parent: a}
    """, 2, 26, "parent cycle: a -> b -> a")
    error(tmp_path, """
        objects:
          a: {mesh: box}
          b: {mesh: box, parent: c}
          c: {mesh: box, parent: d}
          d: {mesh: box, parent: b}
    """, 3, 26, "parent cycle: b -> c -> d -> b")
    error(tmp_path, "objects:\n  a: {mesh: box, parent: a}\n", 2, 26, "its own parent")


def test_rotation_and_orientation(tmp_path):
    error(tmp_path, """
        objects:
          ball:
            mesh: box
            rotation: [0, 0, 0]
            orientation: {axis: [0, 1, 0], angle: 3}
    """, 5, 5, "object 'ball' sets both rotation and orientation; use one")
    error(tmp_path, """
        objects:
          ball: {mesh: box, rotation: [0, 0, 0]}
        keyframes:
          - at: 1
            ball: {orientation: {quaternion: [1, 0, 0, 0]}}
    """, 5, 12, "keys orientation of object 'ball', which uses rotation (line 2)")
    error(tmp_path, """
        objects:
          ball: {mesh: box}
        keyframes:
          - at: 1
            ball: {rotation: [0, 0, 0]}
          - at: 2
            ball: {orientation: {quaternion: [1, 0, 0, 0]}}
    """, 7, 12, "which uses rotation (key frame at 1s)")
    error(tmp_path, "objects:\n  b: {mesh: box, orientation: {axis: [0, 0, 0], angle: 3}}\n",
          2, 38, "must not be zero")
    error(tmp_path, "objects:\n  b: {mesh: box, orientation: {quaternion: [0, 0, 0, 0]}}\n",
          2, 44, "must not be zero")
    error(tmp_path, "objects:\n  b: {mesh: box, orientation: {axis: [0, 1, 0]}}\n",
          2, 31, "needs both axis and angle")
    error(tmp_path, "objects:\n  b: {mesh: box, rotation_order: xzz}\n", 2, 34, "'xyz'")


def test_object_errors(tmp_path):
    error(tmp_path, "objects:\n  b: {position: [0, 0, 0]}\n", 2, 3, "needs a mesh")
    error(tmp_path, "objects:\n  b: {mesh: box, smooth: 200}\n", 2, 26, "[0, 180]")
    error(tmp_path, "objects:\n  b: {mesh: box, smooth: yes please}\n", 2, 26,
          "true, false or a crease angle")
    error(tmp_path, "objects:\n  b: {mesh: box, tracks: {colour: {}}}\n", 2, 27,
          "not a keyable property")
    error(tmp_path, "objects:\n  b: {mesh: box, tracks: {position: {curve: hermite}}}\n", 2,
          45, "'linear', 'smooth', 'step', 'tcb' or 'bezier'")
    error(tmp_path, "objects:\n  b: {mesh: box, tracks: {position: {loop: forever}}}\n", 2,
          44, "'hold', 'cycle' or 'ping-pong'")
    error(tmp_path, "objects:\n  b: {mesh: box, material: 3}\n", 2, 28,
          "a material's name or an inline material")


# ---------------------------------------------------------------- warnings

def test_warnings_for_suspicious_things(tmp_path):
    path = write(tmp_path, """
        camera: {position: [0, 0, 0], look_at: [0, 0, 0]}
        materials:
          m: {diffuse: 1.5}
        objects:
          b:
            mesh: box
            tracks:
              position: {curve: linear, tension: 0.5, pace: uniform}
        keyframes:
          - at: 1
            b: {position: {value: [1, 0, 0], ease: in-quad}}
    """)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load(path)
    messages = [str(w.message) for w in caught if issubclass(w.category, StoryboardWarning)]
    assert any(m.startswith(f"{path}:1:") and "no view direction" in m for m in messages)
    assert any(f"{path}:3:" in m and "above 1" in m for m in messages)
    assert any(f"{path}:8:33:" in m and "only shapes curve: tcb" in m for m in messages)
    assert any(f"{path}:11:" in m and "pace: uniform" in m for m in messages)


def test_missing_storyboard_is_an_error(tmp_path):
    with pytest.raises(StoryboardError, match="does not exist"):
        load(tmp_path / "nope.yaml")


def test_non_utf8_storyboard(tmp_path):
    path = tmp_path / "latin.yaml"
    path.write_bytes(b"title: ok\ntitle2: caf\xe9\n")
    with pytest.raises(StoryboardError) as info:
        load(path)
    assert info.value.location.line == 2 and "UTF-8" in info.value.message


def test_track_options_default():
    assert TrackOptions().curve == "linear"


def test_line_color_null_is_the_default(tmp_path):
    assert load_text(tmp_path, "render: {line_color: null}\n").render.line_color is None
    assert load_text(tmp_path, "render: {line_color: white}\n").render.line_color == (1, 1, 1)


def test_output_file_inside_a_folder_is_fine(tmp_path):
    assert load_text(tmp_path, "output: {file: out/x.gif}\n").output.file == "out/x.gif"


@settings(max_examples=60, deadline=None)
@given(st.decimals(min_value=0, max_value=86400, allow_nan=False, allow_infinity=False,
                   places=6),  # up to properties.MAX_TIME: later times are refused
       st.sampled_from(["", "s", "ms", "f"]))
def test_any_decimal_time_is_read_exactly(value, unit):
    from animator.storyboard.units import time
    from animator.storyboard.yaml_source import parse
    text = f"{value}{unit}"
    node = parse(f"at: {text}\n", "x.yaml").root.get("at")
    scale = {"": 1, "s": 1, "ms": Fraction(1, 1000), "f": Fraction(1, 24)}[unit]
    assert time(node, "at", Fraction(24)) == Fraction(str(value)) * scale


def test_absurd_frame_counts_name_the_limit(tmp_path):
    error(tmp_path, "output: {fps: 30, duration: 3600s}\n", 1, 19,
          "108,001 frames; the limit is 100,000 frames")


def test_the_default_light_never_takes_an_authored_name(tmp_path):
    sb = load_text(tmp_path, textwrap.dedent("""\
        objects:
          default-light: {mesh: box, position: [1, 2, 3]}
        keyframes:
          - at: 1s
            default-light: {position: [0, 0, 0]}
        """))
    assert list(sb.lights) == ["default-light-1"]
    assert list(animator.timeline(sb).value("default-light.position", 0.5)) == [0.5, 1.0, 1.5]


# ---------------------------------------------------------------- limits, tags, hints (issue 19)

@pytest.mark.parametrize("text, line, col, fragment", [
    # a field of view or view height whose projection overflows (the renderer crashed)
    ("camera: {fov: 1e-320}", 1, 15, "camera.fov must be in [0.01, 180) degrees, got 1e-320"),
    ("camera: {projection: orthographic, height: 1e-320}", 1, 44,
     "camera.height must be in [1e-6, 1e9], got 1e-320"),
    ("camera: {far: 1e300}", 1, 15, "camera.far must be in (0, 1e9]"),
    ("lights: {lamp: {type: point, range: 1e12}}", 1, 37, "in (0, 1e9]"),
    # times, coordinates and lengths (OverflowError and LinAlgError tracebacks before)
    ("keyframes:\n  - at: 1e400", 2, 9,
     "key frame time (at) must be at most 86400 s (24 hours, the limit of times), got 1e400s"),
    ("output: {duration: 1e1000s}", 1, 20, "output.duration must be at most 86400 s"),
    ("camera: {look_at: [0, 0, -1e308]}", 1, 26,
     "camera.look_at must stay within -1e9 and 1e9 (the limit of coordinates), got -1e308"),
    ("camera: {position: [1e10, 0, 5]}", 1, 21, "within -1e9 and 1e9"),
    ("lights: {lamp: {type: point, position: [0, 1e300, 0]}}", 1, 44, "within -1e9 and 1e9"),
    ("lights: {sun: {direction: [1e300, -1, -1]}}", 1, 28, "within -1e9 and 1e9"),
    ("objects:\n  b: {mesh: box, position: [0, 0, 2e9]}", 2, 35, "within -1e9 and 1e9"),
    ("objects:\n  b: {mesh: box, scale: 1e7}", 2, 25, "in [-1e6, 1e6]"),
    ("objects:\n  b: {mesh: box, scale: [1, -2e6, 1]}", 2, 29, "within -1e6 and 1e6"),
    ("objects:\n  b: {mesh: {icosphere: {radius: 1e300}}}", 2, 34, "in (0, 1e9]"),
    ("objects:\n  b: {mesh: {box: {size: [1, 1e10, 1]}}}", 2, 30, "within -1e9 and 1e9"),
    # the frame rate's range (ffmpeg failed, exit 3, after validating)
    ("output: {fps: 1e-320}", 1, 15,
     "output.fps must be from 1/10 (one frame every 10 s) to 1000 frames per second"),
    ("output: {fps: 1/20}", 1, 15, "from 1/10"),
])
def test_numbers_past_their_limits_are_refused_at_their_line(tmp_path, text, line, col,
                                                             fragment):
    error(tmp_path, text + "\n", line, col, fragment)


@pytest.mark.parametrize("text, col, message", [
    # Python turns at most 4,300 digits into an integer (a ValueError traceback before)
    ("output: {duration: 0." + "1" * 5000 + "}", 20,
     "this number is written with 5,001 digits; a storyboard's numbers have at most 1,000"),
    ("output: {fps: 1e" + "1" * 5000 + "}", 15,
     "this number is written with 5,001 digits; a storyboard's numbers have at most 1,000"),
    ("output: {fps: '" + "9" * 3000 + "/" + "9" * 2999 + "'}", 15,
     "output.fps must be a number of frames per second like 30 or a fraction like "
     "30000/1001, got '" + "9" * 56 + "..."),
])
def test_numbers_of_thousands_of_digits_are_refused_where_written(tmp_path, text, col,
                                                                  message):
    assert error(tmp_path, text + "\n", 1, col).message == message


def test_a_lone_surrogate_escape_is_refused_where_written(tmp_path):
    # "\ud800" made a string no output can encode: `info` printed a traceback
    for text, col in (('title: "\\ud800 x"', 8), ('objects: {"b\\udc00": {mesh: box}}', 11)):
        err = error(tmp_path, text + "\n", 1, col)
        assert err.message == (
            f"the text holds '\\u{'d800' if col == 8 else 'dc00'}', half of a UTF-16 "
            "surrogate pair, which is not a character; write the character itself (or its "
            "\\U escape)")


def test_numbers_at_their_limits_are_accepted(tmp_path):
    with pytest.warns(StoryboardWarning, match="fov is 0.01: fov is in degrees"):
        sb = load_text(tmp_path, """
            output: {fps: 1/10, duration: 86400s}
            camera: {fov: 0.01, far: 1e9, look_at: [0, 0, -1e9]}
            objects:
              b: {mesh: box, position: [1e9, -1e9, 0], scale: [1e6, -1e6, 1]}
        """)
    assert sb.output.fps == Fraction(1, 10) and sb.output.duration == 86400
    assert sb.camera.fov == 0.01 and sb.objects["b"].scale == (1e6, -1e6, 1)


def test_version_with_a_tag_is_refused(tmp_path):
    error(tmp_path, "version: !!str 1\n", 1, 10, "YAML tag '!!str' is not allowed")


@pytest.mark.parametrize("text, col, tag", [
    ("title: !!str 12", 8, "!!str"),
    ("objects: !!map {b: {mesh: box}}", 10, "!!map"),
    ("output: {size: !!seq [64, 48]}", 16, "!!seq"),
    ("output: {fps: !!int 30}", 15, "!!int"),
    ("title: ! plain", 8, "!"),
])
def test_every_tag_written_in_the_file_is_refused(tmp_path, text, col, tag):
    error(tmp_path, text + "\n", 1, col, f"YAML tag '{tag}' is not allowed")


def test_an_unquoted_hex_color_in_a_flow_mapping_says_the_hash_starts_a_comment(tmp_path):
    err = error(tmp_path, """
        materials:
          paper: {color: #d8c3a5}
        objects:
          b: {mesh: box, material: paper}
    """, 2, 18, "'#' starts a YAML comment", "flow mapping opened at line 2",
          'quote the color: "#d8c3a5"')
    assert "YAML syntax error" not in err.message


def test_an_unquoted_hex_color_in_a_flow_list(tmp_path):
    error(tmp_path, """
        output: {background: [#fff, 1]}
        objects:
          b: {mesh: box}
    """, 1, 23, "'#' starts a YAML comment", "flow list",
          'quote the color: "#fff"')


def test_a_quoted_hash_in_a_flow_mapping_is_not_blamed(tmp_path):
    err = error(tmp_path, """
        title: "a # b"
        output: {size: [64, 48], fps: "#30"
        objects:
          b: {mesh: box}
    """, 3, None, "YAML syntax error")
    assert "comment" not in err.message


def _warnings(tmp_path, text: str) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load(write(tmp_path, text))
    return [str(w.message) for w in caught if issubclass(w.category, StoryboardWarning)]


def test_a_bare_time_over_600_seconds_is_warned_about_with_its_likely_meaning(tmp_path):
    found = _warnings(tmp_path, """
        objects:
          b: {mesh: box}
        keyframes:
          - at: 0
          - at: 1500
            b: {position: [1, 0, 0]}
    """)
    assert found == [
        f"{tmp_path / 'scene.yaml'}:5:9: key frame time (at) is 1500 with no unit, so 1500 "
        "seconds (25 minutes, 45,001 frames at 30 fps); if you meant milliseconds, write "
        "'1500ms' (or '1500f' for frames); write '1500s' to keep seconds"]


def test_bare_durations_warn_too_and_written_units_never_do(tmp_path):
    found = _warnings(tmp_path, """
        output: {duration: 900}
        objects:
          b: {mesh: box}
        keyframes:
          - at: 600
          - at: 700s
          - at: 800000ms
    """)
    assert len(found) == 1 and ":1:20: output.duration is 900 with no unit" in found[0]


def test_a_field_of_view_under_5_degrees_is_warned_about_as_maybe_radians(tmp_path):
    found = _warnings(tmp_path, """
        camera: {fov: 0.7}
        objects:
          b: {mesh: box}
        keyframes:
          - at: 1
            camera: {fov: 4}
    """)
    assert found == [
        f"{tmp_path / 'scene.yaml'}:1:15: camera.fov is 0.7: fov is in degrees, so this is "
        "a very narrow view; if you meant radians, 0.7 rad is 40.1 degrees: write that",
        f"{tmp_path / 'scene.yaml'}:6:19: camera.fov in key frame at 1s is 4: fov is in "
        "degrees, so this is a very narrow view"]
    assert _warnings(tmp_path, "camera: {fov: 5}\nobjects:\n  b: {mesh: box}\n") == []
