"""Benchmark: two source trees' frame times, measured in alternation.

On a shared machine the same frame can take 1.7 times longer a minute later, so two
benchmark runs one after the other compare the machine's moods, not the code. This
starts one Python per tree (each importing its own `animator`, with its own kernel
cache), warms both, then asks them in turn for a few frames of a scene, A B B A A B ...,
round after round: both see the same machine within a fraction of a second. It prints
each tree's median frame time and the median of the per-round ratios B / A with its
spread (the middle half of the rounds).

    python benchmarks/ab.py TREE_A TREE_B [--scene sphere --scene dense] [--rounds 30]
        [--python-b OTHER_VENV/bin/python] [--env-b GOMP_SPINCOUNT=0]

(the same tree twice with --env-b or --python-b compares settings or environments)

Scenes: those of benchmarks/frame_scenes.py (build_scenes), plus `dense-floor`,
`crowd-spot`, `point-floor` (shadows on; `-plain` for the same without, `-turning`
for each object turning about its own Y axis 2 degrees a frame, so their maps are
drawn again every frame), `dense-floor-morphing` (its sphere squashing, as a morph
blends it: new vertices every frame), `textured`, `dense-flat`,
`dense-gouraud`, `dense-floor-flat`, `dense-floor-gouraud` (shadow receivers lit at
faces or vertices), and `sphere-dither` and `dense-dither` (dithered, as a storyboard's sRGB
frames are by default).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

#: The worker: builds the scenes with its own tree's code, then answers
#: "scene frames" lines with the frames' times (seconds, JSON).
_WORKER = r"""
import dataclasses, json, sys, time
sys.path.insert(0, "benchmarks")
import frame_scenes as fs
from animator.render import render
scenes = dict(fs.build_scenes())
shadowed = fs.shadow_scenes(True)
for name, state in shadowed.items():
    scenes[name] = state
    # the maps drawn again every frame
    scenes[name + "-turning"] = [fs.turned(state, a) for a in range(0, 60, 2)]
for name, state in fs.shadow_scenes(False).items():
    scenes[name + "-plain"] = state
scenes["dense-floor-morphing"] = fs.squashing(shadowed["dense-floor"])
scenes["textured"] = fs.textured_sphere_frame()
for model in ("flat", "gouraud"):
    scenes["dense-" + model] = fs.sphere_frame(6, shading=model)
    # shadow receivers lit at faces or vertices (shading._receiver_run)
    floor = scenes["dense-floor"]
    scenes["dense-floor-" + model] = dataclasses.replace(floor, objects=tuple(
        dataclasses.replace(o, material=dataclasses.replace(o.material, shading=model))
        for o in floor.objects))
for name in ("sphere", "dense"):  # dithered, as a storyboard's sRGB frames are
    scenes[name + "-dither"] = dataclasses.replace(scenes[name], dither=True)
wanted = sys.argv[1].split(",")
states = {name: s if isinstance(s, list) else [s] for name, s in scenes.items()}
drawn = dict.fromkeys(states, 0)


def draw(name):
    render(states[name][drawn[name] % len(states[name])])
    drawn[name] += 1


for name in wanted:
    draw(name)  # compile or load the kernels, size the buffers
    draw(name)
print("ready", flush=True)
for line in sys.stdin:
    name, count = line.split()
    times = []
    for _ in range(int(count)):
        t = time.perf_counter()
        draw(name)
        times.append(time.perf_counter() - t)
    print(json.dumps(times), flush=True)
"""


def _start(tree: Path, scenes: list[str], python: str, extra: list[str]) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(tree))
    env.update(item.split("=", 1) for item in extra)
    proc = subprocess.Popen([python, "-c", _WORKER, ",".join(scenes)], cwd=tree,
                            env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            text=True)
    return proc


def _ask(proc: subprocess.Popen, scene: str, frames: int) -> list[float]:
    proc.stdin.write(f"{scene} {frames}\n")
    proc.stdin.flush()
    return json.loads(proc.stdout.readline())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    parser.add_argument("--scene", action="append", help="default: sphere, dense, crowd")
    parser.add_argument("--rounds", type=int, default=30)
    parser.add_argument("--frames", type=int, default=5, help="frames per turn")
    parser.add_argument("--python-b", default=sys.executable,
                        help="B's interpreter (another environment), default this one")
    parser.add_argument("--env-b", action="append", default=[], metavar="NAME=VALUE",
                        help="a variable set for B only (a thread setting, say)")
    args = parser.parse_args(argv)
    scenes = args.scene or ["sphere", "dense", "crowd"]
    procs = [_start(args.a.resolve(), scenes, sys.executable, []),
             _start(args.b.resolve(), scenes, args.python_b, args.env_b)]
    for proc in procs:  # warm-ups one after the other: a cold cache compiles
        if proc.stdout.readline().strip() != "ready":
            print("a worker failed to start", file=sys.stderr)
            return 1
    print(f"A = {args.a}, B = {args.b}; {args.rounds} rounds of {args.frames} frames "
          f"each, in turn (the median frame of each turn)")
    print(f"{'scene':14s}{'A ms':>9s}{'B ms':>9s}{'B / A':>8s}  middle half of B / A")
    for scene in scenes:
        per = ([], [])
        ratios = []
        for r in range(args.rounds):
            order = (0, 1) if r % 2 == 0 else (1, 0)
            got = {}
            for i in order:
                got[i] = statistics.median(_ask(procs[i], scene, args.frames))
                per[i].append(got[i])
            ratios.append(got[1] / got[0])
        q = statistics.quantiles(ratios, n=4)
        print(f"{scene:14s}{1e3 * statistics.median(per[0]):9.2f}"
              f"{1e3 * statistics.median(per[1]):9.2f}{statistics.median(ratios):8.3f}"
              f"  {q[0]:.3f} .. {q[2]:.3f}")
    for proc in procs:
        proc.stdin.close()
        proc.wait()
    return 0


if __name__ == "__main__":
    sys.exit(main())
