"""Images in, video file out: the encoder knows nothing about scenes, only frames.

The output is chosen by the target's suffix (:data:`SUFFIXES`, :func:`open_writer`):

- ``.mp4``: H.264, yuv420p, BT.709 (:class:`VideoWriter`);
- ``.webm``: VP9, yuv420p, BT.709 (:class:`WebmWriter`); yuva420p with alpha;
- ``.mov``: ProRes 4444 (prores_ks), 10-bit 4:4:4, BT.709, with a 16-bit alpha plane
  when frames have alpha (:class:`MovWriter`);
- ``.gif``: one palette for the whole animation, made by ffmpeg's palettegen from
  every frame and applied with paletteuse; loops forever (:class:`GifWriter`); with
  alpha, alpha below 1/2 is the palette's transparent color;
- no suffix: a folder of PNG files ``0000.png``, ``0001.png``, ... numbered by frame
  (:class:`PngSequenceWriter`); RGBA with alpha.

Frames are (h, w, 3) uint8 RGB, or (h, w, 4) RGBA with straight (not premultiplied)
alpha for a writer made with ``alpha=True`` (every format but MP4:
:func:`alpha_problem`). MP4 and WebM writers also take an
:class:`animator.output.audio.AudioTrack` to mux (AAC, Opus).

The three video formats are written by an ffmpeg process reading raw frames from a
pipe: yuv420p for MP4 and WebM (converted here by :mod:`animator.output.yuv`, in parallel,
half the bytes of RGB), RGB for GIF. Everything above this module talks only to :func:`open_writer` (or
:func:`write_video`), and asks :func:`format_problem` and :func:`size_problem` what a
target needs before rendering anything.

Output is never half-written: it goes to a hidden temporary file (or folder) beside
the target, and only a complete one, checked by decoding it again (or, for PNGs, by
counting and opening every file), replaces the target.
"""
from __future__ import annotations

import collections
import numbers
import os
import queue
import re
import shutil
import subprocess
import threading
from fractions import Fraction
from pathlib import Path
from types import TracebackType
from typing import IO, TYPE_CHECKING, Iterable, NamedTuple, Protocol

import imageio_ffmpeg
import numpy as np

from animator.errors import ExternalFailure
from animator.runtime import kernel_lock
from animator.output.files import ffmpeg_path
from animator.output.yuv import prepare as prepare_yuv
from animator.output.yuv import to_yuv420

if TYPE_CHECKING:
    from animator.output.audio import AudioTrack
    from animator.progress import Progress

__all__ = [
    "QUALITY",
    "SUFFIXES",
    "ffmpeg_exe",
    "ffmpeg_path",
    "kill_encoders",
    "mp4_frame_count",
    "last_line",
    "FrameFeeder",
    "FrameWriter",
    "GifWriter",
    "MovWriter",
    "PngSequenceWriter",
    "VideoWriter",
    "WebmWriter",
    "count_frames",
    "alpha_problem",
    "even_size_problem",
    "format_problem",
    "open_writer",
    "size_problem",
    "writer_for",
    "write_video",
]


class X264Settings(NamedTuple):
    preset: str
    crf: int


# storyboard `output.quality` -> x264 settings. A lower CRF is better quality (and a
# bigger file); a slower preset is a smaller file at the same quality.
QUALITY: dict[str, X264Settings] = {
    # Quick previews: fast to encode, visibly blocky on gradients.
    "draft": X264Settings("ultrafast", 28),
    # The default. CRF 20 is 3 steps better than x264's own default of 23, which
    # matters for rendered content: smooth shaded gradients band and thin wireframe
    # lines smear first. `veryfast` keeps encoding far ahead of the renderer. Measured
    # on 90 synthetic shaded 640x480 frames (PSNR of the encode against the same
    # yuv420p input): veryfast/23 43.7 dB 91 KiB; veryfast/20 44.9 dB 138 KiB;
    # faster/21 44.8 dB 131 KiB at 1.5x the time; medium/20 45.7 dB 158 KiB at 2.2x.
    "good": X264Settings("veryfast", 20),
    # Final output: visually transparent, encode time is not a concern.
    "best": X264Settings("slow", 16),
}

# Frames reach the MP4 and WebM encoders as yuv420p, converted by animator.output.yuv with
# the BT.709 matrix in TV range. `setparams` stamps the matrix, primaries and transfer
# on the frames: ffmpeg takes the stream's colour description from the frames, so
# without it the -color_primaries/-color_trc options alone end up "unknown" in the file.
_YUV_FILTER = "setparams=colorspace=bt709:color_primaries=bt709:color_trc=bt709:range=tv"
_MP4_TAGS = [
    "-colorspace", "bt709",
    "-color_primaries", "bt709",
    "-color_trc", "bt709",
    "-color_range", "tv",
]

_STDERR_LINES_KEPT = 20


def ffmpeg_exe() -> str:
    """The ffmpeg binary imageio-ffmpeg provides (or IMAGEIO_FFMPEG_EXE)."""
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError as err:
        raise ExternalFailure(f"ffmpeg not found: {err}") from None


def even_size_problem(size: tuple[int, int]) -> str | None:
    """None if ``size`` (width, height) suits MP4, else a message saying what would.

    H.264 in yuv420p halves the colour resolution in both directions, so width and
    height must be even. We never stretch or pad silently; the author picks a size.
    """
    width, height = size
    if width % 2 == 0 and height % 2 == 0:
        return None
    wa, wb = (width, width) if width % 2 == 0 else (width - 1, width + 1)
    ha, hb = (height, height) if height % 2 == 0 else (height - 1, height + 1)
    smaller, larger = f"{wa}x{ha}", f"{wb}x{hb}"
    if wa <= 0 or ha <= 0:
        suggestion = f"use {larger}"
    else:
        suggestion = f"use {smaller} or {larger}"
    return f"MP4 needs an even width and height; {width}x{height} is odd: {suggestion}"


