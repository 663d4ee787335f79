"""Frame-parallel MP4 rendering in chunks: resumable, on local processes or a Dask cluster.

An MP4 render is cut into chunks of consecutive frames (:func:`plan_chunks`; the plan
depends only on the frames rendered and the chunk length, never on the worker count).
Each chunk is rendered and encoded to its own H.264 segment by an encoder of its own,
started fresh, with the same settings everywhere (:func:`_segment_writer`: one x264
thread, closed GOPs), so a segment's bytes depend only on its chunk's frames: a render
resumed after any interruption, on any number of workers, is byte for byte the
uninterrupted one. The segments are then joined losslessly by ffmpeg's concat demuxer
with stream copy, after checking that their stream parameters (codec, profile, level,
pixel format, colour, size, frame rate, time base, and the SPS/PPS bytes themselves)
agree, and exactly the expected frames must be read back from the joined file
(video.read_frames) before it replaces the target.

Resume: the segments live in a work folder beside the output,
``.NAME.chunks-HASH``, where HASH (:func:`render_key`) covers everything that decides
the frames and their encoding: the storyboard's text, the bytes of every mesh (and the
sha256 of every mesh file), the output's size, fps and quality, the frames rendered,
the chunk plan, animator's version and the source of the animator package. A segment
is written under a temporary name and renamed only when it is complete (with the
SHA-256 of each of its raw frames beside it, ``chunk-NNNN.sha256``, written first;
NO_DIGEST lines when the render writes no manifest), so
a later render with the same HASH renders only the chunks that are missing. A changed
storyboard has another HASH and never sees the old segments. ``fresh=True`` empties the
work folder first. The work folder is removed after a successful join (and after a
failure that left no finished segment). While a render runs it holds the folder's
``lock`` (an flock, with its pid and host written inside): a second render of the
same frames to the same output stops at once (ExternalFailure) naming the first.

Executors (:func:`render_chunked`): in this process, the default (kernels on every
core; each chunk's encoder is started while the chunk before renders, frames reach it
from a thread of their own, and a finished chunk's encoder is ended, checked and
named on another thread while the next chunk renders: :func:`_render_here`); local
worker processes (``workers=N``: numba's threads set to 1 in each; Ctrl-C, SIGTERM or
a dead worker stop them all, their encoders with them, and a worker dies with its
parent: :func:`_render_local`); or a Dask distributed scheduler
(``scheduler=ADDRESS``: one thread per worker process; a worker gets the pickled
Timeline and its chunk, and sends the segment back as bytes; a chunk whose worker
dies is run again on another worker).

A worker needs nothing but a FrameSource (api.TimelineFrames: the compiled Timeline,
plain data that pickles, and how to draw its frames) and a Chunk. This module renders
nothing itself and knows no storyboard: the caller (animator.api.render_video) hands it
the frames' source and the bytes that identify the render (:func:`render_key`).
"""
from __future__ import annotations

import hashlib
import json
import os
import queue
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Iterable, Iterator, Protocol, Sequence

from animator.errors import ExternalFailure, UsageError
from animator.frames import CHUNK_FRAMES
from animator.runtime import usable_cores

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


#: x264's threads for every segment, whoever encodes it: x264's output depends on its
#: thread count, so one number everywhere keeps segments byte-identical across
#: executors, worker counts and machines. One thread: several chunks' encoders run
#: side by side instead (the one finishing, the one being fed, the next one starting).
SEGMENT_THREADS = 1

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
    """The work folder of the render with this key, beside its output (its name
    shortened where a long output name would not leave room: files.sibling)."""
    from animator.output.files import sibling

    return sibling(Path(out_path), ".", f".chunks-{key[:16]}")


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

