"""The `animator` command end to end: files written, exit codes, one-line errors."""
from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from animator.cli import main
from animator.output.video import count_frames
from builders import Yaml, small_board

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
    (["still", "{b}", "--at", "-1s"], "--at takes a time like 1.5s, 500ms or 45f, got '-1s'"),
    (["still", "{b}", "-o", "x.jpg"], "does not end in .png"),
    (["render", "{b}", "--frames", "5:2"], "is empty"),
    (["render", "{b}", "--frames", "5:99"], "outside the storyboard's frames 0:11"),
    (["still", "{b}", "--at", "1\nsoon"],
     "animator: --at takes a time like 1.5s, 500ms or 45f, got '1\\nsoon'\n"),
])
def test_bad_command_lines_exit_2_with_a_reason(board, capsys, args, message):
    assert main([a.format(b=board) for a in args]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.splitlines()) == 1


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


@pytest.mark.parametrize("args, code", [(["info", "{b}"], 0), (["info", "{b}x"], 2)])
def test_the_command_leaves_with_its_exit_code_output_flushed_and_handlers_run(board, args,
                                                                               code):
    # cli.run ends the process at once (os._exit) once the exit handlers have run: what
    # the command and a handler printed (buffered: a newcomer's shell sets no
    # PYTHONUNBUFFERED) must still reach the pipe, and the exit code be main()'s
    argv = ["animator", *[a.format(b=board) for a in args]]
    script = ("import atexit, sys\n"
              "atexit.register(lambda: print('an exit handler ran'))\n"
              f"sys.argv = {argv!r}\n"
              "from animator.cli import run\n"
              "run()\n")
    result = _python(script)
    assert result.returncode == code, result.stderr
    assert result.stdout.endswith("an exit handler ran\n")
    if code == 0:
        assert "64x48" in result.stdout and result.stderr == ""
    else:
        assert result.stderr.count("\n") == 1 and "does not exist" in result.stderr


def test_the_command_with_a_reader_that_stopped_reading_leaves_quietly(board):
    script = ("import os, sys\n"
              "r, w = os.pipe(); os.close(r); os.dup2(w, 1)\n"
              f"sys.argv = ['animator', 'info', '--json', {str(board)!r}]\n"
              "from animator.cli import run\n"
              "run()\n")
    result = _python(script)
    assert (result.returncode, result.stderr) == (0, "")


# ---------------------------------------------------------------- what a fuzz campaign found (issue 19)

def _run(args: list[str], cwd: Path, env: dict | None = None, timeout: float = 300):
    """The command in a process of its own: a crash is an exit code, not a dead run."""
    import os

    return subprocess.run([sys.executable, "-m", "animator", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout,
                          env={**(env if env is not None else os.environ),
                               "PYTHONPATH": str(ROOT)})


def _clean_environment() -> dict:
    """This environment without what a newcomer's shell would not have set."""
    import os

    return {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}


def _python(script: str) -> subprocess.CompletedProcess:
    """`script` in a Python of its own, as a newcomer's shell runs it (no
    PYTHONUNBUFFERED: what is printed stays in stdout's buffer until the end)."""
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          cwd=ROOT, env={**_clean_environment(), "PYTHONPATH": str(ROOT)})


@pytest.mark.parametrize("args", [["info", "--json", "{b}"], ["bake", "{b}"]])
def test_a_reader_that_stops_reading_is_not_an_error_with_buffered_output(board, args):
    # as a newcomer's shell runs it: without PYTHONUNBUFFERED, so what main() printed
    # is still in stdout's buffer when it returns
    argv = [a.format(b=board) for a in args]
    script = ("import os, sys\n"
              "from animator.cli import main\n"
              "r, w = os.pipe(); os.close(r); os.dup2(w, 1)\n"
              f"sys.exit(main({argv!r}))\n")
    result = _python(script)
    assert (result.returncode, result.stderr) == (0, "")


