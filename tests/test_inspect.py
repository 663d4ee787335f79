"""info, explain and bake: values checked against storyboards written here."""
from __future__ import annotations

import csv
import math
import io
import json
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import animator
from animator import easing
from animator.api import timeline
from animator.cli import main
from animator.inspect import bake, explain_data, info_data
from animator.storyboard.loader import loads
from builders import Yaml, small_board

ROOT = Path(__file__).resolve().parent.parent
STORYBOARDS = sorted(p.name for p in (ROOT / "storyboards").glob("*.yaml"))

# line numbers matter below: small_board writes a line per key (its docstring), so line 9
# is the ball's `position: [0, 2, 0]`, 16 and 19 the ball's keys at 1 s and 2 s
KNOWN = small_board(
    title="known", output={"duration": "3s"}, camera=None,
    lights={"sun": {"type": "directional", "color": "white"}},
    objects=Yaml("""
        ball:
          mesh: {icosphere: {subdivisions: 1}}
          position: [0, 2, 0]
          tracks:
            rotation: {loop: cycle}
        box: {mesh: box, parent: ball, visible: false}
        """),
    keyframes=[{"at": "1s", "label": "down",
                "ball": {"position": {"value": [0, 0, 0], "ease": "in-quad"},
                         "rotation": [0, 90, 0]}},
               {"at": "2s", "ease": "out-cubic", "ball": {"position": [4, 0, 0]},
                "sun": {"color": "#ff0000"}},
               {"at": "2s", "label": "cut", "ball": {"position": [4, 1, 0]}}])


@pytest.fixture(scope="module")
def known():
    sb = loads(KNOWN, "known.yaml")
    return sb, timeline(sb)


@pytest.fixture
def known_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "known.yaml").write_text(KNOWN)
    return "known.yaml"


# -- info -----------------------------------------------------------------------------

def test_info_counts_what_is_there(known):
    data = info_data(*known)
    assert data["duration"] == "3 s" and data["frames"] == 31 and data["fps"] == "10"
    assert [(o["name"], o["triangles"]) for o in data["objects"]] == [("ball", 80), ("box", 12)]
    assert data["triangles"] == 92
    assert data["objects"][1]["parent"] == "ball" and data["objects"][1]["visible"] is False
    tracks = {t["name"]: t for t in data["tracks"]}
    assert set(tracks) == {"ball.position", "ball.rotation", "sun.color"}
    assert tracks["ball.position"]["keys"] == 4  # implicit 0, 1 s, the cut's two at 2 s
    assert tracks["ball.position"]["implicit"] == 1
    assert tracks["ball.position"]["eases"] == ["in-quad", "out-cubic"]  # the cut shapes none
    assert tracks["ball.rotation"]["loop"] == "cycle"
    assert data["eases"] == ["in-quad", "out-cubic", "linear"]
    assert data["curves"] == ["linear"]
    assert data["keys"] == 4 + 2 + 2


