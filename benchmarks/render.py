"""Benchmark: every figure of the speed issue, in one run.

    python benchmarks/render.py [--runs N] [--video-runs N] [--skip-video] [--skip-startup]
                                [--skip-scaling] [--skip-farm]
                                [--only-shadows] [--only-textures]

Prints, for this machine (core count, numba threads and threading layer, load):
- per-frame medians of the benchmark scenes (benchmarks/frame_scenes.py): sphere at
  1280x720 and 640x480, dense (81,920 faces), crowd, all Phong at 1280x720; dense under
  gouraud and flat; dense at 1920x1080; dense turning (a new world matrix every frame);
- the stage split of each (gather, setup, raster, shading, encoding) and its slowest;
- gouraud and flat against Phong, the three drawn in turn (the ratio per round);
- the baseline: the same scenes drawn by Mesa llvmpipe through moderngl's headless EGL
  context with an equivalent Phong shader (benchmarks/llvmpipe.py), and our time over
  llvmpipe's (skipped, saying why, where EGL or moderngl is missing);
- end to end: `animator render` of a 10 s, 30 fps, 1280x720 storyboard of the dense
  scene turning, as a fresh process: wall time, frames/s, x real time; beside ffmpeg
  alone encoding the very same frames (rendered once to a raw file) with the very same
  command VideoWriter runs (the default quality's x264 preset and CRF); its floor (a
  fresh process's warm start-up to its first frame + the frames' draw in one process +
  ffmpeg alone) and the render's ratio to it, and the time stage by stage (import,
  load, timeline, checks, first frame; per frame the timeline, draw and conversion;
  encoding; the rest: pipe, join and what did not overlap) with the slowest;
- Timeline.at for the 100-object crowd storyboard, batched beside the per-track path;
- per frame through `animator.render_frame(storyboard, t)` (timeline included) of the
  sphere, dense and crowd (100 separate objects under a parent) storyboards, beside
  llvmpipe drawing the same frame state;
- start-up: `animator still` of the sphere scene, first run (empty kernel and mesh
  caches: every kernel compiled) and second run (cached), warm (median of 5) beside an
  empty mesh cache, the imports alone, and a warm still's stages in one process;
- memory: peak RSS of the animator process (ffmpeg not counted) rendering 31 and 301
  frames at 1280x720, and 31 frames at 1920x1080 (`--workers 1`: drawn in that process);
- shadows: the shadow scenes of benchmarks/frame_scenes.py (the dense sphere on a floor
  under a directional light with shadows; the crowd before a backdrop under a spot
  with shadows; the dense sphere on a floor under a point light with shadows), ms per frame beside the same scene without shadows, their ratio
  (goal: at most 1.6), and the shadow-map pass alone;
- textures: the dense scene untextured and with a 1024^2 trilinear texture
  (benchmarks/frame_scenes.py), drawn in turn, and their ratio (goal: at most 1.3);
- scaling: ms per frame for icosphere subdivisions 3..7 and for 640x360 .. 3840x2160;
- the same 10 s render in this process (`--workers 1`, the default), on 2 local
  worker processes (`--workers 2`) and on a LocalCluster of 2 single-threaded Dask
  worker processes (`--scheduler`; skipped without dask).

The machine may be shared: figures are medians of several runs, and the load average
is printed before and after.
"""
from __future__ import annotations

import argparse
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import types
from fractions import Fraction
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT))

import animator.runtime  # noqa: E402,F401  (thread settings before numpy/numba load)

DENSE_TURNING = """\
version: 1
title: dense sphere turning (benchmark)
output: {{size: [{w}, {h}], fps: 30, duration: {seconds}s}}
render: {{shading: phong, ambient: 0.25, antialias: 1}}
camera: {{position: [0, 0, 3], look_at: [0, 0, 0], fov: 45}}
lights:
  sun: {{type: directional, direction: [1, -1, -1]}}
materials:
  white: {{color: white, diffuse: 0.8, specular: 0.5, shininess: 8}}
objects:
  dense: {{mesh: {{icosphere: {{subdivisions: 6, radius: 1}}}}, material: white, smooth: true}}
keyframes:
  - at: 0s
  - at: {seconds}s
    dense: {{rotation: [30, {degrees}, 0]}}
"""

SPHERE_STILL = """\
version: 1
title: sphere (benchmark)
output: {size: [1280, 720], fps: 30, duration: 1s}
render: {shading: phong, ambient: 0.25, antialias: 1}
camera: {position: [0, 0, 3], look_at: [0, 0, 0], fov: 45}
lights:
  sun: {type: directional, direction: [1, -1, -1]}
materials:
  white: {color: white, diffuse: 0.8, specular: 0.5, shininess: 8}
objects:
  ball: {mesh: {icosphere: {subdivisions: 4, radius: 1}}, material: white, smooth: true}
"""