def _check_size(size: tuple[int, int]) -> tuple[int, int]:
    try:
        width, height = size
    except (TypeError, ValueError):
        raise ValueError(f"size must be (width, height), not {size!r}") from None
    for name, value in (("width", width), ("height", height)):
        if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value <= 0:
            raise ValueError(f"{name} must be a positive integer, not {value!r}")
    return int(width), int(height)


def _check_fps(fps: Fraction | int) -> Fraction:
    # Exact rationals only: 29.97 is not 30000/1001, and the difference drifts audibly.
    if isinstance(fps, bool) or not isinstance(fps, numbers.Rational):
        raise ValueError(
            f"fps must be an exact Fraction or int (e.g. Fraction(30000, 1001)), not {fps!r}"
        )
    fps = Fraction(fps)
    if fps <= 0:
        raise ValueError(f"fps must be positive, not {fps}")
    return fps


def _check_quality(quality: str) -> X264Settings:
    try:
        return QUALITY[quality]
    except (KeyError, TypeError):
        raise ValueError(
            f"quality must be one of {', '.join(QUALITY)}, not {quality!r}"
        ) from None


def _partial_path(path: Path) -> Path:
    """The hidden temporary file beside ``path`` that ffmpeg writes first (its name
    shortened where a long target's would not fit: files.sibling)."""
    from animator.output.files import sibling

    return sibling(path.with_suffix(""), ".", f".partial-{os.getpid()}{path.suffix}")


#: Every process animator runs ffmpeg in, while it runs (what a worker kills when it is
#: told to stop: output.farm).
_running: set[subprocess.Popen] = set()
_running_lock = threading.Lock()


def kill_encoders() -> None:
    """Kill every ffmpeg this process started that is still running."""
    with _running_lock:
        running = list(_running)
    for proc in running:
        if proc.poll() is None:
            try:
                proc.kill()
            except OSError:  # pragma: no cover - it has just exited
                pass


def _remove(path: Path) -> None:
    try:
        path.unlink(missing_ok=True)
    except OSError:
        pass  # Nothing better to do; the original error is the one to report.


def last_line(lines: Iterable[str]) -> str:
    for line in reversed(list(lines)):
        if line.strip():
            return line.strip()
    return "no error output"


def _drain(pipe: IO[bytes], keep: collections.deque[str]) -> None:
    """Read ``pipe`` to its end, keeping its last lines (ffmpeg's stderr)."""
    pending = b""
    # Whole chunks, not readline(): the pipe is unbuffered (bufsize=0).
    while chunk := pipe.read(65536):
        *lines, pending = (pending + chunk).split(b"\n")
        keep.extend(line.decode("utf-8", "replace").rstrip() for line in lines)
    if pending:
        keep.append(pending.decode("utf-8", "replace").rstrip())


class FrameWriter(Protocol):
    """What every output writer offers: a context manager that takes RGB frames."""

    def write(self, frame: np.ndarray) -> None: ...
    def close(self) -> None: ...
    def abort(self) -> None: ...
    def __enter__(self) -> FrameWriter: ...
    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None: ...


class _AllOrNothing:
    """A writer used as a context manager: close() (finish, check, move onto the
    target) when the body ends normally, abort() (remove the temporary output) when it
    raises, whose exception then propagates unchanged; abort() too when the writer is
    dropped unclosed, so no half-written output is ever finished unchecked."""

    _finished = True

    def close(self) -> None:  # pragma: no cover - every writer has its own
        raise NotImplementedError

    def abort(self) -> None:  # pragma: no cover
        raise NotImplementedError

    def _check_frame(self, frame) -> None:
        """A frame for this writer: (h, w, 3) uint8 of its size ((h, w, 4) with alpha),
        and not one too many."""
        if not isinstance(frame, np.ndarray) or frame.shape != self._shape \
                or frame.dtype != np.uint8:
            got = (
                f"shape {frame.shape} dtype {frame.dtype}"
                if isinstance(frame, np.ndarray) else type(frame).__name__
            )
            layout = "RGBA" if self._shape[2] == 4 else "RGB"
            raise ValueError(f"frame must be a {self._shape} uint8 array (h, w, {layout}), "
                             f"got {got}")
        if self.frames_written >= self.expected_frames:
            raise ValueError(
                f"more frames than the {self.expected_frames} expected for {self.path}"
            )

    def __del__(self) -> None:
        if not self._finished:
            try:
                self.abort()
            except Exception:  # pragma: no cover - interpreter shutdown
                pass

    def __enter__(self):
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


