"""--watch: redo the work when the storyboard changes; bad input keeps watching."""
from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import animator
from animator.cli import main
from animator.watch import signature, watch
from builders import small_board

GOOD = small_board(  # its line 6 is the key frame's `ball: {position: [1, 0, 0]}`
    version=None, camera=None, output={"size": [32, 24], "duration": None},
    keyframes=[{"at": "1s", "ball": {"position": [1, 0, 0]}}])


def touch(path: Path, text: str, tick: int) -> None:
    """Write `text` and move the mtime on, so the change shows at any clock resolution."""
    path.write_text(text)
    stamp = 1_700_000_000 + tick
    os.utime(path, (stamp, stamp))


class Script:
    """A sleep() that edits the storyboard at given polls (the watch's clock)."""

    def __init__(self, path: Path, edits: dict[int, str]):
        self.path, self.edits, self.polls = path, edits, 0

    def __call__(self, seconds: float) -> None:
        self.polls += 1
        if self.polls in self.edits:
            touch(self.path, self.edits[self.polls], self.polls)


def test_it_runs_once_then_after_each_change(tmp_path):
    sb = tmp_path / "s.yaml"
    touch(sb, GOOD, 0)
    runs = []

    def action():
        runs.append(sb.read_text())
        return "done", [sb]

    out = io.StringIO()
    sleep = Script(sb, {2: GOOD.replace("1, 0, 0", "2, 0, 0")})
    count = watch(sb, action, max_cycles=6, out=out, sleep=sleep)
    assert count == 2 and len(runs) == 2
    assert "2, 0, 0" in runs[1]
    assert out.getvalue().startswith(f"watching {sb} for changes (Ctrl-C to stop)")
    assert out.getvalue().count(" done (") == 2


def test_a_change_is_read_once_it_has_settled(tmp_path):
    sb = tmp_path / "s.yaml"
    touch(sb, GOOD, 0)
    seen = []
    # two writes on consecutive polls (an editor saving in steps): one run, of the last
    sleep = Script(sb, {1: "half written", 2: GOOD + "# done\n"})
    watch(sb, lambda: (seen.append(sb.read_text()), ("ok", [sb]))[1], max_cycles=6,
          out=io.StringIO(), sleep=sleep)
    assert seen == [GOOD, GOOD + "# done\n"]


def test_a_bad_storyboard_prints_one_line_and_keeps_watching(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sb = tmp_path / "s.yaml"
    touch(sb, GOOD, 0)
    out_png = tmp_path / "still.png"

    def action():
        board = animator.load(sb)
        from animator.output.files import write_png
        write_png(animator.render_frame(board, 1), out_png)
        return str(out_png), [sb]

    out = io.StringIO()
    sleep = Script(sb, {2: GOOD.replace("position", "positon"),
                        5: GOOD.replace("1, 0, 0", "-1, 0, 0")})
    count = watch(sb, action, max_cycles=9, out=out, sleep=sleep)
    assert count == 3
    lines = out.getvalue().splitlines()
    errors = [line for line in lines if "did you mean 'position'" in line]
    assert len(errors) == 1 and f"{sb}:6:" in errors[0]
    assert "(still watching: fix it and save)" in out.getvalue()
    # the fixed storyboard was rendered after the error
    expected = animator.render_frame(animator.load(sb), 1)
    np.testing.assert_array_equal(np.asarray(Image.open(out_png)), expected)


def test_a_missing_file_is_a_change_too(tmp_path):
    sb = tmp_path / "s.yaml"
    touch(sb, GOOD, 0)
    before = signature([sb])
    sb.unlink()
    assert signature([sb]) != before


def test_mesh_files_are_watched_as_well(tmp_path):
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    sb = tmp_path / "s.yaml"
    touch(sb, "objects: {tri: {mesh: {file: tri.obj}}}\n", 0)
    from animator.watch import storyboard_files

    assert storyboard_files(animator.load(sb)) == [sb, tmp_path / "tri.obj"]
    runs = []
    mesh = tmp_path / "tri.obj"

    def sleep(seconds, polls=[0]):
        polls[0] += 1
        if polls[0] == 2:
            mesh.write_text("v 0 0 0\nv 2 0 0\nv 0 2 0\nf 1 2 3\n")
            os.utime(mesh, (1_800_000_000, 1_800_000_000))

    watch(sb, lambda: (runs.append(1), ("ok", storyboard_files(animator.load(sb))))[1],
          max_cycles=5, out=io.StringIO(), sleep=sleep)
    assert len(runs) == 2


@pytest.mark.parametrize("command,output", [
    (["still", "s.yaml", "--at", "1s", "-o", "still.png"], "still.png"),
    (["sheet", "s.yaml", "--width", "320", "-o", "sheet.png"], "sheet.png"),
    pytest.param(["render", "s.yaml", "-o", "anim.gif"], "anim.gif", marks=pytest.mark.video),
])
def test_watch_commands_redo_their_output_and_exit_130_on_ctrl_c(
        command, output, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    sb = tmp_path / "s.yaml"
    touch(sb, GOOD, 0)
    import animator.watch as watch_module

    polls = []

    def sleep(seconds):
        polls.append(seconds)
        if len(polls) == 1:
            touch(sb, GOOD.replace("position", "positon"), 1)  # a typo: one error line
        elif len(polls) == 3:
            touch(sb, GOOD.replace("1, 0, 0", "0, 1, 0"), 2)  # fixed
        elif len(polls) == 5:
            raise KeyboardInterrupt

    monkeypatch.setattr(watch_module.time, "sleep", sleep)
    assert main([*command, "--watch"]) == 130
    err = capsys.readouterr().err
    assert err.count(f" {output} (") == 2  # rendered at the start and after the fix
    assert err.count("did you mean 'position'") == 1
    assert "interrupted" in err
    assert (tmp_path / output).exists()