def dense_board(seconds: int = 10, size=(1280, 720)) -> str:
    return DENSE_TURNING.format(w=size[0], h=size[1], seconds=seconds, degrees=36 * seconds)


def crowd_board(seconds: int = 2) -> str:
    """The crowd scene (frame_scenes.py) as a storyboard: 100 separate icospheres
    (subdivisions 2, radius 0.4, a 10 x 10 grid spaced 1.0) under one empty parent that
    turns; every ball moves, turns and grows on its own keys (301 tracks)."""
    grid = [(i, j) for j in range(10) for i in range(10)]
    lines = ["version: 1", "title: crowd of 100 objects (benchmark)",
             f"output: {{size: [1280, 720], fps: 30, duration: {seconds}s}}",
             "render: {shading: phong, ambient: 0.25, antialias: 1}",
             "camera: {position: [0, 0, 12], look_at: [0, 0, 0], fov: 45}",
             "lights:", "  sun: {type: directional, direction: [1, -1, -1]}",
             "materials:", "  white: {color: white, diffuse: 0.8, specular: 0.5, shininess: 8}",
             "objects:", "  crowd: {mesh: none}"]
    lines += [f"  ball{i}{j}: {{mesh: {{icosphere: {{subdivisions: 2, radius: 0.4}}}}, "
              f"material: white, smooth: true, parent: crowd, position: [{i - 4.5}, {j - 4.5}, 0]}}"
              for i, j in grid]
    lines += ["keyframes:", "  - at: 0s", f"  - at: {seconds}s", "    crowd: {rotation: [0, 0, 30]}"]
    lines += [f"    ball{i}{j}: {{position: [{i - 4.5}, {j - 4.5}, {0.1 * ((i + j) % 5):g}], "
              f"rotation: [0, {9 * i}, {9 * j}], scale: {1 + 0.02 * i:g}, ease: in-out-cubic}}"
              for i, j in grid]
    return "\n".join(lines) + "\n"


def sphere_board(seconds: int = 2) -> str:
    """The sphere scene as a storyboard, turning (so its timeline has a track)."""
    return SPHERE_STILL.replace("duration: 1s", f"duration: {seconds}s") + (
        f"keyframes:\n  - at: 0s\n  - at: {seconds}s\n    ball: {{rotation: [0, 90, 0]}}\n")


def _load() -> str:
    return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def _cpu_model() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "?"


def header() -> None:
    import llvmlite
    import numba
    import numpy

    from animator import runtime

    cores = os.cpu_count()
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else cores
    print(f"machine: {_cpu_model()}, {cores} cores ({usable} usable), Python "
          f"{platform.python_version()}, numpy {numpy.__version__}, numba {numba.__version__}"
          f" (llvmlite {llvmlite.__version__})")
    print(f"numba: {numba.get_num_threads()} threads, threading layer "
          f"{runtime.threading_layer()}; {runtime.describe()}")
    print(_load())


# ---------------------------------------------------------------- frames


def _time(state, runs: int, render) -> tuple[float, float]:
    render(state)  # warm-up: load the cached kernels, size the buffers
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        render(state)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times), 1e3 * min(times)


def _stages(state, runs: int) -> dict[str, float]:
    """Median ms of gather, setup (colors, triangles, lines), raster, shading, encoding."""
    from animator.render.frame import draw
    from animator.render.pipeline import workspace

    ws = workspace()
    out = {}
    samples: dict[str, list[float]] = {}
    for upto in (1, 2, 3):
        draw(state, ws, upto=upto)
        for _ in range(runs):
            times: dict[str, float] = {}
            draw(state, ws, upto=upto, times=times)
            samples.setdefault(f"strips{upto}", []).append(times["strips"])
            if upto == 3:
                for key in ("gather", "colors", "setup", "lines"):
                    samples.setdefault(key, []).append(times[key])
    med = {k: 1e3 * statistics.median(v) for k, v in samples.items()}
    out["gather"] = med["gather"]
    out["setup"] = med["colors"] + med["setup"] + med["lines"]
    out["raster"] = med["strips1"]
    out["shading"] = max(med["strips2"] - med["strips1"], 0.0)
    out["encoding"] = max(med["strips3"] - med["strips2"], 0.0)
    return out


def frame_scenes():
    from frame_scenes import build_scenes, sphere_frame

    scenes = build_scenes()
    return {
        "sphere": scenes["sphere"],
        "sphere-640": scenes["sphere-640"],
        "dense": scenes["dense"],
        "crowd": scenes["crowd"],
        "dense-gouraud": sphere_frame(6, shading="gouraud"),
        "dense-flat": sphere_frame(6, shading="flat"),
        "dense-1080p": sphere_frame(6, (1920, 1080)),
    }


