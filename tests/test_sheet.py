"""The storyboard sheet: what its panels contain, not only that a PNG appears."""
from __future__ import annotations

from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import animator
from animator.cli import main
from animator.sheet import FADE, PAPER, changes, make_sheet, panel_storyboard, shots
from animator.storyboard.loader import loads
from builders import small_board

ROOT = Path(__file__).resolve().parent.parent
STORYBOARDS = sorted(p.name for p in (ROOT / "storyboards").glob("*.yaml"))

SMALL = small_board(
    title="A small test", output={"duration": None},
    keyframes=[{"at": "0s", "label": "at rest"},
               {"at": "1s", "label": "to the right",
                "ball": {"position": {"value": [1, 0, 0], "ease": "out-back"}}},
               {"at": "2s", "label": "up and bigger", "ease": "in-out-sine",
                "ball": {"position": [1, 1, 0], "scale": 1.5}, "camera": {"fov": 40}}])


def ten_keys() -> str:
    lines = ["version: 1", "title: ten keys", "output: {size: [160, 90], fps: 24}",
             "objects:", "  box: {mesh: box, material: {color: steelblue}}", "keyframes:"]
    for i in range(10):
        lines.append(f"  - at: {i}s")
        lines.append(f"    label: step number {i + 1} of a long tour around the stage")
        if i:
            lines.append(f"    box: {{position: [{(i % 3) - 1}, {(i % 2) * 0.5}, 0]}}")
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def small():
    return loads(SMALL, "small.yaml")


@pytest.fixture(scope="module")
def sheet(small):
    return make_sheet(small, width=400)


def test_one_panel_per_key_frame_each_at_its_time(small, sheet):
    keys = [p for p in sheet.panels if p.kind == "key"]
    assert len(sheet.panels) == len(keys) == 3
    assert [p.time for p in keys] == [Fraction(0), Fraction(1), Fraction(2)]
    assert [p.keyframe for p in keys] == [0, 1, 2]


def test_panels_keep_the_storyboards_aspect_and_fit_the_sheet(sheet):
    h, w, _ = sheet.image.shape
    assert w == 400
    pw, ph = sheet.panel_size
    assert abs(pw / ph - 64 / 48) < 0.02
    for panel in sheet.panels:
        x, y, bw, bh = panel.box
        assert (bw, bh) == (pw, ph)
        assert 0 <= x and x + bw <= w and 0 <= y and y + bh <= h
    boxes = [p.box for p in sheet.panels]
    for i, a in enumerate(boxes):  # no two panels overlap
        for b in boxes[i + 1:]:
            assert a[0] + a[2] <= b[0] or b[0] + b[2] <= a[0] or \
                a[1] + a[3] <= b[1] or b[1] + b[3] <= a[1]


def test_a_key_frames_panel_is_render_frame_at_the_panel_size(small, sheet):
    at_panel_size = panel_storyboard(small, sheet.panel_size)
    for panel in sheet.panels:
        x, y, w, h = panel.box
        expected = animator.render_frame(at_panel_size, panel.time)
        assert expected.shape == (h, w, 3)
        np.testing.assert_array_equal(sheet.image[y:y + h, x:x + w], expected)
    # and the panel really is the frame at that time: the ball moves between panels
    first, last = (sheet.image[p.box[1]:p.box[1] + p.box[3], p.box[0]:p.box[0] + p.box[2]]
                   for p in (sheet.panels[0], sheet.panels[-1]))
    assert not np.array_equal(first, last)


def test_a_sheet_of_shadows_and_cones_names_their_keys_and_draws_them():
    sb = loads(small_board(
        lights={"lamp": {"type": "spot", "position": [0, 3, 1], "direction": [0, -1, -0.3],
                         "shadows": True}},
        render={"shadows": {"map_size": 256}},
        keyframes=[{"at": "0s"}, {"at": "1s", "lamp": {"outer_angle": 20, "shadows": False},
                                  "ball": {"cast_shadows": False}}]), "lit.yaml")
    sheet = make_sheet(sb, width=480)
    assert "lamp: outer_angle, shadows" in sheet.panels[1].caption
    assert "ball: cast_shadows" in sheet.panels[1].caption
    at_panel_size = panel_storyboard(sb, sheet.panel_size)
    for panel in sheet.panels:
        x, y, w, h = panel.box
        np.testing.assert_array_equal(sheet.image[y:y + h, x:x + w],
                                      animator.render_frame(at_panel_size, panel.time))


