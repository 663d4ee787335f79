"""Frame-parallel MP4 rendering in chunks: resumable, on local processes or a Dask cluster.

An MP4 render is cut into chunks of consecutive frames (:func:`plan_chunks`; the plan
depends only on the frames rendered and the chunk length, never on the worker count).
Each chunk is rendered and encoded to its own H.264 segment with the same encoder
settings (closed GOPs, every segment starting on an IDR frame); the segments are then
joined losslessly by ffmpeg's concat demuxer with stream copy, after checking that their
stream parameters (codec, profile, level, pixel format, colour, size, frame rate, time
base, and the SPS/PPS bytes themselves) agree, and the joined file must decode to exactly
the expected frame count before it replaces the target.

Resume: the segments live in a work folder beside the output,
``.NAME.chunks-HASH``, where HASH (:func:`render_key`) covers everything that decides
the frames and their encoding: the storyboard's text, the bytes of every mesh (and the
sha256 of every mesh file), the output's size, fps and quality, the frames rendered,
the chunk plan, animator's version and the source of the animator package. A segment
is written under a temporary name and renamed only when it is complete (with the
SHA-256 of each of its raw frames beside it, ``chunk-NNNN.sha256``, written first;
NO_DIGEST lines when the render writes no manifest), so
a later render with the same HASH renders only the chunks that are missing. A changed
storyboard has another HASH and never sees the old segments. ``fresh=True`` removes the
work folder first. The work folder is removed after a successful join (and after a
failure that left no finished segment).

Executors (:func:`render_chunked`): in this process, the default (kernels on every
core; one ffmpeg per run of consecutive missing chunks, whose segment muxer writes one
segment per chunk: :func:`_render_run`); local worker processes (``workers=N``:
numba's threads set to 1 in each, x264's threads to cores // N, so kernels and
encoders do not oversubscribe the cores; an encoder per chunk); or a Dask distributed
scheduler (``scheduler=ADDRESS``: one thread per worker process; a worker gets the
pickled Timeline and its chunk, and sends the segment back as bytes; a chunk whose
worker dies is run again on another worker).

A worker needs nothing but a FrameSource (api.TimelineFrames: the compiled Timeline,
plain data that pickles, and how to draw its frames) and a Chunk. This module renders
nothing itself and knows no storyboard: the caller (animator.api.render_video) hands it
the frames' source and the bytes that identify the render (:func:`render_key`).
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Iterable, Iterator, Protocol, Sequence

from animator.errors import ExternalFailure, UsageError

if TYPE_CHECKING:
    import numpy as np

    from animator.output.audio import AudioTrack
    from animator.progress import Progress


class FrameSource(Protocol):
    """What renders a chunk's frames: picklable (it goes to worker processes)."""

    def frames(self, indices: range) -> Iterator[np.ndarray]:
        """The frames with these indices, in order, as (H, W, 3) uint8 arrays."""

__all__ = [
    "CHUNK_FRAMES",
    "Chunk",
    "Encoding",
    "FrameSource",
    "frame_digest",
    "join_segments",
    "manifest_path",
    "plan_chunks",
    "render_chunked",
    "render_key",
    "stream_parameters",
    "work_folder",
    "write_manifest",
]

#: Frames per chunk unless told otherwise: 2 s at 24 fps, 1.6 s at 30 fps. Short enough
#: that an interruption loses little and two workers share a 10 s render evenly; long
#: enough that each segment's first (IDR) frame costs little.
CHUNK_FRAMES = 48

#: How many times Dask runs a chunk again after an exception in it (a worker dying is
#: handled by the scheduler itself: the chunk goes to another worker).
DASK_RETRIES = 2

#: What a chunk's digest file holds for a frame that was not hashed (no --manifest).
NO_DIGEST = "-"

#: Test hook (tests only): "CHUNK_INDEX:MARKER_FILE". The first attempt of that chunk,
#: while MARKER_FILE does not exist, creates it and kills its own worker process.
_DIE_HOOK = "ANIMATOR_FARM_TEST_DIE"
#: Test hook (tests only): seconds to wait before every chunk but the first, so that a
#: test can kill a render between two segments.
_PAUSE_HOOK = "ANIMATOR_FARM_TEST_PAUSE"


@dataclass(frozen=True)
class Chunk:
    """Frames ``start`` up to, not including, ``stop``: segment number ``index``."""

    index: int
    start: int
    stop: int

    @property
    def frames(self) -> range:
        return range(self.start, self.stop)

    @property
    def name(self) -> str:
        return f"chunk-{self.index:04d}"


