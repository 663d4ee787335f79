"""A sound track for a video: decoded, shifted, scaled, cut and padded by ffmpeg.

`AudioTrack(path, offset, volume, duration)` is what a writer is handed: the sound
file (an absolute path, given to ffmpeg as `file:PATH`, so no name is read as a
protocol or an option), the sound's time at the video's first frame (`offset`: 2 s
starts 2 s into the sound, -1 s plays 1 s of silence first), a linear gain and the
video's length. The track is resampled to 48 kHz, and then exactly
round(duration * 48000) samples long: cut at the video's end, silence after the sound
ends. MP4 carries it as AAC, WebM as Opus (both at 48 kHz); no other output does.

`probe(path)` decodes a sound file whole (ffmpeg's null muxer) and says whether it can
be used: that is the check `animator validate` makes.
"""
from __future__ import annotations

import os
import subprocess
from dataclasses import dataclass
from fractions import Fraction

from animator.errors import ExternalFailure
from animator.output.files import ffmpeg_path

#: The sound track's sample rate (Opus's, and a rate AAC takes).
SAMPLE_RATE = 48000
#: Output suffix -> the encoder's options for its sound track.
CODECS: dict[str, list[str]] = {
    ".mp4": ["-c:a", "aac", "-b:a", "192k"],
    ".webm": ["-c:a", "libopus", "-b:a", "128k"],
}


@dataclass(frozen=True)
class AudioTrack:
    """What a writer muxes: see the module's docstring."""

    path: str  # absolute
    offset: Fraction = Fraction(0)  # the sound's time at the first frame written
    volume: float = 1.0
    duration: Fraction = Fraction(0)  # the video's length: frames / fps

    @property
    def samples(self) -> int:
        """The track's length in samples at SAMPLE_RATE."""
        return round(self.duration * SAMPLE_RATE)

    def input_args(self) -> list[str]:
        return ["-i", ffmpeg_path(self.path)]

    def filter(self) -> str:
        """The audio filter chain: resample, shift, scale, pad and cut."""
        steps = [f"aresample={SAMPLE_RATE}"]
        shift = round(self.offset * SAMPLE_RATE)
        if shift > 0:
            steps += [f"atrim=start_sample={shift}", "asetpts=PTS-STARTPTS"]
        elif shift < 0:
            steps.append(f"adelay=delays={-shift}S:all=1")
        if self.volume != 1.0:
            steps.append(f"volume={self.volume!r}:precision=double")
        steps += [f"apad=whole_len={self.samples}", f"atrim=end_sample={self.samples}"]
        return ",".join(steps)

    def output_args(self, suffix: str, input_index: int) -> list[str]:
        """The options that map, filter and encode the track into a `suffix` file
        (video from input 0, sound from input `input_index`)."""
        return ["-map", "0:v:0", "-map", f"{input_index}:a:0", "-af", self.filter(),
                *CODECS[suffix]]


def takes_audio(suffix: str) -> bool:
    return suffix.lower() in CODECS


def probe(path: str | os.PathLike) -> tuple[str | None, float | None]:
    """(None, seconds) if ffmpeg decodes the sound file's first audio stream whole,
    else (why not, None)."""
    from animator.output.video import ffmpeg_exe, last_line

    command = [ffmpeg_exe(), "-hide_banner", "-nostdin", "-loglevel", "error",
               "-i", ffmpeg_path(path), "-map", "0:a:0", "-f", "null",
               "-progress", "pipe:1", "-nostats", "-"]
    try:
        result = subprocess.run(command, stdin=subprocess.DEVNULL, capture_output=True)
    except OSError as err:
        raise ExternalFailure(f"cannot start ffmpeg ({command[0]}): {err.strerror or err}") \
            from None
    stderr = result.stderr.decode("utf-8", "replace").splitlines()
    if result.returncode != 0:
        if any("matches no streams" in line for line in stderr):  # not the last line,
            return "it has no sound (no audio stream)", None  # in ffmpeg 6 and 7
        return f"ffmpeg cannot decode it: {last_line(stderr)}", None
    seconds = None
    for line in result.stdout.decode("utf-8", "replace").splitlines():
        key, _, value = line.partition("=")
        if key == "out_time_us" and value.strip().lstrip("-").isdigit():
            seconds = int(value) / 1e6
    if not seconds:
        return "ffmpeg finds no sound in it (0 samples decoded)", None
    return None, seconds