@pytest.mark.parametrize("output, fragment", [
    ("file:/tmp/elsewhere/x.gif", "holds ':', as a URL (file:, tcp://, ...) does"),
    ("'tcp://127.0.0.1:9/x.gif'", "holds ':', as a URL"),
    ("renders/a\\nb.mp4", "holds a control character"),
])
def test_output_file_must_be_a_plain_relative_path(board, capsys, output, fragment):
    board.write_text(small_board(output={"file": Yaml_(output)}))
    assert main(["render", str(board), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"{board}:2:") and fragment in err, err


def Yaml_(text: str):
    """`text` as a YAML string: as it is if single-quoted, else double-quoted."""
    return Yaml(text if text.startswith("'") else f'"{text}"')


@pytest.mark.video
def test_an_output_url_never_reaches_the_network(board, tmp_path, capsys):
    import socket

    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen(1)
        server.settimeout(0.5)
        port = server.getsockname()[1]
        url = f"tcp://127.0.0.1:{port}/x.gif"
        board.write_text(small_board(output={"file": Yaml_(f"'{url}'")}))
        assert main(["render", str(board), "-q"]) == 2  # output.file
        board.write_text(SMALL)
        assert main(["render", str(board), "-o", url, "-q"]) == 2  # -o
        assert f"'{url}' is a URL; animator writes files" in capsys.readouterr().err
        with pytest.raises(socket.timeout):
            server.accept()  # nobody called


def test_an_output_may_not_be_the_storyboard_or_a_file_it_reads(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    board = tmp_path / "s.png"  # a storyboard may be called anything
    board.write_text(small_board())
    text = board.read_text()
    assert main(["still", str(board), "-o", str(board)]) == 2
    assert "is the storyboard itself: writing there would destroy it" in capsys.readouterr().err
    assert board.read_text() == text
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "squash.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 2 0\nf 1 2 3\n")
    board.write_text(small_board(objects={"ball": {
        "mesh": {"icosphere": None, "file": "tri.obj"}, "morphs": {"s": {"file": "squash.obj"}}}}))
    for target in ("tri.obj", "squash.obj"):
        assert main(["render", str(board), "-o", f"./{target}", "-q"]) == 2
        assert f"is a file the storyboard reads ({tmp_path / target})" in \
            capsys.readouterr().err
    assert (tmp_path / "tri.obj").read_text().startswith("v 0 0 0")


def test_an_output_that_is_a_device_is_refused(board, tmp_path, capsys):
    import os

    (tmp_path / "null.mp4").symlink_to(os.devnull)
    assert main(["render", str(board), "-o", "null.mp4", "-q"]) == 2
    assert "it is not a regular file (a device, a pipe or a socket)" in capsys.readouterr().err
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp_path / "fifo.png")
        assert main(["still", str(board), "-o", "fifo.png", "-q"]) == 2
        assert "not a regular file" in capsys.readouterr().err
    board.write_text(small_board(output={"file": "null.mp4"}))
    assert main(["validate", str(board)]) == 2
    assert capsys.readouterr().err.startswith(f"{board}:2:")


def test_an_output_under_a_file_is_refused_as_the_command_lines(board, tmp_path, capsys):
    # a file where a folder on the way would be: one line, exit 2 (not the file
    # system's failure, exit 3), nothing written; a folder that does not exist yet is
    # made as before
    (tmp_path / "taken.png").write_bytes(b"mine")
    for command in (["still", str(board), "-o", "taken.png/x.png", "-q"],
                    ["render", str(board), "-o", "taken.png/sub/x.mp4", "-q"],
                    ["sheet", str(board), "-o", "taken.png/s.png"]):
        assert main(command) == 2, command
        assert capsys.readouterr().err.strip().endswith(
            "'taken.png' is a file, not a folder; give a path in a folder")
    assert (tmp_path / "taken.png").read_bytes() == b"mine"
    assert main(["still", str(board), "-o", "new/deeper/x.png", "-q"]) == 0
    assert (tmp_path / "new" / "deeper" / "x.png").exists()