def _segment_writer(path: Path, encoding: Encoding, frames: int):
    """A fresh encoder for one segment, with the settings every segment shares (closed
    GOPs, SEGMENT_THREADS), counted from its index when done (the join reads every frame back)."""
    from animator.output.video import VideoWriter

    return VideoWriter(path, size=encoding.size, fps=encoding.fps, quality=encoding.quality,
                       expected_frames=frames, threads=SEGMENT_THREADS,
                       x264_params="open-gop=0", verify="count")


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
                   *, hash_frames: bool = True,
                   progress: Callable[[int], None] | None = None) -> list[str]:
    """Render ``chunk`` to the H.264 segment ``segment`` and its frames' digests beside it.

    The digests (``.sha256``; NO_DIGEST lines unless ``hash_frames``) are written
    first; the segment takes its name only when it is complete and holds the chunk's
    frame count. Returns the digests.
    """
    from animator.output.video import FrameFeeder

    _test_hook(chunk)
    digests = []
    with _segment_writer(segment, encoding, len(chunk.frames)) as writer:
        with FrameFeeder(writer) as feeder:  # the next frame renders while this one is sent
            for frame in source.frames(chunk.frames):
                feeder.put(frame)
                digests.append(frame_digest(frame) if hash_frames else NO_DIGEST)
                if progress is not None:
                    progress(1)
        _write_digests(segment, digests)
    return digests


def render_segment_bytes(source: FrameSource, chunk: Chunk, encoding: Encoding,
                         hash_frames: bool = True) -> tuple[int, bytes, list[str]]:
    """For a remote worker: the chunk's segment as bytes, and its frames' digests.

    numba's kernels use one thread (a Dask worker process runs one task at a time with
    ``--nthreads 1``), as x264 does in every segment.
    """
    import numba

    numba.set_num_threads(1)
    with tempfile.TemporaryDirectory(prefix="animator-chunk-") as tmp:
        segment = Path(tmp) / f"{chunk.name}.mp4"
        digests = render_segment(source, chunk, encoding, segment, hash_frames=hash_frames)
        return chunk.index, segment.read_bytes(), digests


# -- the chunks in this process ----------------------------------------------------------

def _finish_segment(writer, chunk: Chunk, digests: list[str]) -> tuple[int, list[str]]:
    """End a chunk's encoder: its digests beside it, then the segment under its name;
    then its stream parameters, for the join (_probe_finished)."""
    _write_digests(writer.path, digests)
    writer.close()
    _probe_finished(Path(writer.path))
    return chunk.index, digests


#: stream_parameters of the segments this process finished, by path, with the file's
#: stamp (_stamp) when they were probed: the join probes only the others. A probe is
#: an ffmpeg run of some 30-70 ms; made as each segment is finished, while the next
#: chunk draws, it is off the render's end, where the join waited for all of them.
_probed: dict[str, tuple[tuple[int, int, int], dict[str, str]]] = {}
_probed_lock = threading.Lock()


def _stamp(path: Path) -> tuple[int, int, int]:
    """The file's inode, size and modification time: a segment written again differs."""
    st = os.stat(path)
    return st.st_ino, st.st_size, st.st_mtime_ns


def _probe_finished(path: Path) -> None:
    """Keep a finished segment's stream parameters for the join (where the probe fails
    the join probes it again, and says why)."""
    try:
        found = (_stamp(path), stream_parameters(path))
    except (OSError, ExternalFailure):
        return
    with _probed_lock:
        _probed[str(path)] = found


def _segment_parameters(path: Path) -> dict[str, str]:
    """stream_parameters of a segment: as _probe_finished kept them, if the file is
    still the one probed, else probed now."""
    with _probed_lock:
        kept = _probed.pop(str(path), None)
    if kept is not None:
        try:
            if kept[0] == _stamp(path):
                return kept[1]
        except OSError:
            pass
    return stream_parameters(path)


