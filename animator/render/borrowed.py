"""Arrays the strip kernels use without touching their reference counts.

Every array a numba function takes is counted: one atomic increment on entry and a
decrement on exit, on the array's shared memory record, unless LLVM proves the pair
useless. The strip pass and the row shader it calls (shading.shade_row) call helpers
per chunk of pixels (the light sums, the shadow lookup, the texture sampler); from two
threads at once those atomics bounce the same cache lines between the cores, and a
helper compiled as a function of its own (not inlined, which costs the first run's
compile far less) paid for it with up to 40 % of
a shadowed frame. borrow(a) is the same array with no memory record (the record a
numba carray has): counting it is a null test. Borrow only what outlives the borrowed
copy: a kernel's arguments (its caller holds them until it returns), or views of them.
A local array the kernel made is freed after its last use, which may be the borrow.
"""
from __future__ import annotations

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic


@intrinsic
def borrow(typingctx, array):
    """array, its memory record and parent object null: not reference counted (valid
    while the caller holds `array`). A number or boolean is returned as it is."""
    if isinstance(array, (types.Number, types.Boolean)):
        return array(array), lambda context, builder, signature, args: args[0]
    if not isinstance(array, types.Array):
        return None

    def codegen(context, builder, signature, args):
        src = context.make_array(signature.args[0])(context, builder, args[0])
        out = context.make_array(signature.return_type)(context, builder)
        for field in ("nitems", "itemsize", "data", "shape", "strides"):
            setattr(out, field, getattr(src, field))
        out.meminfo = cgutils.get_null_value(out.meminfo.type)
        out.parent = cgutils.get_null_value(out.parent.type)
        return out._getvalue()

    return array(array), codegen


@intrinsic
def keep(typingctx, owned):
    """Nothing, compiled to no code: a use of `owned` (an array or a tuple of them) where
    it is called, so that numba keeps them alive up to there (it frees a local after
    its last use) and borrowed copies of them stay valid until then."""
    def codegen(context, builder, signature, args):
        return context.get_dummy_value()

    return types.void(owned), codegen
