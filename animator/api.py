"""The Python API: load a storyboard, compile its timeline, render a frame or a video.

    load(path)                  a validated, immutable Storyboard (plain data)
    timeline(storyboard)        its compiled Timeline (once per Storyboard)
    render_frame(sb, t)         the (H, W, 3) uint8 image at t seconds (RGBA when transparent)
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

from animator import blur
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
    """The frame at time t (seconds) as an (H, W, 3) uint8 array ((H, W, 4) RGBA,
    straight alpha, with `output.background: transparent`); with render.motion_blur,
    the mean of its sub-frame renders (animator.blur)."""
    tl = storyboard if isinstance(storyboard, Timeline) else timeline(storyboard)
    return _channels(blur.frame(tl, t), tl)


def _channels(image: np.ndarray, tl: Timeline) -> np.ndarray:
    """The frame with the channels its output takes: RGBA for a transparent
    background (the renderer gives (H, W, 4) straight alpha then; an RGB frame, from
    a renderer that does not, is made opaque: alpha 255)."""
    transparent = tl.scene.transparent
    if transparent and image.shape[2] == 3:
        alpha = np.full(image.shape[:2] + (1,), 255, np.uint8)
        return np.ascontiguousarray(np.concatenate((image, alpha), axis=2))
    if not transparent and image.shape[2] == 4:
        return np.ascontiguousarray(image[:, :, :3])
    return image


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
    it exists and is not a regular file (a device, a pipe, a socket; `folder`: a
    folder is what is written there), or a file stands where a folder on its way
    would be."""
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
    try:
        if path.exists() and not path.is_file() and not (folder and path.is_dir()):
            kind = "a folder" if path.is_dir() else \
                "not a regular file (a device, a pipe or a socket)"
            return f"cannot write '{text}': it is {kind}; give a file name"
        for above in path.parents:  # the nearest folder on the way that exists
            if above.exists():
                if not above.is_dir():
                    return (f"cannot write '{text}': '{above}' is a file, not a folder; "
                            "give a path in a folder")
                break
    except OSError as error:  # a path too long to open, a folder on the way not searchable
        return f"cannot write '{text}': {error.strerror or error}"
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
    _check_transparency(storyboard, path)
    _check_audio(storyboard, path)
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


def _check_transparency(storyboard: Storyboard, path: Path) -> None:
    """A transparent background needs an output that stores alpha (not MP4)."""
    from animator.output.video import alpha_problem
    from animator.properties import TRANSPARENT

    if storyboard.output.background != TRANSPARENT:
        return
    problem = alpha_problem(path)
    if problem:
        raise StoryboardError(f"output.background is transparent, but {problem}"
                              + (" (e.g. output.file: renders/"
                                 f"{storyboard.name}.webm)" if not storyboard.output.file
                                 else ""),
                              storyboard.where("output.background"))


def _check_audio(storyboard: Storyboard, path: Path) -> None:
    """The sound file decodes (ffmpeg is asked); an output without sound warns."""
    import warnings

    from animator.errors import StoryboardWarning
    from animator.output.audio import probe, takes_audio
    from animator.output.video import writer_for

    audio = storyboard.output.audio
    if audio is None:
        return
    where = storyboard.where("output.audio.file") or storyboard.where("output.audio")
    problem, _ = probe(audio.path)
    if problem:
        raise StoryboardError(f"audio file '{audio.file}': {problem}", where)
    suffix = path.suffix.lower()
    if not takes_audio(suffix):
        name = writer_for(path).format_name
        warnings.warn(f"{storyboard.where('output.audio')}: output.audio is left out of "
                      f"{path}: {name} carries no sound (MP4 and WebM do)",
                      StoryboardWarning, stacklevel=3)


def audio_track(storyboard: Storyboard, path: Path, indices: range):
    """The sound track to mux into `path` for frames `indices`, or None (no audio, or
    an output without sound)."""
    from animator.output.audio import AudioTrack, takes_audio

    audio = storyboard.output.audio
    if audio is None or not takes_audio(path.suffix):
        return None
    fps = Fraction(storyboard.output.fps)
    return AudioTrack(path=audio.path, offset=audio.offset + Fraction(indices.start) / fps,
                      volume=audio.volume, duration=Fraction(len(indices)) / fps)


def frames(tl: Timeline, indices: Iterable[int]) -> Iterator[np.ndarray]:
    """Render the frames with these indices, in order (motion blur and alpha as
    render_frame: every process renders a frame the same way)."""
    for i in indices:
        yield _channels(blur.frame(tl, tl.frame_time(i)), tl)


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

    for name, material in storyboard.materials.items():
        if material.texture is not None:  # the texture file's bytes
            parts.append(("texture", f"{name} {material.texture.image.digest}"))
    for name, obj in storyboard.objects.items():
        parts.append(("object", name))
        parts.append(("mesh-source", obj.mesh.source))
        parts.append(("mesh-file-sha256", obj.mesh.digest))
        if obj.mesh.texture is not None:  # a texture the mesh file names
            parts.append(("mesh-texture-sha256", obj.mesh.texture.digest))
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

    The suffix chooses the format: .mp4, .webm, .mov, .gif, or none for a folder of
    PNG frames named by frame number (animator.output.video.SUFFIXES); with a
    transparent background the frames keep their alpha (not in MP4). output.audio is
    muxed into MP4 (at the join of its chunks) and WebM.

    The file appears only when it is complete and holds the expected frame count
    (read back from the file, or decoded: output.video); an earlier file at the same
    path is left as it was on any failure.
    `progress`: None shows a progress bar only on a terminal.

    MP4 is rendered in chunks (animator.output.farm): one H.264 segment per chunk of
    `chunk_frames` frames, kept in a work folder beside the output until they are
    joined, so a render run again after an interruption renders only the missing
    chunks (`fresh=True` starts over). `workers`: local processes (default 1: this
    process, kernels on every core, one encoder streaming every chunk); `scheduler`:
    the address of a Dask distributed scheduler to run the chunks on instead. WebM, MOV,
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
    audio = audio_track(storyboard, path, indices)
    with Progress(len(indices), enabled=progress if progress is not None else None) as bar:
        if writer_for(path) is VideoWriter:
            encoding = Encoding(size=tuple(out.size), fps=Fraction(out.fps), quality=out.quality)
            digests = render_chunked(TimelineFrames(tl), render_identity(storyboard), encoding,
                                     path, indices, workers=workers, scheduler=scheduler,
                                     fresh=fresh, manifest=manifest, chunk_frames=chunk_frames,
                                     progress=bar, audio=audio)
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
                        expected_frames=len(indices), progress=bar, first_frame=indices.start,
                        alpha=tl.scene.transparent, audio=audio)
    if manifest:
        write_manifest(path, digests)
    return path


def _hashed(source: Iterator[np.ndarray], indices: range, digests: list[tuple[int, str]],
            digest) -> Iterator[np.ndarray]:
    for i, frame in zip(indices, source):
        digests.append((i, digest(frame)))
        yield frame