@dataclass(frozen=True)
class Encoding:
    """What every segment's encoder is given (the same for all segments)."""

    size: tuple[int, int]
    fps: Fraction
    quality: str


def plan_chunks(frames: range, chunk_frames: int = CHUNK_FRAMES) -> tuple[Chunk, ...]:
    """Cut ``frames`` (step 1) into consecutive chunks of ``chunk_frames`` (the last shorter)."""
    if frames.step != 1 or len(frames) < 1:
        raise ValueError(f"frames must be a non-empty range with step 1, not {frames!r}")
    if isinstance(chunk_frames, bool) or not isinstance(chunk_frames, int) or chunk_frames < 1:
        raise ValueError(f"chunk_frames must be a positive integer, not {chunk_frames!r}")
    return tuple(
        Chunk(i, start, min(start + chunk_frames, frames.stop))
        for i, start in enumerate(range(frames.start, frames.stop, chunk_frames))
    )


def frame_digest(frame: np.ndarray) -> str:
    """The SHA-256 of a frame's raw RGB bytes (row-major, h x w x 3 uint8)."""
    import numpy as np

    return hashlib.sha256(memoryview(np.ascontiguousarray(frame, dtype=np.uint8)).cast("B")
                          ).hexdigest()


# -- what decides the frames -------------------------------------------------------------

def _package_digest() -> str:
    """The sha256 of animator's own .py files: a changed renderer is a changed render."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def render_key(identity: Iterable[tuple[str, bytes | str]], encoding: Encoding,
               chunks: Sequence[Chunk]) -> str:
    """A hash of everything that decides a chunked render's segments: animator's
    version and source, the render's `identity` (labelled parts: the storyboard's text,
    its meshes' bytes; animator.api.render_identity), the encoding and the plan."""
    from animator.version import __version__

    h = hashlib.sha256()

    def part(label: str, data: bytes | str) -> None:
        data = data.encode() if isinstance(data, str) else data
        h.update(f"{label}:{len(data)}:".encode())
        h.update(data)

    part("animator", __version__)
    part("package", _package_digest())
    for label, data in identity:
        part(label, data)
    part("encoding", json.dumps({"size": list(encoding.size), "fps": str(encoding.fps),
                                 "quality": encoding.quality}))
    part("plan", json.dumps([[c.start, c.stop] for c in chunks]))
    return h.hexdigest()


def work_folder(out_path: str | os.PathLike, key: str) -> Path:
    """The work folder of the render with this key, beside its output."""
    out = Path(out_path)
    return out.with_name(f".{out.name}.chunks-{key[:16]}")


def manifest_path(out_path: str | os.PathLike) -> Path:
    """Where ``--manifest`` writes the frames' SHA-256: ``OUTPUT.frames.sha256``."""
    out = Path(out_path)
    return out.with_name(f"{out.name}.frames.sha256")


def write_manifest(out_path: str | os.PathLike, digests: Iterable[tuple[int, str]]) -> Path:
    """Write ``frame_index sha256`` lines beside the output (atomically)."""
    from animator.output.files import atomic_write

    text = "".join(f"{i} {d}\n" for i, d in digests)
    return atomic_write(manifest_path(out_path), lambda temp: temp.write_text(text))


# -- one chunk -------------------------------------------------------------------------

def _segment_writer(path: Path, encoding: Encoding, frames: int, x264_threads: int):
    """The MP4 writer with the segment's settings: closed GOPs, bounded threads."""
    from animator.output.video import VideoWriter

    return VideoWriter(path, size=encoding.size, fps=encoding.fps, quality=encoding.quality,
                       expected_frames=frames, threads=x264_threads,
                       x264_params="open-gop=0")


def _test_hook(chunk: Chunk) -> None:
    pause = os.environ.get(_PAUSE_HOOK)
    if pause and chunk.index > 0:
        import time

        time.sleep(float(pause))
    hook = os.environ.get(_DIE_HOOK)
    if not hook:
        return
    index, _, marker = hook.partition(":")
    if int(index) == chunk.index and not os.path.exists(marker):
        Path(marker).write_text(str(os.getpid()))
        os._exit(17)  # as a crashed machine would: no cleanup, no reply


