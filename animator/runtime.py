"""Thread settings for the renderer's kernels: numba's threading layer and BLAS threads.

Importing this module only sets environment defaults (cheap: it imports no numpy, no
numba), so it is best imported before numpy, as animator/__init__.py may do, for the
BLAS variables to take effect. animator.render calls `choose()` before any parallel
kernel runs. It also lets numba load cached kernels without first loading everything
numba can compile (`_load_cached_kernels_lightly`: 0.4-0.6 s of a warm still), and has
numba's array support imported without the scipy.linalg import numba would spend on it
(`_load_numba_array_support`).

Threading layer (numba.config.THREADING_LAYER), chosen once per process:
- `tbb` when Intel TBB is installed (the `tbb` wheel): safe when several Python threads
  call the kernels at once, and in forked processes;
- else `omp` (GNU OpenMP, which numba's wheels link): safe from several threads; not
  fork-safe: a process forked after the kernels ran must not run them (it would hang).
  Process pools (the farm, Dask) should start workers with 'spawn' or 'forkserver':
  `mp_context()` gives the right one. Dask's own workers are spawned by default;
- else `workqueue`: not safe from several threads, so every frame then holds
  `kernel_lock()` (render() does), and threads take turns.
NUMBA_THREADING_LAYER in the environment wins over all of this.

LLVM optimises the kernels at -O2 (NUMBA_OPT=2, set on import unless the environment
sets a level; numba reads it when it is first imported, so after animator) rather than
numba's default -O3: the first frame's kernels compile in 10.0-10.5 s of CPU against
11.4-11.9 s (`ANIMATOR_PREWARM=0 benchmarks/compile.py`), and they draw about as
fast (benchmarks/ab.py, every kernel at -O2 against -O3, 12 and 24 rounds: 0.97-1.04 on
eight scenes; -O3 against -O2 on the crowd's scenes 0.98-1.00: a percent or two at
most). Processes started from this one (the prewarm helper, the farm's workers)
inherit it.

Threads: numba uses every core (NUMBA_NUM_THREADS, or numba.set_num_threads); numpy's
BLAS (OpenBLAS / MKL) is held to one thread, so its pool never competes with the
kernels on a small machine (the renderer makes only tiny BLAS calls). Variables already
set in the environment are left alone.

GNU OpenMP's workers sleep as soon as a parallel region ends (GOMP_SPINCOUNT=0, set on
import unless the environment sets it; only libgomp reads it). By default they spin for a
while, and the strip pass, which runs on Python threads after the frame's parallel
kernels (render/tasks.py), then shares the cores with a spinning worker: a sphere frame
took 1.8 times as long. With the workers asleep the frames take what the parallel-loop
strip pass took under the default spin, or less (benchmarks/ab.py, 2 cores, ratios:
sphere 0.92, dense 1.11, crowd 0.84, dense + floor with shadows 0.87; the middle half
of the rounds spans 1 for the first two), and the 10 s dense storyboard renders in
8.7 s against 9.2 s (medians of three, alternating).
"""
from __future__ import annotations

import contextlib
import importlib.machinery
import importlib.util
import multiprocessing
import os
import sys
import threading
import types

# numpy's BLAS: one thread (only effective before numpy is first imported)
_BLAS_VARS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS",
              "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")
for _name in _BLAS_VARS:
    os.environ.setdefault(_name, "1")
# GNU OpenMP's workers asleep when a parallel region ends (see above). libgomp reads it
# once, when it is loaded: by the first parallel kernel, or by choose() asking whether
# the omp layer is there, so it is set here, before either
os.environ.setdefault("GOMP_SPINCOUNT", "0")
#: LLVM's optimisation level for the kernels (see above), unless the environment sets one
LLVM_OPT = "2"
os.environ.setdefault("NUMBA_OPT", LLVM_OPT)

_lock = threading.RLock()
_array_support_lock = threading.Lock()
_chosen: str | None = None


def _tbb_available() -> bool:
    if importlib.util.find_spec("numba") is None:
        return False
    try:
        from numba.np.ufunc import tbbpool  # noqa: F401
    except (ImportError, OSError):
        return False
    return True


def _omp_available() -> bool:
    try:
        from numba.np.ufunc import omppool  # noqa: F401
    except (ImportError, OSError):
        return False
    return True


def choose() -> str:
    """Set numba's threading layer (once) and return the name asked for."""
    global _chosen
    if _chosen is not None:
        return _chosen
    import numba

    wanted = os.environ.get("NUMBA_THREADING_LAYER")
    if wanted:
        _chosen = wanted
    elif _tbb_available():
        _chosen = "tbb"
    elif _omp_available():
        _chosen = "omp"
    else:
        _chosen = "workqueue"
    numba.config.THREADING_LAYER = _chosen
    _limit_blas()
    if not _load_cached_kernels_lightly():
        _load_numba_array_support()
    return _chosen


#: numba's `Cache.load_overload` as the light load below was checked against (0.68.1):
#: it refreshes the whole target context before it reads a cached kernel
_LOAD_OVERLOAD = '''
def load_overload(self, sig, target_context):
    target_context.refresh()
    with self._guard_against_spurious_io_errors():
        return self._load_overload(sig, target_context)
'''