class FrameFeeder:
    """Hands frames to a writer on a thread of its own, through a queue of `depth`.

    The caller renders frame n + 1 while the feeder converts frame n and waits for
    ffmpeg to take it (a pipe holds far less than a frame; ffmpeg reads one when its
    encoder is ready for it). On the 2-core machine this took the default render of the
    10 s benchmark storyboard from 6.59 to 6.16 s (medians of 10, alternating) and its
    CPU time from 10.0 to 7.8 s: the renderer no longer waits on a blocked pipe.

    The writer's own error, if any, is raised by the next put() or by close(); after
    an error the frames still queued are dropped. Use as a context manager inside the
    writer's: close() on success, stop() (no waiting for ffmpeg) on an exception.
    """

    def __init__(self, writer: FrameWriter, depth: int = 2) -> None:
        self._writer = writer
        self._queue: queue.Queue[np.ndarray | None] = queue.Queue(maxsize=depth)
        self._error: BaseException | None = None
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name="frame-feeder", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            frame = self._queue.get()
            if frame is None:
                return
            if self._error is None and not self._stopped:
                try:
                    self._writer.write(frame)
                except BaseException as err:  # raised in the caller's thread
                    self._error = err

    def put(self, frame: np.ndarray) -> None:
        """Queue one frame (waits while `depth` frames are queued)."""
        if self._error is not None:
            raise self._error
        self._queue.put(frame)

    def close(self) -> None:
        """Wait until every queued frame is written; raise the writer's error, if any."""
        self._queue.put(None)
        self._thread.join()
        if self._error is not None:
            raise self._error

    def stop(self) -> None:
        """Let the thread end without writing what is queued (the caller is failing)."""
        self._stopped = True
        while True:  # make room for the end marker: the queued frames are dropped
            try:
                self._queue.put_nowait(None)
                return
            except queue.Full:
                try:
                    self._queue.get_nowait()
                except queue.Empty:
                    pass

    def __enter__(self) -> FrameFeeder:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.stop()


