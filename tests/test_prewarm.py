"""The first run's helper (animator/render/prewarm.py): it compiles the strip pass for
the argument types the real frame calls it with, and never gets in the way."""
from __future__ import annotations

import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import animator
from animator.render import prewarm, prewarm_helper, row_shader, shading, strips

BOARDS = Path(__file__).resolve().parents[1] / "storyboards"


@pytest.mark.parametrize("name, at", [("lecture", 1), ("shadows", 1), ("textures", 2),
                                      ("stagger", 1), ("orbit", 0)])
def test_the_reduced_frame_calls_the_strip_pass_with_the_same_types(name, at, strip_call):
    state = animator.timeline(animator.load(BOARDS / f"{name}.yaml")).at(Fraction(at))
    tiny = prewarm_helper._tiny(state)
    assert tiny.size == (16, 16)
    assert all(len(o.faces) <= 1 and len(o.vertices) <= 3 for o in tiny.objects)
    full = strip_call(state)
    small = strip_call(tiny)
    assert prewarm.signature(small) == prewarm.signature(full)
    # and the same under the other ways a frame is drawn: buffers kept, linear rows
    channels = 4 if state.transparent else 3
    for kw in ({"export": True},
               {"linear": np.zeros((state.size[1], state.size[0], channels))}):
        tkw = dict(kw)
        if "linear" in kw:  # as the helper makes it
            tkw["linear"] = np.zeros((16, 16, channels))
        assert prewarm.signature(strip_call(tiny, **tkw)) == \
            prewarm.signature(strip_call(state, **kw))


class _NotCompiled:
    """A stand-in for strips.draw_strips not compiled in this process."""
    signatures: list = []


@pytest.fixture
def launches(monkeypatch):
    """The helpers prewarm launches, recorded instead of started (each a process that
    has ended at once), with the strip pass compiled nowhere, on two cores, prewarm on
    and this process's first frame still to come."""
    started = []

    class Proc:
        def poll(self):
            return 0

    monkeypatch.setattr(prewarm.subprocess, "Popen",
                        lambda *a, **k: started.append(a) or Proc())
    monkeypatch.setattr(strips, "draw_strips", _NotCompiled())
    monkeypatch.setattr(prewarm, "usable_cores", lambda: 2)
    monkeypatch.delenv("ANIMATOR_PREWARM", raising=False)
    monkeypatch.setattr(prewarm, "_started", False)
    monkeypatch.setattr(prewarm, "_pending", None)
    return started


@pytest.mark.parametrize("cached, env, helper, row_cached", [
    (True, {}, False, False), (False, {"ANIMATOR_PREWARM": "0"}, False, False),
    (False, {}, True, False), (False, {}, True, True)])
def test_a_helper_only_when_the_strip_pass_is_not_cached_and_not_turned_off(
        cached, env, helper, row_cached, monkeypatch, launches):
    started = launches
    monkeypatch.setattr(prewarm, "_has_cache", lambda dispatcher: row_cached
                        if dispatcher is shading.shade_row else cached)
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    state = animator.timeline(animator.load(BOARDS / "orbit.yaml")).at(Fraction(0))
    prewarm.start(state, False, None, False)
    assert (prewarm._helper is not None) == helper
    assert len(started) == (1 if helper else 0)
    if helper:  # a row shader cached here is claimed at once: the helper leaves it
        assert prewarm._row_mine == row_cached
        assert prewarm.claim(prewarm._helper[1], prewarm.ROW_SHADER) == (not row_cached)
    prewarm._stop()
    assert prewarm._helper is None


@pytest.mark.parametrize("shader_missing, strips_missing, helper", [
    (True, True, True), (True, False, False), (False, True, False)])
