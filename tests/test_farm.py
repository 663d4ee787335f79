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
def test_a_render_in_this_process_encodes_each_chunk_with_an_encoder_of_its_own(
        board, tmp_path, monkeypatch, reference):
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
    # a fresh encoder per chunk, so a segment's bytes depend on its chunk alone
    assert started == [f"chunk-{i:04d}.mp4" for i in range(CHUNKS)]
    assert manifest(out) == reference


@pytest.mark.video
def test_each_segment_is_probed_as_it_is_finished_not_at_the_join(board, tmp_path,
                                                                    monkeypatch):
    # the join compares the segments' stream parameters: those of the segments this
    # process finished were taken as each was finished (while the next chunk drew)
    probed, joining = [], []
    real_probe, real_join = farm.stream_parameters, farm.join_segments
    monkeypatch.setattr(farm, "stream_parameters",
                        lambda path: probed.append((Path(path).name, bool(joining)))
                        or real_probe(path))
    monkeypatch.setattr(farm, "join_segments",
                        lambda *a, **k: joining.append(1) or real_join(*a, **k))
    out = tmp_path / "out.mp4"
    assert main(["render", str(board), "-o", str(out), "--workers", "1", *CHUNK, "-q"]) == 0
    assert sorted(probed) == [(f"chunk-{i:04d}.mp4", False) for i in range(CHUNKS)]
    assert count_frames(out) == FRAMES


def test_a_kept_probe_is_used_only_for_the_very_file_it_was_made_of(tmp_path, monkeypatch):
    segment = tmp_path / "chunk-0000.mp4"
    segment.write_bytes(b"x" * 10)
    monkeypatch.setattr(farm, "stream_parameters", lambda path: {"probed": "now"})
    monkeypatch.setattr(farm, "_probed", {})
    farm._probed[str(segment)] = (farm._stamp(segment), {"probed": "when finished"})
    assert farm._segment_parameters(segment) == {"probed": "when finished"}
    assert farm._segment_parameters(segment) == {"probed": "now"}  # taken once
    farm._probed[str(segment)] = (farm._stamp(segment), {"probed": "when finished"})
    segment.write_bytes(b"y" * 12)  # written again since: probed again
    assert farm._segment_parameters(segment) == {"probed": "now"}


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
    from animator.output.video import mp4_frame_count

    assert mp4_frame_count(segment) == count_frames(segment) == 7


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


@pytest.mark.video
def test_the_join_reads_every_frame_back_and_a_file_cut_short_reads_fewer(timeline, source,
                                                                         tmp_path):
    from animator.output.video import read_frames

    small = farm.Encoding(size=(64, 48), fps=timeline.fps, quality="good")
    a, b = tmp_path / "a.mp4", tmp_path / "b.mp4"
    farm.render_segment(source, farm.Chunk(0, 0, 3), small, a)
    farm.render_segment(source, farm.Chunk(1, 3, 6), small, b)
    joined = tmp_path / "joined.mp4"
    farm.join_segments([a, b], joined, 6)
    assert read_frames(joined) == count_frames(joined) == 6
    # the joined file's index is at its front (faststart): cut in the middle of its
    # frame data, the index still names six frames, and fewer are read back
    data = joined.read_bytes()
    at = data.index(b"mdat")
    cut = tmp_path / "cut.mp4"
    cut.write_bytes(data[:at + (len(data) - at) // 2])
    assert read_frames(cut) < 6


@pytest.mark.video
def test_a_joined_file_short_of_frames_is_not_saved(timeline, source, tmp_path, monkeypatch):
    from animator.output import video

    small = farm.Encoding(size=(64, 48), fps=timeline.fps, quality="good")
    a, b = tmp_path / "a.mp4", tmp_path / "b.mp4"
    farm.render_segment(source, farm.Chunk(0, 0, 3), small, a)
    farm.render_segment(source, farm.Chunk(1, 3, 6), small, b)
    out = tmp_path / "joined.mp4"
    out.write_bytes(b"the previous render")
    monkeypatch.setattr(video, "read_frames", lambda path: 5)
    with pytest.raises(ExternalFailure, match=r"joined .* holds 5 frames, not 6"):
        farm.join_segments([a, b], out, 6)
    assert out.read_bytes() == b"the previous render"
    assert not video._partial_path(out).exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


# -- Dask ---------------------------------------------------------------------------------

def _cluster(workers: int = 2):
    distributed = pytest.importorskip("distributed")
    return distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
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
    # One worker: the one that dies holds the frame source, which the cluster must then
    # make again on the worker its nanny starts in its place.
    with _cluster(workers=1) as cluster:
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


# -- what a fuzz campaign found (issue 19) -----------------------------------------------

def sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def _command(board, out, *extra) -> list[str]:
    return [sys.executable, "-m", "animator", "render", str(board), "-o", str(out), *CHUNK,
            "-q", *extra]


def _env(**extra) -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT), **extra}