class VideoWriter(_AllOrNothing):
    """Writes (h, w, 3) uint8 RGB frames to an MP4 file through an ffmpeg process.

    Use it as a context manager. The target only appears (or is replaced) when the
    ``with`` body ends normally, ffmpeg succeeded, exactly ``expected_frames`` frames
    were written and the file decodes to that many frames; otherwise the temporary
    file is removed, an existing target is left untouched, and either the body's own
    exception or an :class:`ExternalFailure` propagates.
    """

    suffix = ".mp4"
    #: What the format is called in messages.
    format_name = "MP4"
    #: What ffmpeg reads from the pipe: yuv420p (converted by animator.output.yuv) or rgb24.
    pix_fmt = "yuv420p"
    #: The format stores alpha (frames (h, w, 4) when made with alpha=True).
    takes_alpha = False
    #: The format carries a sound track (animator.output.audio.CODECS).
    takes_audio = True

    @staticmethod
    def size_problem(size: tuple[int, int]) -> str | None:
        """None if frames of ``size`` (width, height) can be written, else why not."""
        return even_size_problem(size)

    def _settings(self, quality: str):
        return _check_quality(quality)

    def __init__(
        self,
        path: str | os.PathLike[str],
        size: tuple[int, int],
        fps: Fraction | int = Fraction(30000, 1001),
        quality: str = "good",
        *,
        expected_frames: int,
        x264_params: str | None = None,
        threads: int | None = None,
        alpha: bool = False,
        audio: AudioTrack | None = None,
        verify: str = "decode",
    ) -> None:
        """`x264_params` (e.g. "open-gop=0") and `threads` (x264's) are for chunked
        renders (output.farm), as is `verify="count"`: the finished file's frames are
        counted from its index (the stsz box) instead of decoded, for a segment that the
        join decodes anyway. `alpha`: frames are (h, w, 4) RGBA, straight alpha (formats
        that store it); `audio`: a sound track to mux (MP4, WebM)."""
        if alpha and not self.takes_alpha:
            raise ValueError(alpha_problem(self.suffix) or "no alpha")
        if audio is not None and not self.takes_audio:
            raise ValueError(f"{self.format_name} carries no sound track")
        self.alpha = bool(alpha)
        self.audio = audio
        if self.alpha:
            self.pix_fmt = self.alpha_pix_fmt
        self.x264_params = x264_params
        self.threads = threads
        self.verify = verify
        self.path = Path(path)
        self.size = _check_size(size)
        problem = self.size_problem(self.size)
        if problem:
            raise ValueError(problem)
        self.fps = _check_fps(fps)
        self.settings = self._settings(quality)
        self.quality = quality
        if isinstance(expected_frames, bool) or not isinstance(expected_frames, numbers.Integral) \
                or expected_frames < 1:
            raise ValueError(f"expected_frames must be a positive integer, not {expected_frames!r}")
        self.expected_frames = int(expected_frames)
        self.frames_written = 0
        self.partial_path = _partial_path(self.path)
        self._shape = (self.size[1], self.size[0], 4 if self.alpha else 3)
        self._stderr: collections.deque[str] = collections.deque(maxlen=_STDERR_LINES_KEPT)
        self._proc: subprocess.Popen[bytes] | None = None
        self._reader: threading.Thread | None = None
        self._finished = False
        self._yuv: np.ndarray | None = None
        self._start()
        if self.pix_fmt in ("yuv420p", "yuva420p"):
            prepare_yuv()  # the conversion kernel, ready by the first frame (yuv.py)

    # -- lifecycle -------------------------------------------------------------------

    #: What ffmpeg reads from the pipe when frames have alpha.
    alpha_pix_fmt = "rgba"

    def _input(self) -> list[str]:
        """ffmpeg's inputs: the raw frames on stdin (input 0), the sound (input 1)."""
        width, height = self.size
        return [
            "-f", "rawvideo", "-pix_fmt", self.pix_fmt, "-s", f"{width}x{height}",
            "-framerate", f"{self.fps.numerator}/{self.fps.denominator}",
            "-i", "-",
            *(self.audio.input_args() if self.audio is not None else []),
        ]

    def _sound(self) -> list[str]:
        """The sound track's options, or -an (none)."""
        if self.audio is None:
            return ["-an"]
        return self.audio.output_args(self.suffix, 1)

    def _command(self, exe: str) -> list[str]:
        return [
            exe, "-hide_banner", "-loglevel", "error", "-y",
            *self._input(),
            *self._sound(),
            "-vf", _YUV_FILTER,
            "-c:v", "libx264", "-preset", self.settings.preset, "-crf", str(self.settings.crf),
            *(["-threads", str(self.threads)] if self.threads else []),
            *(["-x264-params", self.x264_params] if self.x264_params else []),
            *_MP4_TAGS,
            "-movflags", "+faststart", "-f", "mp4", ffmpeg_path(self.partial_path),
        ]

    def _start(self) -> None:
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise ExternalFailure(
                f"cannot create the folder {self.path.parent}: {err.strerror or err}"
            ) from None
        # Create the temporary file ourselves first: a clear message if the folder is
        # not writable, before any frame is rendered for nothing.
        try:
            with open(self.partial_path, "wb"):
                pass
        except OSError as err:
            raise ExternalFailure(
                f"cannot write in {self.path.parent}: {err.strerror or err}"
            ) from None
        command = self._command(ffmpeg_exe())
        # Its own process group: a Ctrl-C in the terminal reaches only us, and we
        # decide what happens to ffmpeg (it is killed and its output removed).
        if os.name == "posix":
            group = {"start_new_session": True}
        else:  # pragma: no cover - Windows
            group = {"creationflags": subprocess.CREATE_NEW_PROCESS_GROUP}
        try:
            self._proc = subprocess.Popen(
                command,
                stdin=subprocess.PIPE,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE,
                bufsize=0,  # raw pipe: frames go straight from the buffer to ffmpeg
                **group,
            )
        except OSError as err:
            _remove(self.partial_path)
            raise ExternalFailure(f"cannot start ffmpeg ({command[0]}): {err.strerror or err}") from None
        with _running_lock:
            _running.add(self._proc)
        # Drain stderr on a thread so a chatty ffmpeg can never fill the pipe and stall.
        # (A plain function, not a method: the thread must not keep the writer alive.)
        self._reader = threading.Thread(
            target=_drain, args=(self._proc.stderr, self._stderr),
            name="ffmpeg-stderr", daemon=True,
        )
        self._reader.start()

    def _fail(self, what: str) -> ExternalFailure:
        """Clean up and build the one-line error; ffmpeg's last word is included."""
        self.abort()
        return ExternalFailure(f"{what}: {last_line(self._stderr)}")

    def write(self, frame: np.ndarray) -> None:
        """Send one (h, w, 3) uint8 RGB frame to ffmpeg (as yuv420p, or as it is for rgb24)."""
        if self._finished:
            raise RuntimeError(f"VideoWriter for {self.path} is already closed")
        self._check_frame(frame)
        if self.pix_fmt == "yuv420p":
            with kernel_lock():  # a FrameFeeder calls this beside the renderer
                self._yuv = to_yuv420(frame, self._yuv)
            view = memoryview(self._yuv)
        elif self.pix_fmt == "yuva420p":  # yuv420p, then the alpha plane as it is
            with kernel_lock():
                yuv = to_yuv420(np.ascontiguousarray(frame[:, :, :3]))
            self._yuv = np.concatenate((yuv, frame[:, :, 3].reshape(-1)))
            view = memoryview(self._yuv)
        else:
            if not frame.flags.c_contiguous:
                frame = np.ascontiguousarray(frame)
            view = memoryview(frame).cast("B")
        assert self._proc is not None and self._proc.stdin is not None
        try:
            while view:
                written = self._proc.stdin.write(view)
                view = view[written:]
        except OSError as err:  # BrokenPipeError when ffmpeg has died
            code = self._wait_briefly()
            raise self._fail(
                f"ffmpeg stopped taking frames at frame {self.frames_written + 1} of "
                f"{self.expected_frames} for {self.path} ({err.strerror or err}"
                f"{f', exit code {code}' if code is not None else ''})"
            ) from None
        self.frames_written += 1

    def _wait_briefly(self) -> int | None:
        """ffmpeg's exit code if it exits soon (it usually has), and its stderr read."""
        assert self._proc is not None
        try:
            code = self._proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            return None
        if self._reader is not None:
            self._reader.join(timeout=5)
        return code

    def end_encoder(self, what: str) -> None:
        """Every expected frame written: tell ffmpeg there are no more and wait for it to
        exit 0 (else raise, naming `what` it was writing)."""
        proc = self._proc
        assert proc is not None and proc.stdin is not None
        if self.frames_written != self.expected_frames:
            self.abort()  # no point letting ffmpeg finish a video we will discard
            raise ExternalFailure(
                f"only {self.frames_written} of {self.expected_frames} frames were "
                f"written for {self.path}; the video was not saved"
            )
        try:
            proc.stdin.close()
        except OSError:
            pass  # ffmpeg died; its exit code below says why
        code = proc.wait()
        self._forget()
        if self._reader is not None:
            self._reader.join()
        if code != 0:
            raise self._fail(f"ffmpeg failed writing {what} (exit code {code})")

    def _forget(self) -> None:
        with _running_lock:
            _running.discard(self._proc)

    def _decoded_frames(self) -> int:
        if self.verify == "count":
            return mp4_frame_count(self.partial_path)
        return count_frames(self.partial_path)

    def close(self) -> None:
        """Finish the file, verify it, and move it onto the target (or raise)."""
        if self._finished:
            return
        try:
            self.end_encoder(str(self.path))
            try:
                decoded = self._decoded_frames()
            except ExternalFailure as err:
                self.abort()
                raise ExternalFailure(f"the new {self.path} does not decode: {err}") from None
            if decoded != self.expected_frames:
                self.abort()
                raise ExternalFailure(
                    f"the new {self.path} decodes to {decoded} frames, not "
                    f"{self.expected_frames}; the video was not saved"
                )
            try:
                with open(self.partial_path, "rb") as done:
                    os.fsync(done.fileno())  # on disk before it takes the target's name
                os.replace(self.partial_path, self.path)
            except OSError as err:
                self.abort()
                raise ExternalFailure(
                    f"cannot move the new video onto {self.path}: {err.strerror or err}"
                ) from None
        except BaseException:
            self.abort()  # includes KeyboardInterrupt while ffmpeg finishes
            raise
        self._finished = True

    def abort(self) -> None:
        """Kill ffmpeg and remove the temporary file; the target is not touched."""
        self._finished = True
        proc = self._proc
        if proc is not None:
            if proc.poll() is None:
                proc.kill()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:  # pragma: no cover - unkillable ffmpeg
                pass
            if proc.stdin is not None:
                try:
                    proc.stdin.close()
                except OSError:
                    pass
            if self._reader is not None:
                self._reader.join(timeout=5)
            if proc.stderr is not None:
                proc.stderr.close()
            self._forget()
        _remove(self.partial_path)



