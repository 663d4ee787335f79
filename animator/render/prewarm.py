"""The first run's compile on both cores: the strip pass in a helper process.

With an empty kernel cache a process's first frame compiles every kernel it calls, one
after the other, on one core: the set-up kernels (transforms, triangle set-up, bins,
face and vertex colors, lines, shadow maps), the row shader (shading.shade_row, which
the strip pass calls by address: row_shader.py) and the strip pass (strips.draw_strips
and the raster, lines and encoders under it), the largest of them. The strip pass
needs only the types of the set-up's results, not their values, and only the row
shader's signature, not its code; so on that first frame `start` launches a helper
Python that compiles the strip pass while this process compiles the set-up kernels,
and the row shader goes to whichever of the two is free first:

- the helper (prewarm_helper.py) draws the same frame reduced to one triangle an
  object, every set-up kernel run as plain Python (its `py_func`: nothing compiled,
  instant on three vertices an object), so that it has the arguments, and so the
  argument types, this process will call draw_strips with, and compiles draw_strips
  for them (without running it, which would need the row shader compiled there too);
- it writes those types before it compiles, and compiles into a kernel cache of its
  own (two processes writing one numba cache at once could give one kernel's machine
  code another's name);
- done with the strip pass, the helper compiles the row shader too, unless this
  process has claimed it (`claim`: the first of the two to make a file in the
  helper's folder takes it). This process claims it at the launch when its own cache
  holds the row shader already (loading takes milliseconds), else when its set-up is
  done: with one shading model its set-up is the shorter and it compiles the row
  shader itself; with several (Gouraud and flat colors, hidden lines) the set-up is
  the longer, and the helper does;
- `wait` (frame.draw, just before it calls draw_strips) compiles (or loads) the row
  shader if this process claimed it, then compares the helper's types with this call's: the same, it waits for
  the helper to end and copies its cache files of draw_strips (whose machine code
  holds every kernel under it but the row shader) and of the row shader, if the helper
  compiled it, into this process's cache, so they then load instead of compiling;
  different (or the helper failed), it stops the helper and compiles as before.

`animator still`, `render` (drawn in this process) and `sheet` call `early` before they
load the storyboard: the helper is launched then and waits for its frame, which
`start` writes on the first frame, so its Python starts and imports the renderer (and
sets up numba's compiler) while this process loads the storyboard and builds its
meshes; the sphere's first still, the two trees in turn, 11 rounds: median 9.9
against 10.5 s.

Only when draw_strips has no valid cache at all (the first run after installing, or
after strips.py changed), or, launched late at the strip pass's call (`_late`), when
neither it nor the row shader is cached for that frame's kind (a storyboard that brings
what none before it did: its versions then join this process's cache,
`_merge_kernel`); and JIT is on; never inside the helper itself
(ANIMATOR_PREWARM=0, which also turns it off for a user). Measured with `python
benchmarks/compile.py` (the first frame, empty cache): see docs/rendering.md.
"""
from __future__ import annotations

import atexit
import os
import pickle
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from animator.runtime import LLVM_OPT, usable_cores

_OFF = "ANIMATOR_PREWARM"
_HELPER = "import sys; from animator.render.prewarm_helper import run; run(sys.argv[1])"
#: seconds this process waits for the helper's argument types (written a second or two
#: after it starts) and for its compile, before compiling itself
SIGNATURE_WAIT = 120.0
COMPILE_WAIT = 900.0
#: the name under which this process or the helper claims the row shader (`claim`)
ROW_SHADER = "row-shader"
_lock = threading.Lock()
_started = False
_helper: tuple[subprocess.Popen, Path] | None = None
#: the helper was launched by `early` and waits for its frame (frame.pickle)
_waiting = False
#: whether this process claimed the row shader when it launched the helper (it had it
#: cached already: loading it takes milliseconds, the helper's compile some seconds)
_row_mine = False
#: the first frame's arguments of `start`, kept where the strip pass had a cache then:
#: `wait` launches the helper after all if neither the strip pass nor the row shader
#: is cached for that frame's kind (`_late`)
_pending: tuple | None = None


def _has_cache(dispatcher) -> bool:
    """Whether numba's cache holds a valid entry of `dispatcher` (its source unchanged)."""
    try:
        return bool(dispatcher._cache._cache_file._load_index())
    except Exception:
        return True  # not knowable: behave as before


def signature(args: tuple) -> str:
    """The numba types of a call's arguments, as text both processes write alike."""
    from numba import typeof

    return repr(tuple(typeof(a) for a in args))


def start(state, export: bool, linear, add: bool) -> None:
    """On the first frame of this process, when the strip pass is not in the kernel
    cache: launch the helper on `state` (frame.draw's arguments)."""
    global _started
    if _started:  # every later frame: no lock taken
        return
    with _lock:
        if _started:
            return
        _started = True
        _launch(state, export, linear, add)


def _may_launch() -> bool:
    """Whether a helper may run at all: turned on, JIT on, two cores, and the strip
    pass not compiled in this process already."""
    import numba

    from animator.render.strips import draw_strips

    return not (os.environ.get(_OFF) == "0" or numba.config.DISABLE_JIT
                or draw_strips.signatures or usable_cores() < 2)


