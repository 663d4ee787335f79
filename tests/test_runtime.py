"""Thread settings (animator.runtime) and the strip pass's threads (render.tasks)."""
from __future__ import annotations

import os
import subprocess
import sys
import threading

import numpy as np
import pytest
from numba import njit

from animator.render import tasks

#: In a fresh Python: note GOMP_SPINCOUNT whenever numba's OpenMP layer is imported
#: (libgomp reads the variable once, when it is loaded), then run a parallel kernel.
_SPY = r"""
import importlib.abc, os, sys
seen = []
class Spy(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name == "numba.np.ufunc.omppool":
            seen.append(os.environ.get("GOMP_SPINCOUNT"))
        return None
sys.meta_path.insert(0, Spy())
import numpy as np
from animator.render import pipeline
from animator import runtime
runtime.choose()
import numba
@numba.njit(parallel=True)
def twice(a):
    for i in numba.prange(a.size):
        a[i] *= 2.0
a = np.ones(100)
twice(a)
print(numba.threading_layer(), a.sum(), seen)
"""


def _spy(env_extra: dict[str, str]) -> tuple[str, str, str]:
    """(layer, the kernel's sum, GOMP_SPINCOUNT at each import of the omp layer), the
    layer as animator.runtime chooses it (no NUMBA_THREADING_LAYER: choose() then asks
    whether the omp layer imports, which loads libgomp)."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("GOMP_SPINCOUNT", "NUMBA_THREADING_LAYER")}
    env.update(env_extra)
    done = subprocess.run([sys.executable, "-c", _SPY], env=env, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    layer, total, seen = done.stdout.strip().split(" ", 2)
    if layer != "omp":
        pytest.skip(f"the threading layer here is {layer}, not GNU OpenMP")
    assert float(total) == 200.0
    return layer, total, seen


def test_gnu_openmp_workers_are_asleep_before_libgomp_is_loaded():
    """The strip threads share the cores with OpenMP's workers: their spin count must be
    0 when libgomp reads it, which is when numba's omp layer is first imported (a
    spinning worker made frames 1.3 to 1.9 times slower when the variable came after)."""
    assert _spy({})[2] == "['0']"


def test_a_spin_count_in_the_environment_wins():
    assert _spy({"GOMP_SPINCOUNT": "5000"})[2] == "['5000']"


#: In a fresh Python: choose the thread settings as a frame does, then say whether
#: scipy.linalg got imported, what numba decided about BLAS, and compile and run a
#: kernel that calls BLAS.
_BLAS = r"""
import sys
import numpy as np
from animator import runtime
runtime._load_numba_array_support()
import numba
from numba.np import arraymath
before = "scipy.linalg" in sys.modules
@numba.njit
def dot(a, b):
    return np.dot(a, b)
print(before, arraymath._HAVE_BLAS, dot(np.arange(3.0), np.arange(3.0)),
      "scipy.linalg.cython_blas" in sys.modules)
"""


def test_numbas_array_support_loads_without_scipy_linalg_and_blas_still_works():
    """numba's arraymath asks, on import, whether a BLAS is there by importing
    scipy.linalg (0.15-0.25 s of a first run); runtime answers for it: it must
    not import scipy.linalg, numba must still take BLAS as there, and a kernel calling
    np.dot must then compile against the real module and give the right answer."""
    done = subprocess.run([sys.executable, "-c", _BLAS], capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["False", "True", "5.0", "True"]


#: In a fresh Python: render a storyboard whose kernels are all cached, then print the
#: picture's digest and whether numba loaded its registries (typeddict: only numba's
#: context refresh imports it), its array support (arraymath) or scipy.linalg.
_WARM = r"""
import hashlib, sys
from animator.api import load, render_frame
image = render_frame(load(sys.argv[1]), float(sys.argv[2]))
print(hashlib.sha256(image.tobytes()).hexdigest(), "numba.typed.typeddict" in sys.modules,
      "numba.np.arraymath" in sys.modules, "scipy.linalg" in sys.modules)