class WebmSettings(NamedTuple):
    crf: int
    deadline: str
    cpu_used: int


# storyboard `output.quality` -> libvpx-vp9 settings (constant quality: -crf with
# -b:v 0). cpu-used trades encode time for size at the same quality (0 slowest, 8
# fastest). Measured on the bounce storyboard at 640x360 (121 frames): draft ~3x
# faster than good, best ~4x slower.
WEBM_QUALITY: dict[str, WebmSettings] = {
    "draft": WebmSettings(40, "realtime", 8),
    "good": WebmSettings(32, "good", 5),
    "best": WebmSettings(24, "good", 2),
}


class GifSettings(NamedTuple):
    colors: int  # palette size, at most 256
    dither: str  # paletteuse dither mode


# storyboard `output.quality` -> palette size and dithering. One palette is made for
# the whole animation (palettegen sees every frame); `diff_mode=rectangle` dithers only
# the part of each frame that changed, so still backgrounds do not shimmer.
GIF_QUALITY: dict[str, GifSettings] = {
    "draft": GifSettings(128, "bayer:bayer_scale=4"),
    "good": GifSettings(256, "sierra2_4a"),
    "best": GifSettings(256, "floyd_steinberg"),
}

#: GIF frame delays are whole hundredths of a second, and browsers show delays under
#: 2/100 s as 10/100 s: above this rate a GIF plays slower than it should.
GIF_MAX_FPS = 50


def _table_settings(table: dict, quality: str):
    try:
        return table[quality]
    except (KeyError, TypeError):
        raise ValueError(
            f"quality must be one of {', '.join(table)}, not {quality!r}"
        ) from None


class WebmWriter(VideoWriter):
    """Writes frames to a WebM file: VP9 (libvpx), yuv420p, BT.709 tagged; with alpha
    yuva420p (libvpx keeps the alpha plane in the WebM's BlockAdditions: decode it
    with the libvpx-vp9 decoder, as browsers do); a sound track as Opus.

    Odd sizes are fine: VP9 rounds the halved colour planes up.
    """

    suffix = ".webm"
    format_name = "WebM"
    takes_alpha = True
    alpha_pix_fmt = "yuva420p"

    @staticmethod
    def size_problem(size: tuple[int, int]) -> str | None:
        return None

    def _settings(self, quality: str):
        return _table_settings(WEBM_QUALITY, quality)

    def _command(self, exe: str) -> list[str]:
        settings: WebmSettings = self.settings
        return [
            exe, "-hide_banner", "-loglevel", "error", "-y",
            *self._input(),
            *self._sound(),
            "-vf", _YUV_FILTER,
            "-c:v", "libvpx-vp9", "-crf", str(settings.crf), "-b:v", "0",
            "-deadline", settings.deadline, "-cpu-used", str(settings.cpu_used),
            "-row-mt", "1",
            *(["-auto-alt-ref", "0"] if self.alpha else []),
            *_MP4_TAGS,
            "-f", "webm", ffmpeg_path(self.partial_path),
        ]


class GifWriter(VideoWriter):
    """Writes frames to an animated GIF that loops forever, with one optimised palette.

    ffmpeg keeps every frame until the last has arrived (palettegen needs them all
    before paletteuse can start), so a GIF costs width x height x 3 bytes of memory
    per frame: fine for the short loops GIFs are for. Any size is fine.
    """

    suffix = ".gif"
    format_name = "GIF"
    pix_fmt = "rgb24"  # the palette is chosen from the frames' own colors
    takes_alpha = True
    takes_audio = False
    #: alpha below this (of 255) is the transparent color: below 1/2
    ALPHA_THRESHOLD = 128

    @staticmethod
    def size_problem(size: tuple[int, int]) -> str | None:
        return None

    def _settings(self, quality: str):
        return _table_settings(GIF_QUALITY, quality)

    def __init__(self, path, size, fps=Fraction(30), quality="good", *, expected_frames,
                 alpha=False):
        super().__init__(path, size, fps, quality, expected_frames=expected_frames,
                         alpha=alpha)
        if self.fps > GIF_MAX_FPS:
            import warnings

            from animator.errors import StoryboardWarning

            warnings.warn(
                f"{self.path}: a GIF at {self.fps} fps plays slower in browsers, which "
                f"show frames shorter than 2/100 s for 1/10 s; use at most "
                f"{GIF_MAX_FPS} fps for a GIF", StoryboardWarning, stacklevel=2)

    def _command(self, exe: str) -> list[str]:
        settings: GifSettings = self.settings
        # with alpha: one palette entry is the transparent color, used where alpha
        # is below 1/2 (ffmpeg's GIF encoder then disposes each frame so that what
        # turned transparent does not keep the previous frame's pixels: tested)
        reserve = ":reserve_transparent=1" if self.alpha else ""
        threshold = f":alpha_threshold={self.ALPHA_THRESHOLD}" if self.alpha else ""
        graph = (
            "split[frames][stats];"
            f"[stats]palettegen=max_colors={settings.colors}:stats_mode=full{reserve}[palette];"
            f"[frames][palette]paletteuse=dither={settings.dither}:diff_mode=rectangle"
            f"{threshold}"
        )
        return [
            exe, "-hide_banner", "-loglevel", "error", "-y",
            *self._input(),
            "-filter_complex", graph,
            "-loop", "0",  # forever
            "-f", "gif", ffmpeg_path(self.partial_path),
        ]


