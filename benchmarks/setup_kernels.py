"""Benchmark: the set-up kernels run as tasks, and what a launch of tasks costs.

Prints, for each scene of benchmarks/frame_scenes.py asked for, the face set-up
(raster.setup_faces) of one frame on one thread and on every thread
(tasks.run_on_threads), median wall milliseconds over `--runs`
calls with the frame's own arguments; then what one launch costs with nothing to do:
run_on_threads on every thread against a numba parallel loop of as many tasks (the
set-up kernels were parallel loops before they were tasks: tasks.py, lean.py).

    python benchmarks/setup_kernels.py [--scene dense --scene sphere] [--runs 40]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))


def _setup_args(state):
    """setup_faces' arguments for `state` (its counter left off), from one frame."""
    from animator.render import frame, raster, tasks
    from animator.render.pipeline import workspace

    seen = {}
    run = tasks.run_on_threads

    def capture(kernel, args, threads):
        if kernel is raster.setup_faces:
            seen["args"] = args[:-1]
        run(kernel, args, threads)

    tasks.run_on_threads = capture
    try:
        frame.draw(state, workspace())
    finally:
        tasks.run_on_threads = run
    return seen["args"]


def _median_ms(call, runs: int) -> float:
    call()
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        call()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", action="append", help="default: sphere, dense, crowd")
    parser.add_argument("--runs", type=int, default=40)
    args = parser.parse_args(argv)

    import numba
    import numpy as np

    import frame_scenes
    from animator import runtime
    from animator.render import raster, tasks

    runtime.choose()
    threads = numba.get_num_threads()
    scenes = dict(frame_scenes.build_scenes())
    print(f"face set-up (raster.setup_faces), median ms of {args.runs} calls; "
          f"{threads} threads")
    print(f"{'scene':<12}{'faces':>8}{'1 thread':>10}{f'{threads} threads':>12}")
    for name in args.scene or ["sphere", "dense", "crowd"]:
        kargs = _setup_args(scenes[name])

        def on(n, kargs=kargs):
            tasks.run_on_threads(raster.setup_faces, (*kargs, tasks.new_counter()), n)

        one = _median_ms(lambda: on(1), args.runs)
        every = _median_ms(lambda: on(threads), args.runs)
        print(f"{name:<12}{kargs[0].shape[0]:>8}{one:>10.3f}{every:>12.3f}")

    @numba.njit(nogil=True)
    def nothing(counter, out, t):
        while tasks.fetch_add(counter) < out.shape[0]:
            pass

    @numba.njit(parallel=True)
    def nothing_parallel(out):
        for c in numba.prange(out.shape[0]):
            out[c] = c

    out = np.zeros(4 * threads)
    launch = _median_ms(lambda: tasks.run_on_threads(nothing, (tasks.new_counter(), out),
                                                     threads), 20 * args.runs)
    loop = _median_ms(lambda: nothing_parallel(out), 20 * args.runs)
    print(f"a launch with nothing to do: run_on_threads {1e3 * launch:.1f} us, "
          f"a numba parallel loop {1e3 * loop:.1f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