def render_segment(source: FrameSource, chunk: Chunk, encoding: Encoding, segment: Path,
                   *, x264_threads: int = 1, hash_frames: bool = True,
                   progress: Callable[[int], None] | None = None) -> list[str]:
    """Render ``chunk`` to the H.264 segment ``segment`` and its frames' digests beside it.

    The digests (``.sha256``; NO_DIGEST lines unless ``hash_frames``) are written
    first; the segment takes its name only when it is complete and decodes to the
    chunk's frame count. Returns the digests.
    """
    _test_hook(chunk)
    digests = []
    with _segment_writer(segment, encoding, len(chunk.frames), x264_threads) as writer:
        for frame in source.frames(chunk.frames):
            writer.write(frame)
            digests.append(frame_digest(frame) if hash_frames else NO_DIGEST)
            if progress is not None:
                progress(1)
        _write_digests(segment, digests)
    return digests


def render_segment_bytes(source: FrameSource, chunk: Chunk, encoding: Encoding,
                         hash_frames: bool = True) -> tuple[int, bytes, list[str]]:
    """For a remote worker: the chunk's segment as bytes, and its frames' digests.

    One thread: numba's kernels and x264 each use one (a Dask worker process runs one
    task at a time with ``--nthreads 1``).
    """
    import numba

    numba.set_num_threads(1)
    with tempfile.TemporaryDirectory(prefix="animator-chunk-") as tmp:
        segment = Path(tmp) / f"{chunk.name}.mp4"
        digests = render_segment(source, chunk, encoding, segment, x264_threads=1,
                                 hash_frames=hash_frames)
        return chunk.index, segment.read_bytes(), digests


# -- a run of chunks through one encoder (this process) ----------------------------------

def _stream_writer(work: Path, run: Sequence[Chunk], encoding: Encoding):
    """One ffmpeg for a run of consecutive chunks (video.SegmentStreamWriter)."""
    from animator.output.video import SegmentStreamWriter

    return SegmentStreamWriter(
        work / f"segments-{run[0].index:04d}.txt", size=encoding.size, fps=encoding.fps,
        quality=encoding.quality, expected_frames=sum(len(c.frames) for c in run),
        cuts=[c.start - run[0].start for c in run[1:]],
        # every chunk of a run but its last has the first one's length
        chunk_frames=len(run[0].frames), pattern=str(work / ".partial-seg-%04d.mp4"),
        first_number=run[0].index)


def _render_run(source: FrameSource, run: Sequence[Chunk], encoding: Encoding, work: Path,
                hash_frames: bool, progress: Callable[[int], None] | None) -> dict[int, list[str]]:
    """Render consecutive chunks here, through one encoder, kernels on every core.

    The encoder never waits for a new process between chunks. Each segment ffmpeg
    lists as complete gets its digest file, then its chunk's name; a render
    interrupted at any point keeps those and loses only the chunk it was in."""
    from animator.output.video import FrameFeeder

    digests: dict[int, list[str]] = {c.index: [] for c in run}
    finished: dict[int, list[str]] = {}

    def collect(writer) -> None:
        for name in writer.completed()[len(finished):]:
            if len(finished) == len(run):
                raise ExternalFailure(f"ffmpeg wrote more segments than the {len(run)} "
                                      f"chunks asked for in {work}")
            chunk = run[len(finished)]
            partial = work / name
            count = _mp4_frame_count(partial)
            if name != f".partial-seg-{chunk.index:04d}.mp4" or count != len(chunk.frames):
                raise ExternalFailure(
                    f"ffmpeg's segment {name} holds {count} frames where chunk "
                    f"{chunk.index} has {len(chunk.frames)}; render again with --fresh")
            _write_digests(_segment_path(work, chunk), digests[chunk.index])
            os.replace(partial, _segment_path(work, chunk))
            finished[chunk.index] = digests[chunk.index]

    writer = _stream_writer(work, run, encoding)
    with writer:
        with FrameFeeder(writer) as feeder:  # the next frame renders while this one is sent
            for chunk in run:
                _test_hook(chunk)
                for frame in source.frames(chunk.frames):
                    feeder.put(frame)
                    digests[chunk.index].append(frame_digest(frame) if hash_frames
                                                else NO_DIGEST)
                    if progress is not None:
                        progress(1)
                    collect(writer)
    collect(writer)
    if len(finished) != len(run):
        raise ExternalFailure(f"ffmpeg finished {len(finished)} of the {len(run)} segments "
                              f"in {work}")
    writer.partial_path.unlink(missing_ok=True)
    return finished