class MovSettings(NamedTuple):
    profile: str  # prores_ks profile
    qscale: int | None  # a fixed quantiser (None: prores_ks picks per frame)


# storyboard `output.quality` -> ProRes settings: 4444 throughout (it is the ProRes
# that has alpha); draft with a coarser fixed quantiser, best as 4444 XQ.
MOV_QUALITY: dict[str, MovSettings] = {
    "draft": MovSettings("4444", 12),
    "good": MovSettings("4444", None),
    "best": MovSettings("4444xq", None),
}

# RGB -> Y'CbCr 4:4:4 10-bit by ffmpeg's scaler, BT.709 in TV range, tagged as such.
_MOV_FILTER = ("scale=out_color_matrix=bt709:out_range=tv:flags=accurate_rnd+full_chroma_int,"
               "format={pix_fmt},"
               "setparams=colorspace=bt709:color_primaries=bt709:color_trc=bt709:range=tv")


class MovWriter(VideoWriter):
    """Writes frames to a QuickTime MOV: ProRes 4444 (prores_ks), 10-bit 4:4:4 BT.709,
    and with alpha a 16-bit alpha plane (yuva444p10le): the intermediate compositors
    take. ffmpeg converts the RGB(A) frames it reads from the pipe. No sound track.
    Any size is fine. Every frame is a key frame (ProRes is intra-only)."""

    suffix = ".mov"
    format_name = "MOV (ProRes 4444)"
    pix_fmt = "rgb24"
    takes_alpha = True
    takes_audio = False

    @staticmethod
    def size_problem(size: tuple[int, int]) -> str | None:
        return None

    def _settings(self, quality: str):
        return _table_settings(MOV_QUALITY, quality)

    def _command(self, exe: str) -> list[str]:
        settings: MovSettings = self.settings
        pix_fmt = "yuva444p10le" if self.alpha else "yuv444p10le"
        return [
            exe, "-hide_banner", "-loglevel", "error", "-y",
            *self._input(),
            "-an",
            "-vf", _MOV_FILTER.format(pix_fmt=pix_fmt),
            "-c:v", "prores_ks", "-profile:v", settings.profile,
            *(["-qscale:v", str(settings.qscale)] if settings.qscale else []),
            *(["-alpha_bits", "16"] if self.alpha else []),
            "-vendor", "apl0", "-pix_fmt", pix_fmt,
            *_MP4_TAGS,
            "-f", "mov", str(self.partial_path),
        ]


_PNG_NAME = re.compile(r"^\d+\.png$")
_PNG_COMPRESSION = {"draft": 1, "good": 6, "best": 9}


def png_name(index: int, digits: int = 4) -> str:
    """The file name of frame ``index`` in a PNG sequence: ``0042.png``."""
    return f"{index:0{digits}d}.png"


def png_folder_problem(path: str | os.PathLike[str]) -> str | None:
    """None if ``path`` may become (or be replaced by) a PNG sequence folder, else why not.

    The folder is replaced whole, so it must not exist, be empty, or hold nothing but
    an earlier sequence (``NNNN.png`` files): animator never deletes files it did not
    write.
    """
    folder = Path(path)
    if not folder.exists():
        return None
    if not folder.is_dir():
        return f"cannot write a PNG sequence to '{folder}': it is a file, not a folder"
    others = sorted(p.name for p in folder.iterdir() if not _PNG_NAME.match(p.name)
                    or not p.is_file())
    if others:
        shown = ", ".join(others[:3]) + (", ..." if len(others) > 3 else "")
        return (f"cannot write a PNG sequence to '{folder}': the folder holds other files "
                f"({shown}) and would be replaced whole; choose a new or empty folder")
    return None


