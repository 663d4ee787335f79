"""`tracks:` on lights, materials and the camera, as on objects (per property, in the
entity's definition): read, checked, located, and used by the timeline."""
from __future__ import annotations

import textwrap
import warnings

import numpy as np
import pytest

import animator
from animator.errors import StoryboardError, StoryboardWarning
from animator.storyboard.loader import loads
from animator.storyboard.model import Camera, Light, Material, TrackOptions


def load(text: str):
    return loads(textwrap.dedent(text).lstrip("\n"), "test.yaml")


def error(text: str, line: int, col: int, *fragments: str) -> StoryboardError:
    with pytest.raises(StoryboardError) as info:
        load(text)
    err = info.value
    assert (err.location.line, err.location.col) == (line, col), str(err)
    for fragment in fragments:
        assert fragment in err.message, f"{fragment!r} not in {err.message!r}"
    return err


def test_every_entity_has_no_track_options_by_default():
    assert Light("sun").tracks == {} and Material("clay").tracks == {}
    assert Camera().tracks == {}
    sb = load("lights: {sun: {}}\nmaterials: {clay: {}}\n")
    assert sb.lights["sun"].tracks == {} and sb.materials["clay"].tracks == {}
    assert sb.camera.tracks == {}


def test_lights_materials_and_the_camera_take_tracks():
    sb = load("""
        lights:
          sun:
            type: directional
            tracks:
              direction: {curve: smooth}
              color: {curve: step}
              intensity: {loop: ping-pong}
          lamp: {type: point, tracks: {position: {curve: tcb, tension: 0.5}, range: {clamp: true}}}
        materials:
          clay: {shininess: 8, tracks: {shininess: {curve: smooth}, shading: {curve: step}}}
        camera:
          fov: 40
          tracks:
            fov: {curve: smooth, pace: uniform, ease: in-out-sine}
            look_at: {curve: smooth}
    """)
    sun, lamp, clay = sb.lights["sun"], sb.lights["lamp"], sb.materials["clay"]
    assert sun.tracks["direction"].curve == "smooth" and sun.tracks["color"].curve == "step"
    assert sun.tracks["intensity"].loop == "ping-pong"
    assert (lamp.tracks["position"].curve, lamp.tracks["position"].tension) == ("tcb", 0.5)
    assert lamp.tracks["range"].clamp is True
    assert clay.tracks["shininess"].curve == "smooth" and clay.shininess == 8
    fov = sb.camera.tracks["fov"]
    assert (fov.curve, fov.pace, fov.ease) == ("smooth", "uniform", "in-out-sine")
    assert fov.location.line == 14 and sb.camera.fov == 40
    assert sb.camera.tracks["look_at"].curve == "smooth"


def test_a_property_that_is_not_keyable_there_is_an_error_at_its_name():
    error("lights:\n  sun: {tracks: {colour: {curve: smooth}}}\n", 2, 18,
          "'colour' in light 'sun' tracks is not a keyable property of light 'sun'",
          "did you mean 'color'")
    error("lights:\n  sun: {type: directional, tracks: {range: {}}}\n", 2, 37,
          "tracks.range", "light 'sun' is directional, so it has no range")
    error("lights:\n  lamp: {type: point, tracks: {direction: {}}}\n", 2, 32,
          "tracks.direction", "point light")
    error("materials:\n  clay: {tracks: {shine: {}}}\n", 2, 19, "did you mean 'shininess'")
    error("camera:\n  tracks: {projection: {curve: step}}\n", 2, 12,
          "tracks.projection", "cannot be keyed")
    error("camera:\n  tracks: {zoom: {curve: step}}\n", 2, 12,
          "not a keyable property of the camera", "'fov'")
    error("lights:\n  sun: {tracks: {type: {}}}\n", 2, 18, "tracks.type", "cannot be keyed")


