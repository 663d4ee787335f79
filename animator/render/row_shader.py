"""shading.shade_row handed to the strip pass as a function value, compiled apart.

strips.draw_strips calls the row shader through its `shade` argument, a numba
first-class function (types.FunctionType): the strip pass's machine code holds a call
to an address, not shade_row's code. So the two compile separately, each once: numba
links a callee's code into its caller and optimises the whole again, so shade_row's
code was optimised a second time as part of the strip pass; and on the first run the
strip pass compiles in a helper process while this one compiles the set-up kernels
and, when its set-up is the shorter, the row shader (prewarm.py): the strip pass needs
only shade_row's signature. The cost at run time is one indirect call per shaded row (the
same frame times: benchmarks/ab.py).

`for_args(args)` is the function value for frame.draw's arguments of draw_strips
(without `shade`): shade_row for the types the strip pass calls it with, which
`signature` spells out from those arguments. It is compiled (or loaded from the kernel
cache) when first asked for its address: by `compile`, or by numba when a kernel is
called with it.
"""
from __future__ import annotations

import inspect
import threading

from numba import types, typeof
from numba._dispatcher import compute_fingerprint

from animator.render.shading import shade_row

_lock = threading.Lock()
_made: dict[types.Signature, RowShader] = {}
_by_key: dict[tuple, RowShader] = {}
_NAMES: tuple[str, ...] | None = None
#: the arguments of draw_strips (after `shade`) that shade_row's signature depends on
_USED = ("ibuf", "cbuf", "abuf", "tpl", "zbuf", "rowbuf", "fs", "bg", "linecol", "tflag",
         "tsrc", "faces", "pos", "mats", "ortho", "back", "dray", "unproj", "ambient",
         "has_point", "eye", "lights", "smaps", "sdata", "slots", "soft", "tnrm", "owners",
         "mself", "mextra", "tex", "ttab", "tlev", "shon", "txon", "pton", "fgon")
_POSITIONS: tuple[int, ...] | None = None


class RowShader(types.WrapperAddressProtocol):
    """shade_row for one signature, as numba's first-class functions take it: typed
    by its signature alone (`_numba_type_`, so typing it costs nothing per frame), its
    address asked for only when a kernel is called with it (which compiles shade_row
    for that signature, or loads it from the cache, once)."""

    def __init__(self, sig: types.Signature):
        self._sig = sig
        self._numba_type_ = types.FunctionType(sig)
        self._address: int | None = None

    def signature(self) -> types.Signature:
        return self._sig

    def __wrapper_address__(self) -> int:
        if self._address is None:
            with _lock:
                if self._address is None:
                    cres = shade_row.get_compile_result(self._sig)
                    self._address = cres.library.get_pointer_to_function(
                        cres.fndesc.llvm_cfunc_wrapper_name)
        return self._address

    def compile(self) -> None:
        """Compile (or load) shade_row for this signature now."""
        self.__wrapper_address__()


def _names() -> tuple[str, ...]:
    """draw_strips' parameter names after `shade`, in order."""
    global _NAMES
    if _NAMES is None:
        from animator.render.strips import draw_strips

        _NAMES = tuple(inspect.signature(draw_strips.py_func).parameters)[1:]
    return _NAMES


def _positions() -> tuple[int, ...]:
    """Where the _USED arguments are in draw_strips' arguments after `shade`."""
    global _POSITIONS
    if _POSITIONS is None:
        _POSITIONS = tuple(_names().index(n) for n in _USED)
    return _POSITIONS


def signature(args: tuple) -> types.Signature:
    """The types shade_row gets from the strip pass, given draw_strips' arguments
    after `shade` (`args`): four int64 (rows and columns), a thread's buffers (one
    slice of each per-thread array), the scene's arrays as they are, and the tuples
    the strip pass builds of the view, the shadow tables and the textures, and the four
    switches (strips.draw_strips: `view`, `sh`, `tx`; shon .. fgon; the thread's slices
    `depth`, `ids`, `mc`, `att`, `row`, `scratch`)."""
    a = {name: args[i] for name, i in zip(_USED, _positions())}  # what for_args keys on

    def t(name):
        return typeof(a[name])

    def one(name):  # a thread's slice of a per-thread buffer
        return typeof(a[name][0])

    def tup(*names):
        return types.BaseTuple.from_types([t(n) for n in names])

    i64 = types.int64
    return types.none(
        i64, i64, i64, i64, one("ibuf"), one("cbuf"), one("abuf"), t("tpl"), one("zbuf"),
        one("rowbuf"), one("fs"), t("bg"), t("linecol"), t("tflag"), t("tsrc"), t("faces"),
        t("pos"), t("mats"),
        tup("ortho", "back", "dray", "unproj", "ambient", "has_point", "eye"),
        t("lights"), tup("smaps", "sdata", "slots", "soft", "tnrm", "owners", "mself"),
        t("mextra"), tup("tex", "ttab", "tlev"), t("shon"), t("txon"), t("pton"), t("fgon"))


def for_args(args: tuple) -> RowShader:
    """The row shader for draw_strips' arguments after `shade` (one object per
    signature, kept). Per frame this costs a fingerprint of each argument the
    signature depends on (numba's own, as its dispatcher keys its compiled versions):
    spelling the signature out with numba.typeof took a sphere frame a fifth of its
    time."""
    key = tuple(map(compute_fingerprint, map(args.__getitem__, _positions())))
    found = _by_key.get(key)
    if found is None:
        sig = signature(args)
        with _lock:
            found = _made.setdefault(sig, RowShader(sig))
            _by_key[key] = found
    return found