class PngSequenceWriter(_AllOrNothing):
    """Writes frames as a folder of PNG files named by frame number: ``0000.png``, ...

    The numbers are the storyboard's frame numbers (``first_frame`` on), with at least
    four digits. The frames go to a hidden folder beside the target; when all of them
    are written and each one opens as a PNG of the right size, that folder replaces the
    target (an earlier sequence there is removed; see :func:`png_folder_problem`).
    Any size is fine.
    """

    suffix = ""
    format_name = "PNG sequence"
    takes_alpha = True
    takes_audio = False

    @staticmethod
    def size_problem(size: tuple[int, int]) -> str | None:
        return None

    def __init__(
        self,
        path: str | os.PathLike[str],
        size: tuple[int, int],
        fps: Fraction | int = Fraction(30),
        quality: str = "good",
        *,
        expected_frames: int,
        first_frame: int = 0,
        alpha: bool = False,
    ) -> None:
        self.path = Path(path)
        self.alpha = bool(alpha)
        self.size = _check_size(size)
        self.fps = _check_fps(fps)
        self.compress_level = _table_settings(_PNG_COMPRESSION, quality)
        self.quality = quality
        if isinstance(expected_frames, bool) or not isinstance(expected_frames, numbers.Integral) \
                or expected_frames < 1:
            raise ValueError(f"expected_frames must be a positive integer, not {expected_frames!r}")
        if isinstance(first_frame, bool) or not isinstance(first_frame, numbers.Integral) \
                or first_frame < 0:
            raise ValueError(f"first_frame must be 0 or more, not {first_frame!r}")
        problem = png_folder_problem(self.path)
        if problem:
            raise ValueError(problem)
        self.expected_frames = int(expected_frames)
        self.first_frame = int(first_frame)
        self.digits = max(4, len(str(self.first_frame + self.expected_frames - 1)))
        self.frames_written = 0
        from animator.output.files import sibling

        self.partial_path = sibling(self.path, ".", f".partial-{os.getpid()}")
        self._shape = (self.size[1], self.size[0], 4 if self.alpha else 3)
        self._finished = False
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise ExternalFailure(
                f"cannot create the folder {self.path.parent}: {err.strerror or err}"
            ) from None
        try:
            if self.partial_path.exists():
                shutil.rmtree(self.partial_path)
            self.partial_path.mkdir()
        except OSError as err:
            raise ExternalFailure(
                f"cannot write in {self.path.parent}: {err.strerror or err}"
            ) from None

    def names(self) -> list[str]:
        """The file names the finished sequence holds, in order."""
        return [png_name(self.first_frame + i, self.digits) for i in range(self.expected_frames)]

    def write(self, frame: np.ndarray) -> None:
        from PIL import Image

        if self._finished:
            raise RuntimeError(f"PngSequenceWriter for {self.path} is already closed")
        self._check_frame(frame)
        name = png_name(self.first_frame + self.frames_written, self.digits)
        try:
            Image.fromarray(np.ascontiguousarray(frame), "RGBA" if self.alpha else "RGB").save(
                self.partial_path / name, "PNG", compress_level=self.compress_level)
        except OSError as err:
            self.abort()
            raise ExternalFailure(
                f"cannot write frame {name} of {self.path}: {err.strerror or err}"
            ) from None
        self.frames_written += 1

    def _verify(self) -> None:
        from PIL import Image

        found = sorted(p.name for p in self.partial_path.iterdir())
        if found != self.names():
            raise ExternalFailure(
                f"the new {self.path} holds {len(found)} files, not the "
                f"{self.expected_frames} frames written; it was not saved")
        for name in found:
            try:
                with Image.open(self.partial_path / name) as image:
                    image.verify()
                    ok = image.format == "PNG" and image.size == self.size
            except (OSError, SyntaxError, ValueError):
                ok = False
            if not ok:
                raise ExternalFailure(f"frame {name} of the new {self.path} does not open as "
                                      f"a {self.size[0]}x{self.size[1]} PNG; it was not saved")

    def close(self) -> None:
        """Check the frames and move the folder onto the target (or raise)."""
        if self._finished:
            return
        try:
            if self.frames_written != self.expected_frames:
                raise ExternalFailure(
                    f"only {self.frames_written} of {self.expected_frames} frames were "
                    f"written for {self.path}; the frames were not saved"
                )
            self._verify()
            problem = png_folder_problem(self.path)  # it may have changed meanwhile
            if problem:
                raise ExternalFailure(problem)
            from animator.output.files import sibling

            old = sibling(self.path, ".", f".old-{os.getpid()}")
            try:
                if self.path.exists():
                    os.replace(self.path, old)
                try:
                    os.replace(self.partial_path, self.path)
                except OSError:
                    if old.exists():
                        os.replace(old, self.path)  # put the earlier sequence back
                    raise
            except OSError as err:
                raise ExternalFailure(
                    f"cannot move the new frames onto {self.path}: {err.strerror or err}"
                ) from None
            shutil.rmtree(old, ignore_errors=True)
        except BaseException:
            self.abort()
            raise
        self._finished = True

    def abort(self) -> None:
        """Remove the temporary folder; the target is not touched."""
        self._finished = True
        shutil.rmtree(self.partial_path, ignore_errors=True)



#: Output suffix -> writer class; "" (no suffix) is a folder of PNG frames.
SUFFIXES: dict[str, type] = {
    VideoWriter.suffix: VideoWriter,
    WebmWriter.suffix: WebmWriter,
    MovWriter.suffix: MovWriter,
    GifWriter.suffix: GifWriter,
    PngSequenceWriter.suffix: PngSequenceWriter,
}

_WHAT_TO_WRITE = (", ".join(s for s in SUFFIXES if s)
                  + ", or a folder (no suffix) for PNG frames")


def format_problem(path: str | os.PathLike[str]) -> str | None:
    """None if ``path``'s suffix names an output animator writes, else what would."""
    suffix = Path(path).suffix.lower()
    if suffix in SUFFIXES:
        if suffix == "":
            return png_folder_problem(path)
        return None
    if suffix == ".png":
        return (f"cannot write a video to '{os.fspath(path)}': a .png is one picture "
                "(use `animator still`); for a PNG per frame, give a folder such as "
                "renders/frames")
    return (f"cannot write '{os.fspath(path)}': the output must end in {_WHAT_TO_WRITE} "
            f"(not {suffix})")


def alpha_suffixes() -> str:
    """The outputs that store alpha, for messages: '.webm, .mov, .gif, or a folder of
    PNG frames (no suffix)'."""
    with_alpha = [s for s, w in SUFFIXES.items() if w.takes_alpha and s]
    folder = "" in SUFFIXES and SUFFIXES[""].takes_alpha
    return ", ".join(with_alpha) + (", or a folder of PNG frames (no suffix)" if folder else "")


def alpha_problem(path: str | os.PathLike[str]) -> str | None:
    """None if ``path``'s format stores alpha (a transparent background), else why not
    and which formats do."""
    suffix = Path(path).suffix.lower() if str(path) not in SUFFIXES else str(path)
    writer = SUFFIXES.get(suffix)
    if writer is None or writer.takes_alpha:
        return None
    return (f"{writer.format_name} ({suffix}) has no alpha, so it cannot keep a "
            f"transparent background; write {alpha_suffixes()}")


