"""The Python API: load a storyboard, compile its timeline, render a frame or a video.

    load(path)                  a validated, immutable Storyboard (plain data)
    timeline(storyboard)        its compiled Timeline (once per Storyboard)
    render_frame(sb, t)         the (H, W, 3) uint8 image at t seconds
    render_video(sb, path)      the video file

This is the top of the flow storyboard -> tweening -> scene -> render -> output: it is
where the layers meet (the output layer is handed the frames to write, never the
storyboard).
"""
from __future__ import annotations

import os
import re
import weakref
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Iterable, Iterator

import numpy as np

from animator.errors import StoryboardError, UsageError
from animator.storyboard.model import Storyboard
from animator.tweening.compile import timeline
from animator.tweening.track import Timeline, TimeLike

__all__ = ["load", "timeline", "render_frame", "render_video", "TimelineFrames"]


def load(path: str | os.PathLike) -> Storyboard:
    """Read and validate a storyboard file; raises StoryboardError naming file:line:col."""
    from animator.storyboard.loader import load as load_storyboard

    return load_storyboard(path)


def render_frame(storyboard: Storyboard | Timeline, t: TimeLike) -> np.ndarray:
    """The frame at time t (seconds) as an (H, W, 3) uint8 array."""
    from animator.render import render

    tl = storyboard if isinstance(storyboard, Timeline) else timeline(storyboard)
    return render(tl.at(t))


def default_output(storyboard: Storyboard) -> Path:
    """Where a render goes unless told otherwise: output.file, or renders/<name>.mp4."""
    return Path(storyboard.output.file or f"renders/{storyboard.name}.mp4")


#: An address with a scheme (`tcp://...`, `file:...`, `pipe:1`); one letter is a drive.
_URL = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]+:")


def _same_file(a: Path, b: str | os.PathLike) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist
        return False


def target_problem(storyboard: Storyboard, path: str | os.PathLike, *,
                   folder: bool = False, beside: str = "") -> str | None:
    """Why animator must not write `path` for this storyboard, or None: it is a URL
    (ffmpeg would open it), its name is too long (with `beside`, the suffix of a file
    written next to it), it is the storyboard itself or a file the storyboard reads,
    or it exists and is not a regular file (a device, a pipe, a socket; `folder`: a
    folder is what is written there)."""
    from animator.output.files import name_problem

    text = os.fspath(path)
    path = Path(path)
    if _URL.match(text):
        return (f"'{text}' is a URL; animator writes files, never to an address: give a "
                "file path")
    problem = name_problem(path, beside)
    if problem:
        return problem
    for source in (storyboard.path, *storyboard.files):
        if _same_file(path, source):
            what = "the storyboard itself" if source == storyboard.path else \
                f"a file the storyboard reads ({source})"
            return f"'{text}' is {what}: writing there would destroy it; choose another name"
    if path.exists() and not path.is_file() and not (folder and path.is_dir()):
        kind = "a folder" if path.is_dir() else "not a regular file (a device, a pipe or a socket)"
        return f"cannot write '{text}': it is {kind}; give a file name"
    return None


def check_output(storyboard: Storyboard, out_path: str | os.PathLike | None = None, *,
                 manifest: bool = False) -> Path:
    """The output path, once its format can be written at the storyboard's size and it
    is safe to write (target_problem; with `manifest`, OUTPUT.frames.sha256 too).

    A problem with `-o` is the command line's (UsageError); one with output.file or
    output.size is the storyboard's, at its line (StoryboardError).
    """
    from animator.output.video import format_problem, size_problem

    path = Path(out_path) if out_path is not None else default_output(storyboard)
    problem = target_problem(storyboard, out_path if out_path is not None else path,
                             folder=path.suffix == "",
                             beside=".frames.sha256" if manifest else "") \
        or format_problem(path)
    if problem:
        if out_path is not None:
            raise UsageError(problem)
        raise StoryboardError(problem, storyboard.where("output.file"))
    problem = size_problem(path, storyboard.output.size)
    if problem:
        raise StoryboardError(problem, storyboard.where("output.size"))
    return path


_scenes_checked: "weakref.WeakSet[Storyboard]" = weakref.WeakSet()


def check_scene(storyboard: Storyboard) -> None:
    """What makes rendering pointless or impossible, as a StoryboardError at its line:
    no objects (every frame would be the background alone), or an object that reaches
    beyond what the renderer can draw (animator.extent). Once per Storyboard."""
    from animator.errors import Location
    from animator.extent import check_extent

    if storyboard in _scenes_checked:
        return
    if not storyboard.objects:
        raise StoryboardError(
            "the storyboard has no objects, so every frame would be the background alone; "
            "add one under objects:, e.g. ball: {mesh: icosphere}",
            storyboard.where("objects") or Location(storyboard.path, 1, 1))
    check_extent(storyboard, timeline(storyboard))
    _scenes_checked.add(storyboard)


def frames(tl: Timeline, indices: Iterable[int]) -> Iterator[np.ndarray]:
    """Render the frames with these indices, in order."""
    from animator.render import render

    for i in indices:
        yield render(tl.at(tl.frame_time(i)))


