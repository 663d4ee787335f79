"""Outputs besides MP4, chosen by suffix: GIF, WebM and a folder of PNG frames."""
from __future__ import annotations

import subprocess
from fractions import Fraction
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

import animator
from animator.cli import main
from animator.errors import ExternalFailure
from animator.output.video import (
    GifWriter, PngSequenceWriter, VideoWriter, WebmWriter, count_frames, format_problem,
    open_writer, png_folder_problem, size_problem, write_video, writer_for,
)
from builders import small_board

ROOT = Path(__file__).resolve().parent.parent
STORYBOARDS = sorted(p.name for p in (ROOT / "storyboards").glob("*.yaml"))
#: the storyboards with a sound track: rendering one decodes the sound (ffmpeg)
WITH_SOUND = {name for name in STORYBOARDS
              if "\n  audio:" in (ROOT / "storyboards" / name).read_text()}

SMALL = small_board(output={"size": [65, 47], "background": "#203040"})


@pytest.fixture
def board(write_board):
    return write_board(SMALL)


def codec(path: Path) -> str:
    result = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(path)],
                            capture_output=True, text=True)
    line = next(l for l in result.stderr.splitlines() if "Video:" in l)
    return line.split("Video:")[1].split()[0].strip(",")


def decode(path: Path, size: tuple[int, int]) -> np.ndarray:
    w, h = size
    raw = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(path),
                          "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
                         capture_output=True, check=True).stdout
    return np.frombuffer(raw, np.uint8).reshape(-1, h, w, 3)


# -- GIF ------------------------------------------------------------------------------

@pytest.mark.video
def test_a_gif_decodes_to_every_frame_and_loops(board, tmp_path):
    assert main(["render", str(board), "-o", "small.gif", "-q"]) == 0
    out = tmp_path / "small.gif"
    assert count_frames(out) == 11  # 1 s at 10 fps
    with Image.open(out) as gif:
        assert gif.n_frames == 11  # still frames are kept, not merged
        assert gif.size == (65, 47)  # odd sizes are fine
        assert gif.info["loop"] == 0  # forever
        durations = []
        for i in range(gif.n_frames):
            gif.seek(i)
            durations.append(gif.info["duration"])
    assert sum(durations) == 1100  # 11 frames of 1/10 s


@pytest.mark.video
def test_a_gif_looks_like_the_frames(board, tmp_path):
    sb = animator.load(board)
    assert main(["render", str(board), "-o", "g.gif", "-q", "--frames", "5:6"]) == 0
    frame = decode(tmp_path / "g.gif", (65, 47))[0].astype(int)
    expected = animator.render_frame(sb, Fraction(1, 2)).astype(int)
    assert np.abs(frame - expected).mean() < 4  # one palette, dithered: close, not equal


# -- WebM -----------------------------------------------------------------------------

@pytest.mark.video
def test_a_webm_is_vp9_and_decodes_to_every_frame(board, tmp_path):
    assert main(["render", str(board), "-o", "small.webm", "-q"]) == 0
    out = tmp_path / "small.webm"
    assert count_frames(out) == 11
    assert codec(out) == "vp9"
    frames = decode(out, (65, 47))
    assert frames.shape == (11, 47, 65, 3)
    expected = animator.render_frame(animator.load(board), 1).astype(int)
    assert np.abs(frames[-1].astype(int) - expected).mean() < 6


@pytest.mark.video
def test_ffmpeg_has_the_vp9_encoder():
    encoders = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-encoders"],
                              capture_output=True, text=True).stdout
    assert "libvpx-vp9" in encoders


# -- PNG sequence ---------------------------------------------------------------------

def test_a_folder_gets_one_png_per_frame_named_by_frame_number(board, tmp_path):
    sb = animator.load(board)
    assert main(["render", str(board), "-o", "frames/", "-q"]) == 0
    files = sorted(p.name for p in (tmp_path / "frames").iterdir())
    assert files == [f"{i:04d}.png" for i in range(11)]
    still = np.asarray(Image.open(tmp_path / "frames" / "0005.png"))
    np.testing.assert_array_equal(still, animator.render_frame(sb, Fraction(1, 2)))  # lossless


def test_part_of_a_sequence_keeps_the_frame_numbers(board, tmp_path):
    assert main(["render", str(board), "-o", "part", "--frames", "2:5", "-q"]) == 0
    assert sorted(p.name for p in (tmp_path / "part").iterdir()) == \
        ["0002.png", "0003.png", "0004.png"]