def writer_for(path: str | os.PathLike[str]) -> type:
    """The writer class for ``path``'s suffix; ValueError naming what is possible."""
    writer = SUFFIXES.get(Path(path).suffix.lower())
    if writer is None:
        raise ValueError(format_problem(path))
    return writer


def size_problem(path: str | os.PathLike[str], size: tuple[int, int]) -> str | None:
    """None if frames of ``size`` (width, height) can be written to ``path``, else why.

    MP4 needs an even width and height; WebM, GIF and PNG take any size. An unknown
    suffix is a problem too (the same message as :func:`format_problem`).
    """
    writer = SUFFIXES.get(Path(path).suffix.lower())
    if writer is None:
        return format_problem(path)
    return writer.size_problem(tuple(size))


def open_writer(
    path: str | os.PathLike[str],
    *,
    size: tuple[int, int],
    fps: Fraction | int,
    quality: str = "good",
    expected_frames: int,
    first_frame: int = 0,
    alpha: bool = False,
    audio: AudioTrack | None = None,
) -> FrameWriter:
    """The writer for ``path``'s suffix, already started.

    ``first_frame`` numbers a PNG sequence's files (the other formats ignore it).
    ``alpha``: frames are (h, w, 4) RGBA (formats that store it); ``audio``: a sound
    track to mux (MP4 and WebM; the other formats are given none).
    """
    writer = writer_for(path)
    options: dict = {"alpha": True} if alpha else {}
    if audio is not None:
        options["audio"] = audio
    if writer is PngSequenceWriter:
        return writer(path, size=size, fps=fps, quality=quality,
                      expected_frames=expected_frames, first_frame=first_frame, **options)
    return writer(path, size=size, fps=fps, quality=quality, expected_frames=expected_frames,
                  **options)


def write_video(
    frames: Iterable[np.ndarray],
    path: str | os.PathLike[str],
    *,
    size: tuple[int, int],
    fps: Fraction | int,
    quality: str = "good",
    expected_frames: int,
    progress: Progress | None = None,
    first_frame: int = 0,
    alpha: bool = False,
    audio: AudioTrack | None = None,
) -> None:
    """Encode ``frames`` into ``path`` (all of them, or nothing is saved).

    ``frames`` may be a lazy generator, so rendering and encoding overlap: ffmpeg
    encodes frame n while the renderer draws frame n + 1. ``alpha`` and ``audio`` as
    for :func:`open_writer`.
    """
    with open_writer(
        path, size=size, fps=fps, quality=quality, expected_frames=expected_frames,
        first_frame=first_frame, alpha=alpha, audio=audio,
    ) as writer, FrameFeeder(writer) as feeder:
        for frame in frames:
            feeder.put(frame)
            if progress is not None:
                progress.update()


def mp4_frame_count(path: str | os.PathLike[str]) -> int:
    """The sample count of an MP4's (only) video track, read from its stsz box (-1 if it
    has none: not a finished MP4)."""
    data = Path(path).read_bytes()
    at = data.find(b"stsz")
    if at < 4 or len(data) < at + 16:
        return -1
    return int.from_bytes(data[at + 12:at + 16], "big")


def count_frames(path: str | os.PathLike[str]) -> int:
    """How many frames the first video stream of ``path`` decodes to (every frame
    decoded; without the deblocking filter, which changes pixels, not the count, and
    takes 40 % of the decoding time of an H.264 file)."""
    return _ffmpeg_frame_count(path, ["-skip_loop_filter", "all"], [], "decode")


def read_frames(path: str | os.PathLike[str]) -> int:
    """How many frames (packets) of the first video stream of ``path`` ffmpeg reads back
    from the file, every one of them (stream copy into nothing: demuxed and parsed, not
    decoded). A file cut short reads fewer than its index names (ffmpeg stops at the
    end of the data). Used for the joined MP4 of a chunked render (output.farm), made
    by stream copy of segments x264 wrote: 0.02-0.05 s for ten seconds of 720p, where
    decoding it again (count_frames) took 0.26-0.41 s, after everything else was done."""
    return _ffmpeg_frame_count(path, [], ["-c", "copy"], "read")


def _ffmpeg_frame_count(path: str | os.PathLike[str], before: list[str], after: list[str],
                        verb: str) -> int:
    """The frame count ffmpeg reports (-progress) for the first video stream of ``path``
    sent to its null muxer; ``before`` / ``after``: options before the input and
    after the stream map; ``verb`` names the check in the error ("cannot decode")."""
    command = [
        ffmpeg_exe(), "-hide_banner", "-nostdin", "-loglevel", "error", *before,
        "-i", ffmpeg_path(path), "-map", "0:v:0", *after,
        "-fps_mode", "passthrough",  # count what is in the file, no CFR dup/drop
        "-f", "null", "-progress", "pipe:1", "-nostats", "-",
    ]
    try:
        result = subprocess.run(command, stdin=subprocess.DEVNULL, capture_output=True)
    except OSError as err:
        raise ExternalFailure(f"cannot start ffmpeg ({command[0]}): {err.strerror or err}") from None
    stderr = result.stderr.decode("utf-8", "replace").splitlines()
    if result.returncode != 0:
        raise ExternalFailure(
            f"ffmpeg cannot {verb} {os.fspath(path)} (exit code {result.returncode}): "
            f"{last_line(stderr)}"
        )
    frames = None
    for line in result.stdout.decode("utf-8", "replace").splitlines():
        if line.startswith("frame="):
            frames = int(line.partition("=")[2].strip())
    if frames is None:
        raise ExternalFailure(f"ffmpeg reported no frame count for {os.fspath(path)}")
    return frames