def test_an_output_name_longer_than_a_file_name_can_be_is_refused_before_rendering(
        board, capsys):
    assert main(["render", str(board), "-o", "x" * 252 + ".mp4", "-q"]) == 2
    assert "is 256 bytes long; file names can be at most 255" in capsys.readouterr().err
    assert main(["render", str(board), "-o", "x" * 240 + ".mp4", "--manifest", "-q"]) == 2
    assert "with '.frames.sha256' is 258 bytes long" in capsys.readouterr().err


@pytest.mark.video
def test_an_output_name_of_255_bytes_renders(board, tmp_path):
    name = "x" * 251 + ".mp4"
    assert main(["render", str(board), "-o", name, "-q", "--chunk-frames", "4"]) == 0
    assert count_frames(tmp_path / name) == 11
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([name, board.name])


@pytest.mark.parametrize("section, shading", [
    ("camera: {fov: 1e-320}", "wireframe"),
    ("camera: {projection: orthographic, height: 1e-320}", "hidden-line"),
])
def test_a_degenerate_camera_is_refused_not_a_crash(tmp_path, section, shading):
    line = 4
    board = tmp_path / "b.yaml"
    board.write_text(small_board(render={"shading": shading}, camera=None)
                     .replace("objects:", section + "\nobjects:"))
    done = _run(["still", str(board), "-o", "x.png"], tmp_path)
    assert done.returncode == 2, done.stderr  # a segmentation fault (-11) before
    assert done.stderr.startswith(f"{board}:{line}:") and len(done.stderr.splitlines()) == 1


@pytest.mark.parametrize("change, line", [
    ({"output": {"duration": None}, "keyframes": [{"at": "0s"}, {"at": Yaml("1e400")}]}, 8),
    ({"output": {"duration": "1e1000s"}}, 2),
    ({"camera": {"look_at": [0, 0, Yaml("-1e308")]}}, 3),
    ({"output": {"fps": Yaml("1e-320")}}, 2),
    ({"output": {"duration": Yaml("0." + "1" * 5000)}}, 2),  # ValueError: 4300 digits
])
def test_extreme_numbers_are_one_line_at_their_place_not_a_traceback(tmp_path, capsys, change,
                                                                     line):
    board = tmp_path / "b.yaml"
    board.write_text(small_board(**change))
    for command in (["validate", str(board)], ["still", str(board), "-o", str(tmp_path / "x.png")]):
        assert main(command) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"{board}:{line}:") and len(err.splitlines()) == 1, err
        assert "Traceback" not in err


def test_a_title_no_output_can_encode_is_refused_at_its_line(tmp_path, capsys):
    board = tmp_path / "b.yaml"
    board.write_text(small_board(title=Yaml(r'"\ud800"')))  # a lone surrogate, escaped
    for command in ("validate", "info"):
        assert main([command, str(board)]) == 2  # info: UnicodeEncodeError, exit 1
        assert capsys.readouterr().err == (
            f"{board}:2:8: the text holds '\\ud800', half of a UTF-16 surrogate pair, which "
            "is not a character; write the character itself (or its \\U escape)\n")


@pytest.mark.parametrize("change, message", [
    ({"objects": {"ball": {"material": {"texture": Yaml('"t/a\\nb.png"')}}}},
     "5:83: texture 't/a\\nb.png' does not exist (looked in {t})"),
    ({"objects": {"ball": {"mesh": Yaml('{file: "t/a\\nb.obj"}')}}},
     "5:23: mesh file 't/a\\nb.obj' does not exist (looked in {t})"),
    ({"output": {"audio": Yaml('"t/a\\rb.wav"')}},
     "2:56: audio file 't/a\\rb.wav' does not exist (looked in {t})"),
    ({"output": {"size": Yaml('"6\\u20284"')}},
     "2:16: output.size must be [width, height] with 2 positive integers, got '6\\u20284'"),
])
def test_a_line_break_in_a_name_is_written_as_an_escape_in_a_one_line_error(
        tmp_path, capsys, change, message):
    (tmp_path / "t").mkdir()
    board = tmp_path / "b.yaml"
    board.write_text(small_board(**change))
    assert main(["validate", str(board)]) == 2  # two lines before: the name's break
    assert capsys.readouterr().err == \
        f"{board}:{message.format(t=tmp_path / 't')}\n"