class _SegmentFeeder:
    """Hands frames to the chunks' encoders on a thread of its own (as video.FrameFeeder
    does for one writer), and each chunk's encoder, once it has all its frames, to a
    second thread that ends it, checks it and names it (_finish_segment): the renderer
    waits for neither. An error on either thread is raised by the next put() or by
    close()."""

    def __init__(self, depth: int = 2) -> None:
        self._queue: queue.Queue = queue.Queue(maxsize=depth)
        self._error: BaseException | None = None
        self._stopped = False
        self._finisher = ThreadPoolExecutor(max_workers=1, thread_name_prefix="segment-end")
        self._finishing: list = []
        self._thread = threading.Thread(target=self._run, name="segment-feeder", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            writer, frame, finish = item
            if self._error is not None or self._stopped:
                if finish is not None:
                    writer.abort()  # some of its frames were dropped
                continue
            try:
                if finish is None:
                    writer.write(frame)
                else:
                    self._finishing.append(self._finisher.submit(_finish_segment, writer,
                                                                 *finish))
            except BaseException as err:  # raised in the caller's thread
                self._error = err

    def _check(self) -> None:
        if self._error is not None:
            raise self._error
        for future in self._finishing:
            if future.done() and future.exception() is not None:
                raise future.exception()

    def put(self, writer, frame) -> None:
        """Queue one frame for `writer` (waits while `depth` items are queued)."""
        self._check()
        self._queue.put((writer, frame, None))

    def finish(self, writer, chunk: Chunk, digests: list[str]) -> None:
        """`writer` has all its frames: end it and name its segment, once they are sent."""
        self._check()
        self._queue.put((writer, None, (chunk, digests)))

    def close(self) -> dict[int, list[str]]:
        """Wait until every segment is finished; its digests by chunk (or the error)."""
        self._queue.put(None)
        self._thread.join()
        self._finisher.shutdown(wait=True)
        if self._error is not None:
            raise self._error
        return dict(future.result() for future in self._finishing)

    def stop(self) -> None:
        """Drop what is queued (its encoders aborted); let the chunks already complete
        finish, so that they are kept."""
        self._stopped = True
        while True:
            try:
                self._queue.put_nowait(None)
                break
            except queue.Full:
                try:
                    writer, _, finish = self._queue.get_nowait()
                    if finish is not None:
                        writer.abort()
                except queue.Empty:
                    pass
        self._thread.join()
        self._finisher.shutdown(wait=True)


def _render_here(source: FrameSource, todo: Sequence[Chunk], encoding: Encoding, work: Path,
                 hash_frames: bool, progress: Callable[[int], None] | None
                 ) -> dict[int, list[str]]:
    """Render the chunks here, kernels on every core, each through an encoder of its own.

    The next chunk's encoder is started as soon as this chunk's first frame is drawn,
    so no chunk waits for an ffmpeg to start; a render interrupted at any point keeps
    every chunk that was complete and loses only the one it was in."""
    feeder = _SegmentFeeder()
    current = spare = None
    try:
        for n, chunk in enumerate(todo):
            _test_hook(chunk)
            current = spare if spare is not None else _segment_writer(
                _segment_path(work, chunk), encoding, len(chunk.frames))
            spare = None
            digests: list[str] = []
            for k, frame in enumerate(source.frames(chunk.frames)):
                feeder.put(current, frame)
                digests.append(frame_digest(frame) if hash_frames else NO_DIGEST)
                if progress is not None:
                    progress(1)
                if k == 0 and n + 1 < len(todo):
                    after = todo[n + 1]
                    spare = _segment_writer(_segment_path(work, after), encoding,
                                            len(after.frames))
            feeder.finish(current, chunk, digests)
            current = None
        return feeder.close()
    except BaseException:
        feeder.stop()
        for writer in (current, spare):
            if writer is not None:
                writer.abort()
        raise


# -- local worker processes ---------------------------------------------------------------

# Local worker processes: the frame source is sent once, when each process starts.
_worker_source: FrameSource | None = None

_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _die_with_parent(parent: int) -> None:
    """This process ends when the process `parent` does, even when that one is killed
    (SIGKILL leaves it no time to stop its workers): on Linux the kernel sends SIGKILL
    (prctl PR_SET_PDEATHSIG); elsewhere a thread watches the parent's pid."""
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):  # pragma: no cover - no prctl
            pass
    if os.getppid() != parent:  # it died before the watch began
        os._exit(1)
    if not sys.platform.startswith("linux"):  # pragma: no cover
        def watch() -> None:
            import time

            while os.getppid() == parent:
                time.sleep(0.5)
            _stop_worker(signal.SIGTERM, None)

        threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _stop_worker(signum, frame) -> None:
    """A worker told to stop (SIGTERM from its parent): its encoders first, then itself.
    Its half-written segment is the parent's to remove. Nothing is imported here (the
    signal may arrive in the middle of an import): no video module, no encoder yet."""
    video = sys.modules.get("animator.output.video")
    kill = getattr(video, "kill_encoders", None)
    if kill is not None:
        kill()
    os._exit(128 + signum)