@dataclass(frozen=True)
class TimelineFrames:
    """A timeline's frames, drawn by the renderer: what the output layer's chunked
    renders (animator.output.farm) are handed. Plain data: it pickles to workers."""

    timeline: Timeline

    def frames(self, indices: range) -> Iterator[np.ndarray]:
        return frames(self.timeline, indices)


def render_identity(storyboard: Storyboard) -> list[tuple[str, bytes | str]]:
    """What decides a storyboard's frames besides animator itself, as labelled parts
    for output.farm.render_key: its text (or, built in code, its compiled timeline)
    and every mesh's source, file digest and bytes."""
    import pickle

    parts: list[tuple[str, bytes | str]] = []
    if storyboard.source_text:
        parts.append(("storyboard", storyboard.source_text))
    else:  # built in code: the compiled timeline is all there is
        parts.append(("timeline", pickle.dumps(timeline(storyboard), protocol=5)))

    def array(a: np.ndarray) -> None:
        a = np.ascontiguousarray(a)
        parts.append(("array", f"{a.dtype.str}{a.shape}".encode() + a.tobytes()))

    for name, obj in storyboard.objects.items():
        parts.append(("object", name))
        parts.append(("mesh-source", obj.mesh.source))
        parts.append(("mesh-file-sha256", obj.mesh.digest))
        array(obj.mesh.vertices)
        array(obj.mesh.faces)
        for morph, vertices in sorted(obj.morphs.items()):
            parts.append(("morph", morph))
            array(vertices)
    return parts


def render_video(storyboard: Storyboard, out_path: str | os.PathLike | None = None, *,
                 frame_range: range | None = None, progress: bool | None = None,
                 workers: int | None = None, scheduler: str | None = None,
                 fresh: bool = False, manifest: bool = False,
                 chunk_frames: int | None = None) -> Path:
    """Render a storyboard (or frames `frame_range` of it) to a video file.

    The suffix chooses the format: .mp4, .webm, .gif, or none for a folder of PNG
    frames named by frame number (animator.output.video.SUFFIXES).

    The file appears only when it is complete and decodes to the expected frame
    count; an earlier file at the same path is left as it was on any failure.
    `progress`: None shows a progress bar only on a terminal.

    MP4 is rendered in chunks (animator.output.farm): one H.264 segment per chunk of
    `chunk_frames` frames, kept in a work folder beside the output until they are
    joined, so a render run again after an interruption renders only the missing
    chunks (`fresh=True` starts over). `workers`: local processes (default 1: this
    process, kernels on every core, one encoder streaming every chunk); `scheduler`:
    the address of a Dask distributed scheduler to run the chunks on instead. WebM,
    GIF and PNG sequences are rendered in one pass, in this process. `manifest=True`
    also writes `OUTPUT.frames.sha256`: the SHA-256 of every raw frame, one
    `frame_index sha256` line each.
    """
    from animator.output.farm import Encoding, frame_digest, render_chunked, write_manifest
    from animator.output.video import VideoWriter, write_video, writer_for
    from animator.progress import Progress

    path = check_output(storyboard, out_path, manifest=manifest)
    check_scene(storyboard)
    tl = timeline(storyboard)
    indices = frame_range if frame_range is not None else range(tl.frame_count)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise UsageError(f"workers must be a positive integer, not {workers!r}")
    if chunk_frames is not None and (isinstance(chunk_frames, bool)
                                     or not isinstance(chunk_frames, int) or chunk_frames < 1):
        raise UsageError(f"chunk frames must be a positive integer, not {chunk_frames!r}")
    out = storyboard.output
    with Progress(len(indices), enabled=progress if progress is not None else None) as bar:
        if writer_for(path) is VideoWriter:
            encoding = Encoding(size=tuple(out.size), fps=Fraction(out.fps), quality=out.quality)
            digests = render_chunked(TimelineFrames(tl), render_identity(storyboard), encoding,
                                     path, indices, workers=workers, scheduler=scheduler,
                                     fresh=fresh, manifest=manifest, chunk_frames=chunk_frames,
                                     progress=bar)
        else:  # cannot be joined by stream copy: one pass, here
            if scheduler or (workers or 1) > 1:
                import warnings

                warnings.warn(f"{writer_for(path).format_name} output is rendered in one pass "
                              "in this process; --workers and --scheduler apply to MP4 only",
                              stacklevel=2)
            digests = []
            source = frames(tl, indices)
            if manifest:
                source = _hashed(source, indices, digests, frame_digest)
            write_video(source, path, size=out.size, fps=out.fps, quality=out.quality,
                        expected_frames=len(indices), progress=bar, first_frame=indices.start)
    if manifest:
        write_manifest(path, digests)
    return path


def _hashed(source: Iterator[np.ndarray], indices: range, digests: list[tuple[int, str]],
            digest) -> Iterator[np.ndarray]:
    for i, frame in zip(indices, source):
        digests.append((i, digest(frame)))
        yield frame
