"""The helper process of prewarm.py: the first frame reduced, the strip pass compiled.

Run as `python -c prewarm._HELPER FOLDER` (prewarm.start; `run`): reads FOLDER/frame.pickle
(the frame state and frame.draw's other arguments), draws the frame reduced to one
triangle an object with every set-up kernel run as plain Python, writes the strip
pass's argument types to FOLDER/signature, compiles draw_strips for them (into the
helper's own NUMBA_CACHE_DIR; not run: that would need the row shader it calls), and
writes FOLDER/cache_path: the folder of that cache that holds draw_strips. Then, unless
the process that asked has claimed it (prewarm.claim), it compiles the row shader and
writes FOLDER/row_cache_path.
"""
from __future__ import annotations

import os
import pickle
import sys
import time
import traceback
from pathlib import Path

from animator.render import prewarm
from animator.render.prewarm import signature


def _tiny(state):
    """`state` with each object reduced to its first face (three vertices): the same
    kinds of arrays, materials, lights, shadows and textures."""
    import dataclasses

    import numpy as np

    objs = []
    for o in state.objects:
        if len(o.faces):
            keep = np.asarray(o.faces[0], np.int64)
            faces = np.array([[0, 1, 2]], dtype=o.faces.dtype)
        elif len(o.vertices) >= 2:
            keep = np.arange(2)
            faces = o.faces[:0]
        else:
            objs.append(o)
            continue
        edges = np.array([[0, 1]], dtype=o.edges.dtype) if len(o.edges) else o.edges
        objs.append(dataclasses.replace(
            o, vertices=np.ascontiguousarray(o.vertices[keep]), faces=faces,
            vertex_normals=np.ascontiguousarray(o.vertex_normals[keep]), edges=edges,
            face_edges=None, uvs=None if o.uvs is None else np.ascontiguousarray(o.uvs[keep])))
    # a small frame and small maps: the set-up's Python loops over pixels and texels
    # stay short (the sizes are values, not types)
    return dataclasses.replace(state, objects=tuple(objs), size=(16, 16),
                               shadow_map_size=min(int(state.shadow_map_size), 16))


def _as_python() -> list:
    """Every kernel run as plain Python from now on (this process), until the returned
    list is handed to _restore: the set-up kernels' Python bodies call the helpers by
    their module names, so those are swapped too; the strip pass must be compiled with
    the real ones (numba reads a kernel's globals when it compiles it)."""
    from numba.core.dispatcher import Dispatcher

    from animator.render import (lines, pipeline, raster, sampling, shading, shadows,
                                 visibility)

    swapped = []
    for mod in (pipeline, raster, shading, lines, shadows, visibility, sampling):
        for name, value in list(vars(mod).items()):
            if isinstance(value, Dispatcher):
                swapped.append((mod, name, value))
                setattr(mod, name, value.py_func)
    # the kernel-only helpers: what their compiled versions do, in Python
    for mod, name, stand_in in (
            (shading, "_visibility_if", lambda shon, n, fs, slot, sh, every, me: False),
            (shading, "_texel_run_if", lambda *args: None),
            (raster, "fetch_add", _fetch_add), (shading, "fetch_add", _fetch_add)):
        swapped.append((mod, name, getattr(mod, name)))
        setattr(mod, name, stand_in)
    return swapped


def _fetch_add(counter):
    """tasks.fetch_add in Python (one thread: no atomics needed)."""
    value = int(counter[0])
    counter[0] += 1
    return value


def _restore(swapped: list) -> None:
    for mod, name, value in swapped:
        setattr(mod, name, value)


def _frame_written(work: Path) -> bool:
    """Wait for FOLDER/frame.pickle (a helper launched early, prewarm.early, starts
    before the frame is known), meanwhile setting up numba's compiler (its typing and
    target contexts: some tenths of a second of the first compile) so that the strip
    pass's compile begins at once. False if the process that launched this one ends
    first."""
    frame = work / "frame.pickle"
    if frame.exists():
        return True
    parent = os.getppid()
    try:
        from numba.core.registry import cpu_target

        cpu_target.typing_context.refresh()
        cpu_target.target_context.refresh()
    except Exception:  # noqa: BLE001 - only a head start
        pass
    while not frame.exists():
        if os.getppid() != parent:
            return False
        time.sleep(0.02)
    return True


def main(folder: str) -> int:
    """The helper: draw the reduced frame, draw_strips compiled (and the row shader,
    if unclaimed); say where their cache is."""
    import numpy as np
    from numba import typeof

    from animator.render import frame, tasks
    from animator.render.pipeline import workspace
    from animator.render.shading import shade_row
    from animator.render.strips import draw_strips

    work = Path(folder)
    if not _frame_written(work):
        return 5  # the process that asked is gone
    state, export, spec, add, theirs = pickle.loads((work / "frame.pickle").read_bytes())
    if str(Path(prewarm.__file__).resolve()) != theirs:
        return 4  # another copy of animator than the one that asked: of no use to it
    swapped = _as_python()
    run = tasks.run_on_threads
    shaders = []

    def announce(kernel, args, threads):
        if kernel is draw_strips:
            _restore(swapped)
            (work / "signature.tmp").write_text(signature(args))
            os.replace(work / "signature.tmp", work / "signature")
            # compiled, not run: running it would need the row shader (args[0])
            # compiled first, which the process that asked does meanwhile, or this
            # one once done with the strip pass (below)
            kernel.compile(tuple(typeof(a) for a in (*args, 0)))
            shaders.append(args[0])
            return
        run(kernel, args, 1)

    tasks.run_on_threads = announce
    tiny = _tiny(state)
    # a linear frame the reduced frame's size, with as many channels as the real one's
    linear = None if spec is None else np.zeros((tiny.size[1], tiny.size[0], spec[0][2]),
                                                np.dtype(spec[1]))
    frame.draw(tiny, workspace(), export=export, linear=linear, add=add)
    # where its cache of draw_strips is (under NUMBA_CACHE_DIR, by the source's path)
    (work / "cache_path").write_text(str(draw_strips._cache._cache_path))
    # the row shader too, unless the process that asked has begun on it
    if shaders and prewarm.claim(work, prewarm.ROW_SHADER):
        shaders[0].compile()
        (work / "row_cache_path").write_text(str(shade_row._cache._cache_path))
    return 0


def run(folder: str) -> None:
    """main(folder), then the process ends at once with its exit code (os._exit). The
    process that launched this one waits for it to end before it takes its cache files,
    and Python's own exit, tearing down an interpreter that has just compiled the strip
    pass, took 0.7-1.0 s of the sphere's first still. Everything main writes is closed
    when it returns (numba's cache files are written as each kernel is compiled)."""
    code = 1
    try:
        code = main(folder)
    except BaseException:  # noqa: BLE001 - said on stderr, as Python would
        traceback.print_exc()
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(code)

