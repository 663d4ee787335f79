"""Motion blur's cost: milliseconds per frame without blur and with `samples` renders.

    python benchmarks/motion_blur.py [--runs 5] [--samples 8]

The scene: the dense benchmark sphere (icosphere subdivisions 6, 81,920 faces, Phong,
1280x720) moving across the view, as a storyboard; each row is the median over
`--runs` of `animator.render_frame` at one time (so the blur's averaging and the
frame state builds are counted, as a render counts them). The issue's goal is at most
8.5 x one frame for 8 samples: the renders themselves are 8 x, the rest is adding
the sub-frames' linear rows into one sum and encoding it once (blur.py). Figures for notes are measured on a quiet
machine.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import animator  # noqa: E402
from animator.storyboard.loader import loads  # noqa: E402

BOARD = """
output: {{size: [1280, 720], fps: 30, duration: 1s}}
render: {{shading: phong, motion_blur: {blur}}}
camera: {{position: [0, 0, 3]}}
lights: {{sun: {{type: directional, direction: [1, -1, -1]}}}}
objects:
  ball:
    mesh: {{icosphere: {{subdivisions: 6, radius: 1}}}}
    material: {{specular: 0.5}}
keyframes:
  - at: 0s
    ball: {{position: [-1, 0, 0]}}
  - at: 1s
    ball: {{position: [1, 0, 0]}}
"""


def ms_per_frame(samples: int, runs: int) -> float:
    blur = f"{{samples: {samples}, shutter: 0.5}}" if samples > 1 else "null"
    tl = animator.timeline(loads(BOARD.format(blur=blur), "bench.yaml"))
    animator.render_frame(tl, 0.5)  # compile, warm the buffers
    times = []
    for i in range(runs):
        start = time.perf_counter()
        animator.render_frame(tl, 0.5 + i / 1000)
        times.append(time.perf_counter() - start)
    return 1000 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--samples", type=int, default=8)
    args = parser.parse_args()
    one = ms_per_frame(1, args.runs)
    blurred = ms_per_frame(args.samples, args.runs)
    print(f"{'scene':<28}{'ms/frame':>10}{'x one frame':>13}")
    print(f"{'dense, no blur':<28}{one:>10.1f}{1.0:>13.2f}")
    print(f"{f'dense, {args.samples} samples':<28}{blurred:>10.1f}{blurred / one:>13.2f}")


if __name__ == "__main__":
    main()
