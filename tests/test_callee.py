"""Helpers that only kernels call (animator/render/callee.py): compiled without numba's
Python wrappers, yet callable from Python with the same results."""
from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from animator.render import shading
from animator.render.callee import CalleeDispatcher, callee


@callee(error_model="numpy")
def _scaled_sum(a, scale, out):
    out[0] = 0.0
    for k in range(a.shape[0]):
        out[0] += a[k] * scale
    return a.shape[0]


@njit
def _kernel(a, scale, out):
    return _scaled_sum(a, scale, out)


def test_a_kernel_and_python_get_the_same_results():
    a = np.arange(5.0)
    by_kernel, by_python = np.zeros(1), np.zeros(1)
    assert _kernel(a, 0.5, by_kernel) == 5
    assert _scaled_sum(a, 0.5, by_python) == 5  # through a kernel made for the call
    assert by_kernel[0] == by_python[0] == 5.0


def test_no_python_wrapper_is_compiled():
    _kernel(np.ones(2), 1.0, np.zeros(1))
    (cres,) = _scaled_sum.overloads.values()
    library = cres.library
    assert library.get_pointer_to_function(cres.fndesc.llvm_cpython_wrapper_name) == 0
    assert library.get_pointer_to_function(cres.fndesc.llvm_cfunc_wrapper_name) == 0
    # a plain kernel has both
    (plain,) = _kernel.overloads.values()
    assert plain.library.get_pointer_to_function(plain.fndesc.llvm_cpython_wrapper_name)


def test_the_row_shader_keeps_its_c_wrapper_and_drops_the_python_one():
    # the strip pass calls the row shader by the C wrapper's address (row_shader.py)
    assert isinstance(shading.shade_row, CalleeDispatcher)
    assert shading.shade_row.targetoptions["no_cfunc_wrapper"] is False
    assert shading.shade_row.targetoptions["no_cpython_wrapper"] is True
    assert isinstance(shading.encode_row, CalleeDispatcher)


def test_keyword_arguments_from_python_are_refused_with_the_helpers_name():
    with pytest.raises(TypeError, match="_scaled_sum: a kernel helper takes no keyword"):
        _scaled_sum(np.ones(1), 1.0, out=np.zeros(1))