def test_a_new_kind_gets_the_helper_late_when_neither_kernel_is_cached(
        shader_missing, strips_missing, helper, monkeypatch, launches):
    """The strip pass has a cache (start launches nothing), but not for this frame's
    kind: at the strip pass's call the helper is launched after all, when the row
    shader also has to be compiled (this process takes that, the helper the strip
    pass); when only one of the two must be compiled, this process does it alone."""
    started = launches
    monkeypatch.setattr(prewarm, "_has_cache", lambda dispatcher: True)
    monkeypatch.setattr(prewarm, "_missing", lambda dispatcher, sig: (
        shader_missing if dispatcher is shading.shade_row else strips_missing))
    monkeypatch.setattr(prewarm, "SIGNATURE_WAIT", 0.5)
    state = animator.timeline(animator.load(BOARDS / "orbit.yaml")).at(Fraction(0))
    prewarm.start(state, False, None, False)
    assert prewarm._helper is None and prewarm._pending is not None
    shader = _Shader()
    prewarm.wait((shader,))
    assert len(started) == (1 if helper else 0)
    assert prewarm._pending is None  # asked once, on the first frame
    # launched late, this process took the row shader at once and compiled it
    assert shader.compiled == (1 if helper else 0)
    assert prewarm._helper is None  # ended with the call (no types came)
    prewarm.wait((shader,))
    assert len(started) == (1 if helper else 0)


def test_a_late_helpers_kernels_join_this_process_cache(tmp_path):
    """_take_kernel where this process's cache holds the kernel already (another kind):
    the helper's versions are added to it, the ones it had kept, and both load."""
    import os
    import textwrap

    (tmp_path / "kernels.py").write_text(textwrap.dedent("""
        from numba import njit

        @njit(cache=True)
        def plus(x):
            return x + 1
        """))
    root = Path(__file__).resolve().parents[1]

    def run(code: str, cache: Path) -> str:
        env = dict(os.environ, NUMBA_CACHE_DIR=str(cache),
                   PYTHONPATH=os.pathsep.join([str(tmp_path), str(root)]))
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        return done.stdout.strip()

    theirs = Path(run("from kernels import plus; plus(1.5); print(plus._cache._cache_path)",
                      tmp_path / "theirs"))
    run("from kernels import plus; plus(1)", tmp_path / "mine")
    run("from pathlib import Path; from kernels import plus; "
        "from animator.render import prewarm; "
        f"prewarm._take_kernel(plus, Path({str(theirs)!r}))", tmp_path / "mine")
    out = run("from kernels import plus; print(len(plus._cache._cache_file._load_index()), "
              "plus(1), plus(1.5), sorted(map(str, plus.stats.cache_hits)), "
              "len(plus.stats.cache_misses), sep='|')", tmp_path / "mine")
    assert out.split("|") == ["2", "2", "2.5", "['(float64,)', '(int64,)']", "0"], out


class _Shader(row_shader.RowShader):
    """A row shader that counts its compiles instead of compiling."""

    def __init__(self):
        super().__init__(row_shader.types.none(row_shader.types.int64))
        self.compiled = 0

    def compile(self):
        self.compiled += 1


def _finished_helper(work: Path, args: tuple, *, row: bool) -> subprocess.Popen:
    """A helper that has ended well: its types written, and (row) the row shader's
    cache path, as if it had compiled it."""
    (work / "signature").write_text(prewarm.signature(args))
    (work / "cache_path").write_text(str(work / "theirs"))
    if row:
        (work / "row_cache_path").write_text(str(work / "theirs"))
    return subprocess.Popen([sys.executable, "-c", "pass"])