def early() -> None:
    """Launch the helper now, before the storyboard is loaded (the drawing commands call
    this first), when the strip pass has no valid cache: its Python starts and imports
    the renderer while this process loads the storyboard and builds its meshes
    (importing trimesh alone takes most of a second), and it waits for its frame,
    which `start` writes on the first frame. Never drawn (an error in the storyboard,
    say), it is stopped at exit, as any helper is."""
    global _helper, _waiting
    from animator.render.strips import draw_strips

    with _lock:
        if _started or _helper is not None or not _may_launch() or _has_cache(draw_strips):
            return
        work = Path(tempfile.mkdtemp(prefix="animator-prewarm-"))
        try:
            proc = _popen(work)
        except Exception:
            shutil.rmtree(work, ignore_errors=True)
            return
        _helper, _waiting = (proc, work), True
        atexit.register(_stop)


def _popen(work: Path) -> subprocess.Popen:
    """The helper process on folder `work`. Run in its folder: from the current folder
    a source tree of animator there would be imported instead of this one (whose cache
    files are the ones to take)."""
    return subprocess.Popen([sys.executable, "-c", _HELPER, str(work)], cwd=work,
                            env=environment(work), stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _launch(state, export: bool, linear, add: bool, late: bool = False) -> None:
    global _helper, _row_mine, _pending, _waiting
    from animator.render.shading import shade_row
    from animator.render.strips import draw_strips

    if _waiting and _helper is not None:  # launched early (`early`): its frame now
        _waiting = False
        proc, work = _helper
        try:
            _row_mine = _has_cache(shade_row) and claim(work, ROW_SHADER)
            write_frame(work, state, export, linear, add)
        except Exception:
            _stop()
        return
    if not _may_launch():
        return
    if not late and _has_cache(draw_strips):
        _pending = (state, export, linear, add)  # for `wait`: another kind, maybe
        return
    work = Path(tempfile.mkdtemp(prefix="animator-prewarm-"))
    try:
        # the row shader cached here already (only strips.py changed, say): this
        # process keeps it, before the helper could begin on it (if its cache lacks
        # this frame's kind, this process compiles it, as without a helper); launched
        # late, this process has its set-up done and takes the row shader at once
        _row_mine = (late or _has_cache(shade_row)) and claim(work, ROW_SHADER)
        write_frame(work, state, export, linear, add)
        proc = _popen(work)
    except Exception:
        shutil.rmtree(work, ignore_errors=True)
        return
    _helper = (proc, work)
    atexit.register(_stop)


def prepare(work: Path, state, export: bool, linear, add: bool) -> dict[str, str]:
    """write_frame, then the helper's environment (environment)."""
    write_frame(work, state, export, linear, add)
    return environment(work)


def write_frame(work: Path, state, export: bool, linear, add: bool) -> None:
    """Write the helper's frame into `work` (frame.pickle: the state, frame.draw's
    other arguments, and this module's file, which the helper's animator must have):
    under a temporary name, then renamed, as a helper launched early waits for it."""
    spec = None if linear is None else (linear.shape, linear.dtype.str)
    temp = work / "frame.pickle.tmp"
    temp.write_bytes(pickle.dumps((state, export, spec, add, str(Path(__file__).resolve()))))
    os.replace(temp, work / "frame.pickle")


def environment(work: Path) -> dict[str, str]:
    """The helper's environment: a kernel cache of its own in `work`, no helper of its
    own, and this animator first on its path where it is not installed."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(work / "cache"), **{_OFF: "0"})
    # LLVM at -O2 rather than numba's -O3 unless the user chose a level, as in this
    # process (animator.runtime): the strip pass compiles some 15 % faster (the longer
    # of the first frame's two compiles), and draws its frames in the same time
    env.setdefault("NUMBA_OPT", LLVM_OPT)
    root = Path(__file__).resolve().parents[2]
    if root.name not in ("site-packages", "dist-packages"):
        path = os.environ.get("PYTHONPATH")
        env["PYTHONPATH"] = str(root) if not path else str(root) + os.pathsep + path
    return env


def _stop() -> None:
    """End the helper (if any) and remove its folder."""
    global _helper, _row_mine, _waiting
    if _helper is None:
        return
    proc, work = _helper
    _helper = None
    _row_mine = False
    _waiting = False
    if proc.poll() is None:
        proc.kill()
        proc.wait()
    shutil.rmtree(work, ignore_errors=True)


def wait(args: tuple) -> None:
    """Before draw_strips(*args, t): compile (or load) the row shader (args[0]) unless
    the helper has begun on it; then, if the helper compiles draw_strips for these
    argument types, wait for it and take its compiled kernels into this process's
    cache."""
    if _helper is None and _pending is not None:
        _late(args)
    if _helper is None:
        return
    with _lock:
        if _waiting:  # launched early, but its frame was never written: of no use
            _stop()
        if _helper is not None:
            _wait(args)


def _late(args: tuple) -> None:
    """The first frame of a kind this process's cache has not seen (a storyboard that
    brings shadows, textures, a point light, transparency, lines: the kernels are
    compiled for what a frame uses), where the strip pass had a cache, so `start` did
    not launch the helper: launch it now if neither the strip pass nor the row shader
    is cached for these arguments. Then, as on the first run, the helper compiles the
    strip pass while this process compiles the row shader, instead of the two one
    after the other here; its strip pass joins this process's cache (_take_kernel)."""
    global _pending
    from numba import typeof

    from animator.render.row_shader import RowShader
    from animator.render.shading import shade_row
    from animator.render.strips import draw_strips

    with _lock:
        if _pending is None:
            return
        state, export, linear, add = _pending
        _pending = None
        try:
            if not (isinstance(args[0], RowShader) and _missing(shade_row, args[0].signature())
                    and _missing(draw_strips, tuple(typeof(a) for a in (*args, 0)))):
                return
        except Exception:  # not knowable: compile here, as before
            return
        _launch(state, export, linear, add, late=True)


