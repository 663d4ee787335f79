"""animator.output.video and animator.progress: real MP4 files in tmp_path, decoded again."""
from __future__ import annotations

import io
import os
import re
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from animator.output import video
from animator.errors import ExternalFailure
from animator.progress import Progress
from animator.output.video import (
    QUALITY,
    FrameFeeder,
    GifWriter,
    VideoWriter,
    count_frames,
    even_size_problem,
    open_writer,
    write_video,
)

W, H = 64, 48
NTSC = Fraction(30000, 1001)

COLORS = {
    "mid-gray": (128, 128, 128),
    "red": (255, 0, 0),
    "green": (0, 255, 0),
    "blue": (0, 0, 255),
    "white": (255, 255, 255),
    "black": (0, 0, 0),
}


def solid(rgb: tuple[int, int, int], w: int = W, h: int = H) -> np.ndarray:
    frame = np.empty((h, w, 3), np.uint8)
    frame[...] = rgb
    return frame


def ffmpeg() -> str:
    return imageio_ffmpeg.get_ffmpeg_exe()


def decode_rgb(path: Path, matrix: str = "bt709") -> list[np.ndarray]:
    """Decode to RGB with an explicit Y'CbCr matrix (TV range), not ffmpeg's guess."""
    gen = imageio_ffmpeg.read_frames(
        str(path), output_params=["-vf", f"scale=in_color_matrix={matrix}:in_range=tv"]
    )
    meta = next(gen)
    w, h = meta["size"]
    return [np.frombuffer(b, np.uint8).reshape(h, w, 3) for b in gen]