def _init_local_worker(source: FrameSource, parent: int) -> None:
    global _worker_source
    import numba

    # A terminal's Ctrl-C reaches the whole process group: the parent decides what
    # happens (it stops every worker). SIGINT and SIGTERM were blocked while this
    # process started (_render_local), so neither has been acted on yet.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _stop_worker)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP_SIGNALS)
    _die_with_parent(parent)
    numba.set_num_threads(1)
    _worker_source = source


def _local_worker_task(chunk: Chunk, encoding: Encoding, segment: str,
                       hash_frames: bool) -> tuple[int, list[str]]:
    assert _worker_source is not None
    return chunk.index, render_segment(_worker_source, chunk, encoding, Path(segment),
                                       hash_frames=hash_frames)


def _stop_workers(pool) -> None:
    """Stop a process pool's workers now: the pool told to cancel what has not started
    (its own manager thread does it: cancelling futures from here races with it), then
    SIGTERM to every worker (each kills its encoders and exits), SIGKILL to any still
    there after a few seconds, and the pool's manager thread waited for."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    manager = getattr(pool, "_executor_manager_thread", None)
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        if proc.exitcode is None:
            try:
                proc.terminate()
            except (OSError, ValueError, AttributeError):  # pragma: no cover
                pass
    for proc in procs:
        try:
            proc.join(5)
            if proc.exitcode is None:
                proc.kill()
                proc.join(5)
        except (OSError, ValueError, AttributeError, AssertionError):  # pragma: no cover
            pass
    if manager is not None:
        manager.join(10)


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


def _clear(work: Path, keep: str = "lock") -> None:
    """Empty the work folder, but for the lock it holds."""
    for entry in work.iterdir():
        if entry.name == keep:
            continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry)
        else:
            entry.unlink(missing_ok=True)


def _take_work_folder(work: Path, out_path: Path) -> int:
    """Create (or find) the work folder and lock it: the lock's file descriptor
    (ExternalFailure if the folder cannot be made, or another render holds it)."""
    created = not work.exists()
    try:
        work.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ExternalFailure(f"cannot create the work folder {work}: {err.strerror or err}") \
            from None
    try:
        return _lock(work, out_path)
    except ExternalFailure:
        if created:  # made here for nothing (a full disk); empty, so rmdir will do
            try:
                work.rmdir()
            except OSError:
                pass
        raise


def _prepare_work_folder(work: Path, key: str, chunks: Sequence[Chunk], encoding: Encoding,
                         fresh: bool) -> None:
    """The locked work folder made ready: emptied if `fresh` (or if it holds another
    plan), half-written files of an interrupted render removed, the plan written."""
    from animator.output.files import atomic_write

    if fresh:
        _clear(work)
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
            _clear(work)
    if not plan.exists():
        atomic_write(plan, lambda temp: temp.write_text(json.dumps(record, indent=1)))


def _lock(work: Path, out_path: Path) -> int:
    """Hold the work folder's lock (flock on ``lock``, which names this process: pid
    and host) for as long as the descriptor returned stays open. The kernel lets go
    when its process ends however it ends, so a lock left by a dead render is simply
    taken. Where flock is not available, a lock file naming a live process on this host
    counts as held, one naming a dead one is taken over."""
    path = work / "lock"
    me = {"pid": os.getpid(), "host": socket.gethostname()}
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as err:
        raise ExternalFailure(f"cannot lock the work folder {work}: {err.strerror or err}") \
            from None
    try:
        import fcntl

        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = _lock_holder(path)
        os.close(fd)
        raise ExternalFailure(_busy(out_path, work, holder)) from None
    except (ImportError, OSError):  # no flock here: go by the pid written inside
        holder = _lock_holder(path)
        if holder and holder != me and holder.get("host") == me["host"] and \
                _alive(holder.get("pid")):
            os.close(fd)
            raise ExternalFailure(_busy(out_path, work, holder)) from None
    os.ftruncate(fd, 0)
    os.write(fd, json.dumps(me).encode())
    return fd


def _lock_holder(path: Path) -> dict:
    try:
        holder = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return holder if isinstance(holder, dict) else {}


def _alive(pid) -> bool:
    if not isinstance(pid, int) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _busy(out_path: Path, work: Path, holder: dict) -> str:
    who = (f"process {holder['pid']} on {holder.get('host', 'an unknown host')}"
           if holder.get("pid") else "another process")
    return (f"another render is writing {out_path} ({who} holds {work / 'lock'}); let it "
            "finish or stop it, then run this again")


# -- joining -------------------------------------------------------------------------------

def _avcc(path: Path) -> bytes:
    """The avcC box (SPS and PPS) of an MP4 written by ffmpeg, or b"" if none is found."""
    data = path.read_bytes()
    at = data.find(b"avcC")
    if at < 4:
        return b""
    size = int.from_bytes(data[at - 4:at], "big")
    return data[at - 4: at - 4 + size]


def _concat_quoted(text: str) -> str:
    """`text` inside single quotes in a concat list (a quote is closed, escaped, reopened)."""
    return text.replace("'", "'\\''")


def stream_parameters(path: str | os.PathLike) -> dict[str, str]:
    """What must agree between segments for a stream copy join: ffmpeg's description of
    the video stream (without the bit rate, which varies) and the SPS/PPS bytes."""
    import re

    from animator.output.video import ffmpeg_exe, ffmpeg_path

    result = subprocess.run([ffmpeg_exe(), "-hide_banner", "-nostdin", "-i", ffmpeg_path(path)],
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

    Their stream parameters must agree; every one of ``expected_frames`` frames must be
    read back from the joined file (video.read_frames: stream copy of what x264 wrote
    needs no decoding again). A temporary file beside the target takes its name at the
    end.
    """
    from animator.output.video import _partial_path, ffmpeg_exe, ffmpeg_path, last_line, \
        read_frames

    # one ffmpeg probe per segment not probed as it was finished here (_segment_parameters),
    # run side by side (each is mostly ffmpeg's start-up)
    with ThreadPoolExecutor(max_workers=min(len(segments), 2 * usable_cores())) as pool:
        found = list(pool.map(_segment_parameters, segments))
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
    # each segment as a file: URL; the list may name no other protocol
    listing.write_text("".join(f"file '{_concat_quoted(ffmpeg_path(s))}'\n"
                               for s in segments))
    partial = _partial_path(out_path)
    command = [ffmpeg_exe(), "-hide_banner", "-nostdin", "-loglevel", "error", "-y",
               "-f", "concat", "-safe", "0", "-protocol_whitelist", "file,pipe",
               "-i", ffmpeg_path(listing),
               *(audio.input_args() + audio.output_args(".mp4", 1) if audio is not None
                 else ["-map", "0:v:0"]),
               "-c:v", "copy", "-movflags", "+faststart",
               "-f", "mp4", ffmpeg_path(partial)]
    try:
        result = subprocess.run(command, stdin=subprocess.DEVNULL, capture_output=True)
        if result.returncode != 0:
            raise ExternalFailure(
                f"ffmpeg could not join the segments into {out_path} (exit code "
                f"{result.returncode}): "
                f"{last_line(result.stderr.decode('utf-8', 'replace').splitlines())}")
        found = read_frames(partial)
        if found != expected_frames:
            raise ExternalFailure(f"the joined {out_path} holds {found} frames, not "
                                  f"{expected_frames}; the video was not saved")
        with open(partial, "rb") as done:
            os.fsync(done.fileno())
        os.replace(partial, out_path)
    except OSError as err:
        raise ExternalFailure(f"cannot write {out_path}: {err.strerror or err}") from None
    finally:
        partial.unlink(missing_ok=True)


