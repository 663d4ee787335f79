"""Sound (`output.audio`): read and checked at its line, muxed into MP4 (AAC, at the join
of a chunked render) and WebM (Opus), offset and volume applied, cut at the video's end
and padded with silence; left out of other outputs with a warning; listed by `info`."""
from __future__ import annotations

import os
import re
import subprocess
import wave
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import animator
from animator.cli import main
from animator.errors import StoryboardError, StoryboardWarning
from animator.output.audio import SAMPLE_RATE, AudioTrack
from animator.output.video import ffmpeg_exe
from animator.storyboard.loader import load

from builders import Yaml, small_board

RATE = 44100  # the file's own rate: the track is resampled to 48 kHz


def write_wav(path: Path, seconds: float, start: float = 0.0, amplitude: float = 0.5,
              frequency: float = 440.0) -> Path:
    """A mono 16-bit WAV: silence, then from `start` a sine of `amplitude`."""
    t = np.arange(int(seconds * RATE)) / RATE
    signal = np.where(t >= start, amplitude * np.sin(2 * np.pi * frequency * (t - start)), 0)
    path.parent.mkdir(parents=True, exist_ok=True)
    with wave.open(str(path), "wb") as out:
        out.setnchannels(1)
        out.setsampwidth(2)
        out.setframerate(RATE)
        out.writeframes((signal * 32767).astype("<i2").tobytes())
    return path


def decode_audio(path: Path) -> np.ndarray:
    """The first audio stream as float mono samples at 48 kHz."""
    result = subprocess.run([ffmpeg_exe(), "-v", "error", "-i", str(path), "-map", "0:a:0",
                             "-ac", "1", "-ar", str(SAMPLE_RATE), "-f", "f32le", "-"],
                            capture_output=True, check=True)
    return np.frombuffer(result.stdout, "<f4")


def streams(path: Path) -> list[str]:
    text = subprocess.run([ffmpeg_exe(), "-hide_banner", "-i", str(path)],
                          capture_output=True).stderr.decode()
    return re.findall(r"Stream #\S+.*?: (Video|Audio): (\w+)", text)


def audio_board(audio, **more) -> str:
    # 2 s at 10 fps: 21 frames, 2.1 s of video
    return small_board(output={"duration": "2s", "audio": audio}, **more)


def onset(samples: np.ndarray, threshold: float = 0.05) -> float:
    """When the sound first reaches `threshold`, in seconds."""
    return int(np.argmax(np.abs(samples) > threshold)) / SAMPLE_RATE


# ---------------------------------------------------------------- reading

def test_audio_is_read_with_its_offset_and_volume(write_board, tmp_path):
    write_wav(tmp_path / "sound" / "tone.wav", 1)
    sb = load(write_board(audio_board("sound/tone.wav")))
    assert sb.output.audio.file == "sound/tone.wav"
    assert sb.output.audio.path == os.fspath((tmp_path / "sound" / "tone.wav").resolve())
    assert sb.output.audio.offset == 0 and sb.output.audio.volume == 1
    sb = load(write_board(audio_board({"file": "sound/tone.wav", "offset": "-500ms",
                                       "volume": 0.5})))
    assert float(sb.output.audio.offset) == -0.5 and sb.output.audio.volume == 0.5


@pytest.mark.parametrize("audio, fragment", [
    ("sound/tnoe.wav", "audio file 'sound/tnoe.wav' does not exist"),
    ({"file": "sound/tone.wav", "volume": -1}, "volume (a linear gain) must be"),
    ({"file": "sound/tone.wav", "offset": "soon"}, "output.audio offset must be a time such "
     "as -0.3s, 250ms or 6f (the audio's time at frame 0); got 'soon'"),
    ({"fille": "sound/tone.wav"}, "did you mean 'file'?"),
    ({"volume": 1}, "needs a file"),
    ("/etc/passwd", "must be a relative path"),
    ("../tone.wav", "outside the storyboard's folder"),
    ("sound", "is a folder, not a file"),
])
def test_bad_audio_is_an_error_at_its_line(write_board, tmp_path, audio, fragment):
    write_wav(tmp_path / "sound" / "tone.wav", 1)
    write_wav(tmp_path.parent / "tone.wav", 1)
    with pytest.raises(StoryboardError) as info:
        load(write_board(audio_board(audio)))
    assert info.value.location.line == 2 and fragment in str(info.value), str(info.value)


@pytest.mark.parametrize("offset, shown", [("1e999s", "1e999s"), (Yaml("-1e900"), "-1e900s"),
                                           ("86401s", "86401s")])
def test_an_offset_past_the_limit_of_times_is_refused_at_its_line(write_board, tmp_path,
                                                                  capsys, offset, shown):
    write_wav(tmp_path / "sound" / "tone.wav", 1)
    path = write_board(audio_board({"file": "sound/tone.wav", "offset": offset}))
    assert main(["info", str(path)]) == 2  # validate passed, info's OverflowError: exit 1
    assert capsys.readouterr().err == (
        f"{path}:2:87: output.audio offset must be within -86400 s and 86400 s (24 hours "
        f"either way, the limit of times), got {shown}\n")


def test_a_missing_audio_file_suggests_one_close_to_it(write_board, tmp_path):
    write_wav(tmp_path / "sound" / "tone.wav", 1)
    with pytest.raises(StoryboardError, match="did you mean 'tone.wav'"):
        load(write_board(audio_board("sound/tnoe.wav")))


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_is_refused_without_blocking(write_board, tmp_path):
    os.mkfifo(tmp_path / "pipe.wav")
    with pytest.raises(StoryboardError, match="not a regular file"):
        load(write_board(audio_board("pipe.wav")))


