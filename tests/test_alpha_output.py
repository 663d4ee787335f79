"""Transparent output: `output.background: transparent`, RGBA frames through every writer
that stores alpha (PNG folders and stills, WebM VP9 yuva420p, MOV ProRes 4444, GIF's
transparent color), decoded again by ffmpeg; MP4 refused at the background's line."""
from __future__ import annotations

import subprocess
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import animator
from animator.cli import main
from animator.errors import StoryboardError
from animator.output.files import write_png
from animator.output.video import (
    SUFFIXES, MovWriter, alpha_problem, ffmpeg_exe, write_video,
)
from animator.storyboard.loader import loads

from builders import small_board

W, H = 32, 24


def rgba_frames(count: int = 4) -> list[np.ndarray]:
    """A square moving right on a clear background, beside a strip of alphas 0, 64,
    127, 128, 192, 255 (rows 18..23), each color its own."""
    frames = []
    for i in range(count):
        frame = np.zeros((H, W, 4), np.uint8)
        frame[..., :3] = (20, 40, 60)  # hidden under alpha 0
        x = 2 + 4 * i
        frame[4:12, x:x + 8] = (230, 120, 30, 255)
        for j, a in enumerate((0, 64, 127, 128, 192, 255)):
            frame[18:24, 4 * j:4 * j + 4] = (40, 200, 90, a)
        frames.append(frame)
    return frames


def decode_rgba(path: Path, decoder: list[str] | None = None) -> np.ndarray:
    result = subprocess.run([ffmpeg_exe(), "-v", "error", *(decoder or []), "-i", str(path),
                             "-f", "rawvideo", "-pix_fmt", "rgba", "-"],
                            capture_output=True, check=True)
    return np.frombuffer(result.stdout, np.uint8).reshape(-1, H, W, 4)


def test_the_formats_that_store_alpha():
    assert {s for s, w in SUFFIXES.items() if w.takes_alpha} == {".webm", ".mov", ".gif", ""}
    problem = alpha_problem("x.mp4")
    assert "MP4 (.mp4) has no alpha" in problem
    assert ".webm, .mov, .gif, or a folder of PNG frames (no suffix)" in problem
    assert alpha_problem("x.webm") is None and alpha_problem("frames") is None


def test_png_folders_and_stills_keep_rgba(tmp_path):
    frames = rgba_frames(3)
    write_video(frames, tmp_path / "frames", size=(W, H), fps=10, expected_frames=3,
                alpha=True)
    for i, frame in enumerate(frames):
        with Image.open(tmp_path / "frames" / f"{i:04d}.png") as image:
            assert image.mode == "RGBA"
            assert np.array_equal(np.asarray(image), frame)
    write_png(frames[0], tmp_path / "still.png")
    with Image.open(tmp_path / "still.png") as image:
        assert image.mode == "RGBA" and np.array_equal(np.asarray(image), frames[0])


def test_rgb_frames_for_an_alpha_writer_are_refused(tmp_path):
    with pytest.raises(ValueError, match=r"\(24, 32, 4\) uint8 array \(h, w, RGBA\)"):
        write_video([np.zeros((H, W, 3), np.uint8)], tmp_path / "f", size=(W, H), fps=10,
                    expected_frames=1, alpha=True)
    with pytest.raises(ValueError, match="has no alpha"):
        write_video([], tmp_path / "x.mp4", size=(W, H), fps=10, expected_frames=1,
                    alpha=True)


@pytest.mark.video
def test_webm_decodes_with_its_alpha(tmp_path):
    frames = rgba_frames()
    write_video(frames, tmp_path / "a.webm", size=(W, H), fps=10, expected_frames=4,
                quality="best", alpha=True)
    decoded = decode_rgba(tmp_path / "a.webm", ["-c:v", "libvpx-vp9"])
    assert len(decoded) == 4
    for got, want in zip(decoded, frames):
        alpha, expect = got[..., 3].astype(int), want[..., 3].astype(int)
        assert np.abs(alpha - expect).mean() < 3
        assert alpha[0:3, 20:32].max() <= 4  # clear stays clear
        assert alpha[6:10].max() >= 250  # the square's inside stays opaque
        inside = want[..., 3] == 255
        assert np.abs(got[..., :3][inside].astype(int) - want[..., :3][inside]).mean() < 8