# -- executors -----------------------------------------------------------------------------

class _SignalsHeld:
    """SIGINT and SIGTERM held back (blocked, not lost) in this thread while worker
    processes are started: a started process inherits the block, so it cannot be
    interrupted halfway through its start-up (a terminal's Ctrl-C reaches the whole
    process group) before it has chosen to leave the signals to its parent
    (_init_local_worker). Held ones are acted on here when the block ends.

    multiprocessing's resource tracker unblocks both signals in the thread that starts
    it, so it is started first, and `block()` blocks them again before each worker."""

    def __enter__(self):
        if os.name == "posix":
            from multiprocessing import resource_tracker

            resource_tracker.ensure_running()
        self._old = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
        return self

    def block(self) -> None:
        signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)

    def __exit__(self, *exc) -> None:
        signal.pthread_sigmask(signal.SIG_SETMASK, self._old)


def _render_local(source, todo, encoding, work, workers, hash_frames, progress) -> dict[int, list[str]]:
    import multiprocessing
    from concurrent.futures import FIRST_EXCEPTION, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    by_index = {c.index: c for c in todo}
    done = {}
    pool = None
    futures: list = []
    try:
        with _SignalsHeld() as held:  # every worker starts in here (in submit)
            # spawn, not fork: numba's thread pool and ffmpeg's pipes do not survive a fork
            pool = ProcessPoolExecutor(max_workers=workers,
                                       mp_context=multiprocessing.get_context("spawn"),
                                       initializer=_init_local_worker,
                                       initargs=(source, os.getpid()))
            for c in todo:
                held.block()
                futures.append(pool.submit(_local_worker_task, c, encoding,
                                           str(_segment_path(work, c)), hash_frames))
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
        if pool is not None:
            _stop_workers(pool)
        raise
    pool.shutdown(wait=True)
    return done


