"""Fixtures shared by the test modules."""
from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable

import pytest

# the built-mesh cache (animator/scene/mesh_cache.py) of every test and of the processes
# they start: a folder of this run, never the user's ~/.cache
os.environ["ANIMATOR_CACHE_DIR"] = _CACHE = tempfile.mkdtemp(prefix="animator-test-cache-")
atexit.register(shutil.rmtree, _CACHE, ignore_errors=True)

# ffmpeg for the tests not marked `video`: fails, saying why
_NO_FFMPEG = """#!/bin/sh
echo "this test runs ffmpeg: mark it @pytest.mark.video (tests/conftest.py)" >&2
exit 1
"""


@pytest.fixture(scope="session")
def _no_ffmpeg(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("no-ffmpeg") / "ffmpeg"
    path.write_text(_NO_FFMPEG)
    path.chmod(0o755)
    return path


@pytest.fixture(autouse=True)
def _ffmpeg_only_in_video_tests(request, monkeypatch) -> None:
    """Outside tests marked `video`, imageio-ffmpeg's ffmpeg (IMAGEIO_FFMPEG_EXE) is a
    script that fails: a test that runs ffmpeg unmarked fails rather than quietly
    slowing `pytest -m "not video"`. Tests that put in their own fake ffmpeg still can."""
    if os.name == "posix" and request.node.get_closest_marker("video") is None:
        monkeypatch.setenv("IMAGEIO_FFMPEG_EXE", str(request.getfixturevalue("_no_ffmpeg")))


@pytest.fixture
def write_board(tmp_path: Path, monkeypatch) -> Callable[..., Path]:
    """write_board(text, name="small.yaml"): the storyboard written into tmp_path, which
    becomes the working folder (so default outputs land in tmp_path/renders)."""
    monkeypatch.chdir(tmp_path)

    def write(text: str, name: str = "small.yaml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write


@pytest.fixture(scope="session")
def preview_board(tmp_path_factory) -> Path:
    """A copy of storyboards/bounce.yaml that the preview's tests may edit (and put back)."""
    import shutil

    from preview_server import ROOT

    path = tmp_path_factory.mktemp("preview") / "bounce.yaml"
    shutil.copy(ROOT / "storyboards" / "bounce.yaml", path)
    return path


@pytest.fixture(scope="session")
def preview_server(preview_board):
    """One `animator preview` of `preview_board` (tests/preview_server.py) for the
    preview's API and page tests: a server start costs seconds (the imports, the
    kernels), so they share it."""
    from preview_server import PreviewProcess

    with PreviewProcess(preview_board) as server:
        server.wait_until_drawing()
        yield server


@pytest.fixture
def strip_call(monkeypatch) -> Callable[..., tuple]:
    """strip_call(state, **kw): the arguments frame.draw(state, workspace(), **kw) hands
    the strip pass (strips.draw_strips), which is not run; no first-run helper starts."""
    from animator.render import frame, prewarm, strips
    from animator.render.pipeline import workspace

    run = frame.tasks.run_on_threads

    def call(state, **kw) -> tuple:
        seen = []

        def capture(kernel, args, threads):
            if kernel is strips.draw_strips:
                seen.append(args)
            else:  # the set-up's kernels run as they would
                run(kernel, args, threads)

        monkeypatch.setattr(frame.tasks, "run_on_threads", capture)
        monkeypatch.setattr(prewarm, "_started", True)  # no helper from these draws
        frame.draw(state, workspace(), **kw)
        assert len(seen) == 1
        return seen[0]

    return call