def test_info_lists_it(write_board, tmp_path, capsys):
    write_wav(tmp_path / "tone.wav", 1)
    path = write_board(audio_board({"file": "tone.wav", "offset": "1.5s", "volume": 0.8}))
    assert main(["info", str(path)]) == 0
    assert "audio      tone.wav (offset 1.5 s, volume 0.8)" in capsys.readouterr().out


def test_the_track_is_cut_padded_shifted_and_scaled():
    track = AudioTrack(path="/x.wav", offset=Fraction(1, 2),
                       volume=0.5, duration=Fraction(21, 10))
    assert track.samples == 100800
    chain = track.filter()
    assert chain == ("aresample=48000,atrim=start_sample=24000,asetpts=PTS-STARTPTS,"
                     "volume=0.5:precision=double,apad=whole_len=100800,"
                     "atrim=end_sample=100800")
    assert track.input_args() == ["-i", "file:/x.wav"]


# ---------------------------------------------------------------- muxed

@pytest.mark.video
def test_an_mp4_has_one_aac_stream_as_long_as_the_video(write_board, tmp_path):
    write_wav(tmp_path / "tone.wav", 5)  # longer than the video: cut at its end
    out = animator.render_video(load(write_board(audio_board("tone.wav"))), "a.mp4",
                                progress=False)
    assert streams(out) == [("Video", "h264"), ("Audio", "aac")]
    samples = decode_audio(out)
    assert abs(len(samples) - 2.1 * SAMPLE_RATE) <= 1024  # one AAC frame
    write_wav(tmp_path / "short.wav", 0.5)  # shorter: silence after it ends
    out = animator.render_video(load(write_board(audio_board("short.wav"), "b.yaml")), "b.mp4",
                                progress=False)
    samples = decode_audio(out)
    assert abs(len(samples) - 2.1 * SAMPLE_RATE) <= 1024
    assert np.abs(samples[int(0.6 * SAMPLE_RATE):]).max() < 0.01
    assert np.abs(samples[: int(0.4 * SAMPLE_RATE)]).max() > 0.4


@pytest.mark.video
def test_offset_and_volume_are_applied(write_board, tmp_path):
    write_wav(tmp_path / "late.wav", 3, start=1.0, amplitude=0.5)
    plain = decode_audio(animator.render_video(
        load(write_board(audio_board("late.wav"))), "p.webm", progress=False))
    assert abs(onset(plain) - 1.0) < 0.005
    shifted = decode_audio(animator.render_video(load(write_board(audio_board(
        {"file": "late.wav", "offset": "0.5s", "volume": 0.5}), "s.yaml")), "s.webm",
        progress=False))
    assert abs(onset(shifted, 0.025) - 0.5) < 0.005
    steady = slice(int(1.0 * SAMPLE_RATE), int(1.5 * SAMPLE_RATE))
    rms = lambda x: float(np.sqrt(np.mean(x[steady] ** 2)))  # noqa: E731
    assert abs(rms(shifted) / (0.5 / np.sqrt(2)) - 0.5) < 0.02
    later = decode_audio(animator.render_video(load(write_board(audio_board(
        {"file": "late.wav", "offset": "-0.5s"}), "n.yaml")), "n.mp4", progress=False))
    assert abs(onset(later) - 1.5) < 0.005


@pytest.mark.video
def test_a_chunked_render_has_the_sound_of_one_chunk(write_board, tmp_path):
    write_wav(tmp_path / "tone.wav", 3, start=0.3)
    sb = load(write_board(audio_board("tone.wav")))
    chunked = animator.render_video(sb, "c.mp4", chunk_frames=4, progress=False)
    whole = animator.render_video(sb, "w.mp4", chunk_frames=1000, progress=False)
    assert np.array_equal(decode_audio(chunked), decode_audio(whole))
    # a part of the video takes the sound from its first frame's time on
    part = animator.render_video(sb, "part.mp4", frame_range=range(5, 15), progress=False)
    samples = decode_audio(part)
    assert abs(len(samples) - 1.0 * SAMPLE_RATE) <= 1024
    assert np.abs(samples[: int(0.1 * SAMPLE_RATE)]).max() > 0.4  # 0.5 s in: playing


@pytest.mark.video
def test_webm_gets_opus_and_gif_warns_and_leaves_it_out(write_board, tmp_path):
    write_wav(tmp_path / "tone.wav", 1)
    sb = load(write_board(audio_board("tone.wav")))
    out = animator.render_video(sb, "a.webm", progress=False)
    assert streams(out) == [("Video", "vp9"), ("Audio", "opus")]
    with pytest.warns(StoryboardWarning, match="carries no sound"):
        out = animator.render_video(sb, "a.gif", progress=False)
    assert streams(out) == [("Video", "gif")]


@pytest.mark.video
def test_an_undecodable_audio_file_fails_validate_at_its_line(write_board, tmp_path, capsys):
    (tmp_path / "noise.wav").write_text("this is not a sound")
    path = write_board(audio_board({"file": "noise.wav"}))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{path}:2:") and "audio file 'noise.wav'" in err
    assert "ffmpeg cannot decode it" in err
    write_wav(tmp_path / "tone.wav", 1)
    assert main(["validate", str(write_board(audio_board("tone.wav"), "ok.yaml"))]) == 0


@pytest.mark.video
def test_a_picture_given_as_the_sound_is_said_to_have_none(write_board, tmp_path, capsys):
    from PIL import Image

    Image.new("RGB", (4, 4), "white").save(tmp_path / "cover.png")
    path = write_board(audio_board("cover.png"))
    assert main(["validate", str(path)]) == 2
    # ffmpeg's last line before: "Error opening output files: Invalid argument"
    assert capsys.readouterr().err == (
        f"{path}:2:49: audio file 'cover.png': it has no sound (no audio stream)\n")
