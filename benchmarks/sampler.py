"""Benchmark: the texture sampler alone, ns a pixel for each filter.

Calls `sampling.texel_run` on runs of 256 pixels, one thread, with the dense
benchmark scene's 1024^2 texture (benchmarks/frame_scenes.py, repeat 4 x 2) and
triangle planes like the dense sphere's (a triangle every 4 pixels, levels of detail
about 1 to 3): the figure to watch when the sampler's loops are changed, apart from
the raster and the shading around it (`benchmarks/render.py --only-textures` gives
the whole frame's).

    python benchmarks/sampler.py [--rows 300] [--repeats 7]
"""
from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def planes(triangles: int = 64, seed: int = 0) -> np.ndarray:
    """UV planes (raster._uv_planes' u / w, v / w, 1 / w over pixels) of `triangles`
    receding triangles, their texel footprints some 2 to 8 texels of level 0."""
    rng = np.random.default_rng(seed)
    tpl = np.zeros((triangles, 9))
    for r in range(triangles):
        tpl[r] = [0.1 * r, 0.0005 * (1 + 3 * rng.random()), 0.0005, 0.2, 0.0003,
                  0.0004 * (1 + 2 * rng.random()), 1.0 + 0.1 * rng.random(), 1e-4, 2e-4]
    return tpl


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=300, help="rows of 1,024 pixels a repeat")
    parser.add_argument("--repeats", type=int, default=7, help="timed repeats (the median)")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(HERE))
    sys.path.insert(0, str(HERE.parent))
    from numba import njit

    from animator.render import sampling
    from frame_scenes import textured_sphere_frame

    texture = textured_sphere_frame().objects[0].material.texture
    tpl = planes()
    ids = np.tile(np.repeat(np.arange(tpl.shape[0], dtype=np.int32), 4), 8)[:1280].copy()
    out = np.zeros((3, 256), np.float32)
    run = sampling.texel_run

    @njit
    def rows(n, tpl, ids, tex, ttab, tlev, out):
        acc = 0.0
        for y in range(n):
            for x0 in range(0, 1024, 256):
                run(256, x0, float(y % 700), ids, tpl, 0, 0, 0.0, 0.0, 4.0, 2.0, tex, ttab,
                    tlev, out)
                acc += out[0, 7]
        return acc

    print(f"texel_run alone, one thread, runs of 256 pixels, {args.rows} rows of 1,024 "
          f"pixels; median of {args.repeats}")
    for name in ("nearest", "bilinear", "trilinear"):
        tex, ttab, tlev = sampling.pack_textures([dataclasses.replace(texture, filter=name)])
        rows(2, tpl, ids, tex, ttab, tlev, out)  # compiled
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            rows(args.rows, tpl, ids, tex, ttab, tlev, out)
            times.append(time.perf_counter() - t0)
        ns = 1e9 * statistics.median(times) / (args.rows * 1024)
        print(f"  {name:<10}{ns:7.1f} ns a pixel")


if __name__ == "__main__":
    main()