"""


def test_cached_kernels_load_without_numbas_registries_and_draw_the_same_picture():
    """A warm process loads every kernel from numba's cache without the refresh that
    imports and registers all numba can compile (0.4-0.6 s of a warm still): a module
    only the refresh imports stays unimported, and so do numba's array support and
    scipy.linalg; the picture is the one this process drew."""
    import hashlib
    from pathlib import Path

    import animator.render  # noqa: F401  (choose(): the light load is installed)
    from animator import runtime
    from animator.api import load, render_frame
    from numba.core import caching

    assert runtime._load_cached_kernels_lightly()
    assert caching.Cache.load_overload._animator_light
    board = Path(__file__).resolve().parents[1] / "storyboards" / "lecture.yaml"
    here = hashlib.sha256(render_frame(load(board), 2.0).tobytes()).hexdigest()
    done = subprocess.run([sys.executable, "-c", _WARM, str(board), "2.0"],
                          capture_output=True, text=True, timeout=600,
                          env={**os.environ, "ANIMATOR_PREWARM": "0"})
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == [here, "False", "False", "False"]


def test_another_numba_cache_loader_is_left_as_it_is(monkeypatch):
    """Where numba's load_overload is not the one the light load was checked against,
    numba keeps its own."""
    from animator import runtime
    from numba.core import caching

    def load_overload(self, sig, target_context):
        target_context.refresh()
        return self._load_overload(sig, target_context)

    monkeypatch.setattr(caching.Cache, "load_overload", load_overload)
    assert not runtime._load_cached_kernels_lightly()
    assert caching.Cache.load_overload is load_overload


@njit(nogil=True)
def _take_all(counter, n, taken, t):
    while True:
        k = tasks.fetch_add(counter)
        if k >= n:
            break
        taken[k] = t


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_every_task_is_taken_once_by_one_of_the_threads(threads):
    n = 5000
    taken = np.full(n, -1, np.int64)
    counter = tasks.new_counter()
    tasks.run_on_threads(_take_all, (counter, n, taken), threads)
    assert (taken >= 0).all() and (taken < threads).all()
    # each call stops at the first number past the end: n + threads numbers were drawn
    assert counter[0] == n + threads


def test_run_on_threads_calls_each_thread_number_once_and_waits_for_all():
    lock = threading.Lock()
    out: list[int] = []

    def kernel(out, t):
        if t != 0:  # the pool's threads finish after this one's
            threading.Event().wait(0.2)
        with lock:
            out.append(t)

    tasks.run_on_threads(kernel, (out,), 3)
    assert sorted(out) == [0, 1, 2]


def test_an_error_on_any_thread_is_raised_after_every_thread_has_ended():
    ended = []

    def kernel(t):
        if t == 1:
            raise ValueError("strip 1 failed")
        threading.Event().wait(0.1)
        ended.append(t)

    with pytest.raises(ValueError, match="strip 1 failed"):
        tasks.run_on_threads(kernel, (), 3)
    assert sorted(ended) == [0, 2]


def test_two_callers_at_once_each_get_every_thread_number():
    # the workers serve one caller at a time; a second caller meanwhile goes to an
    # executor, and neither waits for the other's calls or loses one of its own
    started = threading.Event()
    results: dict[str, list[int]] = {"a": [], "b": []}
    lock = threading.Lock()

    def kernel(name, t):
        if name == "a":
            started.set()
            threading.Event().wait(0.2)  # "a" holds the workers while "b" runs
        with lock:
            results[name].append(t)

    other = threading.Thread(target=tasks.run_on_threads, args=(kernel, ("a",), 3))
    other.start()
    assert started.wait(5)
    tasks.run_on_threads(kernel, ("b",), 3)
    other.join(5)
    assert sorted(results["a"]) == [0, 1, 2]
    assert sorted(results["b"]) == [0, 1, 2]


def test_the_workers_serve_the_next_call_after_an_error():
    def failing(t):
        if t == 2:
            raise RuntimeError("worker 2 failed")

    with pytest.raises(RuntimeError, match="worker 2 failed"):
        tasks.run_on_threads(failing, (), 3)
    n = 2000
    taken = np.full(n, -1, np.int64)
    counter = tasks.new_counter()
    tasks.run_on_threads(_take_all, (counter, n, taken), 3)
    assert (taken >= 0).all() and counter[0] == n + 3


def test_the_error_of_this_thread_comes_first():
    def failing(t):
        raise ValueError(f"call {t}")

    with pytest.raises(ValueError, match="call 0"):
        tasks.run_on_threads(failing, (), 3)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_forked_child_makes_workers_of_its_own():
    out: list[int] = []
    tasks.run_on_threads(lambda out, t: out.append(t), (out,), 2)  # workers made here
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: the parent's workers are not running here
        try:
            seen: list[int] = []
            tasks.run_on_threads(lambda seen, t: seen.append(t), (seen,), 3)
            os.write(write, bytes(sorted(seen)))
        finally:
            os._exit(0)
    os.close(write)
    try:
        got = os.read(read, 16)
    finally:
        os.close(read)
        os.waitpid(pid, 0)
    assert list(got) == [0, 1, 2]


_OPT_LEVEL = "import animator, numba; print(int(numba.config.OPT))"


@pytest.mark.parametrize("given, expected", [(None, 2), ("3", 3), ("1", 1)])
def test_kernels_compile_at_o2_unless_the_environment_chose_a_level(given, expected):
    """numba's LLVM level as a fresh process that imports animator first sees it: -O2
    (the kernels compile faster and draw as fast), a user's own NUMBA_OPT kept."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_OPT"}
    if given is not None:
        env["NUMBA_OPT"] = given
    done = subprocess.run([sys.executable, "-c", _OPT_LEVEL], env=env, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert int(done.stdout) == expected