@pytest.mark.parametrize("mine_at_launch, helper_claimed, compiles, takes_row", [
    (False, False, 1, False),  # this process is free first: it compiles the row shader
    (False, True, 0, True),  # the helper began on it: its cache files are taken
    (True, False, 1, False),  # cached here: claimed at the launch, loaded here
])
def test_the_row_shader_is_compiled_by_one_process_and_taken_by_this_one(
        mine_at_launch, helper_claimed, compiles, takes_row, tmp_path, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    if mine_at_launch or helper_claimed:
        assert prewarm.claim(work, prewarm.ROW_SHADER)
    shader = _Shader()
    args = (shader, 1, 2.0)
    proc = _finished_helper(work, args, row=helper_claimed)
    taken = []
    monkeypatch.setattr(prewarm, "_take_kernel", lambda d, theirs: taken.append(d))
    monkeypatch.setattr(prewarm, "_helper", (proc, work))
    monkeypatch.setattr(prewarm, "_row_mine", mine_at_launch)
    prewarm.wait(args)
    assert shader.compiled == compiles
    assert taken == [strips.draw_strips] + ([shading.shade_row] if takes_row else [])
    assert not work.exists() and prewarm._helper is None and not prewarm._row_mine


def test_a_helper_compiling_other_types_is_stopped_and_its_folder_removed(tmp_path,
                                                                          monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    (work / "signature").write_text("(other types)")
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    monkeypatch.setattr(prewarm, "_helper", (proc, work))
    prewarm.wait((1, 2.0, np.zeros(3)))
    assert proc.poll() is not None  # killed, not waited for a minute
    assert not work.exists()
    assert prewarm._helper is None


def test_a_failed_helper_leaves_the_frame_to_this_process(tmp_path, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    proc = subprocess.Popen([sys.executable, "-c", "raise SystemExit(3)"])
    monkeypatch.setattr(prewarm, "_helper", (proc, work))
    prewarm.wait((1,))
    assert proc.returncode == 3
    assert not work.exists()


def run_helper(work: Path, state, *, theirs: str | None = None):
    """The helper as prewarm.start runs it (its frame and environment from
    prewarm.prepare), but on this process's kernel cache, where the strip pass loads
    instead of compiling. `theirs`: the asking module's file, if not this one's."""
    import os
    import pickle

    env = prewarm.prepare(work, state, False, None, False)
    if "NUMBA_CACHE_DIR" in os.environ:
        env["NUMBA_CACHE_DIR"] = os.environ["NUMBA_CACHE_DIR"]
    else:
        del env["NUMBA_CACHE_DIR"]
    if theirs is not None:
        frame_args = pickle.loads((work / "frame.pickle").read_bytes())
        (work / "frame.pickle").write_bytes(pickle.dumps((*frame_args[:-1], theirs)))
    return subprocess.run([sys.executable, "-c", prewarm._HELPER, str(work)], env=env,
                          cwd=work, capture_output=True, text=True, timeout=600)


def test_the_helper_compiles_at_o2_unless_the_user_chose_a_level(tmp_path, monkeypatch):
    """NUMBA_OPT 2 in the helper's environment (the strip pass compiles faster, its
    frames as fast), a user's own NUMBA_OPT kept; its own cache, no helper of its own."""
    state = animator.timeline(animator.load(BOARDS / "lecture.yaml")).at(Fraction(1))
    monkeypatch.delenv("NUMBA_OPT", raising=False)
    env = prewarm.prepare(tmp_path, state, False, None, False)
    assert env["NUMBA_OPT"] == "2" and env["ANIMATOR_PREWARM"] == "0"
    assert env["NUMBA_CACHE_DIR"] == str(tmp_path / "cache")
    monkeypatch.setenv("NUMBA_OPT", "3")
    assert prewarm.prepare(tmp_path, state, False, None, False)["NUMBA_OPT"] == "3"


@pytest.mark.parametrize("name, at", [("lecture", 1), ("shadows", 1), ("textures", 2)])
def test_the_helper_draws_the_reduced_frame_and_names_its_types(name, at, tmp_path,
                                                                strip_call):
    """Its set-up runs as plain Python, it writes the types the real frame's call has,
    and where its cache of the strip pass is."""
    state = animator.timeline(animator.load(BOARDS / f"{name}.yaml")).at(Fraction(at))
    done = run_helper(tmp_path, state)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "signature").read_text() == \
        prewarm.signature(strip_call(state))
    assert (tmp_path / "cache_path").read_text() == str(strips.draw_strips._cache._cache_path)
    # the row shader unclaimed, the helper took it when done with the strip pass
    assert (tmp_path / "row_cache_path").read_text() == \
        str(shading.shade_row._cache._cache_path)
    assert not prewarm.claim(tmp_path, prewarm.ROW_SHADER)


def test_the_helper_leaves_a_claimed_row_shader_alone(tmp_path):
    state = animator.timeline(animator.load(BOARDS / "orbit.yaml")).at(Fraction(0))
    assert prewarm.claim(tmp_path, prewarm.ROW_SHADER)  # as this process does first
    assert not prewarm.claim(tmp_path, prewarm.ROW_SHADER)  # and only once
    done = run_helper(tmp_path, state)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "cache_path").exists()
    assert not (tmp_path / "row_cache_path").exists()


def test_a_helper_importing_another_copy_of_animator_gives_up_at_once(tmp_path):
    state = animator.timeline(animator.load(BOARDS / "orbit.yaml")).at(Fraction(0))
    done = run_helper(tmp_path, state, theirs="/elsewhere/animator/render/prewarm.py")
    assert done.returncode == 4
    assert not (tmp_path / "signature").exists()


def test_a_helper_that_never_says_its_types_is_not_waited_for(tmp_path, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    monkeypatch.setattr(prewarm, "_helper", (proc, work))
    monkeypatch.setattr(prewarm, "SIGNATURE_WAIT", 0.5)
    prewarm.wait((1,))
    assert proc.poll() is not None
    assert not work.exists()


def test_a_helper_launched_early_gets_its_frame_at_the_first_frame(monkeypatch, launches):
    """`animator still` and `render` launch the helper before the storyboard loads
    (prewarm.early): it waits, and the first frame writes what it compiles for."""
    started = launches
    monkeypatch.setattr(prewarm, "_has_cache", lambda dispatcher: False)
    prewarm.early()
    assert len(started) == 1 and prewarm._waiting
    work = prewarm._helper[1]
    assert not (work / "frame.pickle").exists()
    prewarm.early()  # once
    assert len(started) == 1
    state = animator.timeline(animator.load(BOARDS / "orbit.yaml")).at(Fraction(0))
    prewarm.start(state, False, None, False)
    assert len(started) == 1  # no second helper: the early one has its frame
    assert (work / "frame.pickle").exists() and not prewarm._waiting
    assert prewarm.claim(work, prewarm.ROW_SHADER)  # left to whoever is free first
    prewarm._stop()
    assert not work.exists()


def test_no_early_helper_where_the_strip_pass_is_cached(monkeypatch, launches):
    started = launches
    monkeypatch.setattr(prewarm, "_has_cache", lambda dispatcher: True)
    prewarm.early()
    assert started == [] and prewarm._helper is None


def test_an_early_helper_whose_frame_never_came_is_stopped_not_waited_for(monkeypatch,
                                                                           tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    monkeypatch.setattr(prewarm, "_helper", (proc, work))
    monkeypatch.setattr(prewarm, "_waiting", True)
    prewarm.wait((1,))
    assert proc.poll() is not None  # killed at once, not after SIGNATURE_WAIT
    assert not work.exists() and prewarm._helper is None and not prewarm._waiting


def test_the_helper_waits_for_its_frame_and_gives_up_when_its_parent_is_gone(
        tmp_path, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    parents = iter([100, 100, 100, 1])  # launched by 100, which then ends
    monkeypatch.setattr(prewarm_helper.os, "getppid", lambda: next(parents))
    monkeypatch.setattr(prewarm_helper.time, "sleep", lambda s: None)
    assert prewarm_helper._frame_written(work) is False
    (work / "frame.pickle").write_bytes(b"")
    assert prewarm_helper._frame_written(work) is True


def test_a_helper_started_before_its_frame_compiles_for_it(tmp_path, strip_call):
    """The real helper, started on an empty folder as prewarm.early starts it, then
    given the frame: it writes the frame's types and where its strip pass is."""
    import os

    state = animator.timeline(animator.load(BOARDS / "orbit.yaml")).at(Fraction(0))
    env = prewarm.environment(tmp_path)
    if "NUMBA_CACHE_DIR" in os.environ:  # this process's cache: the strip pass loads
        env["NUMBA_CACHE_DIR"] = os.environ["NUMBA_CACHE_DIR"]
    else:
        del env["NUMBA_CACHE_DIR"]
    proc = subprocess.Popen([sys.executable, "-c", prewarm._HELPER, str(tmp_path)], env=env,
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        assert proc.poll() is None  # waiting
        prewarm.write_frame(tmp_path, state, False, None, False)
        out, err = proc.communicate(timeout=600)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert (tmp_path / "signature").read_text() == prewarm.signature(strip_call(state))


def _run_with(main_body: str) -> subprocess.CompletedProcess:
    """prewarm_helper.run in a fresh Python, its `main` replaced by `main_body`."""
    code = ("import threading, animator.render.prewarm_helper as h\n"
            f"def main(folder):\n    {main_body}\n"
            "h.main = main\n"
            "threading.Thread(target=threading.Event().wait, daemon=False).start()\n"
            "h.run('unused')\n")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)


def test_the_helper_ends_at_once_with_mains_exit_code():
    # a thread that would keep Python's own exit waiting forever: run leaves regardless,
    # with what main returned, its output flushed
    done = _run_with("print('said'); return 3")
    assert done.returncode == 3
    assert done.stdout == "said\n"


def test_a_helper_whose_main_fails_says_why_and_exits_1():
    done = _run_with("raise RuntimeError('no frame')")
    assert done.returncode == 1
    assert "RuntimeError: no frame" in done.stderr
