"""Chunked MP4 rendering: segments, lossless join, resume, local workers, Dask."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import animator
from animator.output import farm
from animator.cli import main
from animator.errors import ExternalFailure
from animator.output.video import count_frames
from builders import small_board

ROOT = Path(__file__).resolve().parent.parent

# 3 s at 10 fps: 31 frames; with --chunk-frames 4, 8 chunks (the last of 3 frames).
BOARD = small_board(
    output={"duration": "3s"},
    keyframes=[{"at": "0s"},
               {"at": "3s", "ball": {"position": [1, 0.5, 0], "rotation": [0, 90, 0]}}])
FRAMES = 31
CHUNK = ["--chunk-frames", "4"]
CHUNKS = 8


@pytest.fixture
def board(write_board):
    return write_board(BOARD, "b.yaml")


def manifest(out: Path) -> list[str]:
    return farm.manifest_path(out).read_text().splitlines()


def work_folders(folder: Path, name: str) -> list[Path]:
    return sorted(folder.glob(f".{name}.chunks-*"))


@pytest.fixture
def calls(monkeypatch):
    """The chunks rendered in this process (each starts with farm._test_hook) and the
    mtimes of the work folder's segments just before the join."""
    rendered: list[int] = []
    before_join: dict[str, int] = {}
    real_hook, real_join = farm._test_hook, farm.join_segments

    def hook(chunk):
        rendered.append(chunk.index)
        return real_hook(chunk)

    def join_segments(segments, *args, **kwargs):
        before_join.update({s.name: s.stat().st_mtime_ns for s in segments})
        return real_join(segments, *args, **kwargs)

    monkeypatch.setattr(farm, "_test_hook", hook)
    monkeypatch.setattr(farm, "join_segments", join_segments)
    return rendered, before_join


@pytest.fixture
def reference(board, tmp_path):
    """An uninterrupted render in this process: its manifest."""
    out = tmp_path / "ref.mp4"
    assert main(["render", str(board), "-o", str(out), "--workers", "1", *CHUNK,
                 "--manifest", "-q"]) == 0
    return manifest(out)


def test_the_plan_cuts_the_frames_into_consecutive_chunks():
    chunks = farm.plan_chunks(range(2, 13), 4)
    assert [(c.index, c.start, c.stop) for c in chunks] == [(0, 2, 6), (1, 6, 10), (2, 10, 13)]
    with pytest.raises(ValueError):
        farm.plan_chunks(range(0, 10), 0)


@pytest.mark.video
def test_a_chunked_render_joins_to_the_frames_of_a_one_pass_render(board, tmp_path, reference):
    # GIF is rendered in one pass; its raw frames are the same as the MP4's chunks.
    assert main(["render", str(board), "-o", "one.gif", "--manifest", "-q"]) == 0
    assert manifest(tmp_path / "one.gif") == reference
    assert len(reference) == FRAMES
    assert reference[5].split()[0] == "5"
    assert count_frames(tmp_path / "ref.mp4") == FRAMES
    assert work_folders(tmp_path, "ref.mp4") == []  # removed after the join
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())