def test_a_modified_copy_renders_the_same_frame_smaller(small):
    copy = replace(small, output=replace(small.output, size=(32, 24)))
    assert animator.render_frame(copy, 1).shape == (24, 32, 3)
    assert panel_storyboard(small, (32, 24)).output.size == (32, 24)


def test_captions_carry_label_time_frame_and_what_changes(sheet):
    captions = [" | ".join(p.caption) for p in sheet.panels]
    assert captions[0].startswith("at rest | key 1 · 0 s · frame 0")
    assert captions[1].startswith("to the right | key 2 · 1 s · frame 10")
    assert "ball: position | ease out-back" in captions[1]
    assert "ball: position, scale" in captions[2] and "camera: fov" in captions[2]
    assert "ease in-out-sine" in captions[2]


def test_a_narrow_panel_wraps_its_time_line_at_the_dots_instead_of_cutting_it():
    from animator.sheet import TEXT_SIZE, _wrap_parts, font

    text = font(TEXT_SIZE)
    line = "key 11 · 3.1 s · frame 93 · land"
    width = int(text.getlength("key 11 · 3.1 s · frame 93")) + 2
    assert _wrap_parts(line, text, width, 2) == ["key 11 · 3.1 s · frame 93", "land"]
    narrower = int(max(text.getlength("key 11 · 3.1 s"), text.getlength("frame 93 · land"))) + 2
    assert _wrap_parts(line, text, narrower, 2) == ["key 11 · 3.1 s", "frame 93 · land"]
    # what does not fit in two lines is cut short on the second, with an ellipsis
    cut = _wrap_parts(line, text, int(text.getlength("frame 93")) + 2, 2)
    assert cut[0] == "key 11" and cut[1].endswith("…") and len(cut) == 2


def test_every_time_line_of_the_stagger_sheet_is_whole():
    sb = animator.load(Path(__file__).parents[1] / "storyboards" / "stagger.yaml")
    sheet = make_sheet(sb)
    for panel in sheet.panels:
        shown = " ".join(line for line in panel.caption if line.startswith("key ")
                         or line.startswith("frame "))
        assert "…" not in shown and "frame " in shown, panel.caption


def test_the_title_is_on_top(small):
    plain = make_sheet(replace(small, title=None), width=400)
    titled = make_sheet(small, width=400)
    top = slice(0, titled.panels[0].box[1] - 4)
    assert not np.array_equal(plain.image[top], titled.image[top])
    paper = np.array(PAPER, dtype=np.uint8)
    assert (titled.image[top] != paper).any(axis=-1).sum() > 200  # ink up there


def test_between_adds_n_faded_in_betweens_per_gap(small):
    sheet = make_sheet(small, between=2, width=400)
    kinds = [p.kind for p in sheet.panels]
    assert kinds == ["key", "between", "between", "key", "between", "between", "key"]
    times = [p.time for p in sheet.panels]
    assert times[:4] == [0, Fraction(1, 3), Fraction(2, 3), 1]
    assert times == sorted(times)
    at_panel_size = panel_storyboard(small, sheet.panel_size)
    for panel in sheet.panels:
        x, y, w, h = panel.box
        picture = sheet.image[y:y + h, x:x + w].astype(int)
        frame = animator.render_frame(at_panel_size, panel.time).astype(int)
        if panel.kind == "key":
            np.testing.assert_array_equal(picture, frame)
        else:  # the in-between is the frame at its time, faded toward the paper
            faded = np.round(frame * (1 - FADE) + np.array(PAPER) * FADE)
            np.testing.assert_array_equal(picture, faded)