def _mp4_frame_count(path: Path) -> int:
    """The sample count of an MP4's (only) video track, read from its stsz box."""
    data = path.read_bytes()
    at = data.find(b"stsz")
    if at < 4 or len(data) < at + 16:
        return -1
    return int.from_bytes(data[at + 12:at + 16], "big")


def _runs(todo: Sequence[Chunk]) -> list[list[Chunk]]:
    """The chunks to render, as runs of consecutive chunks."""
    runs: list[list[Chunk]] = []
    for chunk in todo:
        if runs and runs[-1][-1].index + 1 == chunk.index:
            runs[-1].append(chunk)
        else:
            runs.append([chunk])
    return runs


# Local worker processes: the frame source is sent once, when each process starts.
_worker_source: FrameSource | None = None


def _init_local_worker(source: FrameSource) -> None:
    global _worker_source
    import numba

    numba.set_num_threads(1)
    _worker_source = source


def _local_worker_task(chunk: Chunk, encoding: Encoding, segment: str,
                       x264_threads: int, hash_frames: bool) -> tuple[int, list[str]]:
    assert _worker_source is not None
    return chunk.index, render_segment(_worker_source, chunk, encoding, Path(segment),
                                       x264_threads=x264_threads, hash_frames=hash_frames)


# -- the work folder ---------------------------------------------------------------------

def _segment_path(work: Path, chunk: Chunk) -> Path:
    return work / f"{chunk.name}.mp4"


def _finished_digests(work: Path, chunk: Chunk, need: bool = False) -> list[str] | None:
    """The chunk's frame digests if its segment is finished, else None.

    A render without ``--manifest`` does not hash its frames: its digest files hold
    NO_DIGEST lines, and when ``need`` (a manifest is asked for) such a chunk counts
    as unfinished and is rendered again."""
    segment = _segment_path(work, chunk)
    digests = segment.with_suffix(".sha256")
    if not (segment.is_file() and digests.is_file()):
        return None
    lines = digests.read_text().split()
    if len(lines) != len(chunk.frames) or (need and NO_DIGEST in lines):
        return None
    return lines


def _write_digests(segment: Path, digests: Sequence[str]) -> None:
    from animator.output.files import atomic_write

    text = "".join(f"{d}\n" for d in digests)
    atomic_write(segment.with_suffix(".sha256"), lambda temp: temp.write_text(text))


def _open_work_folder(work: Path, key: str, chunks: Sequence[Chunk], encoding: Encoding,
                      fresh: bool) -> None:
    from animator.output.files import atomic_write

    if fresh and work.exists():
        shutil.rmtree(work)
    try:
        work.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ExternalFailure(f"cannot create the work folder {work}: {err.strerror or err}") \
            from None
    for stale in work.glob(".*partial-*"):  # left by an interrupted encoder
        stale.unlink(missing_ok=True)
    plan = work / "plan.json"
    record = {"key": key, "encoding": {"size": list(encoding.size), "fps": str(encoding.fps),
                                       "quality": encoding.quality},
              "chunks": [asdict(c) for c in chunks]}
    if plan.exists():
        try:
            stored = json.loads(plan.read_text())
        except (OSError, ValueError):
            stored = None
        if stored != record:  # not ours after all: start this folder again
            shutil.rmtree(work)
            work.mkdir(parents=True)
    if not plan.exists():
        atomic_write(plan, lambda temp: temp.write_text(json.dumps(record, indent=1)))


# -- joining -------------------------------------------------------------------------------

def _avcc(path: Path) -> bytes:
    """The avcC box (SPS and PPS) of an MP4 written by ffmpeg, or b"" if none is found."""
    data = path.read_bytes()
    at = data.find(b"avcC")
    if at < 4:
        return b""
    size = int.from_bytes(data[at - 4:at], "big")
    return data[at - 4: at - 4 + size]