def test_an_earlier_sequence_is_replaced_whole(board, tmp_path):
    assert main(["render", str(board), "-o", "frames", "-q"]) == 0
    assert main(["render", str(board), "-o", "frames", "--frames", "0:2", "-q"]) == 0
    assert sorted(p.name for p in (tmp_path / "frames").iterdir()) == ["0000.png", "0001.png"]
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name or ".old-" in p.name]


def test_a_folder_holding_other_files_is_refused(board, tmp_path, capsys):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep me")
    assert main(["render", str(board), "-o", "mine", "-q"]) == 2
    assert "holds other files (notes.txt)" in capsys.readouterr().err
    assert (tmp_path / "mine" / "notes.txt").read_text() == "keep me"
    assert png_folder_problem(tmp_path / "mine")
    assert png_folder_problem(tmp_path / "new") is None


def test_a_failed_sequence_leaves_the_earlier_one(tmp_path):
    target = tmp_path / "frames"
    write_video([np.zeros((4, 5, 3), np.uint8)] * 2, target, size=(5, 4), fps=10,
                expected_frames=2)
    with pytest.raises(ExternalFailure, match="only 1 of 3 frames"):
        with open_writer(target, size=(5, 4), fps=10, expected_frames=3) as writer:
            writer.write(np.full((4, 5, 3), 255, np.uint8))
    assert sorted(p.name for p in target.iterdir()) == ["0000.png", "0001.png"]
    assert np.asarray(Image.open(target / "0000.png")).max() == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames"]


def test_an_interrupted_sequence_leaves_nothing(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with open_writer(tmp_path / "frames", size=(5, 4), fps=10, expected_frames=3) as w:
            w.write(np.zeros((4, 5, 3), np.uint8))
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


# -- every format, every storyboard ---------------------------------------------------

@pytest.mark.parametrize("suffix", [pytest.param(".gif", marks=pytest.mark.video),
                                    pytest.param(".webm", marks=pytest.mark.video), ""])
@pytest.mark.parametrize("name", [pytest.param(n, marks=[pytest.mark.video] if n in WITH_SOUND
                                               else []) for n in STORYBOARDS])
def test_every_storyboard_renders_to_every_format(name, suffix, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / f"out{suffix}"
    path = ROOT / "storyboards" / name
    assert main(["render", str(path), "-o", str(out), "--frames", "0:2", "-q"]) == 0
    if suffix:
        assert count_frames(out) == 2
    else:
        assert sorted(p.name for p in out.iterdir()) == ["0000.png", "0001.png"]
        w, h = animator.load(path).output.size
        assert Image.open(out / "0001.png").size == (w, h)


# -- what each format needs -----------------------------------------------------------

def test_suffixes_choose_the_writer(tmp_path):
    assert writer_for(tmp_path / "a.mp4") is VideoWriter
    assert writer_for(tmp_path / "a.WEBM") is WebmWriter
    assert writer_for(tmp_path / "a.gif") is GifWriter
    assert writer_for(tmp_path / "frames") is PngSequenceWriter
    with pytest.raises(ValueError, match=r"\.mp4, \.webm, \.mov, \.gif, or a folder"):
        writer_for(tmp_path / "a.avi")


def test_only_mp4_needs_an_even_size(tmp_path):
    assert "even width and height" in size_problem("a.mp4", (65, 47))
    assert size_problem("a.mp4", (64, 48)) is None
    for target in ("a.gif", "a.webm", "frames"):
        assert size_problem(target, (65, 47)) is None
    assert "must end in" in size_problem("a.avi", (64, 48))


def test_a_png_target_is_pointed_to_still_and_to_folders():
    problem = format_problem("renders/x.png")
    assert "animator still" in problem and "folder" in problem
    assert format_problem("renders/x.gif") is None


def test_unknown_suffix_exits_2_and_odd_mp4_names_the_size(board, capsys):
    assert main(["render", str(board), "-o", "x.avi", "-q"]) == 2
    assert "the output must end in .mp4, .webm, .mov, .gif" in capsys.readouterr().err
    assert main(["render", str(board), "-o", "x.mp4", "-q"]) == 2
    assert "64x46 or 66x48" in capsys.readouterr().err


@pytest.mark.video
def test_output_file_in_the_storyboard_picks_the_format_too(board, tmp_path):
    board.write_text(SMALL.replace("duration: 1s", "duration: 1s, file: out/anim.gif"))
    assert main(["render", str(board), "-q"]) == 0
    assert count_frames(tmp_path / "out" / "anim.gif") == 11