@pytest.mark.video
def test_killed_midway_and_resumed_equals_an_uninterrupted_render(board, tmp_path, reference,
                                                                  calls):
    out = tmp_path / "out.mp4"
    command = [sys.executable, "-m", "animator", "render", str(board), "-o", str(out),
               "--workers", "1", *CHUNK, "--manifest", "-q"]
    env = {**os.environ, farm._PAUSE_HOOK: "0.5", "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(command, cwd=tmp_path, env=env)
    deadline = time.monotonic() + 120  # a first run may compile the kernels
    try:
        while not list(tmp_path.glob(".out.mp4.chunks-*/chunk-0000.mp4")):
            assert proc.poll() is None, "the render ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.01)
        time.sleep(0.6)  # the second segment, maybe, then the kill during the third
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert not out.exists()
    [work] = work_folders(tmp_path, "out.mp4")
    kept = sorted(p.name for p in work.glob("chunk-*.mp4"))
    assert 1 <= len(kept) < CHUNKS
    mtimes = {name: (work / name).stat().st_mtime_ns for name in kept}

    rendered, before_join = calls
    rendered.clear()
    assert main(["render", str(board), "-o", str(out), "--workers", "1", *CHUNK,
                 "--manifest", "-q"]) == 0
    assert sorted(rendered) == [i for i in range(CHUNKS) if f"chunk-{i:04d}.mp4" not in kept]
    assert {name: before_join[name] for name in kept} == mtimes  # the kept ones untouched
    assert manifest(out) == reference
    assert count_frames(out) == FRAMES
    assert work_folders(tmp_path, "out.mp4") == []


def _interrupted(board, out, monkeypatch, *extra) -> Path:
    """Render every segment but fail the join: the work folder stays, complete."""
    def no_join(*args, **kwargs):
        raise ExternalFailure("join refused by the test")

    with monkeypatch.context() as m:
        m.setattr(farm, "join_segments", no_join)
        assert main(["render", str(board), "-o", str(out), "--workers", "1", *CHUNK, "-q",
                     *extra]) == 3
    [work] = work_folders(out.parent, out.name)
    assert len(list(work.glob("chunk-*.mp4"))) == CHUNKS
    return work


@pytest.mark.video
def test_a_changed_storyboard_reuses_no_segment(board, tmp_path, monkeypatch, calls, reference):
    out = tmp_path / "out.mp4"
    old = _interrupted(board, out, monkeypatch)
    old_segments = {p.name: p.read_bytes() for p in old.glob("chunk-*")}
    board.write_text(BOARD.replace("tomato", "steelblue"))
    rendered, _ = calls
    rendered.clear()
    assert main(["render", str(board), "-o", str(out), "--workers", "1", *CHUNK,
                 "--manifest", "-q"]) == 0
    assert sorted(rendered) == list(range(CHUNKS))  # every chunk rendered again
    assert work_folders(tmp_path, "out.mp4") == [old]  # the new folder had another name
    assert {p.name: p.read_bytes() for p in old.glob("chunk-*")} == old_segments
    new = manifest(out)
    assert len(new) == FRAMES and new != reference


@pytest.mark.video
def test_unchanged_resume_renders_nothing_and_fresh_renders_everything(board, tmp_path,
                                                                      monkeypatch, calls,
                                                                      reference):
    out = tmp_path / "out.mp4"
    _interrupted(board, out, monkeypatch, "--manifest")
    rendered, _ = calls
    rendered.clear()
    assert main(["render", str(board), "-o", str(out), "--workers", "1", *CHUNK,
                 "--manifest", "-q"]) == 0
    assert rendered == []
    assert manifest(out) == reference

    _interrupted(board, out, monkeypatch, "--manifest")
    rendered.clear()
    assert main(["render", str(board), "-o", str(out), "--workers", "1", *CHUNK,
                 "--manifest", "--fresh", "-q"]) == 0
    assert sorted(rendered) == list(range(CHUNKS))
    assert manifest(out) == reference
    assert work_folders(tmp_path, "out.mp4") == []


@pytest.mark.video
def test_a_manifest_after_a_render_without_one_renders_the_unhashed_chunks_again(
        board, tmp_path, monkeypatch, calls, reference):
    # Without --manifest no frame is hashed (2 ms a 720p frame); the digest files say
    # so, and a resume that must write a manifest renders those chunks again.
    out = tmp_path / "out.mp4"
    work = _interrupted(board, out, monkeypatch)
    assert set((work / "chunk-0000.sha256").read_text().split()) == {farm.NO_DIGEST}
    rendered, _ = calls
    rendered.clear()
    assert main(["render", str(board), "-o", str(out), "--workers", "1", *CHUNK,
                 "--manifest", "-q"]) == 0
    assert sorted(rendered) == list(range(CHUNKS))
    assert manifest(out) == reference


@pytest.mark.video
def test_a_resume_without_a_manifest_keeps_every_finished_chunk(board, tmp_path, monkeypatch,
                                                                calls):
    out = tmp_path / "out.mp4"
    _interrupted(board, out, monkeypatch)
    rendered, _ = calls
    rendered.clear()
    assert main(["render", str(board), "-o", str(out), "--workers", "1", *CHUNK, "-q"]) == 0
    assert rendered == []
    assert count_frames(out) == FRAMES
    assert not farm.manifest_path(out).exists()


@pytest.mark.video
def test_a_render_in_this_process_runs_one_encoder_for_all_its_chunks(board, tmp_path,
                                                                     monkeypatch, reference):
    from animator.output import video

    started = []
    real_start = video.VideoWriter._start

    def start(self):
        started.append(self.path.name)
        return real_start(self)

    monkeypatch.setattr(video.VideoWriter, "_start", start)
    out = tmp_path / "one.mp4"
    assert main(["render", str(board), "-o", str(out), "--workers", "1", *CHUNK,
                 "--manifest", "-q"]) == 0
    assert len(started) == 1  # not one per chunk: the encoder never waits for a new one
    assert manifest(out) == reference


@pytest.mark.video
def test_missing_chunks_between_finished_ones_are_rendered_in_runs(board, tmp_path,
                                                                   monkeypatch, calls,
                                                                   reference):
    out = tmp_path / "out.mp4"
    work = _interrupted(board, out, monkeypatch, "--manifest")
    for i in (2, 3, 6):
        (work / f"chunk-{i:04d}.mp4").unlink()
    rendered, _ = calls
    rendered.clear()
    assert main(["render", str(board), "-o", str(out), "--workers", "1", *CHUNK,
                 "--manifest", "-q"]) == 0
    assert rendered == [2, 3, 6]
    assert manifest(out) == reference
    assert count_frames(out) == FRAMES


@pytest.fixture
def timeline(board):
    return animator.timeline(animator.load(board))


@pytest.fixture
def source(timeline):
    """The timeline's frames, as api.render_video hands them to the farm."""
    from animator.api import TimelineFrames

    return TimelineFrames(timeline)


@pytest.mark.video
def test_the_frame_count_read_from_a_segment_is_the_decoded_count(timeline, source, tmp_path):
    encoding = farm.Encoding(size=(64, 48), fps=timeline.fps, quality="good")
    segment = tmp_path / "seg.mp4"
    farm.render_segment(source, farm.Chunk(0, 3, 10), encoding, segment)
    assert farm._mp4_frame_count(segment) == count_frames(segment) == 7


@pytest.mark.video
def test_two_local_workers_equal_one(board, tmp_path, reference):
    out = tmp_path / "two.mp4"
    assert main(["render", str(board), "-o", str(out), "--workers", "2", *CHUNK,
                 "--manifest", "-q"]) == 0
    assert manifest(out) == reference
    assert count_frames(out) == FRAMES


@pytest.mark.video
def test_segments_that_disagree_are_not_joined(timeline, source, tmp_path):
    small = farm.Encoding(size=(64, 48), fps=timeline.fps, quality="good")
    other = farm.Encoding(size=(64, 48), fps=timeline.fps * 2, quality="good")
    a, b = tmp_path / "a.mp4", tmp_path / "b.mp4"
    farm.render_segment(source, farm.Chunk(0, 0, 3), small, a)
    farm.render_segment(source, farm.Chunk(1, 3, 6), other, b)
    with pytest.raises(ExternalFailure, match="cannot be joined"):
        farm.join_segments([a, b], tmp_path / "joined.mp4", 6)
    assert not (tmp_path / "joined.mp4").exists()


# -- Dask ---------------------------------------------------------------------------------

def _cluster():
    distributed = pytest.importorskip("distributed")
    return distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                    dashboard_address=None)