def test_a_storyboard_named_with_a_line_break_is_named_on_one_line(tmp_path, capsys):
    board = tmp_path / "a\nb.yaml"
    board.write_text(small_board(output={"size": "big"}))
    assert main(["validate", str(board)]) == 2
    assert capsys.readouterr().err == (
        f"{tmp_path}/a\\nb.yaml:2:16: output.size must be [width, height] with 2 positive "
        "integers, got 'big'\n")


LONG = "x" * 300


@pytest.mark.parametrize("change, message", [
    ({"objects": {"ball": {"material": {"texture": f"t/{LONG}.png"}}}},
     f"5:83: texture 't/{'x' * 35}...' holds a name ('{'x' * 37}...') that is 304 bytes "
     "long; file names can be at most 255"),
    ({"objects": {"ball": {"mesh": Yaml(f"{{file: {LONG}.obj}}")}}},
     f"5:23: mesh file '{'x' * 37}...' is 304 bytes long; file names can be at most 255"),
    ({"output": {"audio": f"{LONG}.wav"}},
     f"2:56: audio file '{'x' * 37}...' is 304 bytes long; file names can be at most 255"),
    ({"output": {"file": "a/" * 2100 + "x.mp4"}},
     f"2:55: output.file '{'a/' * 18}a...' is 4,205 bytes long; a path can be at most 4,096"),
])
def test_a_file_name_too_long_to_open_is_refused_at_its_line(tmp_path, capsys, change,
                                                            message):
    board = tmp_path / "b.yaml"
    board.write_text(small_board(**change))
    assert main(["validate", str(board)]) == 2  # 'File name too long' and exit 3 before
    assert capsys.readouterr().err == f"{board}:{message}\n"


def test_an_output_path_too_long_to_open_is_a_usage_error(board, tmp_path, capsys):
    out = tmp_path / ("a/" * 2100 + "x.png")
    assert main(["still", str(board), "-o", str(out)]) == 2  # exit 3 before
    err = capsys.readouterr().err
    assert err == f"animator: cannot write '{out}': File name too long\n"


def test_an_empty_storyboard_is_an_error_not_a_black_video(tmp_path, capsys):
    board = tmp_path / "empty.yaml"
    board.write_text("# nothing yet\n# still nothing\n")
    assert main(["validate", str(board)]) == 2
    assert capsys.readouterr().err.strip() == (
        f"{board}:1:1: the storyboard has no objects, so every frame would be the background "
        "alone; add one under objects:, e.g. ball: {mesh: icosphere}")
    board.write_text("output: {size: [64, 48]}\nobjects: {}\n")
    assert main(["still", str(board), "-o", str(tmp_path / "x.png")]) == 2
    assert capsys.readouterr().err.startswith(f"{board}:2:1: the storyboard has no objects")
    assert not (tmp_path / "x.png").exists()


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_compiling_says_so_once_on_a_terminal(monkeypatch):
    from numba import njit

    from animator import cli
    from animator.progress import COMPILING

    assert COMPILING == "compiling the renderer, first run only for this kind of scene"
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    monkeypatch.setattr(cli, "_said_compiling", False)
    listener = cli._compiling_notice()
    try:
        njit(lambda x: x + 1)(1)  # a fresh function: numba compiles it
        njit(lambda x: x + 2)(1)
    finally:
        _remove(listener)
    assert terminal.getvalue() == f"\r\x1b[Kanimator: {COMPILING}\n"


def _remove(listener) -> None:
    from numba.core import event

    if listener is not None:
        event.unregister("numba:compile", listener)


def test_compiling_is_not_announced_off_a_terminal(monkeypatch):
    from numba import njit

    from animator import cli

    quiet = io.StringIO()
    monkeypatch.setattr(sys, "stderr", quiet)
    monkeypatch.setattr(cli, "_said_compiling", False)
    _remove(cli._compiling_notice())
    njit(lambda x: x + 3)(1)
    assert quiet.getvalue() == ""