def test_info_command_prints_it(known_file, capsys):
    assert main(["info", known_file]) == 0
    out = capsys.readouterr().out
    assert "3 s, 31 frames at 10 fps" in out
    assert "ball" in out and "80 triangles" in out and "12 triangles" in out
    assert "ball.position" in out and "4 keys (1 implicit at 0)" in out
    assert "eases used  in-quad, out-cubic, linear" in out
    assert main(["info", known_file, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["frames"] == 31


@pytest.mark.parametrize("name", STORYBOARDS)
def test_info_on_every_storyboard(name, capsys):
    path = ROOT / "storyboards" / name
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    sb = animator.load(path)
    assert f"{timeline(sb).frame_count} frames" in out
    for obj in sb.objects.values():
        assert f"{len(obj.mesh.faces)} triangles" in out


# -- explain --------------------------------------------------------------------------

def test_explain_between_two_keys(known):
    sb, tl = known
    data = explain_data(sb, tl, "ball.position", Fraction(1, 2))
    assert data["where"] == "between"
    assert (data["k0"].time, data["k1"].time) == (0, 1)
    assert data["k0"].implicit and data["k0"].location.line == 9  # the definition
    assert data["k1"].location.line == 16  # the key frame's ball.position
    assert data["p"] == 0.5
    assert data["u"] == pytest.approx(easing.get("in-quad")(0.5)) == pytest.approx(0.25)
    assert data["ease"] == "in-quad" and data["curve"] == "linear"
    np.testing.assert_allclose(data["value"], [0, 1.5, 0])


def test_explain_command_output(known_file, capsys):
    assert main(["explain", known_file, "ball.position", "--at", "15f"]) == 0
    out = capsys.readouterr().out
    assert "ball.position at 1.5 s (frame 15 at 10 fps)" in out
    assert "between key 2 at 1 s: [0, 0, 0]    known.yaml:16:12" in out
    assert "and key 3 at 2 s: [4, 0, 0]    known.yaml:19:12" in out
    assert "local progress p = 0.5000" in out
    u = easing.get("out-cubic")(0.5)
    # the ease's own line: written on the key frame at 2 s
    assert f"ease out-cubic (written on the key frame, known.yaml:18:5): " \
           f"eased progress u = {u:.4f}" in out
    assert f"value [{4 * u:.6g}, 0, 0]" in out


def test_explain_says_where_the_ease_was_written_or_that_none_was(known_file, capsys):
    assert main(["explain", known_file, "ball.position", "--at", "5f"]) == 0
    out = capsys.readouterr().out
    assert "ease in-quad (written on the property, known.yaml:16:41): " in out
    assert main(["explain", known_file, "ball.rotation", "--at", "5f"]) == 0
    out = capsys.readouterr().out
    assert "ease linear (the default: no ease is written for this key): " in out


def test_explain_on_a_cut_after_the_end_and_when_not_keyed(known_file, capsys):
    assert main(["explain", known_file, "ball.position", "--at", "2s"]) == 0
    out = capsys.readouterr().out
    assert "on key 4 at 2 s: [4, 1, 0]" in out and "a cut" in out
    assert main(["explain", known_file, "ball.position", "--at", "2.5s"]) == 0
    assert "after the last, key 4 at 2 s" in capsys.readouterr().out
    assert main(["explain", known_file, "ball.scale", "--at", "1s"]) == 0
    out = capsys.readouterr().out
    assert "not keyed" in out and "value [1, 1, 1]" in out


def test_explain_a_looping_track_and_a_color(known):
    sb, tl = known
    data = explain_data(sb, tl, "ball.rotation", Fraction(5, 2))  # cycle of 1 s
    assert data["local_time"] == Fraction(1, 2) and data["pass"] == 3
    np.testing.assert_allclose(data["value"], [0, 45, 0])
    color = explain_data(sb, tl, "sun.color", Fraction(2))
    np.testing.assert_allclose(color["value"], [1, 0, 0])


def test_explain_every_track_when_no_property_is_named(known_file, capsys):
    assert main(["explain", known_file, "--at", "1s"]) == 0
    out = capsys.readouterr().out
    for name in ("ball.position", "ball.rotation", "sun.color"):
        assert f"{name} at 1 s" in out


@pytest.mark.parametrize("args,message", [
    (["ball.postion", "--at", "1s"], "no property 'ball.postion'; did you mean 'ball.position'?"),
    (["ball.position", "--at", "9s"], "after the storyboard's end"),
    (["ball.position", "--at", "soon"], "--at takes a time"),
])
def test_explain_bad_arguments_exit_2(known_file, capsys, args, message):
    assert main(["explain", known_file, *args]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("name", STORYBOARDS)
def test_explain_on_every_storyboard(name, capsys):
    path = ROOT / "storyboards" / name
    sb = animator.load(path)
    half = sb.output.duration / 2
    assert main(["explain", str(path), "--at", f"{float(half)}s"]) == 0
    out = capsys.readouterr().out
    for track in timeline(sb).tracks:
        assert f"{track} at " in out


# -- bake -----------------------------------------------------------------------------

def test_bake_is_every_track_at_every_frame(known):
    sb, tl = known
    baked = bake(tl)
    frames = [tl.frame_time(i) for i in range(31)]
    assert list(baked["frame"]) == list(range(31))
    np.testing.assert_array_equal(baked["time"], [float(t) for t in frames])
    for name in tl.tracks:
        np.testing.assert_array_equal(baked[name], tl.sample(name, frames))
    np.testing.assert_allclose(baked["ball.position"][5], [0, 1.5, 0])


def test_bake_csv(known_file, capsys, tmp_path):
    assert main(["bake", known_file, "-o", "s.csv"]) == 0
    rows = list(csv.reader(open(tmp_path / "s.csv")))
    assert rows[0] == ["frame", "time", "ball.position.x", "ball.position.y", "ball.position.z",
                       "ball.rotation.x", "ball.rotation.y", "ball.rotation.z",
                       "sun.color.r", "sun.color.g", "sun.color.b"]
    assert len(rows) == 32
    assert rows[6][:5] == ["5", "0.5", "0.0", "1.5", "0.0"]
    tl = timeline(animator.load(known_file))
    for row in rows[1:]:  # full precision: the text reads back to the sampled floats
        t = tl.frame_time(int(row[0]))
        assert [float(v) for v in row[2:5]] == list(tl.sample("ball.position", [t])[0])


def test_bake_npz_frames_and_tracks(known_file, tmp_path):
    assert main(["bake", known_file, "-o", "s.npz", "--frames", "10:20",
                 "--track", "ball.*", "-q"]) == 0
    with np.load(tmp_path / "s.npz", allow_pickle=False) as data:
        assert sorted(data.files) == ["ball.position", "ball.rotation", "frame", "time"]
        assert list(data["frame"]) == list(range(10, 20))
        assert data["ball.position"].shape == (10, 3)


def test_bake_to_stdout(known_file, capsys):
    assert main(["bake", known_file, "--track", "sun.color", "--frames", ":2"]) == 0
    text = capsys.readouterr().out
    assert list(csv.reader(io.StringIO(text)))[0] == ["frame", "time", "sun.color.r",
                                                      "sun.color.g", "sun.color.b"]
    assert len(text.splitlines()) == 3


@pytest.mark.parametrize("args,message", [
    (["-o", "s.txt"], "bake writes .csv or .npz"),
    (["--track", "ball.postion"], "did you mean 'ball.position'?"),
    (["--frames", "5:99"], "outside the storyboard's frames"),
])
def test_bake_bad_arguments_exit_2(known_file, capsys, args, message):
    assert main(["bake", known_file, *args]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("name", STORYBOARDS)
def test_bake_on_every_storyboard(name, tmp_path):
    path = ROOT / "storyboards" / name
    assert main(["bake", str(path), "-o", str(tmp_path / "s.npz"), "-q"]) == 0
    tl = timeline(animator.load(path))
    with np.load(tmp_path / "s.npz", allow_pickle=False) as data:
        assert len(data["frame"]) == tl.frame_count
        assert set(data.files) == {"frame", "time", *tl.tracks}


def test_explain_names_the_tracks_own_ease_under_uniform_pace():
    from animator.errors import StoryboardWarning

    with pytest.warns(StoryboardWarning, match="pace: uniform"):
        sb = loads("""\
objects:
  ball:
    mesh: box
    tracks: {position: {pace: uniform, ease: in-out-sine}}
keyframes:
  - at: 1s
    ball: {position: {value: [1, 0, 0], ease: in-quad}}
  - at: 2s
    ball: {position: [2, 0, 0]}
""", "paced.yaml")
    data = explain_data(sb, animator.timeline(sb), "ball.position", Fraction(1, 2))
    assert data["ease"] == "in-out-sine"
    assert data["u"] == pytest.approx(0.5 - 0.5 * math.cos(math.pi * 0.25))


# -- lights: cones and shadows --------------------------------------------------------

LIT = small_board(
    lights={"lamp": {"type": "spot", "position": [0, 3, 0], "direction": [0, -1, 0],
                     "inner_angle": 10, "outer_angle": 30, "shadows": True},
            "sun": {"direction": [1, -1, 0], "shadows": True},
            "bulb": {"type": "point", "position": [1, 1, 1]}},
    render={"shadows": {"map_size": 1024, "softness": 2}},
    objects={"ball": {"cast_shadows": False}},
    keyframes=[{"at": "0s"}, {"at": "1s", "lamp": {"outer_angle": 20}}])


def test_info_names_the_cones_and_the_shadows():
    sb = loads(LIT, "lit.yaml")
    data = info_data(sb, timeline(sb))
    assert data["lights"][0] == {"name": "lamp", "type": "spot", "shadows": True,
                                 "inner_angle": 10.0, "outer_angle": 30.0}
    assert data["shadows"] == {"map_size": 1024, "softness": 2.0}
    assert data["objects"][0]["cast_shadows"] is False
    from animator.inspect import format_info

    text = format_info(data)
    assert "lamp (spot 10-30°, shadows), sun (directional, shadows), bulb (point)" in text
    assert "shadows    maps of 1024 texels a side, softness 2 (render.shadows)" in text
    assert "casts no shadow" in text


def test_explain_shows_a_lights_cone_and_shadow_settings(tmp_path, capsys):
    path = tmp_path / "lit.yaml"
    path.write_text(LIT)
    assert main(["explain", str(path), "lamp", "--at", "0.5s"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("light lamp (spot) at 0.5 s (frame 5 at 10 fps), defined at ")
    assert "full light within 10° of its axis (inner_angle), none beyond 25° (outer_angle, " \
           "keyed)" in out
    assert "shadows   on: a perspective map of 1024 x 1024 texels along the spot's axis" in out
    assert "filter    percentage-closer: the share of a box 4 texels wide" in out
    assert "bias      each texel compared with the receiver's own plane" in out
    assert main(["explain", str(path), "sun", "--at", "0s"]) == 0
    assert "an orthographic map of 1024 x 1024 texels looking along the light, fitted " \
           "every frame" in capsys.readouterr().out
    assert main(["explain", str(path), "bulb", "--at", "0s"]) == 0
    out = capsys.readouterr().out
    assert "shadows   off" in out and "range 10" in out


def test_a_texture_offset_bakes_as_u_and_v():
    from animator.inspect import bake_csv, columns_of

    sb = loads("materials:\n  tiles: {color: white}\nobjects:\n  floor: {mesh: plane, "
               "material: tiles}\nkeyframes:\n  - at: 1s\n    tiles: {texture: {offset: "
               "[0.5, 0.25]}}\n", "t.yaml")
    tl = animator.timeline(sb)
    assert columns_of(tl, "tiles.texture.offset") == ["tiles.texture.offset.u",
                                                      "tiles.texture.offset.v"]
    csv = bake_csv(bake(tl, ["tiles.texture.offset"], range(30, 31)), tl)
    assert csv.splitlines() == ["frame,time,tiles.texture.offset.u,tiles.texture.offset.v",
                                "30,1.0,0.5,0.25"]