@pytest.mark.video
def test_a_local_cluster_of_two_workers_equals_the_local_render(board, tmp_path, reference):
    with _cluster() as cluster:
        out = tmp_path / "dask.mp4"
        assert main(["render", str(board), "-o", str(out), "--scheduler",
                     cluster.scheduler_address, *CHUNK, "--manifest", "-q"]) == 0
    assert manifest(out) == reference
    assert count_frames(out) == FRAMES
    assert work_folders(tmp_path, "dask.mp4") == []


@pytest.mark.video
def test_a_worker_dying_midway_still_yields_the_complete_identical_video(
        board, tmp_path, reference, monkeypatch):
    marker = tmp_path / "died"
    # Read by the worker processes: the first attempt of chunk 2 kills its worker.
    monkeypatch.setenv(farm._DIE_HOOK, f"2:{marker}")
    with _cluster() as cluster:
        out = tmp_path / "dask.mp4"
        assert main(["render", str(board), "-o", str(out), "--scheduler",
                     cluster.scheduler_address, *CHUNK, "--manifest", "-q"]) == 0
    assert marker.exists()  # a worker did die
    assert manifest(out) == reference
    assert count_frames(out) == FRAMES


TETRA = """\
v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
f 1 3 2
f 1 2 4
f 1 4 3
f 2 3 4
"""


def test_the_render_key_covers_mesh_file_bytes_quality_and_the_plan(tmp_path):
    from animator.api import render_identity

    board = tmp_path / "m.yaml"
    board.write_text(BOARD.replace("{icosphere: {subdivisions: 1}}", "{file: tetra.obj}"))
    mesh = tmp_path / "tetra.obj"
    mesh.write_text(TETRA)

    def key(quality="good", chunk=4):
        sb = animator.load(board)
        encoding = farm.Encoding(size=(64, 48), fps=sb.output.fps, quality=quality)
        return farm.render_key(render_identity(sb), encoding,
                               farm.plan_chunks(range(FRAMES), chunk))

    first = key()
    assert key() == first  # the same inputs, the same work folder
    mesh.write_text("# the same shape, other bytes\n" + TETRA)
    assert key() != first
    assert len({key(), key("best"), key(chunk=5)}) == 3
    assert farm.work_folder(tmp_path / "o.mp4", first).name == f".o.mp4.chunks-{first[:16]}"


@pytest.mark.video
def test_a_part_of_the_storyboard_is_chunked_by_its_own_frame_numbers(board, tmp_path,
                                                                       reference):
    assert main(["render", str(board), "-o", "part.mp4", "--frames", "5:14", *CHUNK,
                 "--workers", "1", "--manifest", "-q"]) == 0
    assert manifest(tmp_path / "part.mp4") == reference[5:14]
    assert count_frames(tmp_path / "part.mp4") == 9


@pytest.mark.video
def test_a_local_worker_dying_keeps_the_finished_segments_for_the_next_run(
        board, tmp_path, reference, monkeypatch, capsys):
    monkeypatch.setenv(farm._DIE_HOOK, f"3:{tmp_path / 'died'}")  # read by the workers
    out = tmp_path / "out.mp4"
    args = ["render", str(board), "-o", str(out), "--workers", "2", *CHUNK, "--manifest", "-q"]
    assert main(args) == 3
    assert "run the same command again to resume" in capsys.readouterr().err
    assert not out.exists() and len(work_folders(tmp_path, "out.mp4")) == 1
    assert main(args) == 0
    assert manifest(out) == reference