def stream_parameters(path: str | os.PathLike) -> dict[str, str]:
    """What must agree between segments for a stream copy join: ffmpeg's description of
    the video stream (without the bit rate, which varies) and the SPS/PPS bytes."""
    import re

    from animator.output.video import ffmpeg_exe

    result = subprocess.run([ffmpeg_exe(), "-hide_banner", "-nostdin", "-i", os.fspath(path)],
                            stdin=subprocess.DEVNULL, capture_output=True)
    lines = [line.strip() for line in result.stderr.decode("utf-8", "replace").splitlines()
             if "Video:" in line]
    if not lines:
        raise ExternalFailure(f"ffmpeg finds no video stream in {os.fspath(path)}")
    video = lines[0].split("Video:", 1)[1]
    video = re.sub(r",\s*\d+(\.\d+)? kb/s", "", video)
    # where the first frame is shown (a segment cut from a longer stream starts after
    # its B-frame delay) is the container's business: the join re-times every file
    video = re.sub(r",\s*start -?\d+(\.\d+)?", "", video)
    return {"stream": video.strip(), "avcC": _avcc(Path(path)).hex()}


def join_segments(segments: Sequence[Path], out_path: Path, expected_frames: int,
                  audio: AudioTrack | None = None) -> None:
    """Join H.264 segments losslessly into ``out_path`` (all or nothing), with the
    sound track ``audio`` (encoded here, at the join: the segments are video only).

    Their stream parameters must agree; the joined file must decode to
    ``expected_frames``. A temporary file beside the target takes its name at the end.
    """
    from animator.output.video import count_frames, ffmpeg_exe, last_line

    # one ffmpeg probe per segment, run side by side (each is mostly ffmpeg's start-up)
    with ThreadPoolExecutor(max_workers=min(len(segments), 2 * usable_cores())) as pool:
        found = list(pool.map(stream_parameters, segments))
    first = found[0]
    for segment, other in zip(segments[1:], found[1:]):
        if other != first:
            what = "stream" if other["stream"] != first["stream"] else "SPS/PPS"
            raise ExternalFailure(
                f"the segments cannot be joined: {segment.name}'s {what} differs from "
                f"{segments[0].name}'s ({other['stream']} vs {first['stream']}); "
                f"render again with --fresh")
    work = segments[0].parent
    listing = work / "concat.txt"
    listing.write_text("".join(f"file '{s.name}'\n" for s in segments))
    partial = out_path.with_name(f".{out_path.stem}.partial-{os.getpid()}{out_path.suffix}")
    command = [ffmpeg_exe(), "-hide_banner", "-nostdin", "-loglevel", "error", "-y",
               "-f", "concat", "-safe", "0", "-i", str(listing),
               *(audio.input_args() + audio.output_args(".mp4", 1) if audio is not None
                 else ["-map", "0:v:0"]),
               "-c:v", "copy", "-movflags", "+faststart",
               "-f", "mp4", str(partial)]
    try:
        result = subprocess.run(command, stdin=subprocess.DEVNULL, capture_output=True)
        if result.returncode != 0:
            raise ExternalFailure(
                f"ffmpeg could not join the segments into {out_path} (exit code "
                f"{result.returncode}): "
                f"{last_line(result.stderr.decode('utf-8', 'replace').splitlines())}")
        decoded = count_frames(partial)
        if decoded != expected_frames:
            raise ExternalFailure(f"the joined {out_path} decodes to {decoded} frames, not "
                                  f"{expected_frames}; the video was not saved")
        with open(partial, "rb") as done:
            os.fsync(done.fileno())
        os.replace(partial, out_path)
    except OSError as err:
        raise ExternalFailure(f"cannot write {out_path}: {err.strerror or err}") from None
    finally:
        partial.unlink(missing_ok=True)


# -- executors -----------------------------------------------------------------------------