def _wait_for(condition, proc, what: str, limit: float = 180) -> None:
    deadline = time.monotonic() + limit  # a first run may compile the kernels
    while not condition():
        assert proc.poll() is None, f"the render ended before {what}"
        assert time.monotonic() < deadline, f"no {what} in {limit} s"
        time.sleep(0.01)


def _segments(folder: Path, name: str) -> list[Path]:
    return sorted(folder.glob(f".{name}.chunks-*/chunk-*.mp4"))


def _children() -> dict[int, list[int]]:
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            children.setdefault(int(stat.rsplit(")", 1)[1].split()[1]), []).append(int(entry))
    return children


def descendants(pid: int) -> set[int]:
    """Every process below `pid` now (its workers, their encoders, ...)."""
    children, found, todo = _children(), set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.add(child)
            todo.append(child)
    return found


def running(pids: set[int]) -> set[int]:
    """Those of `pids` still running (not gone, not a zombie waiting to be reaped)."""
    alive = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            alive.add(pid)
    return alive


def _all_gone(pids: set[int], limit: float = 15) -> set[int]:
    deadline = time.monotonic() + limit
    while running(pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    return running(pids)


def _workers_of(pid: int) -> list[int]:
    found = []
    for child in _children().get(pid, []):
        try:
            line = Path(f"/proc/{child}/cmdline").read_bytes()
        except OSError:
            continue
        if b"spawn_main" in line:
            found.append(child)
    return found


def _sigint_held_or_ignored(pid: int) -> bool | None:
    """Whether process `pid` has SIGINT blocked or ignored (None: it has gone)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    masks = {line.split(":")[0]: int(line.split(":")[1], 16) for line in status.splitlines()
             if line.startswith(("SigBlk:", "SigIgn:"))}
    bit = 1 << (signal.SIGINT - 1)
    return bool((masks["SigBlk"] | masks["SigIgn"]) & bit)


@pytest.fixture
def uninterrupted(board, tmp_path):
    """The MP4 of an uninterrupted render in this process, and its sha256."""
    out = tmp_path / "ref.mp4"
    assert main(["render", str(board), "-o", str(out), "--workers", "1", *CHUNK, "-q"]) == 0
    return sha256(out)


@pytest.mark.video
def test_a_resumed_render_is_byte_identical_whatever_the_interruption_and_the_workers(
        board, tmp_path, uninterrupted, monkeypatch):
    found = {}
    # killed (SIGKILL) in this process's render after its first segment, resumed here
    out = tmp_path / "killed.mp4"
    proc = subprocess.Popen(_command(board, out, "--workers", "1"), cwd=tmp_path,
                            env=_env(**{farm._PAUSE_HOOK: "0.3"}))
    try:
        _wait_for(lambda: _segments(tmp_path, out.name), proc, "a first segment")
        time.sleep(0.4)
    finally:
        proc.kill()
        proc.wait()
    kept = len(_segments(tmp_path, out.name))
    assert 1 <= kept < CHUNKS
    assert main(["render", str(board), "-o", str(out), *CHUNK, "-q"]) == 0
    found["killed, resumed here"] = sha256(out)
    # a worker of two dying at chunk 3, resumed on two workers
    out = tmp_path / "died.mp4"
    monkeypatch.setenv(farm._DIE_HOOK, f"3:{tmp_path / 'died'}")
    assert main(["render", str(board), "-o", str(out), "--workers", "2", *CHUNK, "-q"]) == 3
    monkeypatch.delenv(farm._DIE_HOOK)
    assert main(["render", str(board), "-o", str(out), "--workers", "2", *CHUNK, "-q"]) == 0
    found["a worker died, resumed on 2"] = sha256(out)
    # every segment rendered, the join interrupted, a third of them removed, resumed here
    out = tmp_path / "parts.mp4"
    work = _interrupted(board, out, monkeypatch)
    for i in (0, 4, 7):
        (work / f"chunk-{i:04d}.mp4").unlink()
    assert main(["render", str(board), "-o", str(out), *CHUNK, "-q"]) == 0
    found["segments removed, resumed here"] = sha256(out)
    # on two workers from the start
    out = tmp_path / "two.mp4"
    assert main(["render", str(board), "-o", str(out), "--workers", "2", *CHUNK, "-q"]) == 0
    found["2 workers"] = sha256(out)
    assert found == {what: uninterrupted for what in found}


@pytest.mark.video
@pytest.mark.parametrize("when, how", [("starting", "Ctrl-C"), ("rendering", "Ctrl-C"),
                                       ("rendering", "SIGTERM")])
def test_stopping_a_render_on_workers_stops_every_process_it_started(board, tmp_path, when,
                                                                     how):
    out = tmp_path / "out.mp4"
    proc = subprocess.Popen(_command(board, out, "--workers", "2"), cwd=tmp_path,
                            env=_env(**{farm._PAUSE_HOOK: "0.5"}), start_new_session=True,
                            stderr=subprocess.PIPE, text=True)
    try:
        if when == "starting":  # the first worker is on its way up
            _wait_for(lambda: _workers_of(proc.pid), proc, "a worker", limit=60)
            worker = _workers_of(proc.pid)[0]
            for _ in range(20):  # from its start on, a Ctrl-C can never reach it
                assert _sigint_held_or_ignored(worker) in (True, None)
                time.sleep(0.01)
        else:
            _wait_for(lambda: _segments(tmp_path, out.name), proc, "a first segment")
        below = descendants(proc.pid)
        if how == "Ctrl-C":  # as a terminal sends it: to the whole process group
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130
    said = "stopped (SIGTERM)" if how == "SIGTERM" else "interrupted"
    assert err == (f"animator: {said}; earlier output left as it was; a render to MP4 keeps "
                   "the chunks it finished, and the same command resumes from them (--fresh "
                   "starts over)\n")
    assert _all_gone(below) == set()
    assert not out.exists()
    assert not list(tmp_path.glob(".out.mp4.chunks-*/.*partial-*"))


@pytest.mark.video
def test_workers_die_with_a_killed_render(board, tmp_path):
    out = tmp_path / "out.mp4"
    proc = subprocess.Popen(_command(board, out, "--workers", "2"), cwd=tmp_path,
                            env=_env(**{farm._PAUSE_HOOK: "0.5"}), start_new_session=True)
    try:
        _wait_for(lambda: _segments(tmp_path, out.name), proc, "a first segment")
        below = descendants(proc.pid)
        assert len(_workers_of(proc.pid)) == 2
        proc.kill()  # no time to stop anything
        proc.wait()
        assert _all_gone(below) == set()
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.mark.video
def test_a_worker_killed_midway_ends_the_render_with_exit_3_and_nothing_left_running(
        board, tmp_path, uninterrupted):
    out = tmp_path / "out.mp4"
    proc = subprocess.Popen(_command(board, out, "--workers", "2"), cwd=tmp_path,
                            env=_env(**{farm._PAUSE_HOOK: "0.5"}), start_new_session=True,
                            stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(lambda: len(_segments(tmp_path, out.name)) >= 2, proc, "two segments")
        below = descendants(proc.pid)
        os.kill(_workers_of(proc.pid)[0], signal.SIGKILL)
        _, err = proc.communicate(timeout=60)  # it hung here before
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 3
    assert err == ("animator: a worker process died; the segments finished so far are kept: "
                   "run the same command again to resume\n")
    assert _all_gone(below) == set()
    assert main(["render", str(board), "-o", str(out), "--workers", "2", *CHUNK, "-q"]) == 0
    assert sha256(out) == uninterrupted


@pytest.mark.video
def test_a_second_render_of_the_same_output_stops_at_once_naming_the_first(board, tmp_path,
                                                                           calls, capsys):
    import socket

    out = tmp_path / "out.mp4"
    first = subprocess.Popen(_command(board, out, "--workers", "1"), cwd=tmp_path,
                             env=_env(**{farm._PAUSE_HOOK: "0.5"}))
    try:
        _wait_for(lambda: list(tmp_path.glob(".out.mp4.chunks-*/plan.json")), first,
                  "a work folder")
        [work] = work_folders(tmp_path, "out.mp4")
        rendered, _ = calls
        assert main(["render", str(board), "-o", str(out), "--workers", "1", *CHUNK, "-q"]) == 3
        assert rendered == []  # not a frame
        assert capsys.readouterr().err == (
            f"animator: another render is writing {out} (process {first.pid} on "
            f"{socket.gethostname()} holds {work / 'lock'}); let it finish or stop it, then "
            "run this again\n")
        assert first.wait(timeout=120) == 0  # the first one was not disturbed
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    assert count_frames(out) == FRAMES


def _reaped() -> int:
    proc = subprocess.Popen(["true"])
    proc.wait()
    return proc.pid


@pytest.mark.video
@pytest.mark.parametrize("flock", [True, False])
def test_a_lock_left_by_a_dead_render_is_taken_over(board, tmp_path, monkeypatch, flock):
    import json
    import socket

    out = tmp_path / "out.mp4"
    work = _interrupted(board, out, monkeypatch)
    (work / "lock").write_text(json.dumps({"pid": _reaped(), "host": socket.gethostname()}))
    if not flock:  # a file system without flock: the pid inside decides
        import fcntl

        def no_flock(*args):
            raise OSError(37, "No locks available")

        monkeypatch.setattr(fcntl, "flock", no_flock)
    assert main(["render", str(board), "-o", str(out), *CHUNK, "-q"]) == 0
    assert count_frames(out) == FRAMES


def test_without_flock_a_lock_of_a_live_process_on_this_host_holds(tmp_path, monkeypatch):
    import fcntl
    import json
    import socket

    def no_flock(*args):
        raise OSError(37, "No locks available")

    monkeypatch.setattr(fcntl, "flock", no_flock)
    sleeper = subprocess.Popen(["sleep", "30"])
    try:
        (tmp_path / "lock").write_text(json.dumps({"pid": sleeper.pid,
                                                   "host": socket.gethostname()}))
        with pytest.raises(ExternalFailure, match=f"process {sleeper.pid} on"):
            farm._lock(tmp_path, tmp_path / "out.mp4")
    finally:
        sleeper.kill()
        sleeper.wait()
    os.close(farm._lock(tmp_path, tmp_path / "out.mp4"))  # dead now: taken over
    assert json.loads((tmp_path / "lock").read_text())["pid"] == os.getpid()


def test_a_full_disk_leaves_no_work_folder_behind(board, tmp_path, monkeypatch, capsys):
    from animator.output import files

    real = files.atomic_write

    def full(path, write):
        if Path(path).name == "plan.json":
            raise ExternalFailure(f"could not write {path}: No space left on device")
        return real(path, write)

    monkeypatch.setattr(files, "atomic_write", full)
    out = tmp_path / "out.mp4"
    assert main(["render", str(board), "-o", str(out), *CHUNK, "-q"]) == 3
    assert "No space left on device" in capsys.readouterr().err
    assert work_folders(tmp_path, "out.mp4") == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.yaml"]


def test_a_long_output_name_gets_a_work_folder_whose_name_fits():
    out = Path("renders") / ("x" * 251 + ".mp4")
    work = farm.work_folder(out, "0123456789abcdef" * 4)
    assert len(work.name.encode()) == 255 and work.name.endswith(".chunks-0123456789abcdef")
    assert work.parent == out.parent and work.name.startswith(".xxx")
    other = farm.work_folder(Path("renders") / ("x" * 250 + "y.mp4"), "0123456789abcdef" * 4)
    assert other.name != work.name  # the full name's hash tells them apart
