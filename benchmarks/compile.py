"""Benchmark: what the first run pays for compiling the renderer, kernel by kernel.

Renders one frame of a storyboard (the sphere of benchmarks/render.py unless a file is
given) in a fresh Python with NUMBA_CACHE_DIR pointing at an empty folder, so every
kernel it uses is compiled, and prints numba's compile events: each kernel's compile
time with the kernels compiled inside it indented under it, then the first frame's
wall time and the same frame again (compiled). The figures the speed issue asks for
first ("measure it per kernel") and the ones to watch when kernels are restructured.

    python benchmarks/compile.py [STORYBOARD] [--at 0.5]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: Run in the fresh interpreter: listen to numba's compile events around one frame.
_CHILD = r"""
import sys, time
from fractions import Fraction
t0 = time.perf_counter()
import animator
from numba.core import event
from animator.render import render
imported = time.perf_counter() - t0
sb = animator.load(sys.argv[1])
state = animator.timeline(sb).at(Fraction(sys.argv[2]))


class Listener(event.Listener):
    def __init__(self):
        self.stack, self.rows = [], []

    def on_start(self, ev):
        self.rows.append(None)  # filled in at the end, in the order compiles began
        self.stack.append((len(self.rows) - 1, time.perf_counter(), time.thread_time()))

    def on_end(self, ev):
        row, start, cpu = self.stack.pop()
        dispatcher = ev.data.get("dispatcher")
        func = getattr(dispatcher, "py_func", None)
        name = f"{func.__module__}.{func.__qualname__}" if func else str(dispatcher)
        self.rows[row] = (len(self.stack), time.perf_counter() - start,
                          time.thread_time() - cpu, name)


listener = Listener()
with event.install_listener("numba:compile", listener):
    t = time.perf_counter()
    c = time.process_time()
    render(state)
    first = time.perf_counter() - t
    first_cpu = time.process_time() - c
t = time.perf_counter()
render(state)
again = time.perf_counter() - t
for depth, seconds, cpu, name in listener.rows:
    print(f"ROW\t{depth}\t{seconds:.3f}\t{cpu:.3f}\t{name}")
print(f"SUM\t{imported:.3f}\t{first:.3f}\t{again:.4f}\t{first_cpu:.3f}")
"""


def _sphere(folder: Path) -> Path:
    sys.path.insert(0, str(HERE))
    from render import sphere_board  # the benchmark's own sphere

    path = folder / "sphere.yaml"
    path.write_text(sphere_board())
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("storyboard", nargs="?", help="default: the benchmark's sphere")
    parser.add_argument("--at", default="0", help="the frame's time in seconds (default 0)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        board = Path(args.storyboard).resolve() if args.storyboard else _sphere(folder)
        cache = folder / "numba-cache"
        cache.mkdir()
        env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
        done = subprocess.run([sys.executable, "-c", _CHILD, str(board), args.at], env=env,
                              capture_output=True, text=True)
        if done.returncode:
            sys.stderr.write(done.stderr)
            return done.returncode
    rows = [line.split("\t")[1:] for line in done.stdout.splitlines() if line.startswith("ROW")]
    imported, first, again, first_cpu = next(line.split("\t")[1:] for line in done.stdout.splitlines()
                                  if line.startswith("SUM"))
    print(f"First frame of {board.name} with an empty kernel cache (NUMBA_CACHE_DIR empty)")
    print("(wall: seconds on the clock; cpu: the compiling thread's CPU seconds, the figure")
    print(" to compare on a busy machine, where the wall time also counts other programs)")
    print(f"{'wall s':>8}{'cpu s':>8}  kernel (kernels compiled inside it indented)")
    top = top_cpu = 0.0
    for depth, seconds, cpu, name in rows:
        depth = int(depth)
        top += float(seconds) if depth == 0 else 0.0
        top_cpu += float(cpu) if depth == 0 else 0.0
        print(f"{float(seconds):>8.2f}{float(cpu):>8.2f}  {'  ' * depth}"
              f"{name.removeprefix('animator.')}")
    print(f"{top:>8.2f}{top_cpu:>8.2f}  all kernels (the top-level rows' sum)")
    print(f"  import {float(imported):.2f} s; first frame {float(first):.2f} s wall, "
          f"{float(first_cpu):.2f} s CPU; the same frame again {1e3 * float(again):.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