def _held(source: FrameSource) -> FrameSource:
    """The frame source, as a Dask task's result that every chunk's task depends on."""
    return source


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
        # A task, not scattered data: when the worker holding the source dies, the
        # scheduler computes it again elsewhere; scattered data would be lost for good.
        remote_source = client.submit(_held, source, key=f"animator-{work.name}-source",
                                      pure=False, retries=DASK_RETRIES)
        futures = [client.submit(render_segment_bytes, remote_source, c, encoding,
                                 hash_frames, key=f"animator-{work.name}-{c.name}", pure=False,
                                 retries=DASK_RETRIES) for c in todo]
        try:
            for future in as_completed(futures, loop=client.loop):
                try:
                    index, data, digests = future.result()
                except Exception as err:
                    if type(err).__name__ not in ("KilledWorker", "FutureCancelledError",
                                                  "CancelledError"):
                        raise
                    raise ExternalFailure(
                        f"the Dask cluster lost a chunk ({err}); the segments finished "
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
    ``workers``: None or 1 renders here (kernels on every core, an encoder per chunk,
    overlapped); N > 1 in N local processes. Returns ``(frame index,
    sha256 of its raw frame)`` for every frame, in order; the digests are NO_DIGEST
    unless ``manifest`` (hashing every frame costs about 2 ms a 720p frame).
    """
    chunks = plan_chunks(frames, chunk_frames or CHUNK_FRAMES)
    key = render_key(identity, encoding, chunks)
    work = work_folder(out_path, key)
    lock = None
    digests: dict[int, list[str]] = {}
    try:
        lock = _take_work_folder(work, out_path)
        _prepare_work_folder(work, key, chunks, encoding, fresh)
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
        if lock is not None:  # ours to tidy: what the encoders left half-written
            for stale in work.glob(".*partial-*"):
                stale.unlink(missing_ok=True)
            if not any(_finished_digests(work, c) for c in chunks):
                shutil.rmtree(work, ignore_errors=True)  # nothing worth keeping
        raise
    finally:
        if lock is not None:
            os.close(lock)
    shutil.rmtree(work, ignore_errors=True)
    return [(i, d) for c in chunks for i, d in zip(c.frames, digests[c.index])]