def usable_cores() -> int:
    """The machine's cores (those this process may use)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _render_here(source, todo, encoding, work, hash_frames,
                 progress) -> dict[int, list[str]]:
    done = {}
    for run in _runs(todo):
        done.update(_render_run(source, run, encoding, work, hash_frames, progress))
    return done


def _render_local(source, todo, encoding, work, workers, hash_frames, progress) -> dict[int, list[str]]:
    import multiprocessing
    from concurrent.futures import FIRST_EXCEPTION, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    x264_threads = max(1, usable_cores() // workers)
    by_index = {c.index: c for c in todo}
    done = {}
    # spawn, not fork: numba's thread pool and ffmpeg's pipes do not survive a fork.
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_init_local_worker, initargs=(source,))
    futures: list = []
    try:
        futures = [pool.submit(_local_worker_task, c, encoding, str(_segment_path(work, c)),
                               x264_threads, hash_frames) for c in todo]
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, return_when=FIRST_EXCEPTION)
            for future in finished:
                try:
                    index, digests = future.result()  # re-raises a worker's error
                except BrokenProcessPool:
                    raise ExternalFailure(
                        "a worker process died; the segments finished so far are kept: "
                        "run the same command again to resume") from None
                done[index] = digests
                if progress is not None:
                    progress(len(by_index[index].frames))
    except BaseException:
        for future in futures:
            future.cancel()
        for proc in multiprocessing.active_children():
            proc.terminate()  # the pool's workers; their encoders die with their pipes
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    return done


def _render_dask(source, todo, encoding, work, scheduler, hash_frames, progress) -> dict[int, list[str]]:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise UsageError("--scheduler needs Dask distributed: pip install 'animator[cluster]'") \
            from None
    from animator.output.files import atomic_write

    done = {}
    try:
        client = Client(scheduler, set_as_default=False)
    except (OSError, TimeoutError) as err:
        raise ExternalFailure(f"cannot reach the Dask scheduler at {scheduler}: {err}") from None
    with client:
        remote_source = client.scatter(source, broadcast=True, hash=False)
        futures = [client.submit(render_segment_bytes, remote_source, c, encoding,
                                 hash_frames, key=f"animator-{work.name}-{c.name}", pure=False,
                                 retries=DASK_RETRIES) for c in todo]
        try:
            for future in as_completed(futures, loop=client.loop):
                try:
                    index, data, digests = future.result()
                except Exception as err:
                    if type(err).__name__ != "KilledWorker":
                        raise
                    raise ExternalFailure(
                        f"a chunk's Dask workers kept dying ({err}); the segments finished "
                        "so far are kept: run the same command again to resume") from None
                chunk = next(c for c in todo if c.index == index)
                segment = _segment_path(work, chunk)
                text = "".join(f"{d}\n" for d in digests)
                atomic_write(segment.with_suffix(".sha256"), lambda temp: temp.write_text(text))
                atomic_write(segment, lambda temp: temp.write_bytes(data))
                done[index] = digests
                if progress is not None:
                    progress(len(chunk.frames))
        except BaseException:
            client.cancel(futures)
            raise
    return done


def render_chunked(source: FrameSource, identity: Iterable[tuple[str, bytes | str]],
                   encoding: Encoding, out_path: Path, frames: range, *,
                   workers: int | None = None, scheduler: str | None = None,
                   fresh: bool = False, chunk_frames: int | None = None,
                   manifest: bool = False,
                   progress: Progress | None = None,
                   audio: AudioTrack | None = None) -> list[tuple[int, str]]:
    """Render frames ``frames`` of ``source`` to the MP4 ``out_path`` in chunks
    (``audio``: the sound track, added at the join).

    ``identity``: what decides the frames besides animator itself (render_key).
    ``workers``: None or 1 renders here (kernels on every core, one encoder for each
    run of consecutive chunks); N > 1 in N local processes. Returns ``(frame index,
    sha256 of its raw frame)`` for every frame, in order; the digests are NO_DIGEST
    unless ``manifest`` (hashing every frame costs about 2 ms a 720p frame).
    """
    chunks = plan_chunks(frames, chunk_frames or CHUNK_FRAMES)
    key = render_key(identity, encoding, chunks)
    work = work_folder(out_path, key)
    _open_work_folder(work, key, chunks, encoding, fresh)

    digests: dict[int, list[str]] = {}
    todo = []
    for chunk in chunks:
        found = _finished_digests(work, chunk, need=manifest)
        if found is None:
            todo.append(chunk)
        else:
            digests[chunk.index] = found
            if progress is not None:
                progress.update(len(chunk.frames))
    step = progress.update if progress is not None else None
    try:
        if todo:
            if scheduler:
                digests.update(_render_dask(source, todo, encoding, work, scheduler,
                                            manifest, step))
            else:
                n = min(workers or 1, len(todo))
                if n <= 1:
                    digests.update(_render_here(source, todo, encoding, work, manifest,
                                                step))
                else:
                    digests.update(_render_local(source, todo, encoding, work, n,
                                                 manifest, step))
        join_segments([_segment_path(work, c) for c in chunks], out_path, len(frames),
                      audio=audio)
    except BaseException:
        if not any(_finished_digests(work, c) for c in chunks):
            shutil.rmtree(work, ignore_errors=True)  # nothing worth keeping
        raise
    shutil.rmtree(work, ignore_errors=True)
    return [(i, d) for c in chunks for i, d in zip(c.frames, digests[c.index])]