def _missing(dispatcher, sig) -> bool:
    """Whether `dispatcher` has neither compiled nor cached a version for `sig` (a
    tuple of argument types, or a Signature, as it is compiled with)."""
    args = tuple(sig.args) if hasattr(sig, "args") else tuple(sig)
    if args in dispatcher.overloads:
        return False
    cache = dispatcher._cache
    key = cache._index_key(sig, dispatcher.targetctx.codegen())
    return key not in cache._cache_file._load_index()


def claim(work: Path, name: str) -> bool:
    """Whether this process is the first to take kernel `name` to compile (of this
    process and the helper: the one that makes the file `claim-NAME` in `work`)."""
    try:
        os.close(os.open(work / f"claim-{name}", os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except OSError:
        return False
    return True


def _wait(args: tuple) -> None:
    from animator.render.row_shader import RowShader

    proc, work = _helper
    try:
        # the row shader (which the strip pass calls by address: row_shader.py): this
        # process compiles (or loads) it if it claimed it at the launch or claims it now,
        # that is unless the helper, done with the strip pass, has begun on it (a set-up
        # that takes longer than the strip pass, as with several shading models, leaves
        # it to the helper, and this process takes the helper's cache files of it)
        if isinstance(args[0], RowShader) and (_row_mine or claim(work, ROW_SHADER)):
            args[0].compile()
        mine = signature(args)
        sig = work / "signature"
        until = time.monotonic() + SIGNATURE_WAIT
        while not sig.exists() and proc.poll() is None and time.monotonic() < until:
            time.sleep(0.05)
        if sig.exists() and sig.read_text() == mine and proc.wait(COMPILE_WAIT) == 0:
            _take(work)
    except Exception:  # whatever went wrong, this process compiles as it would have
        pass
    finally:
        _stop()


def _take(work: Path) -> None:
    """Copy the helper's cache files of draw_strips into this process's cache (its
    compiled code holds all the kernels under it but the row shader), and of the row
    shader (shading.shade_row) when the helper compiled it. Those this process calls
    itself it compiles itself, so no two processes write one kernel's cache files."""
    from animator.render.shading import shade_row
    from animator.render.strips import draw_strips

    _take_kernel(draw_strips, Path((work / "cache_path").read_text()))
    if (work / "row_cache_path").exists():
        _take_kernel(shade_row, Path((work / "row_cache_path").read_text()))


def _take_kernel(dispatcher, theirs: Path) -> None:
    """Copy the cache files of `dispatcher` in folder `theirs` (the helper's cache) into
    this process's cache. Where this process has no valid cache of it, the files as
    they are: each written under a temporary name and renamed (another process may be
    reading them), the index last. Where it has one (a helper launched late, for a new
    kind: `_late`), each entry it lacks is added to it, through numba's own cache file
    (its index would otherwise be replaced, and the versions it lists lost)."""
    index = Path(dispatcher._cache._cache_file._index_path)
    found = theirs / index.name
    if not found.exists():
        return
    if _has_cache(dispatcher):
        _merge_kernel(dispatcher, theirs)
        return
    index.parent.mkdir(parents=True, exist_ok=True)
    stem = index.name[:-len(".nbi")]
    for source in [*theirs.glob(f"{stem}.*.nbc"), found]:
        temp = index.parent / f".{source.name}.{os.getpid()}.tmp"
        shutil.copyfile(source, temp)
        os.replace(temp, index.parent / source.name)


def _merge_kernel(dispatcher, theirs: Path) -> None:
    """The entries of `dispatcher`'s cache in folder `theirs` that this process's cache
    lacks, saved into it as numba saves a compiled version (a data file under a free
    name, then the index)."""
    import copy

    mine = dispatcher._cache._cache_file
    other = copy.copy(mine)
    other._cache_path = str(theirs)
    other._index_path = os.path.join(str(theirs), mine._index_name)
    have = mine._load_index()
    for key, name in other._load_index().items():
        if key not in have:
            mine.save(key, other._load_data(name))