def decode_ycbcr(path: Path) -> list[tuple[float, float, float]]:
    """The mean Y', Cb, Cr code values of each frame exactly as stored in the file."""
    raw = subprocess.run(
        [ffmpeg(), "-loglevel", "error", "-i", str(path), "-f", "rawvideo",
         "-pix_fmt", "yuv420p", "-"],
        capture_output=True, check=True,
    ).stdout
    n = W * H
    size = n * 3 // 2
    out = []
    for i in range(len(raw) // size):
        d = np.frombuffer(raw, np.uint8, size, i * size).astype(float)
        out.append((d[:n].mean(), d[n:n + n // 4].mean(), d[n + n // 4:].mean()))
    return out


def expected_ycbcr(rgb: tuple[int, int, int], kr: float, kb: float) -> np.ndarray:
    """TV-range 8-bit Y'CbCr of an RGB color for the matrix with luma weights kr, kb."""
    r, g, b = (c / 255 for c in rgb)
    y = kr * r + (1 - kr - kb) * g + kb * b
    cb = (b - y) / (2 * (1 - kb))
    cr = (r - y) / (2 * (1 - kr))
    return np.array([16 + 219 * y, 128 + 224 * cb, 128 + 224 * cr])


BT709 = (0.2126, 0.0722)
BT601 = (0.299, 0.114)


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if ".partial-" in p.name)


@pytest.fixture(scope="module")
def colors_mp4(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("colors") / "colors.mp4"
    frames = [solid(rgb) for rgb in COLORS.values()]
    write_video(frames, path, size=(W, H), fps=NTSC, expected_frames=len(frames))
    return path


# -- the encoded file ------------------------------------------------------------------


@pytest.mark.video
def test_solid_colors_decode_to_the_same_frames(colors_mp4: Path):
    frames = decode_rgb(colors_mp4)
    assert len(frames) == len(COLORS)
    assert count_frames(colors_mp4) == len(COLORS)
    for (name, rgb), frame in zip(COLORS.items(), frames):
        assert frame.shape == (H, W, 3)
        got = frame.reshape(-1, 3).mean(axis=0)
        assert np.abs(got - rgb).max() <= 3, (name, got)


@pytest.mark.video
def test_conversion_uses_the_bt709_matrix(colors_mp4: Path):
    # The stored code values match the BT.709 formulas and are far from BT.601 ones
    # (for green, Y' is 173 in 709 and 145 in 601): it converted, not just tagged.
    for (name, rgb), stored in zip(COLORS.items(), decode_ycbcr(colors_mp4)):
        want709 = expected_ycbcr(rgb, *BT709)
        assert np.abs(np.array(stored) - want709).max() <= 2, (name, stored, want709)
        if name in ("red", "green"):  # (blue differs by ~9 levels, gray not at all)
            want601 = expected_ycbcr(rgb, *BT601)
            assert np.abs(np.array(stored) - want601).max() >= 15, (name, stored)
    # And the RGB comparison above can tell the matrices apart: read as 601, the same
    # file's red and green are off by far more than the tolerance.
    as601 = decode_rgb(colors_mp4, matrix="bt601")
    for i, name in enumerate(COLORS):
        if name in ("red", "green"):
            err = np.abs(as601[i].reshape(-1, 3).mean(axis=0) - COLORS[name]).max()
            assert err > 15, (name, err)


@pytest.mark.video
def test_stream_is_tagged_bt709_tv_range(colors_mp4: Path):
    info = subprocess.run(
        [ffmpeg(), "-hide_banner", "-i", str(colors_mp4)], capture_output=True, text=True
    ).stderr
    stream = next(line for line in info.splitlines() if "Video:" in line)
    # "yuv420p(tv, bt709, progressive)": matrix, primaries and transfer all bt709.
    assert "h264" in stream
    assert re.search(r"yuv420p\(tv, bt709[,)]", stream), stream
    assert f"{W}x{H}" in stream


@pytest.mark.video
def test_ntsc_rate_is_kept_exactly(colors_mp4: Path):
    # Every packet lasts exactly 1001/30000 s in the file's own time base.
    out = subprocess.run(
        [ffmpeg(), "-loglevel", "error", "-i", str(colors_mp4), "-map", "0:v:0",
         "-c", "copy", "-f", "framecrc", "-"],
        capture_output=True, text=True, check=True,
    ).stdout
    num, den = map(int, re.search(r"#tb 0: (\d+)/(\d+)", out).group(1, 2))
    durations = [int(line.split(",")[3]) for line in out.splitlines()
                 if line.startswith("0,")]
    assert len(durations) == len(COLORS)
    assert {Fraction(d * num, den) for d in durations} == {Fraction(1001, 30000)}
    frames, secs = imageio_ffmpeg.count_frames_and_secs(str(colors_mp4))
    assert frames == len(COLORS)
    assert secs == pytest.approx(len(COLORS) * 1001 / 30000, abs=1e-3)


@pytest.mark.video
@pytest.mark.parametrize("quality", sorted(QUALITY))
def test_every_quality_writes_a_valid_file(tmp_path: Path, quality: str):
    path = tmp_path / f"{quality}.mp4"
    write_video((solid((128, 128, 128)) for _ in range(3)), path, size=(W, H),
                fps=Fraction(24), quality=quality, expected_frames=3)
    assert count_frames(path) == 3


def test_good_is_at_least_veryfast_crf23():
    presets = ["ultrafast", "superfast", "veryfast", "faster", "fast", "medium",
               "slow", "slower", "veryslow", "placebo"]
    good = QUALITY["good"]
    assert presets.index(good.preset) >= presets.index("veryfast")
    assert good.crf <= 23
    assert QUALITY["best"].crf <= good.crf <= QUALITY["draft"].crf


@pytest.mark.video
def test_non_contiguous_frames_are_accepted(tmp_path: Path):
    big = solid((0, 0, 255), w=2 * W, h=H)
    frame = big[:, ::2]  # a strided view
    assert not frame.flags.c_contiguous
    path = tmp_path / "strided.mp4"
    with VideoWriter(path, size=(W, H), fps=NTSC, expected_frames=2) as writer:
        writer.write(frame)
        writer.write(np.asfortranarray(solid((0, 0, 255))))
    for got in decode_rgb(path):
        assert np.abs(got.reshape(-1, 3).mean(axis=0) - (0, 0, 255)).max() <= 3


@pytest.mark.video
def test_mp4_frames_go_down_the_pipe_from_one_reused_yuv_buffer(tmp_path: Path):
    # Each frame is converted to yuv420p once, into the writer's own buffer, and that
    # buffer is what ffmpeg reads: no further copy, and no new buffer per frame.
    frames = [solid((9, 9, 9)), solid((200, 10, 10))]
    sent = []
    with VideoWriter(tmp_path / "nocopy.mp4", size=(W, H), fps=NTSC,
                     expected_frames=2) as writer:
        pipe = writer._proc.stdin

        class Spy:
            def write(self, data):
                sent.append((np.shares_memory(np.frombuffer(data, np.uint8), writer._yuv),
                             len(data)))
                return pipe.write(data)

            def close(self):
                pipe.close()

        writer._proc.stdin = Spy()
        buffers = []
        for frame in frames:
            writer.write(frame)
            buffers.append(writer._yuv)
    assert sent and all(shared for shared, _ in sent)
    assert sum(n for _, n in sent) == 2 * W * H * 3 // 2
    assert buffers[0] is buffers[1]


@pytest.mark.video
def test_gif_frames_are_piped_as_rgb_without_a_copy(tmp_path: Path):
    frame = solid((9, 9, 9))
    shared = []
    with GifWriter(tmp_path / "nocopy.gif", size=(W, H), fps=10,
                   expected_frames=1) as writer:
        pipe = writer._proc.stdin

        class Spy:
            def write(self, data):
                shared.append(np.shares_memory(np.frombuffer(data, np.uint8), frame))
                return pipe.write(data)

            def close(self):
                pipe.close()

        writer._proc.stdin = Spy()
        writer.write(frame)
    assert shared and all(shared)


@pytest.mark.video
def test_missing_parent_folders_are_created(tmp_path: Path):
    path = tmp_path / "a" / "b" / "out.mp4"
    write_video([solid((10, 20, 30))], path, size=(W, H), fps=NTSC, expected_frames=1)
    assert count_frames(path) == 1
    assert leftovers(path.parent) == []


@pytest.mark.video
def test_write_video_updates_progress(tmp_path: Path):
    stream = io.StringIO()
    with Progress(4, enabled=True, stream=stream) as progress:
        write_video((solid((50, 50, 50)) for _ in range(4)), tmp_path / "p.mp4",
                    size=(W, H), fps=NTSC, expected_frames=4, progress=progress)
    assert progress.done == 4
    assert "4/4 frames" in stream.getvalue()


# -- arguments -------------------------------------------------------------------------


def test_even_size_problem():
    assert even_size_problem((640, 480)) is None
    assert even_size_problem((641, 480)) == (
        "MP4 needs an even width and height; 641x480 is odd: use 640x480 or 642x480"
    )
    assert even_size_problem((640, 481)) == (
        "MP4 needs an even width and height; 640x481 is odd: use 640x480 or 640x482"
    )
    assert even_size_problem((641, 481)).endswith("use 640x480 or 642x482")
    assert even_size_problem((1, 2)).endswith("use 2x2")


def test_odd_size_is_refused_not_padded(tmp_path: Path):
    with pytest.raises(ValueError, match="use 64x48 or 66x48"):
        VideoWriter(tmp_path / "odd.mp4", size=(65, 48), fps=NTSC, expected_frames=1)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.video
def test_wrong_frame_shape_or_dtype_names_the_expected_shape(tmp_path: Path):
    path = tmp_path / "shape.mp4"
    with pytest.raises(ValueError, match=r"\(48, 64, 3\) uint8"):
        with VideoWriter(path, size=(W, H), fps=NTSC, expected_frames=1) as writer:
            writer.write(np.zeros((W, H, 3), np.uint8))  # transposed
    with pytest.raises(ValueError, match=r"\(48, 64, 3\) uint8"):
        with VideoWriter(path, size=(W, H), fps=NTSC, expected_frames=1) as writer:
            writer.write(np.zeros((H, W, 3), np.float32))
    assert not path.exists()
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("kwargs, match", [
    ({"fps": 29.97}, "exact Fraction"),
    ({"fps": Fraction(0)}, "positive"),
    ({"quality": "ultra"}, "draft, good, best"),
    ({"expected_frames": 0}, "expected_frames"),
    ({"size": (0, 48)}, "width"),
])
def test_bad_arguments_raise_value_error(tmp_path: Path, kwargs, match):
    args = {"size": (W, H), "fps": NTSC, "quality": "good", "expected_frames": 1} | kwargs
    with pytest.raises(ValueError, match=match):
        VideoWriter(tmp_path / "x.mp4", **args)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.video
def test_open_writer_dispatches_on_suffix(tmp_path: Path):
    with pytest.raises(ValueError, match=r"\.mp4"):
        open_writer(tmp_path / "x.avi", size=(W, H), fps=NTSC, expected_frames=1)
    with open_writer(tmp_path / "X.MP4", size=(W, H), fps=NTSC, expected_frames=1) as w:
        assert isinstance(w, VideoWriter)
        w.write(solid((1, 2, 3)))
    assert count_frames(tmp_path / "X.MP4") == 1


# -- failures leave nothing behind -----------------------------------------------------


@pytest.fixture
def target(tmp_path: Path) -> Path:
    path = tmp_path / "out.mp4"
    path.write_bytes(b"the previous render")
    return path


def fake_ffmpeg(tmp_path: Path, body: str, monkeypatch) -> None:
    script = tmp_path / "fake-ffmpeg"
    real = ffmpeg()
    # Decoding (count_frames passes -progress) still goes to the real ffmpeg.
    script.write_text(
        "#!/bin/sh\n"
        f'case "$*" in *-progress*) exec "{real}" "$@";; esac\n'
        f"{body}\n"
    )
    script.chmod(0o755)
    monkeypatch.setattr(video, "ffmpeg_exe", lambda: str(script))


def assert_untouched(target: Path) -> None:
    assert target.read_bytes() == b"the previous render"
    assert leftovers(target.parent) == []


def test_ffmpeg_exiting_with_an_error(tmp_path: Path, target: Path, monkeypatch):
    fake_ffmpeg(tmp_path, "echo 'out.mp4: No space left on device' >&2; exit 1", monkeypatch)
    with pytest.raises(ExternalFailure) as caught:
        with VideoWriter(target, size=(W, H), fps=NTSC, expected_frames=3) as writer:
            writer._proc.wait()  # make sure it is gone before we write
            writer.write(solid((0, 0, 0)))  # broken pipe
    message = str(caught.value)
    assert "\n" not in message
    assert "No space left on device" in message
    assert "frame 1 of 3" in message
    assert caught.value.exit_code == 3
    assert_untouched(target)


def test_ffmpeg_failing_at_the_end(tmp_path: Path, target: Path, monkeypatch):
    fake_ffmpeg(tmp_path, "cat >/dev/null; echo 'Conversion failed!' >&2; exit 1", monkeypatch)
    with pytest.raises(ExternalFailure, match=r"exit code 1\): Conversion failed!"):
        with VideoWriter(target, size=(W, H), fps=NTSC, expected_frames=2) as writer:
            writer.write(solid((0, 0, 0)))
            writer.write(solid((0, 0, 0)))
    assert_untouched(target)


@pytest.mark.video
def test_ffmpeg_claiming_success_without_a_video(tmp_path: Path, target: Path, monkeypatch):
    fake_ffmpeg(tmp_path, "cat >/dev/null; exit 0", monkeypatch)
    with pytest.raises(ExternalFailure, match="does not decode"):
        write_video([solid((0, 0, 0))] * 2, target, size=(W, H), fps=NTSC,
                    expected_frames=2)
    assert_untouched(target)


def test_missing_ffmpeg_binary(tmp_path: Path, target: Path, monkeypatch):
    monkeypatch.setattr(video, "ffmpeg_exe", lambda: str(tmp_path / "no-such-ffmpeg"))
    with pytest.raises(ExternalFailure, match="cannot start ffmpeg"):
        VideoWriter(target, size=(W, H), fps=NTSC, expected_frames=1)
    assert_untouched(target)


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="needs POSIX permissions and a non-root user")
def test_non_writable_folder(tmp_path: Path, target: Path):
    target.parent.chmod(0o555)
    try:
        with pytest.raises(ExternalFailure, match="cannot write in"):
            VideoWriter(target, size=(W, H), fps=NTSC, expected_frames=1)
        assert_untouched(target)
    finally:
        target.parent.chmod(0o755)


def test_parent_that_is_a_file(tmp_path: Path):
    (tmp_path / "file").write_text("not a folder")
    with pytest.raises(ExternalFailure, match="cannot create the folder"):
        VideoWriter(tmp_path / "file" / "out.mp4", size=(W, H), fps=NTSC, expected_frames=1)


@pytest.mark.video
def test_fewer_frames_than_expected(tmp_path: Path, target: Path):
    with pytest.raises(ExternalFailure, match="only 2 of 5 frames"):
        write_video([solid((0, 0, 0))] * 2, target, size=(W, H), fps=NTSC,
                    expected_frames=5)
    assert_untouched(target)
    fresh = tmp_path / "fresh.mp4"
    with pytest.raises(ExternalFailure):
        write_video([solid((0, 0, 0))] * 2, fresh, size=(W, H), fps=NTSC,
                    expected_frames=5)
    assert not fresh.exists()
    assert leftovers(tmp_path) == []


@pytest.mark.video
def test_more_frames_than_expected(tmp_path: Path, target: Path):
    with pytest.raises(ValueError, match="more frames than the 2 expected"):
        write_video([solid((0, 0, 0))] * 3, target, size=(W, H), fps=NTSC,
                    expected_frames=2)
    assert_untouched(target)


@pytest.mark.video
@pytest.mark.parametrize("error", [RuntimeError("renderer broke"), KeyboardInterrupt()])
def test_exception_in_the_body_propagates_and_leaves_nothing(tmp_path: Path, error):
    path = tmp_path / "out.mp4"
    with pytest.raises(type(error)) as caught:
        with VideoWriter(path, size=(W, H), fps=NTSC, expected_frames=3) as writer:
            writer.write(solid((0, 0, 0)))
            assert writer.partial_path.exists()
            raise error
    assert caught.value is error
    assert writer._proc.poll() is not None  # ffmpeg was killed
    assert not path.exists()
    assert leftovers(tmp_path) == []


@pytest.mark.video
def test_exception_in_the_body_keeps_an_existing_target(target: Path):
    with pytest.raises(RuntimeError):
        with VideoWriter(target, size=(W, H), fps=NTSC, expected_frames=3) as writer:
            writer.write(solid((0, 0, 0)))
            raise RuntimeError("boom")
    assert_untouched(target)


@pytest.mark.video
def test_success_replaces_an_existing_target(target: Path):
    write_video([solid((0, 0, 0))], target, size=(W, H), fps=NTSC, expected_frames=1)
    assert target.read_bytes() != b"the previous render"
    assert count_frames(target) == 1
    assert leftovers(target.parent) == []


class _ListWriter:
    """Records the frames it is given; raises on the frame numbered `fail_at`."""

    def __init__(self, fail_at: int | None = None, gate=None):
        self.frames: list[int] = []
        self.fail_at = fail_at
        self.gate = gate
        self.threads: set[str] = set()

    def write(self, frame: np.ndarray) -> None:
        import threading

        if self.gate is not None:
            self.gate.wait()
        self.threads.add(threading.current_thread().name)
        if len(self.frames) == self.fail_at:
            raise ExternalFailure(f"ffmpeg stopped taking frames at frame {self.fail_at + 1}")
        self.frames.append(int(frame[0, 0, 0]))


def test_feeder_writes_every_frame_in_order_on_its_own_thread():
    writer = _ListWriter()
    with FrameFeeder(writer, depth=2) as feeder:
        for i in range(50):
            feeder.put(np.full((2, 2, 3), i, np.uint8))
    assert writer.frames == list(range(50))
    assert writer.threads == {"frame-feeder"}


def test_feeder_raises_the_writers_error_in_the_caller():
    writer = _ListWriter(fail_at=3)
    with pytest.raises(ExternalFailure, match="at frame 4"):
        with FrameFeeder(writer, depth=2) as feeder:
            for i in range(20):
                feeder.put(np.full((2, 2, 3), i, np.uint8))
    assert writer.frames == [0, 1, 2]


def test_feeder_stopped_by_a_failing_caller_ends_its_thread():
    import threading

    gate = threading.Event()  # the writer blocks, as on a full pipe
    writer = _ListWriter(gate=gate)
    with pytest.raises(KeyboardInterrupt):
        with FrameFeeder(writer, depth=2) as feeder:
            for i in range(3):  # one being written, two queued
                feeder.put(np.full((2, 2, 3), i, np.uint8))
            raise KeyboardInterrupt
    gate.set()  # the pipe gives way (ffmpeg was killed)
    feeder._thread.join(timeout=10)
    assert not feeder._thread.is_alive()
    assert writer.frames in ([], [0])  # the queued frames were dropped


def test_write_video_through_the_feeder_keeps_ffmpegs_error(tmp_path: Path, target: Path,
                                                             monkeypatch):
    fake_ffmpeg(tmp_path, "exit 1", monkeypatch)
    frames = (solid((0, 0, 0)) for _ in range(40))
    with pytest.raises(ExternalFailure) as caught:
        write_video(frames, target, size=(W, H), fps=NTSC, expected_frames=40)
    assert "\n" not in str(caught.value)
    assert "ffmpeg" in str(caught.value)
    assert_untouched(target)


@pytest.mark.video
def test_count_frames_of_a_non_video(tmp_path: Path):
    junk = tmp_path / "junk.mp4"
    junk.write_bytes(b"not a video")
    with pytest.raises(ExternalFailure, match="cannot decode"):
        count_frames(junk)


# -- progress --------------------------------------------------------------------------


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_progress_disabled_writes_nothing():
    stream = io.StringIO()
    with Progress(10, enabled=False, stream=stream) as progress:
        for _ in range(10):
            progress.update()
    assert stream.getvalue() == ""
    # Not a terminal: off by default.
    stream = io.StringIO()
    with Progress(10, stream=stream) as progress:
        progress.update(10)
    assert not progress.enabled
    assert stream.getvalue() == ""


def test_progress_draws_bar_rate_and_eta():
    clock = FakeClock()
    stream = io.StringIO()
    progress = Progress(301, enabled=True, stream=stream, clock=clock)
    clock.now += 0.5
    progress.update(1)  # the first frame: its time (start-up, compiling) is not counted
    clock.now += 2.0
    progress.update(119)
    text = stream.getvalue().rsplit("\r", 1)[-1]
    assert stream.getvalue().startswith("\r")
    assert "120/301 frames" in text
    assert "59.5 fps" in text  # 119 frames in 2 s
    assert "ETA 0:04" in text  # 181 frames at 59.5 fps: 3.04 s, rounded up
    assert "[" + "#" * 7 + "." * 13 + "]" in text  # 120/301 of 20 cells
    progress.close()
    assert stream.getvalue().endswith("\n")
    progress.close()
    assert stream.getvalue().count("\n") == 1


def test_progress_redraws_at_most_ten_times_a_second():
    clock = FakeClock()
    stream = io.StringIO()
    progress = Progress(1000, enabled=True, stream=stream, clock=clock)
    for _ in range(500):  # 500 frames in 0.5 s
        clock.now += 0.001
        progress.update()
    assert 4 <= stream.getvalue().count("\r") <= 6
    progress.close()
    assert "500/1000 frames" in stream.getvalue().rsplit("\r", 1)[-1]


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_on_by_default_on_a_terminal():
    stream = FakeTerminal()
    with Progress(2, stream=stream) as progress:
        progress.update(2)
    assert progress.enabled
    assert "fps" in stream.getvalue() and "ETA" in stream.getvalue()


def test_progress_defaults_to_stderr(capsys):
    progress = Progress(1, enabled=True)
    assert progress.stream is sys.stderr
    progress.update()
    progress.close()
    assert "1/1 frames" in capsys.readouterr().err



# ---------------------------------------------------------------- what a fuzz campaign found (issue 19)

def test_the_eta_counts_only_the_frames_after_the_first():
    # a first run: a minute of compiling inside the first frame, then 8 frames a second
    clock = FakeClock()
    progress = Progress(301, enabled=True, stream=io.StringIO(), clock=clock)
    assert progress.line().endswith("-- fps  ETA estimating")
    clock.now += 60.0
    progress.update()
    assert progress.line().endswith("1/301 frames  -- fps  ETA estimating")
    for _ in range(10):
        clock.now += 0.125
        progress.update()
    # 290 frames at 8 a second; counting the minute it would say 0.18 fps, ETA 27:..
    assert progress.line().endswith("11/301 frames  8.0 fps  ETA 0:37")
    # a resumed render: its first update is the chunks already there
    clock = FakeClock()
    progress = Progress(300, enabled=True, stream=io.StringIO(), clock=clock)
    progress.update(200)
    assert progress.line().endswith("ETA estimating")
    clock.now += 5.0
    progress.update(50)
    assert progress.line().endswith("250/300 frames  10.0 fps  ETA 0:05")


def _ffmpeg_commands(monkeypatch) -> list[list[str]]:
    """Every command line animator hands ffmpeg from now on (Popen and run, in every
    module that starts it)."""
    seen: list[list[str]] = []
    real_popen = subprocess.Popen

    class Spy(real_popen):
        def __init__(self, args, *a, **k):
            if isinstance(args, (list, tuple)) and args and "ffmpeg" in os.path.basename(
                    str(args[0])):
                seen.append([str(x) for x in args])
            super().__init__(args, *a, **k)

    monkeypatch.setattr(subprocess, "Popen", Spy)  # subprocess.run starts a Popen too
    return seen


def _paths_in(command: list[str]) -> list[str]:
    """The arguments that name files: after -i, the output (the last), and a list's."""
    found = [command[i + 1] for i, a in enumerate(command[:-1]) if a == "-i"]
    if command[-1] != "-":
        found.append(command[-1])
    return found


@pytest.mark.video
@pytest.mark.parametrize("name", ["out.mp4", "out.gif", "out.webm"])
def test_every_file_handed_to_ffmpeg_is_a_file_url_of_an_absolute_path(tmp_path, monkeypatch,
                                                                       name):
    from builders import small_board

    from animator.cli import main

    monkeypatch.chdir(tmp_path)
    (tmp_path / "b.yaml").write_text(small_board())
    seen = _ffmpeg_commands(monkeypatch)
    assert main(["render", "b.yaml", "-o", name, "-q", "--chunk-frames", "4"]) == 0
    assert seen
    for command in seen:
        for path in _paths_in(command):
            assert path == "-" or path.startswith(f"file:{tmp_path}/"), command
    if name.endswith(".mp4"):
        join = next(c for c in seen if "concat" in c)
        assert join[join.index("-protocol_whitelist") + 1] == "file,pipe"
        assert join.index("-protocol_whitelist") < join.index("-i")


@pytest.mark.video
def test_a_name_that_reads_as_a_protocol_is_written_as_a_local_file(tmp_path, monkeypatch):
    import socket

    monkeypatch.chdir(tmp_path)
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen(1)
        server.settimeout(0.5)
        port = server.getsockname()[1]
        target = Path(f"tcp:/127.0.0.1:{port}/x.mp4")  # what Path makes of tcp://...
        frames = [np.full((48, 64, 3), 40 * i, np.uint8) for i in range(3)]
        write_video(frames, target, size=(64, 48), fps=10, expected_frames=3)
        with pytest.raises(socket.timeout):
            server.accept()  # ffmpeg never connected
    assert count_frames(tmp_path / target) == 3
