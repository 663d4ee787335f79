"""Helpers that only kernels call (animator/render/callee.py): compiled without numba's
Python wrappers, yet callable from Python with the same results."""
from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from numba import njit

import animator
from animator.render import render, shading
from animator.render.callee import CalleeDispatcher, callee

BOARDS = Path(__file__).resolve().parents[1] / "storyboards"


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


def test_the_strip_pass_calls_the_row_shader_at_a_real_address(strip_call):
    state = animator.timeline(animator.load(BOARDS / "bounce.yaml")).at(Fraction(1))
    shade = strip_call(state)[0]
    assert shade.__wrapper_address__() != 0  # the C wrapper's machine code


def test_a_frame_never_goes_through_a_python_call_of_a_helper(monkeypatch):
    # every helper is called by kernels alone while a frame is drawn: a Python call
    # would compile a kernel for it and cost each call a dispatch
    def refuse(self, *args, **kwargs):
        raise AssertionError(f"{self.py_func.__qualname__} called from Python")

    monkeypatch.setattr(CalleeDispatcher, "__call__", refuse)
    for name, at in (("lecture", 1), ("shadows", 1), ("textures", 2)):
        state = animator.timeline(animator.load(BOARDS / f"{name}.yaml")).at(Fraction(at))
        image = render(state)
        assert image.std() > 0  # something drawn


def _writers_kept(args) -> set[str]:
    """The row writers draw_strips still calls once numba has dropped the branches
    whose switch is None for these arguments (its front end and branch pruning only)."""
    from numba import typeof
    from numba.core import ir
    from numba.core.analysis import dead_branch_prune
    from numba.core.compiler import run_frontend

    from animator.render import strips

    func_ir = run_frontend(strips.draw_strips.py_func)
    dead_branch_prune(func_ir, tuple(typeof(a) for a in (*args, 0)))
    names = {inst.value.name for block in func_ir.blocks.values() for inst in block.body
             if isinstance(inst, ir.Assign) and isinstance(inst.value, ir.Global)}
    return names & {"encode_row", "encode_row_alpha", "linear_row", "line_strip"}


@pytest.mark.parametrize("background, blur, kept", [
    ("black", 1, {"encode_row"}), ("transparent", 1, {"encode_row_alpha"}),
    ("black", 4, {"linear_row"})])
def test_each_kind_of_frame_compiles_one_row_writer(background, blur, kept, write_board,
                                                    strip_call):
    board = write_board(f"""
version: 1
output: {{size: [32, 24], fps: 10, background: {background}}}
render: {{antialias: 1, motion_blur: {{samples: {blur}}}}}
camera: {{position: [0, 0, 5], look_at: [0, 0, 0]}}
lights: {{sun: {{type: directional, direction: [0, 0, -1]}}}}
objects: {{ball: {{mesh: {{uv_sphere: {{radius: 1}}}}}}}}
""")
    state = animator.timeline(animator.load(board)).at(Fraction(0))
    if blur > 1:  # the sub-frames are drawn as linear rows into one frame (blur.py)
        linear = np.zeros((24, 32, 3))
        assert _writers_kept(strip_call(state, linear=linear)) == kept
    else:
        assert _writers_kept(strip_call(state)) == kept