def test_a_cut_shows_the_earlier_key_frame_just_before_it():
    sb = loads(SMALL.replace("  - at: 2s\n", "  - at: 1s\n    label: jump\n"
                             "    ball: {position: [-1, 0, 0]}\n  - at: 2s\n"), "cut.yaml")
    planned = shots(sb, between=1)
    keys = [s for s in planned if s.kind == "key"]
    assert keys[1].time < 1 < keys[1].time + Fraction(1, 1000)  # just before the cut
    assert keys[2].time == 1 and "just before" not in " ".join(keys[2].lines)
    assert "just before the cut" in keys[1].lines[0]
    # no in-between inside the cut, one in each real gap
    assert [s.kind for s in planned] == ["key", "between", "key", "key", "between", "key"]


def test_a_storyboard_without_key_frames_gets_one_panel():
    sb = loads("objects: {ball: {mesh: icosphere}}\n", "empty.yaml")
    sheet = make_sheet(sb, width=320)
    assert len(sheet.panels) == 1 and sheet.panels[0].time == 0


def test_ten_keys_read_at_a_glance_in_a_grid():
    sb = loads(ten_keys(), "ten.yaml")
    sheet = make_sheet(sb)
    assert len(sheet.panels) == 10
    assert 3 <= sheet.columns <= 5  # a grid, not a strip or a column
    rows = -(-10 // sheet.columns)
    assert rows >= 2
    assert sheet.panel_size[0] >= 200  # big enough to see what happens
    h, w, _ = sheet.image.shape
    assert 1.0 <= w / h <= 2.2
    for i, panel in enumerate(sheet.panels):  # every caption has its label and number
        assert panel.caption[0].startswith("step number")
        assert f"key {i + 1} · {i} s · frame {24 * i}" in panel.caption


def test_changes_groups_by_entity_and_names_a_shared_ease(small):
    assert changes(small.keyframes[0]) == []
    assert changes(small.keyframes[2]) == ["ball: position, scale", "camera: fov",
                                           "ease in-out-sine"]
    mixed = loads(SMALL.replace("scale: 1.5", "scale: {value: 1.5, ease: out-bounce}"), "m.yaml")
    assert changes(mixed.keyframes[2]) == ["ball: position (in-out-sine), scale (out-bounce)",
                                           "camera: fov (in-out-sine)"]
    alike = loads(SMALL.replace("camera: {fov: 40}", "box: {position: [1, 1, 0], scale: 2}")
                  .replace("objects:\n", "objects:\n  box: {mesh: box}\n"), "a.yaml")
    assert changes(alike.keyframes[2]) == ["ball, box: position, scale", "ease in-out-sine"]


@pytest.mark.parametrize("name", STORYBOARDS)
def test_sheet_command_on_every_storyboard(name, tmp_path):
    out = tmp_path / "sheet.png"
    path = ROOT / "storyboards" / name
    assert main(["sheet", str(path), "-o", str(out), "--width", "360", "-q"]) == 0
    sb = animator.load(path)
    image = np.asarray(Image.open(out).convert("RGB"))
    expected = make_sheet(sb, width=360)
    assert len(expected.panels) == max(1, len(sb.keyframes))
    np.testing.assert_array_equal(image, expected.image)


@pytest.mark.parametrize("args,message", [
    (["--between", "-1"], "--between takes 0 to"),
    (["--width", "10"], "--width takes"),
    (["-o", "sheet.jpg"], "does not end in .png"),
])
def test_bad_sheet_arguments_exit_2(args, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.yaml").write_text(SMALL)
    assert main(["sheet", "s.yaml", *args]) == 2
    assert message in capsys.readouterr().err
    assert not list(tmp_path.glob("*.png")) and not (tmp_path / "renders").exists()


def test_sheet_goes_to_renders_by_default(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.yaml").write_text(SMALL)
    assert main(["sheet", "s.yaml", "--width", "320", "--between", "1"]) == 0
    out = tmp_path / "renders" / "s-sheet.png"
    assert out.exists()
    assert "5 panels" in capsys.readouterr().out
