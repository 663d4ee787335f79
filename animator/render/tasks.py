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
    calls have ended (so no thread still writes to the caller's buffers)."""
    if threads <= 1:
        kernel(*args, 0)
        return
    pool = _pool(threads - 1)
    futures = [pool.submit(kernel, *args, t) for t in range(1, threads)]
    error: BaseException | None = None
    try:
        kernel(*args, 0)
    except BaseException as exc:  # re-raised once the other threads are done
        error = exc
    for future in futures:
        try:
            future.result()
        except BaseException as exc:
            error = error or exc
    if error is not None:
        raise error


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