def test_track_options_are_checked_as_on_objects():
    error("materials:\n  clay: {tracks: {shininess: {curve: hermite}}}\n", 2, 38,
          "'linear', 'smooth', 'step', 'tcb' or 'bezier'")
    error("materials:\n  clay: {tracks: {shading: {curve: bezier}}}\n", 2, 36,
          "curve: bezier shapes numbers, vectors, rotation and colors")
    error("camera:\n  tracks: {fov: {loop: forever}}\n", 2, 24,
          "'hold', 'cycle' or 'ping-pong'")
    error("lights:\n  sun: {tracks: {intensity: {pace: uniform, ease: nope}}}\n", 2, 51,
          "unknown ease 'nope'")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        load("materials:\n  clay: {tracks: {shininess: {curve: smooth, bias: 0.5}}}\n")
    messages = [str(w.message) for w in caught if issubclass(w.category, StoryboardWarning)]
    assert any("test.yaml:2:" in m and "only shapes curve: tcb" in m for m in messages)


def test_an_inline_material_has_no_tracks():
    error("objects:\n  ball: {mesh: box, material: {color: red, tracks: {color: {}}}}\n",
          2, 44, "written inline", "define it under materials")


def test_the_timeline_follows_them():
    tl = animator.timeline(load("""
        lights:
          sun: {type: directional, direction: [1, 0, 0], tracks: {direction: {curve: smooth}}}
          lamp: {type: point, intensity: 0, tracks: {intensity: {loop: cycle}}}
        materials:
          clay: {shininess: 8, tracks: {shininess: {curve: smooth}}}
        camera:
          fov: 40
          tracks: {fov: {curve: step}}
        keyframes:
          - at: 2s
            sun: {direction: [0, 0, -1]}
            lamp: {intensity: 2}
            clay: {shininess: 40}
            camera: {fov: 20}
    """))
    smoothstep = 3 * 0.25 ** 2 - 2 * 0.25 ** 3  # two keys, flat ends: an ease in-out
    assert tl.value("clay.shininess", 0.5) == pytest.approx(8 + 32 * smoothstep, abs=1e-12)
    angle = np.radians(90 * smoothstep)  # along the great circle, eased the same way
    np.testing.assert_allclose(tl.value("sun.direction", 0.5),
                               [np.cos(angle), 0, -np.sin(angle)], atol=1e-12)
    assert tl.value("camera.fov", 1.999) == 40.0 and tl.value("camera.fov", 2) == 20.0
    assert tl.value("lamp.intensity", 1) == 1.0 and tl.value("lamp.intensity", 3) == 1.0
    assert tl.value("lamp.intensity", 4) == 0.0  # at a cycle's seam the next has begun
    assert tl.value("lamp.intensity", 3.999) == pytest.approx(2.0, abs=1e-2)


def test_default_options_are_the_contracts():
    o = TrackOptions()
    assert (o.curve, o.pace, o.ease, o.loop, o.clamp) == ("linear", None, "linear", "hold", False)
    assert (o.tension, o.continuity, o.bias) == (0, 0, 0)


@pytest.mark.parametrize("definition,key,target", [
    ("lights:\n  sun: {type: directional, tracks: {intensity: {pace: uniform}}}\n",
     "sun: {intensity: {value: 0.5, ease: in-quad}}", "sun.intensity"),
    ("camera:\n  tracks: {fov: {pace: uniform}}\n",
     "camera: {fov: {value: 30, ease: in-quad}}", "camera.fov"),
    ("materials:\n  clay: {tracks: {shininess: {pace: uniform}}}\n",
     "clay: {shininess: {value: 30, ease: in-quad}}", "clay.shininess"),
])
def test_eases_on_paced_keys_warn_for_every_kind_of_entity(definition, key, target):
    text = definition + f"keyframes:\n  - at: 1s\n    {key}\n"
    with pytest.warns(StoryboardWarning, match=f"{target} has pace: uniform"):
        loads(text, "x.yaml")