def _load_cached_kernels_lightly() -> bool:
    """Let numba load a cached kernel without first loading every implementation it
    knows; return whether it now does.

    Before its first cached kernel, numba refreshes its target context: it imports and
    registers the implementations of everything it can compile (lists, dicts, random,
    linear algebra, ...), 0.4-0.6 s here (the refresh timed alone in a fresh process).
    Loading machine code from the cache needs none of that, only the runtime (NRT)
    started, which the refresh also does first, and third-party numba extensions
    initialised, as the refresh also does. So the load does those two and reads the
    cache; a kernel that must be compiled still gets the refresh, which numba's compiler
    does for itself (after `_load_numba_array_support`, so that it too skips
    scipy.linalg).

    Only where numba's load_overload reads as _LOAD_OVERLOAD (compared statement by
    statement, without comments, docstrings or blank lines) and its registry loading
    starts the runtime first; any other numba loads as it always has."""
    import inspect
    import textwrap

    try:
        from numba.core import caching, cpu, entrypoints
        from numba.core.runtime import rtsys

        if getattr(caching.Cache.load_overload, "_animator_light", False):
            return True
        ours = _code_lines(textwrap.dedent(inspect.getsource(caching.Cache.load_overload)))
        registries = _code_lines(textwrap.dedent(
            inspect.getsource(cpu.CPUContext.load_additional_registries)))
    except (ImportError, AttributeError, OSError, TypeError):
        return False
    started_first = [line.strip() for line in registries[1:2]] == ["rtsys.initialize(self)"]
    if ours != _code_lines(_LOAD_OVERLOAD) or not started_first:
        return False

    def load_overload(self, sig, target_context):
        rtsys.initialize(target_context)
        entrypoints.init_all()  # third-party extensions, as the refresh loads them (once)
        found = None
        with self._guard_against_spurious_io_errors():
            found = self._load_overload(sig, target_context)
        if found is None:  # numba compiles it next, and refreshes (docstring)
            _load_numba_array_support()
        return found

    load_overload._animator_light = True
    caching.Cache.load_overload = load_overload
    return True


def _code_lines(source: str) -> list[str]:
    """A function's source as its statements: no comments, docstring or blank lines."""
    import ast

    tree = ast.parse(source).body[0]
    if (tree.body and isinstance(tree.body[0], ast.Expr)
            and isinstance(tree.body[0].value, ast.Constant)):
        tree.body = tree.body[1:]
    return ast.unparse(tree).splitlines()


def _load_numba_array_support() -> None:
    """Import numba's array implementations (numba.np.arraymath), which numba loads
    before it compiles or loads the first kernel, without the 0.15-0.25 s of importing
    scipy.linalg they spend to ask whether a BLAS is there for np.dot (their module
    asks once, on import, by importing scipy.linalg.cython_blas). The renderer's
    kernels call no BLAS, and a still would import scipy.linalg for nothing else: so,
    where the scipy installed has that module's file, the question is answered yes
    without loading it (a stand-in module, for the length of that import only: numba
    imports the real one when it compiles a kernel that calls BLAS)."""
    name = "scipy.linalg.cython_blas"
    if "numba.np.arraymath" in sys.modules or name in sys.modules:
        return
    # a lock of its own: the light load calls this holding numba's compiler lock, and
    # _lock is kernel_lock(), which a frame holds while numba compiles or loads its
    # kernels (the other order)
    with _array_support_lock:
        if "numba.np.arraymath" in sys.modules or name in sys.modules:
            return
        spec = importlib.util.find_spec("scipy")
        places = list(spec.submodule_search_locations or []) if spec else []
        if not any(os.path.isfile(os.path.join(p, "linalg", "cython_blas" + suffix))
                   for p in places for suffix in importlib.machinery.EXTENSION_SUFFIXES):
            return  # numba finds out for itself
        sys.modules[name] = types.ModuleType(name)
        try:
            import numba.np.arraymath  # noqa: F401
        finally:
            sys.modules.pop(name, None)


def usable_cores() -> int:
    """The machine's cores (those this process may use)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _limit_blas() -> None:
    """numpy was imported before us: hold its BLAS pool to one thread where we can."""
    if "numpy" not in sys.modules:
        return
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return
    threadpool_limits(1, user_api="blas")


def threading_layer() -> str:
    """The layer numba runs (after the first parallel kernel), else the one asked for."""
    import numba

    try:
        return numba.threading_layer()
    except ValueError:  # no parallel kernel has run yet
        return f"{choose()} (chosen, not yet started)"


def thread_safe() -> bool:
    return choose() in ("tbb", "omp", "threadsafe", "safe")


def fork_safe() -> bool:
    return choose() in ("tbb", "workqueue", "safe", "forksafe")


def kernel_lock():
    """Held around a frame's kernels when the layer is not thread-safe."""
    return contextlib.nullcontext() if thread_safe() else _lock


def mp_context():
    """A multiprocessing context whose workers may run the kernels: 'fork' only when
    the layer survives it, else 'forkserver' (POSIX) or 'spawn'."""
    if fork_safe():
        return multiprocessing.get_context()
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def describe() -> str:
    blas = ", ".join(f"{k}={os.environ.get(k)}" for k in _BLAS_VARS[:2])
    return (f"{'thread-safe' if thread_safe() else 'one frame at a time'}, "
            f"{'fork-safe' if fork_safe() else 'not fork-safe: pools use ' + mp_context().get_start_method()}"
            f"; {blas}; GOMP_SPINCOUNT={os.environ.get('GOMP_SPINCOUNT', 'default')}")

