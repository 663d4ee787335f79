"""The preview's watcher (animator.preview.watcher): a save of the storyboard, or of a
mesh file it reads, reloads the project and tells every page; a bad save keeps the
last good storyboard and tells its error."""
from __future__ import annotations

import io
import os
import re

import numpy as np

from animator.preview.events import EventHub
from animator.preview.project import Project
from animator.preview.watcher import Watcher

TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
BOARD = "version: 1\nobjects: {tri: {mesh: {file: tri.obj}}}\n"


def touch(path, text: str, tick: int) -> None:
    path.write_text(text)
    os.utime(path, (1_800_000_000 + tick, 1_800_000_000 + tick))


def test_a_saved_mesh_reloads_and_a_bad_save_is_an_error_event(tmp_path):
    mesh, board = tmp_path / "tri.obj", tmp_path / "s.yaml"
    touch(mesh, TRIANGLE, 0)
    touch(board, BOARD, 0)
    project = Project(board)
    project.load()
    hub = EventHub()
    out = io.StringIO()
    watcher = Watcher(project, hub, interval=0.02, out=out)
    with hub.subscribe() as events:
        watcher.start()
        try:
            touch(mesh, TRIANGLE.replace("v 1 0 0", "v 2 0 0"), 1)
            event, data, _ = events.get(timeout=10)
            assert (event, data) == ("reload", {"generation": 2})
            vertices = project.good.storyboard.objects["tri"].mesh.vertices
            assert np.allclose(vertices.max(axis=0), [2, 1, 0])

            touch(board, BOARD.replace("file:", "flie:"), 2)
            event, data, _ = events.get(timeout=10)
            assert event == "error" and data["generation"] == 2
            [error] = data["errors"]
            assert (error["file"], error["line"]) == (str(board), 2)
            assert "flie" in error["message"] and error["text"].startswith(f"{board}:2:")
            assert project.errors == (error,) and project.good.generation == 2

            touch(board, BOARD, 3)
            assert events.get(timeout=10)[:2] == ("reload", {"generation": 3})
            assert project.errors == ()
        finally:
            watcher.stop()
            watcher.join(5)
    lines = out.getvalue().splitlines()
    assert re.fullmatch(rf"\d\d:\d\d:\d\d reloaded {re.escape(str(board))} \(\d+\.\d\d s\)",
                        lines[0])
    assert any(f"{board}:2:" in line for line in lines)
    assert "fix it and save" in out.getvalue()