@pytest.mark.video
def test_mov_is_prores_4444_with_alpha(tmp_path):
    frames = rgba_frames()
    write_video(frames, tmp_path / "a.mov", size=(W, H), fps=10, expected_frames=4,
                alpha=True)
    probe = subprocess.run([ffmpeg_exe(), "-hide_banner", "-i", str(tmp_path / "a.mov")],
                           capture_output=True).stderr.decode()
    assert "prores (4444)" in probe and "yuva444p" in probe
    decoded = decode_rgba(tmp_path / "a.mov")
    assert len(decoded) == 4
    for got, want in zip(decoded, frames):
        assert np.abs(got[..., 3].astype(int) - want[..., 3]).max() <= 1
        inside = want[..., 3] > 0
        assert np.abs(got[..., :3][inside].astype(int) - want[..., :3][inside]).max() <= 3


@pytest.mark.video
def test_an_opaque_mov_has_no_alpha_plane(tmp_path):
    frames = [f[..., :3].copy() for f in rgba_frames(2)]
    write_video(frames, tmp_path / "b.mov", size=(W, H), fps=10, expected_frames=2)
    probe = subprocess.run([ffmpeg_exe(), "-hide_banner", "-i", str(tmp_path / "b.mov")],
                           capture_output=True).stderr.decode()
    assert "prores (4444)" in probe and "yuv444p1" in probe and "yuva" not in probe
    assert MovWriter.size_problem((31, 17)) is None


@pytest.mark.video
def test_gif_alpha_below_one_half_is_transparent(tmp_path):
    frames = rgba_frames()
    write_video(frames, tmp_path / "a.gif", size=(W, H), fps=10, expected_frames=4,
                alpha=True)
    decoded = decode_rgba(tmp_path / "a.gif")
    assert len(decoded) == 4
    for got, want in zip(decoded, frames):
        expect = np.where(want[..., 3] >= 128, 255, 0)
        assert np.array_equal(got[..., 3], expect)  # where the square was is clear again


# ---------------------------------------------------------------- the storyboard

def test_transparent_is_read_and_reaches_the_frame_state():
    sb = loads(small_board(output={"background": "transparent"}), "t.yaml")
    assert sb.output.background == "transparent"
    state = animator.timeline(sb).at(0)
    assert state.transparent and np.array_equal(state.background, [0, 0, 0])
    assert not animator.timeline(loads(small_board(), "t.yaml")).at(0).transparent
    with pytest.raises(StoryboardError, match="did you mean 'transparent'") as info:
        loads(small_board(output={"background": "transparant"}), "t.yaml")
    assert info.value.location.line == 2


def test_mp4_is_refused_at_the_backgrounds_line(write_board, capsys):
    path = write_board(small_board(output={"background": "transparent"}))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{path}:2:") and "output.background is transparent" in err
    assert ".webm, .mov, .gif, or a folder of PNG frames" in err
    assert "output.file: renders/small.webm" in err
    path = write_board(small_board(output={"background": "transparent",
                                           "file": "renders/x.webm"}))
    assert main(["validate", str(path)]) == 0
    assert main(["render", str(path), "-o", "renders/x.mp4", "-q"]) == 2
    assert "output.background is transparent" in capsys.readouterr().err


def test_a_transparent_storyboard_writes_rgba_frames(write_board, tmp_path):
    path = write_board(small_board(output={"background": "transparent"}))
    image = animator.render_frame(animator.load(path), 0)
    assert image.shape == (48, 64, 4)
    # the renderer's alpha: nothing drawn in the corner, the box covers the middle
    assert image[0, 0, 3] == 0 and image[24, 32, 3] == 255
    assert main(["still", str(path), "--at", "0.5s", "-o", "s.png", "-q"]) == 0
    with Image.open(tmp_path / "s.png") as still:
        assert still.mode == "RGBA"
    animator.render_video(animator.load(path), "frames", progress=False)
    with Image.open(tmp_path / "frames" / "0000.png") as first:
        assert first.mode == "RGBA"


def test_four_channel_renders_flow_through_as_they_are(write_board, tmp_path, monkeypatch):
    """When the renderer returns RGBA, nothing between it and the writers changes it."""
    import animator.render

    real = animator.render.render

    def with_alpha(state):  # the renderer's RGBA with an alpha of its own
        rgba = real(state).copy()
        rgba[..., 3] = 77
        return rgba

    monkeypatch.setattr(animator.render, "render", with_alpha)
    path = write_board(small_board(output={"background": "transparent"}))
    animator.render_video(animator.load(path), "frames", progress=False, frame_range=range(2))
    with Image.open(tmp_path / "frames" / "0001.png") as frame:
        pixels = np.asarray(frame)
    assert (pixels[..., 3] == 77).all()
    assert np.array_equal(pixels[..., :3], real(animator.timeline(animator.load(path)).at(
        Fraction(1, 10)))[..., :3])
