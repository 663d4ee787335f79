"""Run a serial kernel on every thread at once, its tasks handed out one at a time.

The strip pass (strips.draw_strips) is the largest kernel. As a numba parallel loop its
body would be compiled into a function of its own and the whole tree of kernels under
it (raster, lines, encoders; then also shading, now the row shader it calls by
address: row_shader.py) optimised by LLVM once more: the sphere's first
frame compiled in 50 s that way and in 39 s this way, measured side by side. So it is
a serial kernel, compiled `nogil`, and
run_on_threads calls it on get_num_threads() Python threads at once; each call takes
the next strip from a shared counter (fetch_add, one atomic add) until none is left.
As with a parallel loop of chunk size 1, a thread the system preempts (for the video
encoder, say) holds up one strip, not a share of the frame fixed in advance.

The set-up's kernels over chunks of faces (raster.setup_faces, fill_bins,
setup_depth) run the same way, one chunk a task: as parallel loops they cost the
first run some seconds more to compile (6.8 s against 3.5 for the face set-up) and
needed a serial twin for small frames (a second compile); as tasks one kernel serves
one thread or all. A launch costs what a numba parallel loop's does: the calls go to
worker threads of this module's own, each woken by a lock (run_on_threads).
"""
from __future__ import annotations

import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

_lock = threading.Lock()
_executor: ThreadPoolExecutor | None = None
_executor_pid = -1
_executor_size = 0


@intrinsic
def fetch_add(typingctx, counter):
    """counter[0] += 1, atomically; returns the value before (counter: a 1-d int64
    array). The next task's number for whichever thread asks."""
    if not (isinstance(counter, types.Array) and counter.dtype == types.int64
            and counter.ndim == 1):
        return None

    def codegen(context, builder, signature, args):
        array = context.make_array(signature.args[0])(context, builder, args[0])
        return builder.atomic_rmw("add", array.data, ir.Constant(ir.IntType(64), 1),
                                  "monotonic")

    return types.int64(counter), codegen


def new_counter() -> np.ndarray:
    """A task counter for fetch_add, at 0."""
    return np.zeros(1, np.int64)


def run_on_threads(kernel: Callable[..., None], args: tuple, threads: int) -> None:
    """kernel(*args, t) for t = 0 .. threads - 1, all at once (t = 0 on this thread),
    returning when every call has; the first error raised is raised here, after all
    calls have ended (so no thread still writes to the caller's buffers).

    The other calls go to the process's own worker threads (_Worker), each woken by a
    lock of its own and answering by another: 18 us a launch on this machine, as a numba
    parallel loop's, against 48-60 us through a ThreadPoolExecutor (its queue, futures
    and conditions), and a frame makes a launch per pass. While another thread of this
    process has the workers (two frames drawn at once), the calls go to an executor."""
    if threads <= 1:
        kernel(*args, 0)
        return
    taken = _take_workers(threads - 1)
    if taken is None:  # another thread has the workers: an executor's threads instead
        pool = _pool(threads - 1)
        futures = [pool.submit(kernel, *args, t) for t in range(1, threads)]
        error = _this_one_then_wait(kernel, args, [f.exception for f in futures])
        if error is not None:
            raise error
        return
    busy, workers = taken
    try:
        for t, worker in enumerate(workers, start=1):
            worker.start(kernel, args, t)
        error = _this_one_then_wait(kernel, args, [w.finish for w in workers])
    except BaseException:
        # interrupted while waking or waiting for a worker: the workers' locks no longer
        # say who is done, so these are left to finish alone and new ones made next time
        _drop_workers()
        raise
    finally:
        busy.release()
    if error is not None:
        raise error


class _Worker:
    """A daemon thread that runs one call at a time: `start` hands it the call and
    releases its `go` lock; it runs the call and releases `done`, which `finish` takes."""

    def __init__(self) -> None:
        self.go = threading.Lock()
        self.go.acquire()
        self.done = threading.Lock()
        self.done.acquire()
        self.call: tuple | None = None
        self.error: BaseException | None = None
        threading.Thread(target=self._loop, name="animator-strips", daemon=True).start()

    def start(self, kernel: Callable[..., None], args: tuple, t: int) -> None:
        self.call = (kernel, args, t)
        self.go.release()

    def finish(self) -> BaseException | None:
        """Wait for the call to end; the error it raised, if any."""
        self.done.acquire()
        error, self.error = self.error, None
        return error

    def _loop(self) -> None:
        while True:
            self.go.acquire()
            kernel, args, t = self.call
            self.call = None
            try:
                kernel(*args, t)
            except BaseException as exc:
                self.error = exc
            del kernel, args  # the caller's buffers are not kept alive between frames
            self.done.release()


_busy = threading.Lock()
_workers: list[_Worker] = []
_workers_pid = -1


def _take_workers(count: int) -> tuple[threading.Lock, list[_Worker]] | None:
    """`count` of the process's workers and the lock that keeps them, taken (the caller
    releases it), or None while another thread has them. Made anew in a forked child,
    which inherits the list but not the threads."""
    global _busy, _workers, _workers_pid
    with _lock:
        if _workers_pid != os.getpid():
            _busy = threading.Lock()
            _workers = []
            _workers_pid = os.getpid()
        if not _busy.acquire(blocking=False):
            return None
        while len(_workers) < count:
            _workers.append(_Worker())
        return _busy, _workers[:count]


def _drop_workers() -> None:
    global _workers
    with _lock:
        _workers = []


def _this_one_then_wait(kernel: Callable[..., None], args: tuple,
                        waits: list[Callable[[], BaseException | None]]) -> BaseException | None:
    """kernel(*args, 0) on this thread, then each of `waits` (each waits for one other
    call and returns the error it raised, or None); the first error of all, this
    thread's first."""
    error: BaseException | None = None
    try:
        kernel(*args, 0)
    except BaseException as exc:  # returned once the other threads are done
        error = exc
    for wait in waits:
        failed = wait()
        error = error or failed
    return error


def _pool(size: int) -> ThreadPoolExecutor:
    """The process's worker threads (at least `size`), made again after a fork: a forked
    child inherits the executor but not its threads."""
    global _executor, _executor_pid, _executor_size
    with _lock:
        if _executor is None or _executor_pid != os.getpid() or _executor_size < size:
            if _executor is not None and _executor_pid == os.getpid():
                _executor.shutdown(wait=False)
            _executor = ThreadPoolExecutor(max_workers=size,
                                           thread_name_prefix="animator-strips")
            _executor_pid = os.getpid()
            _executor_size = size
        return _executor
