"""Bad input for the keys of textures, transparency, motion blur and sound: `animator
validate` exits 2 with one line at the key's FILE:LINE:COL and a suggestion."""
from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from animator.cli import main

from builders import Yaml, small_board


@pytest.fixture
def folder(write_board, tmp_path):
    (tmp_path / "t").mkdir()
    Image.fromarray(np.zeros((2, 2, 3), np.uint8)).save(tmp_path / "t" / "a.png")
    (tmp_path / "t" / "b.gif").write_bytes(b"GIF89a")
    return write_board


CASES = [
    # (overrides, line, what the message says)
    ({"materials": {"m": {"texture": "t/c.png"}}}, 5, "texture 't/c.png' does not exist"),
    ({"materials": {"m": {"texture": "t/b.gif"}}}, 5, "must be PNG or JPEG"),
    ({"materials": {"m": {"texture": Yaml("{file: t/a.png, filtre: nearest}")}}}, 5,
     "did you mean 'filter'?"),
    ({"materials": {"m": {"texture": Yaml("{file: t/a.png, wrap: tile}")}}}, 5,
     "'repeat', 'clamp' or 'mirror'"),
    ({"materials": {"m": {"texture": Yaml("{file: t/a.png, offset: [1]}")}}}, 5, "[u, v]"),
    ({"materials": {"m": {"texture": Yaml("{file: t/a.png, repeat: big}")}}}, 5,
     "must be [u, v] with 2 numbers"),
    ({"materials": {"m": {"texture": "t/a.png", "textur": 1}}}, 5,
     "did you mean 'texture'?"),
    ({"output": {"background": "clear"}}, 2, "or transparent, for straight alpha"),
    ({"output": {"audio": "t/none.wav"}}, 2, "audio file 't/none.wav' does not exist"),
    ({"output": {"audio": Yaml("{file: t/a.png, volume: loud}")}}, 2, "must be a number"),
    ({"output": {"audio": Yaml("{file: t/a.png, ofset: 1s}")}}, 2, "did you mean 'offset'?"),
    ({"render": {"motion_blur": Yaml("{samples: 100}")}}, 3, "8 to 16 look smooth"),
    ({"render": {"motion_blur": Yaml("{sample: 8}")}}, 3, "did you mean 'samples'?"),
    ({"render": {"dither": "maybe"}}, 3, "render.dither must be true or false"),
    ({"output": {"background": "transparent", "file": "x.mp4"}}, 2,
     "write .webm, .mov, .gif, or a folder of PNG frames"),
]


@pytest.mark.parametrize("overrides, line, fragment", CASES)
def test_bad_input_exits_2_at_its_line(folder, capsys, overrides, line, fragment):
    path = folder(small_board(**overrides))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"{path}:{line}:"), err
    assert fragment in err and "\n" not in err and "Traceback" not in err, err


def test_a_keyed_texture_file_and_an_unknown_texture_key_exit_2(folder, capsys):
    base = {"materials": {"m": {"texture": "t/a.png"}},
            "objects": {"ball": {"material": "m"}}}
    path = folder(small_board(**base, keyframes=[
        {"at": "0s"}, {"at": "1s", "m": {"texture": {"wrap": "clamp"}}}]))
    assert main(["validate", str(path)]) == 2
    assert "m.texture wrap cannot be keyed" in capsys.readouterr().err
    path = folder(small_board(**base, keyframes=[
        {"at": "0s"}, {"at": "1s", "m": {"texture": [1, 0]}}]))
    assert main(["validate", str(path)]) == 2
    assert "must map 'offset' or 'repeat'" in capsys.readouterr().err


def test_by_adds_to_a_texture_offset_defined_or_not(folder):
    """{by: ...} on texture.offset starts from the texture's offset, or from the
    default [0, 0] where the material has no texture."""
    from animator import load, timeline

    for texture, start in ((Yaml("{file: t/a.png, offset: [0.25, 0]}"), [0.25, 0.0]),
                           (None, [0.0, 0.0])):
        material = {"texture": texture} if texture is not None else {"color": "white"}
        path = folder(small_board(materials={"m": material},
                                  objects={"ball": {"material": "m"}},
                                  keyframes=[{"at": "0s"}, {"at": "1s", "m": {
                                      "texture": {"offset": {"by": [0.5, 1]}}}}]))
        tl = timeline(load(path))
        np.testing.assert_allclose(tl.value("m.texture.offset", 1),
                                   [start[0] + 0.5, start[1] + 1.0])


def test_dither_is_resolved_by_the_encoding():
    from animator import timeline
    from animator.storyboard.loader import loads

    def dither(render) -> bool:
        return timeline(loads(small_board(render=render), "t.yaml")).at(0).dither

    assert dither(None) is True  # srgb, the default encoding
    assert dither({"encoding": "linear"}) is False
    assert dither({"encoding": "linear", "dither": True}) is True
    assert dither({"dither": False}) is False
    assert dither({"dither": None}) is True  # null: the default


def test_the_files_a_storyboard_brings_in_are_watched_and_hashed(folder, tmp_path):
    import wave

    from animator import load
    from animator.api import render_identity
    from animator.watch import storyboard_files

    (tmp_path / "m.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\n"
                                    "f 1/1 2/1 3/1\n")
    (tmp_path / "m.mtl").write_text("newmtl a\nmap_Kd t/m.png\n")
    Image.fromarray(np.zeros((2, 2, 3), np.uint8)).save(tmp_path / "t" / "m.png")
    with wave.open(str(tmp_path / "s.wav"), "wb") as out:
        out.setnchannels(1), out.setsampwidth(2), out.setframerate(8000)
        out.writeframes(b"\0\0" * 800)
    text = small_board(output={"audio": "s.wav"},
                       materials={"m": {"texture": "t/a.png"}},
                       objects={"ball": {"material": "m"}, "o": {"mesh": {"file": "m.obj"}}})
    path = folder(text)
    files = {p.resolve() for p in storyboard_files(load(path))}
    assert {(tmp_path / n).resolve() for n in ("small.yaml", "m.obj", "m.mtl", "t/a.png",
                                               "t/m.png", "s.wav")} <= files
    before = render_identity(load(path))
    Image.fromarray(np.full((2, 2, 3), 9, np.uint8)).save(tmp_path / "t" / "a.png")
    assert render_identity(load(path)) != before  # a changed texture is a changed render
