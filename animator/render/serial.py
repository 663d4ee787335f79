"""A parallel kernel's serial twin: the same Python function compiled without
`parallel=True`, for frames too small to gain from threads.

numba runs a `prange` loop as a plain `range` when a function is compiled without
parallel=True, and a parallel loop costs its kernel's first compile 0.5-2 s more (the
loop body is outlined and compiled again as a function of its own). frame.py takes the
twin below frame.SERIAL_BELOW items. The twin is a copy of the function object under
its own name, so numba's cache, which names its files by a function's qualified name
and first line, gives it files of its own instead of mixing its machine code with the
parallel kernel's.
"""
from __future__ import annotations

import types

from numba import njit


def serial_twin(kernel, name: str):
    """`kernel` (a parallel numba dispatcher) compiled serially, as `name`."""
    f = kernel.py_func
    twin = types.FunctionType(f.__code__, f.__globals__, name, f.__defaults__, f.__closure__)
    twin.__qualname__ = name
    twin.__module__ = f.__module__
    twin.__doc__ = f"{f.__name__} in one thread: the same code compiled serially (serial.py)."
    return njit(cache=True, error_model=kernel.targetoptions.get("error_model", "python"))(twin)
