"""`callee`: njit for a helper that only kernels call, compiled without Python wrappers.

numba compiles every jitted function with two entry points besides its own code: a
CPython wrapper (unboxing each argument from a Python object, boxing the result) and a
C wrapper. A helper that only other kernels call never uses either, yet each is built,
optimised and turned into machine code on the first run with the rest: for a helper of
twenty array arguments the wrapper is as long as the helper. Compiled without them
(`no_cpython_wrapper`, `no_cfunc_wrapper`, as numba compiles the `@overload`
implementations of its own library), the renderer's helpers took the sphere's first
frame 0.7-1.8 s less to compile in one process (21.4 against 22.1, 21.7 against 23.0,
19.3 against 21.1 s, in turn); the strip pass's row encoders, for one, 0.04-0.1 s
each where they took 0.1-0.3.

Called from Python (the tests call some helpers directly) such a helper goes through a
kernel of its own, `_trampoline`, made on the first such call, which calls the helper as
any kernel does: the same compiled code, the same results. (Without it a Python call
would reach the missing wrapper.) `no_cfunc_wrapper=False` keeps the C wrapper for a
helper handed to a kernel by address, as the row shader is (row_shader.py).
"""
from __future__ import annotations

from collections.abc import Callable

from numba import config, njit
from numba.core.registry import CPUDispatcher


class CalleeDispatcher(CPUDispatcher):
    """A dispatcher compiled without a CPython wrapper; a Python call goes through a
    kernel that calls it (`_trampoline`)."""

    _through = None

    def __call__(self, *args, **kwargs):
        if kwargs:
            raise TypeError(f"{self.py_func.__qualname__}: a kernel helper takes no keyword "
                            "arguments from Python")
        if self._through is None:
            self._through = _trampoline(self)
        return self._through(*args)


def _trampoline(helper: CalleeDispatcher):
    """A kernel that calls `helper` with its arguments and returns what it returns."""

    @njit
    def call(*args):
        return helper(*args)

    return call


def callee(func: Callable | None = None, *, cache: bool = False,
           no_cfunc_wrapper: bool = True, **options):
    """njit(**options) for a function that kernels call and Python does not (see the
    module notes): `@callee(cache=True, error_model="numpy")`."""

    def wrap(f: Callable):
        if config.DISABLE_JIT:
            return f
        targetoptions = dict(options, nopython=True, no_cpython_wrapper=True,
                             no_cfunc_wrapper=no_cfunc_wrapper)
        dispatcher = CalleeDispatcher(py_func=f, locals={}, targetoptions=targetoptions)
        if cache:
            dispatcher.enable_caching()
        return dispatcher

    return wrap(func) if func is not None else wrap
