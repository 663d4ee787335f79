"""Kernel options: numba's parallel pipeline with every parallel transformation off.

A kernel compiled with `parallel=True` goes through numba's parfor passes, whose
clean-up of the function's IR (copy propagation, dead code removal) runs over the
whole function before it is lowered, whether or not it holds a parallel loop; without
them numba lowers every temporary it made (the tuples of inlined helpers, the arrays
handed from one variable to the next, each counted in and out, atomically) and LLVM
does not remove them all. Measured on the face set-up (raster.setup_faces, the
dense scene, one thread): 1.35-1.8 ms compiled so against 3.5-4.5 ms compiled plainly,
the same code (benchmarks in docs/rendering.md). With every transformation off
(`OPTS`), no loop becomes parallel and nothing is outlined: the kernel runs exactly as
written, serially, and compiles in about the time a plain kernel does.

numba warns that a kernel compiled with parallel=True had nothing to make parallel;
here that is the point, so that one warning is filtered (for numba's message only).
"""
from __future__ import annotations

import warnings

#: every transformation numba's parallel option knows, off
_NOTHING_PARALLEL = {name: False for name in (
    "comprehension", "prange", "numpy", "reduction", "setitem", "stencil", "fusion",
    "inplace_binop")}

OPTS: dict = {"parallel": _NOTHING_PARALLEL}

warnings.filterwarnings(
    "ignore", message=r"(?s).*The keyword argument 'parallel=True' was specified but no "
    r"transformation for parallel execution was possible")