def frame_figures(runs: int) -> dict[str, float]:
    from animator.render import render
    from frame_scenes import turned

    scenes = frame_scenes()
    print()
    print(f"Per frame (median of {runs} after a warm-up; Phong unless named)")
    print(f"{'scene':<15}{'size':>10}{'faces':>8}{'median ms':>11}{'min ms':>8}   stages ms "
          "(gather / setup / raster / shading / encoding)   slowest")
    medians = {}
    for name, state in scenes.items():
        med, best = _time(state, runs, render)
        medians[name] = med
        st = _stages(state, max(5, runs // 2))
        slowest = max(st, key=st.get)
        faces = sum(len(o.faces) for o in state.objects)
        w, h = state.size
        print(f"{name:<15}{f'{w}x{h}':>10}{faces:>8}{med:>11.2f}{best:>8.2f}   "
              + " / ".join(f"{st[k]:.2f}" for k in ("gather", "setup", "raster", "shading",
                                                    "encoding"))
              + f"   {slowest}")
    # a new world matrix every frame: nothing of the last frame's transforms is reused
    dense = scenes["dense"]
    frames = [turned(dense, 1.2 * k) for k in range(runs + 1)]
    render(frames[0])
    times = []
    for f in frames[1:]:
        t0 = time.perf_counter()
        render(f)
        times.append(time.perf_counter() - t0)
    medians["dense-turning"] = 1e3 * statistics.median(times)
    print(f"{'dense-turning':<15}{'1280x720':>10}{81920:>8}{medians['dense-turning']:>11.2f}"
          f"{1e3 * min(times):>8.2f}   (world matrix new every frame)")
    return medians


def shading_models(runs: int) -> None:
    """Gouraud and flat against Phong on the dense scene, frames of the three drawn in
    turn (so that a change in the machine's load hits all three alike): the median of
    the per-round ratios."""
    from animator.render import render

    scenes = frame_scenes()
    models = {"phong": scenes["dense"], "gouraud": scenes["dense-gouraud"],
              "flat": scenes["dense-flat"]}
    for state in models.values():
        render(state)
    times: dict[str, list[float]] = {name: [] for name in models}
    for _ in range(3 * runs):
        for name, state in models.items():
            t0 = time.perf_counter()
            render(state)
            times[name].append(time.perf_counter() - t0)
    print("Shading models, dense scene, drawn in turn "
          f"({3 * runs} rounds): median ms, and the median per-round ratio to Phong")
    for name, ts in times.items():
        ratio = statistics.median(a / b for a, b in zip(ts, times["phong"]))
        print(f"  {name:<8}{1e3 * statistics.median(ts):>7.2f} ms   {ratio:.3f} x Phong"
              + ("   (target <= 1)" if name != "phong" else ""))


def baseline(runs: int, medians: dict[str, float]):
    """Our per-frame medians over llvmpipe's; returns the llvmpipe Baseline (None
    where it cannot run)."""
    import llvmpipe

    print()
    why = llvmpipe.available()
    if why:
        print(f"llvmpipe baseline: skipped: {why}")
        return None
    base = llvmpipe.Baseline()
    scenes = frame_scenes()
    print(f"Baseline: {base.renderer} via moderngl EGL, same scenes, per-pixel Phong "
          f"(LP_NUM_THREADS={os.environ.get('LP_NUM_THREADS', 'default: all cores')})")
    print(f"{'scene':<15}{'ours ms':>9}{'llvmpipe ms':>13}{'ours/llvmpipe':>15}")
    for name in ("sphere", "sphere-640", "dense", "crowd", "dense-1080p"):
        ms, _ = base.time(scenes[name], runs)
        print(f"{name:<15}{medians[name]:>9.2f}{ms:>13.2f}{medians[name] / ms:>15.2f}")
    return base


# ---------------------------------------------------------------- storyboards


def _median_ms(call, args) -> float:
    times = []
    for a in args:
        t0 = time.perf_counter()
        call(a)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def timeline_figures(runs: int) -> None:
    """Timeline.at for the 100-object crowd (crowd_board: 101 objects, 301 tracks) at
    every frame's time: batched (tweening/batch.py, scene.build.FrameBuilder) beside
    at_one_by_one, the path as first written (one Track.value_at per track, the frame
    state built object by object), in the same run."""
    import animator
    from animator.storyboard.loader import loads

    tl = animator.timeline(loads(crowd_board(), "crowd.yaml"))
    times = [tl.frame_time(i) for i in range(tl.frame_count)]
    tl.at(times[1])
    tl.at_one_by_one(times[1])
    rounds = max(1, runs // 5)
    batched = statistics.median(_median_ms(tl.at, times) for _ in range(rounds))
    one = statistics.median(_median_ms(tl.at_one_by_one, times[::4]) for _ in range(rounds))
    print()
    print(f"Timeline.at, crowd storyboard ({len(tl.scene.objects)} objects, {len(tl.tracks)} "
          f"tracks), median over its {len(times)} frame times ({rounds} rounds)")
    print(f"  batched      : {batched:7.3f} ms   (target <= 1 ms)")
    print(f"  one by one   : {one:7.3f} ms   (Track.value_at per track, as first written; "
          f"{one / batched:.0f} x)")


def storyboard_frames(runs: int, base) -> None:
    """Per frame through `animator.render_frame(storyboard, t)`, the path a user's
    frame takes (timeline included, t in seconds), beside llvmpipe drawing the same
    frame's state."""
    import animator
    from animator.storyboard.loader import loads

    boards = {"sphere": sphere_board(), "dense": dense_board(2), "crowd": crowd_board()}
    print()
    print(f"Per frame through animator.render_frame(storyboard, t), median of {runs} "
          "frames over the animation; llvmpipe draws the middle frame's state")
    print(f"{'scene':<15}{'ours ms':>9}{'timeline ms':>13}{'llvmpipe ms':>13}"
          f"{'ours/llvmpipe':>15}")
    for name, text in boards.items():
        sb = loads(text, f"{name}.yaml")
        tl = animator.timeline(sb)
        times = [(i % tl.frame_count) / float(tl.fps) for i in range(runs)]
        animator.render_frame(sb, times[0])  # warm-up
        ours = _median_ms(lambda t: animator.render_frame(sb, t), times)
        at = _median_ms(tl.at, times)
        if base is None:
            print(f"{name:<15}{ours:>9.2f}{at:>13.3f}{'skipped':>13}")
            continue
        ms, _ = base.time(tl.at(times[len(times) // 2]), runs)
        print(f"{name:<15}{ours:>9.2f}{at:>13.3f}{ms:>13.2f}{ours / ms:>15.2f}")


# ---------------------------------------------------------------- shadows


def shadow_figures(runs: int) -> None:
    """Each shadow scene with and without shadows, drawn in turn (so that a change in
    the machine's load hits both alike): still (the maps are kept from frame to frame)
    and turning (every object turns a little each frame: every map is drawn again);
    and the shadow-map pass alone (frame.draw's `shadows` stage), drawn and kept."""
    from animator.render import render
    from animator.render.frame import draw
    from animator.render.pipeline import workspace
    from frame_scenes import shadow_scenes, turned

    shadowed, plain = shadow_scenes(True), shadow_scenes(False)
    print()
    print(f"Shadows (1280x720, Phong, map 2048, softness 1; median of {runs} after a "
          "warm-up, the two drawn in turn; goal: ratio <= 1.6, map included)")
    print(f"{'scene':<22}{'faces':>8}{'no shadows ms':>15}{'shadows ms':>12}{'ratio':>8}")
    for name in shadowed:
        for motion in ("still", "turning"):
            if motion == "still":
                with_maps = [shadowed[name]] * (runs + 1)
                without = [plain[name]] * (runs + 1)
            else:
                with_maps = [turned(shadowed[name], 0.5 * k) for k in range(runs + 1)]
                without = [turned(plain[name], 0.5 * k) for k in range(runs + 1)]
            render(with_maps[0])
            render(without[0])
            a, b = [], []
            for x, y in zip(without[1:], with_maps[1:]):
                t0 = time.perf_counter()
                render(x)
                t1 = time.perf_counter()
                render(y)
                t2 = time.perf_counter()
                a.append(t1 - t0)
                b.append(t2 - t1)
            faces = sum(len(o.faces) for o in with_maps[0].objects)
            ratio = statistics.median(y / x for x, y in zip(a, b))
            print(f"{name + ', ' + motion:<22}{faces:>8}{1e3 * statistics.median(a):>15.2f}"
                  f"{1e3 * statistics.median(b):>12.2f}{ratio:>8.2f}")
        ws = workspace()
        kept, drawn = [], []
        for _ in range(runs):
            times: dict[str, float] = {}
            draw(shadowed[name], ws, times=times)
            kept.append(times["shadows"])
            ws.shadow_memo.clear()  # the next draw draws every map
            times = {}
            draw(shadowed[name], ws, times=times)
            drawn.append(times["shadows"])
        # the turning frames one after another in one workspace: what a moving scene
        # pays (the memo kept: empty strips and empty cube faces are not cleared again)
        ws = workspace()
        moving = []
        frames = [turned(shadowed[name], 0.5 * k) for k in range(runs + 1)]
        draw(frames[0], ws)
        for f in frames[1:]:
            times = {}
            draw(f, ws, times=times)
            moving.append(times["shadows"])
        print(f"{'':<22}map pass alone: {1e3 * statistics.median(drawn):.2f} ms drawn from "
              f"nothing, {1e3 * statistics.median(moving):.2f} ms moving, "
              f"{1e3 * statistics.median(kept):.2f} ms kept")


def texture_figures(runs: int) -> None:
    """The dense scene untextured and with a 1024^2 trilinear texture, drawn in turn:
    median ms of each and the median per-round ratio (goal <= 1.3)."""
    from animator.render import render
    from frame_scenes import sphere_frame, textured_sphere_frame

    plain, textured = sphere_frame(6), textured_sphere_frame()
    render(plain)
    render(textured)
    a, b = [], []
    for _ in range(runs):
        t0 = time.perf_counter()
        render(plain)
        t1 = time.perf_counter()
        render(textured)
        t2 = time.perf_counter()
        a.append(t1 - t0)
        b.append(t2 - t1)
    ratio = statistics.median(y / x for x, y in zip(a, b))
    print()
    print(f"Textures (1280x720, Phong; median of {runs} after a warm-up, the two drawn in "
          "turn; goal: ratio <= 1.3)")
    print(f"  {'dense':<36}{1e3 * statistics.median(a):>8.2f} ms")
    print(f"  {'dense + 1024^2 trilinear texture':<36}{1e3 * statistics.median(b):>8.2f} ms"
          f"   {ratio:.2f} x dense")


# ---------------------------------------------------------------- scaling


def scaling(runs: int) -> None:
    """ms per frame as the faces and the pixels grow; the marginal cost (the step from
    the row above) shows whether each grows linearly on top of the other's fixed part."""
    from animator.render import render
    from frame_scenes import sphere_frame

    print()
    print("Scaling: icosphere at 1280x720, by subdivisions (per-triangle cost)")
    print(f"{'subdiv':>7}{'faces':>9}{'ms':>9}{'marginal ns/face':>18}")
    last = None
    for sub in range(3, 8):
        st = sphere_frame(sub)
        ms, _ = _time(st, max(5, runs // 2), render)
        faces = len(st.objects[0].faces)
        step = f"{1e6 * (ms - last[1]) / (faces - last[0]):>18.1f}" if last else f"{'':>18}"
        print(f"{sub:>7}{faces:>9}{ms:>9.2f}{step}")
        last = (faces, ms)
    print("Scaling: the dense scene by frame size (per-pixel cost)")
    print(f"{'size':>10}{'Mpx':>7}{'ms':>9}{'marginal ns/px':>16}")
    last = None
    for size in ((640, 360), (1280, 720), (1920, 1080), (3840, 2160)):
        st = sphere_frame(6, size)
        ms, _ = _time(st, max(5, runs // 2), render)
        px = size[0] * size[1]
        step = f"{1e6 * (ms - last[1]) / (px - last[0]):>16.2f}" if last else f"{'':>16}"
        print(f"{f'{size[0]}x{size[1]}':>10}{px / 1e6:>7.2f}{ms:>9.2f}{step}")
        last = (px, ms)


# ---------------------------------------------------------------- processes


def _env(**extra) -> dict:
    """The environment of a timed `animator` run: this one's, as a user's shell has it
    (no PYTHONDONTWRITEBYTECODE: without the modules' .pyc files every start-up
    compiles them from source again, about 0.2 s that an installed copy never pays)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), **extra}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def _animator(args: list[str], cwd: Path, **env) -> tuple[float, int | None, str]:
    """Run the animator command as a fresh process (through peak_rss.py): wall seconds,
    its peak RSS in KiB, stderr."""
    command = [sys.executable, str(HERE / "peak_rss.py"), *args]
    t0 = time.perf_counter()
    done = subprocess.run(command, cwd=cwd, env=_env(**env), capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} failed ({done.returncode}):\n{done.stderr}")
    m = re.search(r"peak_rss_kib (\d+)", done.stderr)
    return wall, int(m.group(1)) if m else None, done.stderr


def _ffmpeg_command(size, fps, quality: str, raw: Path, out: Path) -> list[str]:
    """The very command a chunked render's VideoWriter runs for its segments (their
    x264 threads and parameters: output.farm._segment_writer), reading `raw` instead
    of its pipe."""
    from animator.output.farm import SEGMENT_THREADS
    from animator.output.video import QUALITY, VideoWriter, ffmpeg_exe

    stub = types.SimpleNamespace(size=tuple(size), fps=Fraction(fps),
                                 settings=QUALITY[quality], partial_path=out, quality=quality,
                                 pix_fmt=VideoWriter.pix_fmt, threads=SEGMENT_THREADS,
                                 x264_params="open-gop=0", audio=None)
    stub._input = types.MethodType(VideoWriter._input, stub)
    stub._sound = types.MethodType(VideoWriter._sound, stub)
    command = VideoWriter._command(stub, ffmpeg_exe())
    command[command.index("-i") + 1] = str(raw)
    return command


#: A fresh process doing what `animator render` does before its first frame is drawn
#: (cli._cmd_render), each stage timed; the interpreter's own start is the wall time
#: left over.
_STARTUP = r"""
import sys, time
t0 = time.perf_counter()
import animator.cli
from animator.api import check_scene, load, timeline
from animator.checks import check
from animator.render import render
from animator.output import farm, video
t1 = time.perf_counter()
sb = load(sys.argv[1])
t2 = time.perf_counter()
tl = timeline(sb)
t3 = time.perf_counter()
check_scene(sb)
findings = list(check(sb, tl))
t4 = time.perf_counter()
render(tl.at(tl.frame_time(0)))
t5 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)
"""


def _startup_stages(board: Path, cwd: Path) -> dict[str, float]:
    """The warm start-up of `animator render` of `board`, stage by stage (seconds)."""
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", _STARTUP, str(board)], cwd=cwd, env=_env(),
                          capture_output=True, text=True, check=True)
    total = time.perf_counter() - t0
    _, load, tl, checks, first = map(float, done.stdout.split())
    return {"import": total - (load + tl + checks + first), "load": load, "timeline": tl,
            "checks": checks, "first frame": first, "total": total}


def end_to_end(tmp: Path, video_runs: int) -> None:
    """`animator render` as a fresh process, ffmpeg alone on the same frames, and one
    pipe to one ffmpeg."""
    import animator
    from animator.render import render
    from animator.output.video import QUALITY, count_frames

    board = tmp / "dense-turning.yaml"
    board.write_text(dense_board(10))
    out = tmp / "dense-turning.mp4"
    walls = [_animator(["render", str(board), "-o", str(out), "-q"], tmp)[0]
             for _ in range(video_runs)]
    wall = statistics.median(walls)
    frames = count_frames(out)
    sb = animator.load(board)
    quality = sb.output.quality
    preset, crf = QUALITY[quality]
    # ffmpeg alone: the same frames, rendered once to a raw file in the pixel format
    # VideoWriter sends (yuv420p, converted as VideoWriter converts them)
    from animator.output.video import VideoWriter
    from animator.output.yuv import to_yuv420

    raw = tmp / "frames.raw"
    tl = animator.timeline(sb)
    # the frames' own stages in this process, each summed over the 301 frames: the
    # timeline, the draw, the conversion to the pipe's pixel format
    spent = {"timeline": 0.0, "draw": 0.0, "conversion": 0.0}
    with open(raw, "wb") as f:
        for i in range(tl.frame_count):
            t0 = time.perf_counter()
            state = tl.at(tl.frame_time(i))
            t1 = time.perf_counter()
            frame = render(state)
            t2 = time.perf_counter()
            data = to_yuv420(frame) if VideoWriter.pix_fmt == "yuv420p" else frame
            t3 = time.perf_counter()
            f.write(data)
            spent["timeline"] += t1 - t0
            spent["draw"] += t2 - t1
            spent["conversion"] += t3 - t2
    starts = [_startup_stages(board, tmp) for _ in range(video_runs)]
    start = {key: statistics.median(s[key] for s in starts) for key in starts[0]}
    command = _ffmpeg_command(sb.output.size, sb.output.fps, quality, raw, tmp / "alone.mp4")
    alone = []
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run(command, check=True, stdin=subprocess.DEVNULL)
        alone.append(time.perf_counter() - t0)
    raw.unlink()
    ff = statistics.median(alone)
    # the same frames through one pipe to one ffmpeg, no chunks: api.frames -> VideoWriter
    direct_py = (
        "import sys, animator\n"
        "from animator.api import frames\n"
        "from animator.output.video import write_video\n"
        "sb = animator.load(sys.argv[1]); tl = animator.timeline(sb)\n"
        "write_video(frames(tl, range(tl.frame_count)), sys.argv[2], size=sb.output.size,\n"
        "            fps=sb.output.fps, quality=sb.output.quality,\n"
        "            expected_frames=tl.frame_count)\n")
    directs = []
    for _ in range(video_runs):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", direct_py, str(board), str(tmp / "direct.mp4")],
                       check=True, cwd=tmp, env=_env())
        directs.append(time.perf_counter() - t0)
    direct = statistics.median(directs)
    print()
    print(f"End to end: `animator render` of a 10 s, 30 fps, 1280x720 storyboard of the dense "
          f"scene turning (output.quality {quality!r}: x264 preset {preset}, CRF {crf})")
    print(f"  animator render : {wall:6.2f} s wall for {frames} frames = {frames / wall:5.1f} "
          f"frames/s, {10 / wall:.2f}x real time (fresh process, kernels cached; median "
          f"of {video_runs}: {', '.join(f'{w:.2f}' for w in walls)})")
    print(f"  ffmpeg alone    : {ff:6.2f} s for the same {frames} frames from a raw file "
          f"({frames / ff:.1f} frames/s; median of 3)")
    floor = start["total"] + spent["draw"] + ff
    print(f"  its floor       : {floor:6.2f} s = warm start-up {start['total']:.2f} s + the "
          f"{frames} frames' draw {spent['draw']:.2f} s in one process + ffmpeg alone "
          f"{ff:.2f} s")
    print(f"  render / floor = {wall / floor:.2f} (target <= 1.15); real time / render = "
          f"{10 / wall:.2f} (target >= 2.5); render / ffmpeg alone = {wall / ff:.2f}")
    print("  stage by stage (seconds; start-up: a fresh process up to its first frame, median "
          f"of {video_runs}; frames: summed over the {frames} in one process):")
    print(f"    start-up   interpreter and import {start['import']:.2f}, load "
          f"{start['load']:.2f}, timeline {start['timeline']:.2f}, checks {start['checks']:.2f}, "
          f"first frame (kernels loaded) {start['first frame']:.2f}")
    print(f"    frames     timeline {spent['timeline']:.2f}, draw {spent['draw']:.2f}, "
          f"conversion {spent['conversion']:.2f}; encoding (ffmpeg alone) {ff:.2f}")
    rest = wall - start["total"] - sum(spent.values()) - ff
    print(f"    the render's wall time less all of these: {rest:+.2f} (the pipe, the segments' "
          f"join and what did not overlap; negative: the encoder ran beside the draw)")
    slowest = max([("start-up", start["total"]), ("encoding", ff)] + list(spent.items()),
                  key=lambda kv: kv[1])
    print(f"    slowest stage: {slowest[0]} ({slowest[1]:.2f} s)")
    print(f"  for comparison, one pipe to one ffmpeg (api.frames -> video.write_video, no "
          f"chunks): {direct:.2f} s = {frames / direct:.1f} frames/s, {direct / ff:.2f}x "
          f"ffmpeg alone, {10 / direct:.2f}x real time")


def _timed_render(tmp: Path, board: Path, name: str, *extra: str) -> tuple[float, int]:
    from animator.output.video import count_frames

    out = tmp / f"{name}.mp4"
    command = [sys.executable, "-m", "animator", "render", str(board), "-o", str(out), "-q",
               "--fresh", *extra]
    start = time.perf_counter()
    subprocess.run(command, check=True, cwd=tmp, env=_env())
    return time.perf_counter() - start, count_frames(out)


def farm_figures(tmp: Path, video_runs: int) -> None:
    """Wall time of the 10 s 720p render in this process, on 2 local workers and on a
    LocalCluster (medians)."""
    board = tmp / "dense-turning.yaml"
    board.write_text(dense_board(10))
    runs = [("this process (--workers 1)", ("--workers", "1")),
            ("2 local workers", ("--workers", "2"))]
    for label, extra in runs:
        timed = [_timed_render(tmp, board, "farm", *extra) for _ in range(video_runs)]
        wall, frames = statistics.median(w for w, _ in timed), timed[0][1]
        print(f"  chunked, {label:<26}: {wall:6.2f} s wall for {frames} frames "
              f"({frames / wall:.1f} frames/s; median of {video_runs})")
    try:
        from distributed import LocalCluster
    except ImportError:
        print("  chunked, LocalCluster: skipped (pip install 'animator[cluster]')")
        return
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None,
                      env={"NUMBA_NUM_THREADS": "1"}) as cluster:
        wall, frames = _timed_render(tmp, board, "dask", "--scheduler",
                                     cluster.scheduler_address)
    print(f"  chunked, {'LocalCluster of 2 workers':<26}: {wall:6.2f} s wall for {frames} "
          f"frames ({frames / wall:.1f} frames/s; cluster start not counted)")


#: a warm still's stages in one fresh process, as `animator still` goes through them;
#: prints the seconds of each and whether trimesh was imported
STILL_STAGES = """
import sys, time
t0 = time.perf_counter()
import animator.cli
from animator.api import check_scene, load, render_frame, timeline
from animator.output.files import write_png
from animator.watch import storyboard_files
t1 = time.perf_counter()
sb = load(sys.argv[1])
t2 = time.perf_counter()
check_scene(sb)
tl = timeline(sb)
t3 = time.perf_counter()
image = render_frame(tl, 0)
t4 = time.perf_counter()
write_png(image, sys.argv[2])
t5 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4, "trimesh" in sys.modules)
"""


def startup(tmp: Path) -> None:
    board = tmp / "sphere.yaml"
    board.write_text(SPHERE_STILL)
    png = tmp / "sphere.png"
    cache = tmp / "numba-cache"
    meshes = tmp / "mesh-cache"  # the built-mesh cache (animator/scene/mesh_cache.py)
    first, _, _ = _animator(["still", str(board), "-o", str(png), "-q"], tmp,
                            NUMBA_CACHE_DIR=str(cache), ANIMATOR_CACHE_DIR=str(meshes))
    second, _, _ = _animator(["still", str(board), "-o", str(png), "-q"], tmp,
                             NUMBA_CACHE_DIR=str(cache), ANIMATOR_CACHE_DIR=str(meshes))
    usual, unbuilt = [], []
    for i in range(5):
        usual.append(_animator(["still", str(board), "-o", str(png), "-q"], tmp,
                               ANIMATOR_CACHE_DIR=str(meshes))[0])
        unbuilt.append(_animator(["still", str(board), "-o", str(png), "-q"], tmp,
                                 ANIMATOR_CACHE_DIR=str(tmp / f"empty-mesh-cache-{i}"))[0])
    imports = []
    for _ in range(3):  # the still's imports alone, in a fresh process
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import animator.cli, animator.api"], cwd=tmp,
                       env=_env(ANIMATOR_CACHE_DIR=str(meshes)), check=True)
        imports.append(time.perf_counter() - t0)
    stages = []
    for _ in range(5):
        done = subprocess.run([sys.executable, "-c", STILL_STAGES, str(board), str(png)],
                              cwd=tmp, env=_env(ANIMATOR_CACHE_DIR=str(meshes)), check=True,
                              capture_output=True, text=True)
        *seconds, trimesh = done.stdout.split()
        stages.append([float(x) for x in seconds] + [trimesh == "True"])
    split = [statistics.median(run[k] for run in stages) for k in range(5)]
    print()
    print("Start-up: `animator still` of the sphere scene (1280x720), wall time")
    print(f"  first run, empty kernel cache (every kernel compiled): {first:6.2f} s")
    print(f"  second run (kernels cached)                          : {second:6.2f} s")
    print(f"  warm (kernels and meshes cached), median of 5        : "
          f"{statistics.median(usual):6.2f} s   (target <= 1.0 s)")
    print(f"  kernels cached, empty mesh cache, median of 5        : "
          f"{statistics.median(unbuilt):6.2f} s")
    print(f"    of which Python start-up and imports, median of 3   : "
          f"{statistics.median(imports):6.2f} s")
    print("    warm stages in one process, medians of 5: imports {:.3f} s, load {:.3f} s, "
          "timeline {:.3f} s, first render {:.3f} s, PNG {:.3f} s; trimesh imported: {}"
          .format(*split, "yes" if any(run[5] for run in stages) else "no"))


def memory(tmp: Path) -> None:
    """Peak RSS of the process that renders: `--workers 1`, so the frames are drawn in
    the animator process itself (with more workers it only hands chunks out)."""
    print()
    print("Memory: peak RSS of the animator process rendering (--workers 1; ffmpeg not "
          "counted), antialias 1")
    rows = []
    for seconds, size in ((1, (1280, 720)), (10, (1280, 720)), (1, (1920, 1080))):
        board = tmp / f"dense-{seconds}-{size[1]}.yaml"
        board.write_text(dense_board(seconds, size))
        _, rss, _ = _animator(["render", str(board), "-o", str(tmp / "m.mp4"), "-q",
                               "--workers", "1", "--fresh"], tmp)
        rows.append((30 * seconds + 1, size, rss))
    for frames, size, rss in rows:
        print(f"  {frames:>3} frames {size[0]}x{size[1]}: {rss / 1024:7.1f} MiB")
    a, b = rows[0][2], rows[1][2]
    print(f"  {rows[1][0]} vs {rows[0][0]} frames: {100 * (b - a) / a:+.1f} %")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=21, help="timed renders per figure")
    parser.add_argument("--video-runs", type=int, default=3,
                        help="renders per end-to-end figure (median)")
    parser.add_argument("--skip-video", action="store_true", help="no end-to-end / memory")
    parser.add_argument("--skip-startup", action="store_true")
    parser.add_argument("--skip-scaling", action="store_true")
    parser.add_argument("--skip-farm", action="store_true",
                        help="no chunked renders on 1 and 2 workers and a LocalCluster")
    parser.add_argument("--only-shadows", action="store_true",
                        help="only the shadow figures")
    parser.add_argument("--only-textures", action="store_true",
                        help="only the texture figures")
    args = parser.parse_args()
    t_start = time.perf_counter()
    header()
    if args.only_shadows:
        shadow_figures(args.runs)
        print(f"\n{_load()}; the whole run took {time.perf_counter() - t_start:.0f} s")
        return
    if args.only_textures:
        texture_figures(args.runs)
        print(f"\n{_load()}; the whole run took {time.perf_counter() - t_start:.0f} s")
        return
    medians = frame_figures(args.runs)
    shadow_figures(args.runs)
    texture_figures(args.runs)
    shading_models(args.runs)
    base = baseline(args.runs, medians)
    timeline_figures(args.runs)
    storyboard_frames(args.runs, base)
    with tempfile.TemporaryDirectory(prefix="animator-bench-") as name:
        tmp = Path(name)
        if not args.skip_video:
            end_to_end(tmp, args.video_runs)
            if not args.skip_farm:
                farm_figures(tmp, args.video_runs)
        if not args.skip_startup:
            startup(tmp)
        if not args.skip_video:
            memory(tmp)
        shutil.rmtree(tmp / "numba-cache", ignore_errors=True)
    if not args.skip_scaling:
        scaling(args.runs)
    print()
    print(f"{_load()}; the whole run took {time.perf_counter() - t_start:.0f} s")


if __name__ == "__main__":
    main()
