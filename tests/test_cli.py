"""The `animator` command end to end: files written, exit codes, one-line errors."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from animator.cli import main
from animator.output.video import count_frames
from builders import small_board

ROOT = Path(__file__).resolve().parent.parent

# the builder's small storyboard as it is: its docstring lists the lines the errors below name
SMALL = small_board()


@pytest.fixture
def board(write_board):
    return write_board(SMALL)


@pytest.mark.video
def test_render_writes_an_mp4_with_the_frame_count_the_storyboard_implies(board, tmp_path):
    assert main(["render", str(board), "--quiet"]) == 0
    out = tmp_path / "renders" / "small.mp4"
    assert count_frames(out) == 11  # 1 s at 10 fps: frames 0..10
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    assert meta["size"] == (64, 48)
    assert sum(1 for _ in reader) == 11


@pytest.mark.video
def test_frames_a_to_b_renders_part(board, tmp_path):
    assert main(["render", str(board), "-o", "part.mp4", "--frames", "2:5", "-q"]) == 0
    assert count_frames(tmp_path / "part.mp4") == 3


def test_still_writes_the_frame_at_a_time(board, tmp_path):
    import animator

    assert main(["still", str(board), "--at", "5f", "-o", "f.png", "-q"]) == 0
    still = np.asarray(Image.open(tmp_path / "f.png"))
    expected = animator.render_frame(animator.load(board), 0.5)
    np.testing.assert_array_equal(still, expected)
    assert still.shape == (48, 64, 3)
    assert still[24, 32].tolist() != [0, 0, 0]  # the ball is in the middle


def test_validate_summarises(board, capsys):
    assert main(["validate", str(board)]) == 0
    out = capsys.readouterr().out
    assert "ok" in out and "11 frames" in out


def test_a_bad_storyboard_is_one_line_with_file_and_line_and_exit_2(board, capsys):
    board.write_text(SMALL.replace("position: [1, 0, 0]", "positon: [1, 0, 0]"))
    assert main(["render", str(board), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith(f"{board}:9:")
    assert "did you mean 'position'" in err


def test_odd_sizes_are_refused_for_mp4_with_the_nearest_even_size(board, capsys):
    board.write_text(SMALL.replace("[64, 48]", "[65, 48]"))
    assert main(["render", str(board), "-q"]) == 2
    err = capsys.readouterr().err
    assert f"{board}:2:" in err and "64x48" in err


def test_a_failed_render_leaves_the_earlier_output_byte_identical(board, tmp_path, monkeypatch):
    out = tmp_path / "renders" / "small.mp4"
    out.parent.mkdir()
    out.write_bytes(b"an earlier render")
    import animator.output.video as video

    monkeypatch.setattr(video.imageio_ffmpeg, "get_ffmpeg_exe", lambda: str(tmp_path / "nope"))
    (tmp_path / "nope").write_text("#!/bin/sh\nexit 1\n")
    (tmp_path / "nope").chmod(0o755)
    assert main(["render", str(board), "-q"]) == 3
    assert out.read_bytes() == b"an earlier render"
    assert sorted(p.name for p in out.parent.iterdir()) == ["small.mp4"]


def test_a_bad_storyboard_leaves_the_earlier_output_byte_identical(board, tmp_path):
    out = tmp_path / "renders" / "small.mp4"
    out.parent.mkdir()
    out.write_bytes(b"an earlier render")
    board.write_text(SMALL.replace("tomato", "tomatoe"))
    assert main(["render", str(board), "-q"]) == 2
    assert out.read_bytes() == b"an earlier render"


@pytest.mark.parametrize("args,message", [
    (["still", "{b}", "--at", "soon"], "--at takes a time"),
    (["still", "{b}", "--at", "3s"], "after the storyboard's end"),
    (["still", "{b}", "-o", "x.jpg"], "does not end in .png"),
    (["render", "{b}", "--frames", "5:2"], "is empty"),
    (["render", "{b}", "--frames", "5:99"], "outside the storyboard's frames 0:11"),
])
def test_bad_command_lines_exit_2_with_a_reason(board, capsys, args, message):
    assert main([a.format(b=board) for a in args]) == 2
    assert message in capsys.readouterr().err


def test_python_dash_m_animator_runs_the_command(board):
    result = subprocess.run([sys.executable, "-m", "animator", "validate", str(board)],
                            capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert "ok" in result.stdout


def _shipped(name: str):
    """A shipped storyboard as a parameter; one with a sound track needs ffmpeg to
    validate (the sound is decoded), so it is a video test."""
    text = (ROOT / "storyboards" / name).read_text()
    return pytest.param(name, marks=[pytest.mark.video] if "\n  audio:" in text else [])


@pytest.mark.parametrize("name", [_shipped(p.name) for p in
                                  sorted((ROOT / "storyboards").glob("*.yaml"))])
def test_every_shipped_storyboard_validates(name, capsys):
    assert main(["validate", str(ROOT / "storyboards" / name)]) == 0


def test_validate_refuses_what_render_would_refuse(board, capsys):
    board.write_text(SMALL.replace("[64, 48]", "[65, 48]"))
    assert main(["validate", str(board)]) == 2
    err = capsys.readouterr().err
    assert f"{board}:2:" in err and "64x48" in err


def test_a_reader_that_stops_reading_is_not_an_error(board):
    # stdout is a pipe whose reading end is already closed: every write meets EPIPE,
    # as when `animator info --json ... | head -c 10` stops reading
    script = ("import os, sys\n"
              "from animator.cli import main\n"
              "r, w = os.pipe(); os.close(r); os.dup2(w, 1)\n"
              f"sys.exit(main(['info', '--json', {str(board)!r}]))\n")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
